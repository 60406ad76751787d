// Where the sub-pixel-phase error of the trackers on the lens-blurred book renders comes from
// (issue 6 §3, Table 4.4: both trackers share a jitter against the truth; benchmarks/README.md
// "Session 6: t44"). CAM4, PSF sigma 1.5 px, 2 samples/px, clean: LK (tight convergence) from a
// reference render to renders whose marker image moved in 0.1 px steps over a pixel, against the
// projection of the truth, when
//   (a) the book moved in 3D (as in the sequence),
//   (c) the principal point moved instead (a pure image translation of the render),
//   (d) the reference itself was shifted exactly (DFT phase ramp of a 128 x 128 crop: the blurred
//       image is band-limited) and rounded to 8 bits,
//   (f) as (d) in float, tracked by a 2D Gauss-Newton on the geometry tracker's Catmull-Rom
//       sampler (estimation/photometric_image.h).
// Measured (t44): (a) and (c) agree to 0.0006 px and (d) gives the same +-0.004 px pattern,
// so the render is not the cause; (f) shows it without 8-bit rounding and with the other tracker's
// sampler: it is the interpolators' phase response. Catmull-Rom at offset t is exactly bilinear
// interpolation followed by the symmetric (zero-phase) 3-tap filter [-a, 1 + 2a, -a],
// a = t (1 - t) / 2 (checked in frontend/lk_motion_test), so both share bilinear's phase error and
// its pixel-locking; switching LK to Catmull-Rom cannot remove it. (label long: 2 min 42 s wall,
// 49 s user at load ~8.)
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <cstdio>
#include <opencv2/core.hpp>

#include "estimation/photometric_image.h"
#include "estimation/rig_io.h"
#include "frontend/geometry_tracker.h"
#include "frontend/lucas_kanade.h"
#include "frontend/renderer.h"
#include "frontend/scene.h"
#include "tests/render_fixtures.h"
#include "tests/test_support.h"

