// Issue 6 §3's claims, on sequences this test renders (label long: minutes):
//  - Table 4.4: on the clean stereo book sequence (90 frames, 0.1956 m) tracking from geometry and
//    LK-then-triangulation agree to 0.01 mm in X, Y and Z at the last frame (the dissertation's
//    Table 4.4 compares the last frame; the per-frame difference, its Figure 4.8, is printed).
//    Rendered with the lens blur (collinear render --psf_sigma_px=2.5 --psf_samples=2, whose
//    PSF cells are integrated exactly at edges since s5-blur5), clean, 8-bit. MET at the last
//    frame (measured 2026-12-13, s5-blur5): geometry - LK +0.0017 / -0.0025 / +0.0048 mm at
//    windows 2, 5 and 10; LK - truth -0.0015 / +0.0013 / -0.0015 mm, geometry - truth
//    +0.0003 / -0.0012 / +0.0034 mm; 3D RMSE over the 89 frames LK 0.016, geometry 0.024 mm.
//    Not with margin per frame: |geometry - LK| reaches 0.028 / 0.006 / 0.007 mm (rms 0.011 /
//    0.003 / 0.004) and 59 of the 90 frames are within 0.01 mm on all three axes: the X (depth)
//    difference jitters +-0.01 mm from frame to frame, so the last frame's pass is partly the
//    frame's luck. The blur is what decides (same measurement, last frame geometry - LK):
//    sigma 1.0 px -0.047 / -0.015 / +0.055 mm (9 of 90 frames within 0.01 mm), 1.5 px
//    -0.0100 / -0.0053 / +0.0134 (X fails by 0.00002 mm: -0.010019; Z by 0.0034; 42 of 90),
//    2.5 px as above. At sigma 1.5:
//    LK - truth +0.039 / +0.002 / -0.011 mm, geometry - truth +0.029 / -0.003 / +0.002 mm;
//    per frame |geometry - LK| <= 0.028 / 0.005 / 0.015 mm, both trackers' 3D RMSE 0.03 mm.
//    History: on the default renders (point-sampled texture, 4 x 4 jittered edge samples) the
//    difference was 0.71 / 0.04 / 0.16 mm (s3-geomcore); with the session-4 lens blur, which
//    point-sampled the PSF grid, 0.16 / 0.04 / 0.18 mm: the marker's saddle (the tracked point,
//    190 DN of contrast) moved by half a grid cell left 4-7 DN rms at the true motion (first-order
//    edge error). The exact-edge cells bring that to 0.014 DN (frontend/renderer_test
//    LensBlurredMarkerMovedBySubPixelIsTheShiftedRender), and the difference fell 15-fold.
//    What limits sigma 1.5 is not the images (measured, benchmarks/README.md "Session 5: blur5"):
//    re-rendered at 4 samples/px the last-frame difference is -0.0117 / -0.0059 / +0.0150 mm;
//    without the 8-bit rounding (frontend/table44_float_long_test: the same frames as float DN,
//    in-process) tracking from geometry is as far from the truth as on the 8-bit images (rms
//    over the 89 frames 0.025 / 0.006 / 0.005 mm both), and its last frame is still
//    +0.0013 / -0.0071 / +0.0127 mm from LK's. Nor the trackers' settings: LK's convergence
//    (--epsilon_px=0.0001 --iterations=100: last frame -0.0095 / -0.0051 / +0.0131 mm), the
//    geometry tracker's re-keying (--geometry_rekey_ratio=1000: -0.0022 / -0.0051 / +0.0127)
//    or plane normal (--geometry_normal=truth: -0.0016 / -0.0046 / +0.0127), and on the float
//    frames its iterations (50 per level), patch (21 x 21), loss (none) or brightness model
//    (none), each within 0.0004 mm rms of the default. Both trackers' errors against the truth
//    move together from frame to frame (X, the depth: +0.02 +- 0.02 mm, 0.003 px of
//    disparity), and geometry - LK drifts in Z by ~0.00015 mm per frame, which is LK's: LK -
//    truth in Z averages -0.0004 mm over frames 1-29 and -0.0084 over 60-89, geometry - truth
//    +0.0031 and +0.0036 (LK chains consecutive frames, the geometry tracker keeps a key frame). Not identified further (candidates: the trackers' image resampling,
//    bilinear in LK and Catmull-Rom in the geometry solvers, whose residual at the true motion
//    on the marker is ~0.2 DN against the render's 0.014 DN). That a softer image (2.5 px)
//    brings both trackers to the truth and to each other, removing LK's Z drift, while the
//    render is shift-consistent at every sigma, points at the trackers' image resampling.
//    Session 6 (t44) resolved it: like for like (tracking from geometry built from LK's own
//    windows, frontend/lk_motion.h) the two agree within 0.004 mm at every frame; the
//    default geometry tracker's per-frame difference is its different image model and pixels,
//    and the common jitter against the truth is the trackers' sub-pixel interpolation phase error
//    (pixel locking; Catmull-Rom has bilinear's phase response), not the render
//    (frontend/table44_phase_long_test; benchmarks/README.md "Session 6: t44");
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

