// Issue 6 §3's claims, on sequences this test renders (label long: minutes):
//  - Table 4.4: on the clean stereo book sequence (90 frames, 0.1956 m) tracking from geometry and
//    LK-then-triangulation agree to 0.01 mm in X, Y and Z at the last frame (the dissertation's
//    Table 4.4 compares the last frame; the per-frame difference, its Figure 4.8, is printed).
//    NOT MET on our renders (measured 2026-12-13, s3-geomcore: last-frame difference 0.71 / 0.04 /
//    0.16 mm at every window): LK itself is 0.275 / 0.095 / 0.180 mm from the truth there and
//    geometry 0.99 / 0.13 / 0.02 mm, so 0.01 mm agreement would need both within ~0.005 mm
//    (~0.002 px of disparity: 1 mm in X, the depth, is 0.17 px) of the truth.
//    s4-render4 found that the texture is not what limits it here: the tracked point is the
//    marker's centre, a black/white saddle, and at the TRUE motion the marker patch's residual
//    is 6 DN rms (20 DN max) between two renders, on lens-blurred float renders too
//    (RenderOptions::psf_sigma_px 1.5, float_output), where the cover texture 6 cm away is
//    consistent to 0.01-0.03 DN and recovered to 0.003-0.005 px (frontend/geometry_tracker_test).
//    Re-rendered with the lens blur (collinear render --psf_sigma_px=1.5 --psf_samples=2) the
//    last-frame difference is 0.16 / 0.04 / 0.18 mm and both trackers' errors move together
//    (LK - truth -0.60 / 0.14 / -0.02 mm, geometry - truth -0.44 / 0.10 / 0.16 mm): the
//    lens-blurred renders still carry the edge error of the PSF integral, which point-samples
//    the marker's sharp edges (first order in the sample spacing: a shift by half a sample
//    leaves 4.6 DN rms on the saddle at 2 samples/px, 2.0 DN at 4; benchmarks/README.md
//    "Session 4: render4"); area-averaged PSF samples would make it second order (not done).
//    Neither the surface normal of the affine warp (--geometry_normal=truth), nor tracking
//    against frame 0 without re-keys (--geometry_rekey_ratio=1000), nor 8 x 8 edge samples
//    changes this by more than ~0.1 mm.
//    The check stays at the 0.01 mm and fails honestly;
//  - the room experiments (target partly occluded in one camera, low texture in one view, a
//    light change, heavy lens distortion; 30 frames each): tracking from geometry at windows 2, 5
//    and 10 keeps the 3D track (fix within 10 mm of the truth) at least as often as LK-then-
//    triangulation, with an RMSE no larger. On the drill the geometry tracker is the chuck model
//    (frontend/chuck_tracker.h, compare-trackers' --geometry_model=auto), which also starts from
//    the truth's bit direction; both are scored on the BWB centre C it tracks.
// Both trackers start from the truth (collinear compare-trackers); scores are recomputed here
// from the per-frame CSV and truth.csv.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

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
  const Eigen::Vector3d lk_last_error = lk.back().X - truth.at(89).bwb;
  std::printf("LK last frame - truth: %.4f %.4f %.4f mm\n", 1e3 * lk_last_error[0],
              1e3 * lk_last_error[1], 1e3 * lk_last_error[2]);
  for (int w : {2, 5, 10}) {
    const auto& geo = runs.at({"geometry-ceres", w});
    ASSERT_EQ(geo.size(), lk.size());
    Eigen::Vector3d max_diff = Eigen::Vector3d::Zero();
    std::printf("window %d, geometry - LK per frame (Figure 4.8), mm:\n", w);
    for (size_t i = 1; i < lk.size(); ++i) {
      ASSERT_TRUE(lk[i].ok && geo[i].ok) << "frame " << i << " window " << w;
      const Eigen::Vector3d d = geo[i].X - lk[i].X;
      max_diff = max_diff.cwiseMax(d.cwiseAbs());
      std::printf("  %2zu %8.4f %8.4f %8.4f\n", i, 1e3 * d[0], 1e3 * d[1], 1e3 * d[2]);
    }
    const Eigen::Vector3d last = geo.back().X - lk.back().X;
    const Eigen::Vector3d geo_last_error = geo.back().X - truth.at(89).bwb;
    std::printf("window %d: last frame geometry - LK %.4f %.4f %.4f mm, geometry - truth %.4f %.4f "
                "%.4f mm, largest per-frame |difference| %.4f %.4f %.4f mm\n",
                w, 1e3 * last[0], 1e3 * last[1], 1e3 * last[2], 1e3 * geo_last_error[0],
                1e3 * geo_last_error[1], 1e3 * geo_last_error[2], 1e3 * max_diff[0],
                1e3 * max_diff[1], 1e3 * max_diff[2]);
    for (int a = 0; a < 3; ++a) {
      EXPECT_LT(std::abs(last[a]), 1e-5) << "axis " << "XYZ"[a] << " window " << w
                                         << ": last frame |geometry - LK| " << 1e3 * std::abs(last[a])
                                         << " mm (see the header for why this is not met)";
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
