// Issue 6 §3's claims, on sequences this test renders (label long: minutes):
//  - Table 4.4: on the clean stereo book sequence (90 frames, 0.1956 m) tracking from geometry and
//    LK-then-triangulation agree to 0.01 mm in X, Y and Z in every frame;
//  - the room experiments (target partly occluded in one camera, low texture in one view, a
//    light change, heavy lens distortion; 30 frames each): tracking from geometry at windows 2, 5
//    and 10 keeps the 3D track (fix within 10 mm of the truth) at least as often as LK-then-
//    triangulation, with an RMSE no larger. On the drill the geometry tracker is the chuck model
//    (frontend/chuck_tracker.h, compare-trackers' --geometry_model=auto), which also starts from
//    the truth's bit direction; both are scored on the BWB centre C it tracks.
// Both trackers start from the truth (collinear compare-trackers); scores are recomputed here
// from the per-frame CSV and truth.csv.
#include <gtest/gtest.h>

#include "apps/compare_trackers_test_util.h"
#include "frontend/geometry_stage.h"
#include "tests/test_support.h"

namespace collinear {
namespace {

std::string Render(const std::string& dir, const std::string& args) {
  std::string out;
  EXPECT_EQ(testing::RunCommand(testing::CollinearBinary() + " render --quiet " + args +
                                    " --output=" + dir, &out), 0) << out;
  return dir;
}

testing::TrackedRuns Compare(const std::string& dir) {
  std::string out;
  EXPECT_EQ(testing::RunCommand(testing::CollinearBinary() + " compare-trackers --source=dataset:" +
                                    dir + " --windows=2,5,10 --output=" + dir + ".csv", &out), 0)
      << out;
  std::cout << out;
  return testing::ReadPerFrame(dir + ".csv");
}

TEST(CompareTrackersLongTest, Table44GeometryAgreesWithLkToAHundredthOfAMillimetre) {
  if (!HaveGeometryTracker()) GTEST_SKIP() << "built without frontend/geometry_tracker.h";
  const std::string dir = Render(testing::MakeTempDir("table44_") + "/book90",
                                 "--scene=configs/scenes/stereo.yaml --trajectory=book "
                                 "--noise_dn=0 --shot_noise=0");
  const testing::TrackedRuns runs = Compare(dir);
  const auto truth = ReadTruth(dir + "/truth.csv");
  const auto& lk = runs.at({"lk+intersection", 0});
  ASSERT_EQ(lk.size(), 90u);
  for (int w : {2, 5, 10}) {
    const auto& geo = runs.at({"geometry-ceres", w});
    ASSERT_EQ(geo.size(), lk.size());
    Eigen::Vector3d max_diff = Eigen::Vector3d::Zero();
    for (size_t i = 1; i < lk.size(); ++i) {
      ASSERT_TRUE(lk[i].ok && geo[i].ok) << "frame " << i << " window " << w;
      max_diff = max_diff.cwiseMax((geo[i].X - lk[i].X).cwiseAbs());
    }
    for (int a = 0; a < 3; ++a) {
      EXPECT_LT(max_diff[a], 1e-5) << "axis " << "XYZ"[a] << " window " << w << ": largest |geometry - LK| "
                                   << 1e3 * max_diff[a] << " mm";
    }
    // Both against the truth: the total motion to the last frame.
    const Eigen::Vector3d true_motion = truth.at(89).bwb - truth.at(0).bwb;
    EXPECT_LT(((geo.back().X - geo.front().X) - true_motion).norm(), 2e-3) << "window " << w;
  }
  const Eigen::Vector3d true_motion = truth.at(89).bwb - truth.at(0).bwb;
  EXPECT_NEAR(true_motion.norm(), 0.1956, 1e-6);
  EXPECT_LT(((lk.back().X - lk.front().X) - true_motion).norm(), 2e-3);
}

class RoomExperiment : public ::testing::TestWithParam<const char*> {};

TEST_P(RoomExperiment, GeometryKeepsTheTrackAtLeastAsOftenAndAsAccuratelyAsLk) {
  if (!HaveGeometryTracker()) GTEST_SKIP() << "built without frontend/geometry_tracker.h";
  const std::string scene = GetParam();
  const std::string dir = Render(testing::MakeTempDir("room_experiment_") + "/" + scene,
                                 "--scene=configs/scenes/" + scene +
                                     ".yaml --trajectory=random_walk --frames=30 --seed=3");
  const testing::TrackedRuns runs = Compare(dir);
  const auto truth = ReadTruth(dir + "/truth.csv");
  const testing::Score lk = testing::ScoreRun(runs.at({"lk+intersection", 0}), truth, 0.01);
  for (int w : {2, 5, 10}) {
    const testing::Score geo = testing::ScoreRun(runs.at({"geometry-chuck", w}), truth, 0.01);
    EXPECT_GE(geo.success, lk.success) << scene << " window " << w;
    EXPECT_LE(geo.rmse_m, lk.rmse_m) << scene << " window " << w;
    // What was measured (benchmarks/README.md, geomroom): every frame within 10 mm, RMSE about
    // 0.5 mm, against LK's 10-14 of 29 frames and 12-19 mm.
    EXPECT_EQ(geo.success, geo.frames) << scene << " window " << w;
    EXPECT_LT(geo.rmse_m, 2e-3) << scene << " window " << w;
  }
}

INSTANTIATE_TEST_SUITE_P(Variants, RoomExperiment,
                         ::testing::Values("room_occluded", "room_low_texture",
                                           "room_light_change", "room_distorted"));

}  // namespace
}  // namespace collinear