testing::TrackedRuns Compare(const std::string& dir, const std::string& extra = "",
                             const std::string& tag = "") {
  std::string out;
  EXPECT_EQ(testing::RunCommand(testing::CollinearBinary() + " compare-trackers --source=dataset:" +
                                    dir + " --windows=2,5,10 " + extra + " --output=" + dir + tag +
                                    ".csv", &out), 0)
      << out;
  std::cout << out;
  return testing::ReadPerFrame(dir + tag + ".csv");
}

// Per axis max and rms of a - b over frames 1.. (both with fixes; a frame without is a failure).
struct AxisStats {
  Eigen::Vector3d max = Eigen::Vector3d::Zero(), rms = Eigen::Vector3d::Zero();
};
AxisStats Diff(const std::vector<testing::TrackedFrame>& a,
               const std::vector<testing::TrackedFrame>& b, const std::string& what) {
  AxisStats s;
  EXPECT_EQ(a.size(), b.size()) << what;
  const size_t n = std::min(a.size(), b.size());
  for (size_t i = 1; i < n; ++i) {
    EXPECT_TRUE(a[i].ok && b[i].ok) << what << ": frame " << i;
    const Eigen::Vector3d d = a[i].X - b[i].X;
    s.max = s.max.cwiseMax(d.cwiseAbs());
    s.rms += d.cwiseAbs2();
  }
  s.rms = (s.rms / std::max<size_t>(n - 1, 1)).cwiseSqrt();
  std::printf("%-44s max %.4f %.4f %.4f  rms %.4f %.4f %.4f mm\n", what.c_str(), 1e3 * s.max[0],
              1e3 * s.max[1], 1e3 * s.max[2], 1e3 * s.rms[0], 1e3 * s.rms[1], 1e3 * s.rms[2]);
  return s;
}

std::vector<testing::TrackedFrame> TruthRun(const std::vector<testing::TrackedFrame>& like,
                                            const std::map<int64_t, TruthRecord>& truth) {
  std::vector<testing::TrackedFrame> t = like;
  for (testing::TrackedFrame& f : t) {
    f.ok = true;
    f.X = truth.at(f.frame).bwb;
  }
  return t;
}

// Table 4.4 on the clean, lens-blurred stereo book sequence (90 frames, 0.1956 m), at PSF
// sigma 2.5 px and 1.5 px (collinear render --psf_sigma_px=S --psf_samples=2).
//  - Like for like (what the dissertation's comparison is: Eq. 4.21-4.27 are LK's normal
//    equations in 3D): tracking from geometry built from LK's own windows, interpolation,
//    gradients and pyramid (compare-trackers --lk_motion=joint, 'geometry-lk',
//    frontend/lk_motion.h) against LK-then-triangulation: within 0.01 mm in X, Y and Z at EVERY
//    frame, with both LK interpolations. Measured (session 6, t44; benchmarks/README.md
//    "Session 6: t44"): max |geometry-lk - LK| PSF 2.5 0.0022 / 0.0003 / 0.0003 mm (bilinear);
//    PSF 1.5 0.0039 / 0.0009 / 0.0024 (bilinear), 0.0022 / 0.0004 / 0.0006 (Catmull-Rom);
//    with LK's 6-point Lagrange sampler (--lk_interpolation=lagrange6) 0.0053 / 0.0010 / 0.0005
//    (2.5 px) and 0.0056 / 0.0007 / 0.0008 (1.5 px), and LK - truth in X at 1.5 px falls from
//    0.027 to 0.0061 mm rms (checked < 0.01 mm): the interpolation phase error removed.
//  - The default geometry tracker (Ceres window, 15 x 15 bicubic patch, affine warp, key frame,
//    robust loss) against LK: the last frame within 0.01 mm at PSF 2.5 (Table 4.4's criterion;
//    measured +0.0017 / -0.0025 / +0.0048) and per frame within 0.05 mm (measured 0.028): per
//    frame it is not within 0.01 mm (31 of 89 frames over): a different image model on different
//    pixels, each weighting every frame's 8-bit rounding its own way (the per-frame difference
//    grows 3.2-fold at 1/3 of the contrast; giving LK the Catmull-Rom sampler removes only 15 %:
//    README "Session 7: lag7").
//  - Both against the truth: the total motion of each within 0.1 mm, and every frame's error
//    within 0.1 mm per axis (measured max LK X 0.038 mm at 2.5, 0.069 at 1.5: the sub-pixel
//    interpolation's phase error common to every tracker, frontend/table44_phase_long_test).
class Table44 : public ::testing::TestWithParam<double> {};

