// The demo's room survey in-process, over many seeds: what it reports (EOP sigmas, check-point
// sigmas with and without the EOP covariance, sigma0) agrees with the scatter of its errors
// against the truth. One seed is one draw; forty make the check sharp.
#include <gtest/gtest.h>

#include <cmath>

#include "apps/room_survey.h"
#include "estimation/errors.h"
#include "estimation/rig_io.h"
#include "tests/test_support.h"

namespace collinear {
namespace apps {
namespace {

TEST(RoomSurvey, ReportedSigmasMatchTheScatterOverSeeds) {
  const Rig rig = ReadRig(testing::ConfigPath("room_rig.yaml"));
  constexpr int kSeeds = 40;
  double eop_z2 = 0.0, chi2_true = 0.0, chi2_eop = 0.0, chi2_obs = 0.0, s0_2 = 0.0;
  for (int seed = 1; seed <= kSeeds; ++seed) {
    RoomSurveyOptions options;
    options.seed = seed;
    const RoomSurveyResult r = RunRoomSurvey(rig, options);
    ASSERT_EQ(r.control.size(), 82u);
    ASSERT_EQ(r.check_points.size(), 200u);
    // The room's extent is 8 x 5 x 2.5 m around the cameras.
    EXPECT_NEAR((r.room_max - r.room_min).x(), 8.0, 1e-12);
    EXPECT_NEAR((r.room_max - r.room_min).y(), 5.0, 1e-12);
    EXPECT_NEAR((r.room_max - r.room_min).z(), 2.5, 1e-12);
    for (const RoomSurveyCamera& c : r.cameras) EXPECT_GE(c.num_observations, 15);
    const RoomSurveySummary s = Summarize(r);
    eop_z2 += s.eop_z_rms * s.eop_z_rms;
    chi2_true += s.true_rig.mean_chi2_per_dof;
    chi2_eop += s.resected_with_eop.mean_chi2_per_dof;
    chi2_obs += s.resected.mean_chi2_per_dof;
    s0_2 += s.resection_sigma0_rms * s.resection_sigma0_rms;
  }
  eop_z2 /= kSeeds;
  chi2_true /= kSeeds;
  chi2_eop /= kSeeds;
  chi2_obs /= kSeeds;
  const double s0 = std::sqrt(s0_2 / kSeeds);
  std::printf(
      "mean EOP z^2 %.3f, chi2/dof true rig %.3f, resected with EOP %.3f, obs only %.3f, "
      "resection sigma0 rms %.4f\n",
      eop_z2, chi2_true, chi2_eop, chi2_obs, s0);
  // 960 EOP errors over their sigmas (correlated within a camera): mean square 1 within ~10%.
  EXPECT_NEAR(eop_z2, 1.0, 0.15);
  // 24000 check-point errors with the true rig: 1 within a few percent.
  EXPECT_NEAR(chi2_true, 1.0, 0.05);
  // With the resected rig and the EOP covariance propagated: 1 again (the sigmas are honest)...
  EXPECT_NEAR(chi2_eop, 1.0, 0.2);
  // ... while the observation-only sigmas are too small for these errors.
  EXPECT_GT(chi2_obs, 1.5);
  // About 9000 degrees of freedom in the resections: sigma0 rms 1 within 3%.
  EXPECT_NEAR(s0, 1.0, 0.03);
}

TEST(RoomSurvey, BadOptionsAreRefused) {
  const Rig rig = ReadRig(testing::ConfigPath("room_rig.yaml"));
  RoomSurveyOptions options;
  options.sigma_px = 0.0;
  EXPECT_THROW(RunRoomSurvey(rig, options), InputError);
  options = RoomSurveyOptions();
  options.check_max = options.check_min;
  EXPECT_THROW(RunRoomSurvey(rig, options), InputError);
  // A rig of one camera cannot intersect anything.
  Rig one = rig;
  one.cameras.resize(1);
  EXPECT_THROW(RunRoomSurvey(one, RoomSurveyOptions()), InputError);
}

}  // namespace
}  // namespace apps
}  // namespace collinear
