// The 8-bit floor of the rendered-pair recovery (issue 6 §3, "recovery of a known 3D motion from
// rendered image pairs to 0.01 px-equivalent"), over several lens-blurred pairs of the book's
// cover instead of the one pair of geometry_tracker_test: float renders, the same renders
// rounded to 8 bits (what Mono8 writes), and rounded after a uniform dither of +-0.5 DN (so that
// the quantisation error is white noise of 1/sqrt(12) DN, independent of the image). Three
// solvers: LESS, the Ceres window (K = 2) with its default affine brightness, and the Ceres window
// without brightness (affine_brightness = false). Measured (session 6, win6), rms over 4 pairs,
// px-equivalent:
//                     float    8-bit    dithered
//   LESS              0.0060   0.0216   0.0511
//   Ceres             0.0082   0.0315   0.0604
//   Ceres, no (a, b)  0.0060   0.0216   0.0511
// What costs the Ceres form against LESS is the affine brightness: without it the two agree to
// 1e-4 px on every pair (the loss, the key residual, the iteration count change nothing at 1e-4).
// On this low-contrast cover (~60 DN, texture gradients of ~1 DN/px) a 15 x 15 patch is nearly
// linear in intensity, so the offset b absorbs most of a shift along the gradient and the motion
// rests on the texture's curvature. The 8-bit rounding (0.29 DN rms) then floors every solver at
// ~0.02 px over these pairs: the one pair of the unit test (0.0078 / 0.0127 px) is a favourable
// one. The dithered images (white noise of 0.41 DN rms in all: dither plus rounding) sit at
// 0.05-0.06 px, what white noise of the rounding's 0.29 DN would scale to ~0.036 px: the plain
// rounding's 0.022-0.032 px is the noise floor of 8-bit grey levels on this texture, not an
// interpolation artefact of quantised intensities.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "estimation/photometric_motion.h"
#include "estimation/rig_io.h"
#include "frontend/geometry_tracker.h"
#include "frontend/renderer.h"
#include "frontend/scene.h"
#include "tests/book_pair_fixtures.h"
#include "tests/render_fixtures.h"
#include "tests/test_support.h"

namespace collinear {
namespace {

using testing::CoverPoint;
const Eigen::Vector3d& kStart = testing::kBookStart;
const Eigen::Vector3d& kMotion = testing::kBookMotion;

TEST(GeometryTrackerLongTest, EightBitRoundingFloorsTheRenderedPairRecoveryNear0_02Px) {
  const Rig stereo = ReadRig(testing::ConfigPath("stereo_rig.yaml"));
  const Scene scene = ReadScene(testing::ConfigPath("scenes/stereo.yaml"));
  // geometry_tracker_test's kLensBlurSigmaPx
  const RenderOptions o = testing::NoiseFreeBlurRender(1.5, /*float_output=*/true);
  Renderer renderer(scene, stereo, o);

  GeometryTrackerOptions less;
  less.solver = GeometryTrackerOptions::Solver::kLess;
  less.window = 2;
  GeometryTrackerOptions ceres = less;
  ceres.solver = GeometryTrackerOptions::Solver::kCeres;
  GeometryTrackerOptions plain = ceres;
  plain.affine_brightness = false;
  const GeometryTrackerOptions solvers[3] = {less, ceres, plain};
  const char* names[3] = {"LESS", "Ceres", "Ceres, no (a, b)"};
  const char* kinds[3] = {"float", "8-bit", "dithered 8-bit"};

  constexpr int kPairs = 4;
  double sum2[3][3] = {};   // [solver][kind]
  double worst_same = 0.0;  // |Ceres without brightness - LESS|, px
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> dither(-0.5f, 0.5f);
  for (int p = 0; p < kPairs; ++p) {
    const Eigen::Vector3d start = kStart + 0.004 * p * Eigen::Vector3d(0.3, 0.5, -0.2);
    const Eigen::Vector3d motion = kMotion * (1.0 - 0.15 * p);
    const std::vector<cv::Mat> a = testing::RenderBook(renderer, start, 2 * p);
    const std::vector<cv::Mat> b = testing::RenderBook(renderer, start + motion, 2 * p + 1);
    ASSERT_EQ(a[0].type(), CV_32FC1);
    std::vector<cv::Mat> images[3][2];  // [kind][frame]
    for (int c = 0; c < 2; ++c) {
      images[0][0].push_back(a[c]);
      images[0][1].push_back(b[c]);
      for (int f = 0; f < 2; ++f) {
        const cv::Mat& src = f == 0 ? a[c] : b[c];
        cv::Mat eight, dithered = src.clone();
        src.convertTo(eight, CV_8U);  // round, clamp
        for (int r = 0; r < dithered.rows; ++r) {
          float* row = dithered.ptr<float>(r);
          for (int k = 0; k < dithered.cols; ++k) row[k] += dither(rng);
        }
        dithered.convertTo(dithered, CV_8U);
        images[1][f].push_back(eight);
        images[2][f].push_back(dithered);
      }
    }
    const Eigen::Vector3d x0 = CoverPoint(start), x1 = CoverPoint(start + motion);
    for (int kind = 0; kind < 3; ++kind) {
      double px[3];
      for (int s = 0; s < 3; ++s) {
        GeometryTracker tracker(stereo, solvers[s]);
        tracker.Start(images[kind][0], x0, 0);
        const GeometryStep step = tracker.Track(images[kind][1], 100000000);
        ASSERT_TRUE(step.ok) << names[s] << " pair " << p << " " << kinds[kind] << ": " << step.why;
        px[s] = PxEquivalent(stereo, x1, step.X - x1);
        sum2[s][kind] += px[s] * px[s];
        std::printf("pair %d, %-14s %-16s error %.4f px-equivalent, rms %.3f %.3f DN\n", p,
                    kinds[kind], names[s], px[s], step.photometric_rms[0], step.photometric_rms[1]);
      }
      worst_same = std::max(worst_same, std::abs(px[2] - px[0]));
    }
  }
  double rms[3][3];
  for (int s = 0; s < 3; ++s) {
    for (int kind = 0; kind < 3; ++kind) {
      rms[s][kind] = std::sqrt(sum2[s][kind] / kPairs);
      std::printf("%-16s %-14s rms %.4f px-equivalent over %d pairs\n", names[s], kinds[kind],
                  rms[s][kind], kPairs);
    }
  }
  std::printf("Ceres without brightness vs LESS: worst difference %.1e px\n", worst_same);
  // Without the brightness unknowns the Ceres window solves LESS's problem (measured 1e-4 px).
  EXPECT_LT(worst_same, 1e-3);
  // Float renders: the 0.01 px of the issue for the model without brightness (measured 0.0060).
  EXPECT_LT(rms[0][0], 0.01);
  EXPECT_LT(rms[2][0], 0.01);
  EXPECT_LT(rms[1][0], 0.012);  // with (a, b): measured 0.0082
  for (int s = 0; s < 3; ++s) {
    // The 8-bit floor: above 0.01 px for every solver (measured 0.022-0.032), below the dithered
    // rounding's white noise (0.051-0.060): quantisation noise, not a solver defect.
    EXPECT_GT(rms[s][1], 0.015) << names[s];
    EXPECT_LT(rms[s][1], 0.045) << names[s];
    EXPECT_LT(rms[s][1], rms[s][2]) << names[s];
    EXPECT_LT(rms[s][2], 0.09) << names[s];
    EXPECT_GT(rms[s][1], 2.0 * rms[s][0]) << names[s];
  }
}

}  // namespace
}  // namespace collinear