namespace collinear {
namespace {

// 2D Gauss-Newton translation on the geometry tracker's sampler (level 0 only):
// min sum (A(p0 + o) - B(p0 + d + o))^2 over a 21 x 21 window, from d = 0.
PixelPoint TrackFloat(const cv::Mat& a, const cv::Mat& b, const PixelPoint& p0) {
  const auto pa = BuildPhotometricPyramid(a, 1), pb = BuildPhotometricPyramid(b, 1);
  const PhotometricSampler sa(pa->levels[0]), sb(pb->levels[0]);
  Eigen::Vector2d d = Eigen::Vector2d::Zero();
  for (int it = 0; it < 50; ++it) {
    Eigen::Matrix2d n = Eigen::Matrix2d::Zero();
    Eigen::Vector2d g = Eigen::Vector2d::Zero();
    for (int j = -10; j <= 10; ++j) {
      for (int i = -10; i <= 10; ++i) {
        double f, fc, fr;
        sb.ValueAndGradient(p0.c + d.x() + i, p0.r + d.y() + j, &f, &fc, &fr);
        const Eigen::Vector2d grad(fc, fr);
        n += grad * grad.transpose();
        g += (sa.Value(p0.c + i, p0.r + j) - f) * grad;
      }
    }
    const Eigen::Vector2d step = n.ldlt().solve(g);
    d += step;
    if (step.norm() < 1e-7) break;
  }
  return {p0.c + d.x(), p0.r + d.y()};
}

// img (any depth) crop shifted by (dc, dr) px through a DFT phase ramp, CV_64F.
cv::Mat DftShift(const cv::Mat& img, const cv::Rect& crop, double dc, double dr) {
  const int n = crop.width;
  cv::Mat f, spec, back;
  img(crop).convertTo(f, CV_64F);
  cv::dft(f, spec, cv::DFT_COMPLEX_OUTPUT);
  for (int v = 0; v < n; ++v) {
    for (int u = 0; u < n; ++u) {
      const double fu = (u < n / 2 ? u : u - n) / static_cast<double>(n);
      const double fv = (v < n / 2 ? v : v - n) / static_cast<double>(n);
      const double ph = -2.0 * CV_PI * (fu * dc + fv * dr);
      cv::Vec2d& z = spec.at<cv::Vec2d>(v, u);
      const double c = std::cos(ph), s = std::sin(ph);
      z = cv::Vec2d(z[0] * c - z[1] * s, z[0] * s + z[1] * c);
    }
  }
  cv::idft(spec, back, cv::DFT_SCALE | cv::DFT_REAL_OUTPUT);
  return back;
}

TEST(Table44PhaseLongTest, TheCommonSubPixelErrorIsTheInterpolatorsNotTheRenders) {
  const Scene scene = ReadScene(testing::ConfigPath("scenes/stereo.yaml"));
  Rig base = ReadRig(testing::ConfigPath("stereo_rig.yaml"));
  base.cameras.resize(1);  // CAM4
  const RenderOptions o = testing::NoiseFreeBlurRender(1.5, /*float_output=*/false);
  // Frame 0 of the book sequence (truth.csv) and its per-frame motion: (-0.90, -0.75) px in CAM4.
  const Eigen::Vector3d x0(146.696319666, 246.382336446, 351.394400443);
  const Eigen::Vector3d dir(0.991655617343, -0.118998674081, 0.0495827808672);
  const Eigen::Vector3d step(0.3355e-3, -1.7898e-3, 1.2305e-3);
  auto render = [&](const Rig& rig, const Eigen::Vector3d& x, bool float_output) {
    RenderOptions ro = o;
    ro.float_output = float_output;
    Renderer renderer(scene, rig, ro);
    SceneState s;
    s.target.position = x;
    s.target.direction = dir;
    std::vector<cv::Mat> images;
    renderer.Render(s, 0, &images);
    return images[0];
  };
  LucasKanadeOptions lk;
  lk.epsilon_px = 1e-6;
  lk.max_iterations = 100;
  PixelPoint p0;
  ASSERT_EQ(base.cameras[0].ProjectToPixel(x0, &p0), ProjectionStatus::kOk);
  const cv::Mat ref = render(base, x0, false), ref_float = render(base, x0, true);
  const cv::Rect crop(static_cast<int>(p0.c) - 64, static_cast<int>(p0.r) - 64, 128, 128);
  const PixelPoint q0{p0.c - crop.x, p0.r - crop.y};
  double rms[4] = {0, 0, 0, 0}, max_ac = 0.0, max_dc = 0.0, max_fd = 0.0;
  std::printf(
      "phase c | error c (px): (a) book moved, (c) principal point moved, (d) exact shift "
      "8-bit LK, (f) exact shift float, geometry sampler\n");
  for (int k = 1; k <= 11; ++k) {
    PixelPoint truth;
    ASSERT_EQ(base.cameras[0].ProjectToPixel(x0 + 0.1 * k * step, &truth), ProjectionStatus::kOk);
    Eigen::Vector2d e[4];
    // (a)
    {
      const cv::Mat img = render(base, x0 + 0.1 * k * step, false);
      const LkTrack t = TrackLucasKanade(ref, img, {p0}, lk)[0];
      ASSERT_TRUE(t.tracked);
      e[0] = {t.point.c - truth.c, t.point.r - truth.r};
    }
    // (c): the principal point moved by the image motion; the truth is the projection of x0.
    {
      Rig rig = base;
      Iop iop = rig.cameras[0].iop();
      iop.xo() += (truth.c - p0.c) * rig.cameras[0].pixel_size_mm();
      iop.yo() -= (truth.r - p0.r) * rig.cameras[0].pixel_size_mm();
      rig.cameras[0].set_iop(iop);
      PixelPoint moved;
      ASSERT_EQ(rig.cameras[0].ProjectToPixel(x0, &moved), ProjectionStatus::kOk);
      const LkTrack t = TrackLucasKanade(ref, render(rig, x0, false), {p0}, lk)[0];
      ASSERT_TRUE(t.tracked);
      e[1] = {t.point.c - moved.c, t.point.r - moved.r};
    }
    // (d), (f)
    {
      cv::Mat a, b, a8, b8;
      ref_float(crop).convertTo(a, CV_32F);
      DftShift(ref_float, crop, truth.c - p0.c, truth.r - p0.r).convertTo(b, CV_32F);
      a.convertTo(a8, CV_8U);
      b.convertTo(b8, CV_8U);
      const LkTrack t = TrackLucasKanade(a8, b8, {q0}, lk)[0];
      ASSERT_TRUE(t.tracked);
      e[2] = {t.point.c + crop.x - truth.c, t.point.r + crop.y - truth.r};
      const PixelPoint g = TrackFloat(a, b, q0);
      e[3] = {g.c + crop.x - truth.c, g.r + crop.y - truth.r};
    }
    for (int i = 0; i < 4; ++i) rms[i] += e[i].squaredNorm() / 11.0;
    max_ac = std::max(max_ac, (e[0] - e[1]).cwiseAbs().maxCoeff());
    max_dc = std::max(max_dc, (e[2] - e[1]).cwiseAbs().maxCoeff());
    max_fd = std::max(max_fd, (e[3] - e[2]).cwiseAbs().maxCoeff());
    std::printf("  %.2f | %+.4f %+.4f %+.4f %+.4f\n", truth.c - std::floor(truth.c), e[0].x(),
                e[1].x(), e[2].x(), e[3].x());
  }
  std::printf(
      "rms (px): (a) %.4f (c) %.4f (d) %.4f (f) %.4f; max |(a) - (c)| %.4f, |(d) - (c)| "
      "%.4f, |(f) - (d)| %.4f px\n",
      std::sqrt(rms[0]), std::sqrt(rms[1]), std::sqrt(rms[2]), std::sqrt(rms[3]), max_ac, max_dc,
      max_fd);
  // The render moves consistently: a 3D motion of the book and the pure image translation give the
  // same LK errors (measured 0.0006 px apart), and tracking the exactly shifted reference gives
  // them too (measured 0.0010 px, the 8-bit rounding of the shifted copy): the error is the
  // trackers', not the render's.
  EXPECT_LT(max_ac, 0.001);
  EXPECT_LT(max_dc, 0.0025);
  // The geometry tracker's sampler on the float exact shift has the same error as LK on its 8-bit
  // rounding: neither the rounding nor the tracker (measured rms 0.0052 and 0.0050 px, at most
  // 0.0022 px apart).
  EXPECT_LT(max_fd, 0.003);
  EXPECT_LT(std::sqrt(rms[1]), 0.01);
}

}  // namespace
}  // namespace collinear
