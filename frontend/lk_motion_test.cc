// frontend/lk_motion.h: tracking from geometry on LK's own windows (Eq. 4.27 from LK's normal
// equations) against LK-then-triangulation, and the sampling conventions the two trackers share.
#include "frontend/lk_motion.h"

#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <cstdio>

#include "estimation/errors.h"
#include "estimation/photometric_image.h"
#include "estimation/photometric_motion.h"
#include "estimation/rig_io.h"
#include "frontend/geometry_tracker.h"
#include "frontend/point_tracker.h"
#include "frontend/renderer.h"
#include "frontend/scene.h"
#include "tests/render_fixtures.h"
#include "tests/synthetic_images.h"
#include "tests/test_support.h"

namespace collinear {
namespace {

// The gradient matrix and mismatch against sums written out here, and their sign: for a next
// image that is the previous one moved by t (exact resampling of a band-limited texture), one
// LK step G^-1 b from the true start recovers t to first order (Eq. 2.36).
TEST(LkMotionTest, GradientMatrixAndMismatchGiveTheShift) {
  const testing::SineTexture texture(7);
  const cv::Vec2d t(0.23, -0.17);
  const cv::Mat a = texture.Render(160, 120);
  const cv::Mat b = texture.Render(160, 120, cv::Matx22d::eye(), t, 0.0, 1);
  LucasKanadeOptions o;
  o.max_level = 0;
  LkPyramid pa, pb;
  pa.Build(a, o);
  pb.Build(b, o);
  const PixelPoint p{80.4, 60.7};
  LkWindow wa, wb;
  ASSERT_TRUE(SampleLkWindow(pa.level(0), pa.border_px(), p, o, &wa));
  ASSERT_TRUE(SampleLkWindow(pb.level(0), pb.border_px(), p, o, &wb));
  const Eigen::Matrix2d g = LkGradientMatrix(wa);
  const Eigen::Vector2d m = LkMismatch(wa, wb.image);
  double gxx = 0, gxy = 0, gyy = 0, bx = 0, by = 0;
  for (int j = 0; j < wa.size; ++j) {
    for (int i = 0; i < wa.size; ++i) {
      const size_t k = static_cast<size_t>(j) * wa.stride + i;
      gxx += wa.grad_x[k] * wa.grad_x[k];
      gxy += wa.grad_x[k] * wa.grad_y[k];
      gyy += wa.grad_y[k] * wa.grad_y[k];
      bx += (wa.image[k] - wb.image[k]) * wa.grad_x[k];
      by += (wa.image[k] - wb.image[k]) * wa.grad_y[k];
    }
  }
  EXPECT_NEAR(g(0, 0), gxx, 1e-6 * gxx);
  EXPECT_NEAR(g(0, 1), gxy, 1e-6 * gxx);
  EXPECT_NEAR(g(1, 0), gxy, 1e-6 * gxx);
  EXPECT_NEAR(g(1, 1), gyy, 1e-6 * gyy);
  EXPECT_NEAR(m.x(), bx, 1e-6 * std::abs(bx) + 1e-3);
  EXPECT_NEAR(m.y(), by, 1e-6 * std::abs(by) + 1e-3);
  // The next image shows the texture moved by +t: the step points along +t. One linear step on
  // 8-bit images: within 0.03 px of the shift (the window is 21 px, the shift a fifth of a pixel).
  const Eigen::Vector2d d = g.ldlt().solve(m);
  EXPECT_NEAR(d.x(), t[0], 0.03);
  EXPECT_NEAR(d.y(), t[1], 0.03);
}

// The convention question of Table 4.4 (is there a half-pixel or level offset between the
// trackers?): the geometry tracker's sampler (BuildPhotometricPyramid + PhotometricSampler,
// Catmull-Rom) and LK's window sampling (LkPyramid + SampleLkWindow with kCatmullRom) read the
// same value at the same whole-image point on every pyramid level. Level 0 is the same 8-bit
// image in both (equal to float rounding); above it LK's pyramid is 8-bit (cv::pyrDown rounds),
// the geometry tracker's float: within the rounding (0.5 DN) times the Catmull-Rom weights'
// absolute sum (1.5625 at most): 0.8 DN. Half a level pixel off would differ by several DN on this
// texture (checked below).
TEST(LkMotionTest, GeometrySamplerAndLkWindowsShareTheirPixelAndLevelConventions) {
  const testing::SineTexture texture(11);
  const cv::Mat image = texture.Render(320, 240);
  LucasKanadeOptions o;
  o.interpolation = LkInterpolation::kCatmullRom;
  o.window_size = 3;
  LkPyramid lk;
  lk.Build(image, o);
  const std::shared_ptr<PhotometricPyramid> geo = BuildPhotometricPyramid(image, 4);
  ASSERT_EQ(lk.num_levels(), 4);
  const std::vector<PixelPoint> points = testing::GridPoints(320, 240, 60, 4, 3);
  for (int l = 0; l < 4; ++l) {
    const double s = 1.0 / (1 << l);
    const PhotometricSampler sampler(geo->levels[l]);
    double max_diff = 0.0, max_shifted = 0.0;
    for (const PixelPoint& p : points) {
      LkWindow w;
      ASSERT_TRUE(SampleLkWindow(lk.level(l), lk.border_px(), {p.c * s, p.r * s}, o, &w));
      // The window's centre sample (window 3: index (1, 1)) is the value at the point itself.
      const double lk_value = w.image[w.stride + 1];
      max_diff = std::max(max_diff, std::abs(lk_value - sampler.Value(p.c * s, p.r * s)));
      max_shifted =
          std::max(max_shifted, std::abs(lk_value - sampler.Value(p.c * s + 0.5, p.r * s + 0.5)));
    }
    std::printf("level %d: |LK - geometry sampler| <= %.4f DN (half a pixel off: %.2f DN)\n", l,
                max_diff, max_shifted);
    EXPECT_LT(max_diff, l == 0 ? 1e-3 : 0.8) << "level " << l;
    EXPECT_GT(max_shifted, 3.0) << "level " << l;
  }
}

// Why switching LK to Catmull-Rom leaves the trackers' common sub-pixel-phase error (pixel
// locking) in place: Catmull-Rom at offset t is exactly bilinear interpolation followed by the
// symmetric 3-tap filter [-a, 1 + 2a, -a], a = t (1 - t) / 2, per axis (separable). A symmetric
// filter has zero phase, so the two interpolators have the same phase response at every frequency
// and differ only in gain: a shift estimate's bias, which comes from the phase, is shared
// (frontend/table44_phase_long_test measures it on the renders). Checked on the geometry
// tracker's sampler against the bilinear interpolation of the filtered image written out here.
TEST(LkMotionTest, CatmullRomIsBilinearAfterAZeroPhaseFilter) {
  const testing::SineTexture texture(5);
  const cv::Mat image8 = texture.Render(64, 48);
  cv::Mat image;
  image8.convertTo(image, CV_32F);
  const std::shared_ptr<PhotometricPyramid> pyramid = BuildPhotometricPyramid(image, 1);
  const PhotometricSampler sampler(pyramid->levels[0]);
  auto px = [&](int c, int r) { return static_cast<double>(image.at<float>(r, c)); };
  double max_diff = 0.0, max_bilinear = 0.0;
  for (const auto& [c, r] : {std::pair{20.13, 17.71}, {31.5, 22.25}, {40.87, 30.02}, {25.0, 25.6}}) {
    const int c0 = static_cast<int>(std::floor(c)), r0 = static_cast<int>(std::floor(r));
    const double tc = c - c0, tr = r - r0;
    const double ac = 0.5 * tc * (1 - tc), ar = 0.5 * tr * (1 - tr);
    const double kc[3] = {-ac, 1 + 2 * ac, -ac}, kr[3] = {-ar, 1 + 2 * ar, -ar};
    // The filtered image at (c0 + i, r0 + j), i, j in {0, 1}, then bilinear at (tc, tr).
    auto filtered = [&](int cc, int rr) {
      double v = 0.0;
      for (int j = -1; j <= 1; ++j) {
        for (int i = -1; i <= 1; ++i) v += kc[i + 1] * kr[j + 1] * px(cc + i, rr + j);
      }
      return v;
    };
    auto bilinear = [&](auto f) {
      return (1 - tc) * (1 - tr) * f(c0, r0) + tc * (1 - tr) * f(c0 + 1, r0) +
             (1 - tc) * tr * f(c0, r0 + 1) + tc * tr * f(c0 + 1, r0 + 1);
    };
    const double cr = sampler.Value(c, r);
    max_diff = std::max(max_diff, std::abs(cr - bilinear(filtered)));
    max_bilinear = std::max(max_bilinear, std::abs(cr - bilinear(px)));
  }
  EXPECT_LT(max_diff, 1e-4);     // float rounding of the sampler's sums
  EXPECT_GT(max_bilinear, 0.05);  // and it is not plain bilinear
}

// Rendered stereo pair of the book (the default render: sharp, 4 x 4 edge samples), the point on
// the textured cover beside the marker.
struct BookPair {
  Rig rig = ReadRig(testing::ConfigPath("stereo_rig.yaml"));
  Eigen::Vector3d x0, x1;
  std::vector<cv::Mat> a, b;
  BookPair() {
    const Scene scene = ReadScene(testing::ConfigPath("scenes/stereo.yaml"));
    Renderer renderer(scene, rig, testing::NoiseFreeRender());
    const Eigen::Vector3d end(146.726187, 246.223044, 351.503914);
    const Eigen::Vector3d cover = Eigen::Vector3d(1.0, -0.12, 0.05).normalized();
    const Eigen::Vector3d motion(0.0004, -0.0021, 0.0015);  // ~1-1.5 px in both cameras
    auto render = [&](const Eigen::Vector3d& marker, int64_t i, std::vector<cv::Mat>* out) {
      SceneState state;
      state.t_s = 0.1 * i;
      state.target.position = marker;
      state.target.direction = cover;
      renderer.Render(state, i, out);
    };
    render(end, 0, &a);
    render(end + motion, 1, &b);
    TargetPose pose;
    pose.position = end;
    pose.direction = cover;
    x0 = end + 0.06 * TargetFrame(pose).col(0) - 0.0005 * cover;
    x1 = x0 + motion;
  }
};
const BookPair& Pair() {
  static const BookPair* pair = new BookPair;
  return *pair;
}

LkMotionStep Step(LkMotionMode mode, const LucasKanadeOptions& lk = {}) {
  const BookPair& p = Pair();
  LkMotionOptions o;
  o.lk = lk;
  o.mode = mode;
  LkMotionTracker tracker(p.rig, o);
  tracker.Start(p.a, p.x0, 0);
  return tracker.Track(p.b, 100000000);
}

// What the comparison rests on: (a) with equal weights and every camera started from the
// projection of the 3D point, LkMotionTracker's 2D-then-intersection is exactly LkPointTracker on
// its first frame (same LK, same intersection); (b) tracking from geometry on LK's windows (the
// 3D normal equations) equals the triangulation of the same LK points weighted by LK's gradient
// matrices up to second order in the residual image motion (here < 0.002 px-equivalent); (c) all
// of them recover the true 3D motion to the render's accuracy (0.08 px-equivalent, as
// frontend/geometry_tracker_test's kRenderedTolerancePx on these default renders).
TEST(LkMotionTest, JointSolveIsTheGradientWeightedTriangulationOfLk) {
  const BookPair& p = Pair();
  LucasKanadeOptions tight;
  tight.epsilon_px = 1e-5;
  tight.max_iterations = 100;
  const LkMotionStep joint = Step(LkMotionMode::kJoint, tight);
  const LkMotionStep gw = Step(LkMotionMode::kReseededGradient, tight);
  const LkMotionStep eq = Step(LkMotionMode::kReseededEqual, tight);
  ASSERT_TRUE(joint.ok) << joint.why;
  ASSERT_TRUE(gw.ok) << gw.why;
  ASSERT_TRUE(eq.ok) << eq.why;
  EXPECT_EQ(joint.cameras_used, 2);
  PointTrackerOptions po;
  po.lk = tight;
  LkPointTracker lk(p.rig, po);
  lk.Start(p.a, p.x0, 0);
  const PointStep ref = lk.Track(p.b, 100000000);
  ASSERT_TRUE(ref.ok) << ref.why;
  EXPECT_LT((eq.X - ref.X).norm(), 1e-9);  // (a)
  const double joint_gw = PxEquivalent(p.rig, p.x1, joint.X - gw.X);
  const double joint_truth = PxEquivalent(p.rig, p.x1, joint.X - p.x1);
  const double lk_truth = PxEquivalent(p.rig, p.x1, ref.X - p.x1);
  std::printf(
      "joint - gradient-weighted %.5f px-eq (%.5f mm), joint - truth %.4f px-eq, LK - truth "
      "%.4f px-eq, motion %.2f px-eq\n",
      joint_gw, 1e3 * (joint.X - gw.X).norm(), joint_truth, lk_truth,
      PxEquivalent(p.rig, p.x0, p.x1 - p.x0));
  EXPECT_LT(joint_gw, 0.002);    // (b)
  EXPECT_LT(joint_truth, 0.08);  // (c)
  EXPECT_LT(lk_truth, 0.08);
}

// Both interpolations and the default convergence track the same pair; the joint solve
// iterates on level 0 and reports the cameras' 2D positions as projections of its point.
TEST(LkMotionTest, CatmullRomAndDefaultsTrackTheRenderedPair) {
  const BookPair& p = Pair();
  for (LkInterpolation interpolation : {LkInterpolation::kBilinear, LkInterpolation::kCatmullRom}) {
    LucasKanadeOptions lk;
    lk.interpolation = interpolation;
    const LkMotionStep s = Step(LkMotionMode::kJoint, lk);
    ASSERT_TRUE(s.ok) << s.why;
    EXPECT_GE(s.iterations, 1);
    EXPECT_LT(PxEquivalent(p.rig, p.x1, s.X - p.x1), 0.08) << LkInterpolationName(interpolation);
    for (int k = 0; k < 2; ++k) {
      ASSERT_TRUE(s.pixels[k].has_value());
      PixelPoint q;
      ASSERT_EQ(p.rig.cameras[k].ProjectToPixel(s.X, &q), ProjectionStatus::kOk);
      EXPECT_NEAR(s.pixels[k]->c, q.c, 1e-9);
      EXPECT_NEAR(s.pixels[k]->r, q.r, 1e-9);
    }
  }
}

TEST(LkMotionTest, OneCameraOrMissingImagesHaveNoFixAndBadOptionsThrow) {
  const BookPair& p = Pair();
  LkMotionTracker tracker(p.rig, LkMotionOptions{});
  EXPECT_FALSE(tracker.Track(p.b, 0).ok);  // not started
  tracker.Start(p.a, p.x0, 0);
  std::vector<cv::Mat> one = p.b;
  one[1] = cv::Mat();
  const LkMotionStep s = tracker.Track(one, 100000000);
  EXPECT_FALSE(s.ok);
  EXPECT_NE(s.why.find("two cameras"), std::string::npos) << s.why;
  EXPECT_THROW(tracker.Track({p.b[0]}, 200000000), InputError);
  LkMotionOptions bad;
  bad.lk.window_size = 4;
  EXPECT_THROW(LkMotionTracker(p.rig, bad), InputError);
  bad = LkMotionOptions{};
  bad.min_condition = 0.0;
  std::string error;
  EXPECT_FALSE(bad.Check(&error));
  EXPECT_NE(error.find("min_condition"), std::string::npos);
  for (LkMotionMode m :
       {LkMotionMode::kJoint, LkMotionMode::kReseededEqual, LkMotionMode::kReseededGradient}) {
    EXPECT_EQ(LkMotionModeFromName(LkMotionModeName(m)), m);
  }
  EXPECT_THROW(LkMotionModeFromName("triangulate"), InputError);
}

}  // namespace
}  // namespace collinear