TEST_P(Table44, GeometryAgreesWithLkToAHundredthOfAMillimetreAtEveryFrame) {
  if (!HaveGeometryTracker()) GTEST_SKIP() << "built without frontend/geometry_tracker.h";
  const double sigma = GetParam();
  char args[160];
  std::snprintf(args, sizeof(args),
                "--scene=configs/scenes/stereo.yaml --trajectory=book --noise_dn=0 --shot_noise=0 "
                "--psf_sigma_px=%.1f --psf_samples=2", sigma);
  const std::string dir = Render(testing::MakeTempDir("table44_") + "/book90", args);
  const auto truth = ReadTruth(dir + "/truth.csv");
  const Eigen::Vector3d true_motion = truth.at(89).bwb - truth.at(0).bwb;
  EXPECT_NEAR(true_motion.norm(), 0.1956, 1e-6);
  for (const char* interpolation : {"bilinear", "catmull_rom", "lagrange6"}) {
    const bool lagrange = std::string(interpolation) == "lagrange6";
    const testing::TrackedRuns runs =
        Compare(dir, std::string("--lk_motion=joint --lk_interpolation=") + interpolation,
                std::string("_") + interpolation);
    const auto& lk = runs.at({"lk+intersection", 0});
    ASSERT_EQ(lk.size(), 90u);
    const std::string tag =
        " (PSF " + std::to_string(sigma) + " px, LK " + std::string(interpolation) + ")";
    // Like for like, every frame.
    const AxisStats like = Diff(runs.at({"geometry-lk", 0}), lk, "geometry-lk - LK");
    for (int a = 0; a < 3; ++a) {
      EXPECT_LT(like.max[a], 1e-5) << "axis " << "XYZ"[a] << tag;
    }
    const std::vector<testing::TrackedFrame> t = TruthRun(lk, truth);
    for (const auto* run : {&lk, &runs.at({"geometry-lk", 0})}) {
      const AxisStats e = Diff(*run, t, run == &lk ? "LK - truth" : "geometry-lk - truth");
      EXPECT_LT(e.max.maxCoeff(), 1e-4) << tag;
      EXPECT_LT(((run->back().X - run->front().X) - true_motion).norm(), 1e-4) << tag;
      // The 6-point sampler removes the interpolation's phase error (frontend/lucas_kanade.h):
      // at 1.5 px LK - truth X rms 0.0061 mm (bilinear 0.0274).
      if (lagrange && sigma < 2.0) {
        EXPECT_LT(e.rms.x(), 0.01e-3) << tag;
      }
    }
    for (int w : {2, 5, 10}) {
      const auto& geo = runs.at({"geometry-ceres", w});
      const AxisStats d = Diff(geo, lk, "geometry-ceres window " + std::to_string(w) + " - LK");
      Diff(geo, t, "geometry-ceres window " + std::to_string(w) + " - truth");
      const Eigen::Vector3d last = geo.back().X - lk.back().X;
      std::printf("window %d: last frame geometry - LK %.4f %.4f %.4f mm\n", w, 1e3 * last[0],
                  1e3 * last[1], 1e3 * last[2]);
      // Table 4.4's own criterion (the last frame) holds at 2.5 px with bilinear LK and at 1.5 px
      // only with Catmull-Rom LK (bilinear misses Z by 0.0034 mm, README "Session 5: blur5b").
      if (!lagrange && (sigma > 2.0 || std::string(interpolation) == "catmull_rom")) {
        for (int a = 0; a < 3; ++a) {
          EXPECT_LT(std::abs(last[a]), 1e-5) << "axis " << "XYZ"[a] << " window " << w << tag;
        }
      }
      // (Against the 6-point LK the default geometry tracker, still Catmull-Rom, keeps the phase
      // error the LK lost: up to 0.069 mm at 1.5 px; not guarded.)
      if (!lagrange) {
        EXPECT_LT(d.max.maxCoeff(), 0.05e-3) << "window " << w << tag;
      }
      EXPECT_LT(((geo.back().X - geo.front().X) - true_motion).norm(), 1e-4) << "window " << w;
    }
  }
}

INSTANTIATE_TEST_SUITE_P(LensBlur, Table44, ::testing::Values(2.5, 1.5));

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
