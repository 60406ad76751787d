// Tracking from geometry against rendered truth (configs/scenes/stereo.yaml, the textured book
// with its marker, rendered in-process by frontend/renderer.h): recovery of a known 3D motion by
// both solvers (to 0.08 px-equivalent on the default renders, see kRenderedTolerancePx; to 0.01
// px-equivalent on lens-blurred float renders, see kLensBlurSigmaPx), with a camera
// missing, with heavy lens distortion, the
// one-camera rank deficiency, and the sliding window against the batch solve of the same frames.
//
// "px-equivalent" of a 3D error E: the largest image displacement it causes in any camera that
// sees the point, max_c |J_c E| with J_c the projection Jacobian (pixels per metre).
#include "frontend/geometry_tracker.h"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <cmath>
#include <cstdio>

#include "estimation/errors.h"
#include "estimation/photometric_motion.h"
#include "estimation/rig_io.h"
#include "frontend/renderer.h"
#include "frontend/scene.h"
#include "tests/book_pair_fixtures.h"
#include "tests/render_fixtures.h"
#include "tests/test_support.h"

namespace collinear {
namespace {

// The book pair (tests/book_pair_fixtures.h): Table 4.4's last book position, its cover
// direction, the start of the test motion and a 5 mm motion, a point on the cover, a render.
const Eigen::Vector3d& kCover = testing::kBookCover;
const Eigen::Vector3d& kStart = testing::kBookStart;
const Eigen::Vector3d& kMotion = testing::kBookMotion;
using testing::CoverPoint;

RenderOptions Clean() { return testing::NoiseFreeRender(); }

// CAM4, CAM5 and a third camera: CAM4 raised by 0.3 m (same attitude).
Rig ThreeCameras() {
  Rig rig = ReadRig(testing::ConfigPath("stereo_rig.yaml"));
  Camera third = rig.cameras[0];
  Eop eop = third.eop();
  eop[kEopZL] += 0.3;
  third.set_eop(eop);
  third.set_name("CAM4_UP");
  rig.cameras.push_back(third);
  return rig;
}

// The stereo rig with about 40 % radial distortion at the image corners.
Rig HeavyDistortionRig() {
  Rig rig = ReadRig(testing::ConfigPath("stereo_rig.yaml"));
  for (Camera& c : rig.cameras) c = testing::WithHeavyDistortion(c);
  return rig;
}

std::vector<cv::Mat> Render(Renderer& renderer, const Eigen::Vector3d& marker, int64_t index) {
  return testing::RenderBook(renderer, marker, index);
}

double ErrorPx(const Rig& rig, const Eigen::Vector3d& truth, const Eigen::Vector3d& est) {
  return PxEquivalent(rig, truth, est - truth);
}

Rig Subset(const Rig& rig, std::vector<int> cameras) {
  Rig out;
  for (int c : cameras) out.cameras.push_back(rig.cameras[c]);
  return out;
}

GeometryTrackerOptions Options(GeometryTrackerOptions::Solver solver, int window = 2) {
  GeometryTrackerOptions o;
  o.solver = solver;
  o.window = window;
  return o;
}

Scene BookScene() {
  Scene scene = ReadScene(testing::ConfigPath("scenes/stereo.yaml"));
  return scene;
}

struct Scenes {
  Scene scene = BookScene();
  Rig three = ThreeCameras();
  Renderer renderer{scene, three, Clean()};
};
Scenes& Shared() {
  static Scenes* s = new Scenes;
  return *s;
}

// Rendered images do not reach the 0.01 px of the issue: on clean renders both solvers agree with
// each other to ~0.003 px and sit 0.03 px (pair), 0.06 px (CAM5 missing), 0.05 px (heavy
// distortion) from the truth, with a photometric rms of 0.45 grey levels that no motion removes:
// the renderer point-samples a value-noise texture (trilinear, C0) whose finer octave has 2 px
// cells, so a moved render is not a shifted copy of the first (aliasing). A smoother cover
// texture (2 cm instead of 1 cm) brings the LESS form to 0.009 px. The exact-warp test in
// estimation/photometric_window_test.cc shows the solvers themselves at 1e-4 px and below.
constexpr double kRenderedTolerancePx = 0.08;

// Issue 6 §3: recovery of a known 3D motion from a rendered image pair to 0.01 px-equivalent.
// The default renders above stop at 0.03 px because the book cover's value-noise texture (1 cm
// cells, a finer octave at 3.7 mm = 2.1 px at 2.3 m) reaches the pixel grid's Nyquist limit:
// point sampling (0.035 px) or the pixel's area integral (RenderOptions::texture_supersampling 4:
// 0.031 px) alias it, so no interpolating image model can shift one render onto the next. A lens
// band-limits the image before the pixels sample it; rendered so (RenderOptions::psf_sigma_px,
// the pixel box convolved with a Gaussian PSF) the pair is consistent. Measured on this pair
// with the exact-edge PSF cells (psf_exact_edges, the default since s5-blur5), LESS / Ceres:
// float images 0.0033 / 0.0048 px-equivalent (0.011 / 0.031 mm), 8-bit 0.0078 / 0.0127 px
// (photometric rms 0.01-0.03 DN float, 0.30-0.34 DN 8-bit); the Ceres window without its affine
// brightness (a, b) 0.0033 / 0.0078 px, LESS's numbers: the brightness unknowns are what cost
// the Ceres form here (not the loss, the key residual or the iteration count: measured, session 6
// win6). With the session-4 point-sampled
// PSF cells: sigma 0.7 px 0.015 / 0.018 px, 1.0 px 0.008 / 0.011 px, 1.5 px 0.003 / 0.005 px
// (float), 8-bit 0.0073 / 0.0064 px. Float output removes the 8-bit quantisation, which is then
// the floor (printed below, and bounded so that a regression shows).
constexpr double kLensBlurSigmaPx = 1.5;
TEST(GeometryTrackerTest, BothSolversRecoverAKnownMotionTo0_01PxOnLensBlurredRenders) {
  Scenes& s = Shared();
  const Rig stereo = Subset(s.three, {0, 1});
  RenderOptions o = Clean();
  o.psf_sigma_px = kLensBlurSigmaPx;
  o.psf_samples = 2;  // 2 samples per px: sigma / 3 apart, far below the PSF's scale
  o.float_output = true;
  Renderer renderer(s.scene, stereo, o);
  const std::vector<cv::Mat> a = Render(renderer, kStart, 0);
  const std::vector<cv::Mat> b = Render(renderer, kStart + kMotion, 1);
  ASSERT_EQ(a[0].type(), CV_32FC1);
  // The same images as 8-bit digital numbers: what the Mono8 path writes (round, clamp).
  std::vector<cv::Mat> a8(2), b8(2);
  for (int c = 0; c < 2; ++c) {
    a[c].convertTo(a8[c], CV_8U);
    b[c].convertTo(b8[c], CV_8U);
  }
  const Eigen::Vector3d x0 = CoverPoint(kStart), x1 = CoverPoint(kStart + kMotion);
  std::printf("motion %.2f px-equivalent\n", ErrorPx(stereo, x0, x1));
  // LESS, the Ceres window with its default affine brightness, and without it.
  struct Form {
    GeometryTrackerOptions::Solver solver;
    bool brightness;
    const char* name;
  };
  const Form forms[] = {
      {GeometryTrackerOptions::Solver::kLess, false, "less"},
      {GeometryTrackerOptions::Solver::kCeres, true, "ceres"},
      {GeometryTrackerOptions::Solver::kCeres, false, "ceres without brightness"}};
  double px8[3];
  for (int fi = 0; fi < 3; ++fi) {
    const auto solver = forms[fi].solver;
    double px[2];
    for (int eight = 0; eight < 2; ++eight) {
      GeometryTrackerOptions options = Options(solver);
      options.affine_brightness = forms[fi].brightness;
      GeometryTracker tracker(stereo, options);
      tracker.Start(eight ? a8 : a, x0, 0);
      const GeometryStep step = tracker.Track(eight ? b8 : b, 100000000);
      ASSERT_TRUE(step.ok) << forms[fi].name << ": " << step.why;
      px[eight] = ErrorPx(stereo, x1, step.X);
      std::printf(
          "%s, PSF sigma %.1f px, %s images: error %.4f px-equivalent (%.4f mm), rms %.3f "
          "%.3f grey levels\n",
          forms[fi].name, kLensBlurSigmaPx, eight ? "8-bit" : "float", px[eight],
          1e3 * (step.X - x1).norm(), step.photometric_rms[0], step.photometric_rms[1]);
      if (!eight) {
        for (int c = 0; c < 2; ++c) {
          ASSERT_TRUE(step.pixels[c].has_value());
          PixelPoint truth;
          ASSERT_EQ(stereo.cameras[c].ProjectToPixel(x1, &truth), ProjectionStatus::kOk);
          EXPECT_LT(std::hypot(step.pixels[c]->c - truth.c, step.pixels[c]->r - truth.r), 0.01)
              << forms[fi].name << " camera " << c;
        }
      }
    }
    EXPECT_LT(px[0], 0.01) << forms[fi].name;
    px8[fi] = px[1];
  }
  // 8-bit: LESS 0.0078, Ceres without brightness the same 0.0078 (it solves LESS's problem), Ceres
  // with the affine brightness 0.0127: on this nearly linear low-contrast patch the offset b
  // absorbs most of a shift along the gradient. Over more pairs the 8-bit rounding floors every
  // form near 0.02 px (geometry_tracker_long_test: 0.022 / 0.032 / 0.022 px rms over 4 pairs);
  // this pair is a favourable one.
  EXPECT_LT(px8[0], 0.01);
  EXPECT_LT(px8[2], 0.01);
  EXPECT_NEAR(px8[2], px8[0], 1e-3);
  EXPECT_LT(px8[1], 0.015);
  // The marker's saddle (190 DN of contrast) in the same renders: moved in the cover plane so
  // that its image in CAM4 moves by exactly one pixel along c, the new render is the old one
  // shifted by one pixel (no interpolation involved): measured 0.018 DN rms over the 15 x 15
  // patch (the default renderer: 6.2 DN, its jittered edge samples). With the exact-edge PSF
  // cells this holds for sub-cell shifts too: frontend/renderer_test
  // LensBlurredMarkerMovedBySubPixelIsTheShiftedRender measures 0.014 DN rms at a 1/4 px shift
  // (2 samples/px), where the session-4 point-sampled cells (an O(spacing) edge error) left
  // 4.6-7.2 DN (benchmarks/README.md "Session 4: render4", "Session 5: blur5"). The cover
  // texture has no such edges.
  TargetPose pose;
  pose.position = kStart;
  pose.direction = kCover;
  const Eigen::Matrix<double, 3, 2> plane = TargetFrame(pose).leftCols<2>();
  PixelPoint p0;
  ASSERT_EQ(stereo.cameras[0].ProjectToPixel(kStart, &p0), ProjectionStatus::kOk);
  Eigen::Vector3d motion = Eigen::Vector3d::Zero();
  for (int it = 0; it < 6; ++it) {  // Newton: the image of kStart + motion at p0 + (1, 0)
    PixelPoint p1;
    Eigen::Matrix<double, 2, 3> j;
    ASSERT_EQ(ProjectPixelWithJacobian(stereo.cameras[0], kStart + motion, &p1, &j),
              ProjectionStatus::kOk);
    motion -= plane * (j * plane).inverse() * Eigen::Vector2d(p1.c - p0.c - 1.0, p1.r - p0.r);
  }
  const std::vector<cv::Mat> c = Render(renderer, kStart + motion, 2);
  const int c0 = static_cast<int>(std::lround(p0.c)), r0 = static_cast<int>(std::lround(p0.r));
  double sse = 0.0, range_lo = 1e9, range_hi = -1e9;
  for (int dr = -7; dr <= 7; ++dr) {
    for (int dc = -7; dc <= 7; ++dc) {
      const double v = a[0].at<float>(r0 + dr, c0 + dc);
      const double e = c[0].at<float>(r0 + dr, c0 + dc + 1) - v;
      sse += e * e;
      range_lo = std::min(range_lo, v);
      range_hi = std::max(range_hi, v);
    }
  }
  const double rms = std::sqrt(sse / 225.0);
  std::printf("marker patch (range %.0f..%.0f DN) moved by 1 px: rms %.3f DN against the shifted "
              "render\n", range_lo, range_hi, rms);
  EXPECT_GT(range_hi - range_lo, 150.0);  // the saddle is in the patch
  EXPECT_LT(rms, 0.05);
}

TEST(GeometryTrackerTest, BothSolversRecoverAKnownMotionOnDefaultRenders) {
  Scenes& s = Shared();
  const std::vector<cv::Mat> a = Render(s.renderer, kStart, 0);
  const std::vector<cv::Mat> b = Render(s.renderer, kStart + kMotion, 1);
  const Rig stereo = Subset(s.three, {0, 1});
  const std::vector<cv::Mat> a2 = {a[0], a[1]}, b2 = {b[0], b[1]};
  const Eigen::Vector3d x0 = CoverPoint(kStart), x1 = CoverPoint(kStart + kMotion);
  std::printf("motion %.2f px-equivalent\n", ErrorPx(stereo, x0, x1));
  for (auto solver : {GeometryTrackerOptions::Solver::kLess, GeometryTrackerOptions::Solver::kCeres}) {
    GeometryTracker tracker(stereo, Options(solver));
    tracker.Start(a2, x0, 0);
    ASSERT_TRUE(tracker.started());
    const GeometryStep step = tracker.Track(b2, 100000000);
    ASSERT_TRUE(step.ok) << GeometrySolverName(solver) << ": " << step.why;
    const double px = ErrorPx(stereo, x1, step.X);
    std::printf("%s: error %.3g m = %.4f px-equivalent, sigma0 %.2f, %d iterations, rms %.2f %.2f\n",
                GeometrySolverName(solver), (step.X - x1).norm(), px, step.sigma0,
                step.iterations, step.photometric_rms[0], step.photometric_rms[1]);
    EXPECT_LT(px, kRenderedTolerancePx) << GeometrySolverName(solver);
    // The covariance is a real dispersion: positive definite, sub-millimetre.
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(step.covariance);
    EXPECT_GT(eig.eigenvalues().minCoeff(), 0.0);
    EXPECT_LT(std::sqrt(eig.eigenvalues().maxCoeff()), 1e-3);
    // The 2D positions follow from the 3D solution.
    ASSERT_EQ(step.pixels.size(), 2u);
    for (int c = 0; c < 2; ++c) {
      ASSERT_TRUE(step.pixels[c].has_value());
      PixelPoint truth;
      ASSERT_EQ(stereo.cameras[c].ProjectToPixel(x1, &truth), ProjectionStatus::kOk);
      EXPECT_LT(std::hypot(step.pixels[c]->c - truth.c, step.pixels[c]->r - truth.r),
                kRenderedTolerancePx);
      EXPECT_LT(step.photometric_rms[c], 2.0);  // grey levels, clean images
    }
  }
}

TEST(GeometryTrackerTest, MissingCameraStillRecoversAndOneCameraIsRankDeficient) {
  Scenes& s = Shared();
  const std::vector<cv::Mat> a = Render(s.renderer, kStart, 0);
  const std::vector<cv::Mat> b = Render(s.renderer, kStart + kMotion, 1);
  const Eigen::Vector3d x0 = CoverPoint(kStart), x1 = CoverPoint(kStart + kMotion);
  for (auto solver : {GeometryTrackerOptions::Solver::kLess, GeometryTrackerOptions::Solver::kCeres}) {
    // CAM5 missing in the next frame: CAM4 and the raised CAM4 remain.
    {
      GeometryTracker tracker(s.three, Options(solver));
      tracker.Start(a, x0, 0);
      const GeometryStep step = tracker.Track({b[0], cv::Mat(), b[2]}, 100000000);
      ASSERT_TRUE(step.ok) << GeometrySolverName(solver) << ": " << step.why;
      EXPECT_FALSE(step.pixels[1].has_value());
      EXPECT_TRUE(step.pixels[0].has_value());
      const double px = ErrorPx(s.three, x1, step.X);
      std::printf("%s, CAM5 missing: %.4f px-equivalent\n", GeometrySolverName(solver), px);
      EXPECT_LT(px, kRenderedTolerancePx) << GeometrySolverName(solver);
    }
    // Only CAM4: the motion along its ray is unobservable, and the tracker says so.
    {
      GeometryTracker tracker(s.three, Options(solver));
      tracker.Start(a, x0, 0);
      const GeometryStep step = tracker.Track({b[0], cv::Mat(), cv::Mat()}, 100000000);
      EXPECT_FALSE(step.ok) << GeometrySolverName(solver);
      EXPECT_NE(step.why.find("one camera"), std::string::npos) << step.why;
      // Across the ray the image still fixes the motion: CAM4's projection is right.
      PixelPoint truth, est;
      ASSERT_EQ(s.three.cameras[0].ProjectToPixel(x1, &truth), ProjectionStatus::kOk);
      ASSERT_EQ(s.three.cameras[0].ProjectToPixel(step.X, &est), ProjectionStatus::kOk);
      EXPECT_LT(std::hypot(est.c - truth.c, est.r - truth.r), kRenderedTolerancePx)
          << GeometrySolverName(solver);
    }
  }
}

TEST(GeometryTrackerTest, HeavyLensDistortionInsideTheProjection) {
  const Scene scene = ReadScene(testing::ConfigPath("scenes/stereo.yaml"));
  const Rig heavy = HeavyDistortionRig();
  Renderer renderer(scene, heavy, Clean());
  // Further from the image centre, where the distortion is strong.
  const Eigen::Vector3d start = kStart + Eigen::Vector3d(0.0, 0.35, -0.25);
  const std::vector<cv::Mat> a = Render(renderer, start, 0);
  const std::vector<cv::Mat> b = Render(renderer, start + kMotion, 1);
  const Eigen::Vector3d x0 = CoverPoint(start), x1 = CoverPoint(start + kMotion);
  for (int c = 0; c < 2; ++c) {
    PixelPoint p;
    ASSERT_EQ(heavy.cameras[c].ProjectToPixel(x0, &p), ProjectionStatus::kOk);
    std::printf("CAM%d at (%.0f, %.0f)\n", 4 + c, p.c, p.r);
    ASSERT_TRUE(heavy.cameras[c].InImage(p));
  }
  for (auto solver : {GeometryTrackerOptions::Solver::kLess, GeometryTrackerOptions::Solver::kCeres}) {
    GeometryTracker tracker(heavy, Options(solver));
    tracker.Start(a, x0, 0);
    const GeometryStep step = tracker.Track(b, 100000000);
    ASSERT_TRUE(step.ok) << step.why;
    const double px = ErrorPx(heavy, x1, step.X);
    std::printf("%s, heavy distortion: %.4f px-equivalent\n", GeometrySolverName(solver), px);
    EXPECT_LT(px, kRenderedTolerancePx) << GeometrySolverName(solver);
  }
}

// Frames of a motion with constant acceleration, rendered with sensor noise.
struct Sequence {
  std::vector<Eigen::Vector3d> truth;
  std::vector<PhotometricFrame> frames;
  std::vector<int64_t> t_ns;
};

Sequence MakeSequence(int n) {
  Scenes& s = Shared();
  RenderOptions noisy;  // default read and shot noise
  static Renderer* renderer = new Renderer(s.scene, Subset(s.three, {0, 1}), noisy);
  Sequence q;
  for (int k = 0; k < n; ++k) {
    const Eigen::Vector3d x = kStart + k * kMotion + 0.05 * k * k * Eigen::Vector3d(0.0, 0.001, 0.001);
    const std::vector<cv::Mat> im = Render(*renderer, x, k);
    PhotometricFrame f;
    for (const cv::Mat& m : im) f.push_back(BuildPhotometricPyramid(m, 3));
    q.truth.push_back(CoverPoint(x));
    q.frames.push_back(f);
    q.t_ns.push_back(k * 100000000LL);
  }
  return q;
}

// The batch of all frames (frames[0] held at the truth) started from the given positions.
Eigen::Vector3d BatchLast(const Rig& rig,
                          const PhotometricWindowOptions& wo,
                          const Sequence& q,
                          const std::vector<Eigen::Vector3d>& start) {
  const int n = static_cast<int>(q.frames.size());
  std::vector<PhotometricFrameState> batch(n);
  for (int k = 0; k < n; ++k) {
    batch[k].images = q.frames[k];
    batch[k].t_ns = q.t_ns[k];
    for (int d = 0; d < 3; ++d) batch[k].position[d] = start[k][d];
  }
  SolvePhotometricBatch(rig, wo, {}, &batch);
  return Eigen::Vector3d(batch[n - 1].position[0], batch[n - 1].position[1],
                         batch[n - 1].position[2]);
}

TEST(GeometryTrackerTest, WindowAgreesWithTheBatchSolveOfTheSameFrames) {
  const int n = 8;
  const Sequence q = MakeSequence(n);
  const Rig stereo = Subset(Shared().three, {0, 1});
  PhotometricWindowOptions wo;
  // For information: the batch started from the truth. The chain of consecutive-pair residuals
  // with both ends free is nearly flat along a joint shift of neighbouring positions, and with
  // sensor noise it has several minima about 1 px apart; this one is not the windows' minimum.
  const Eigen::Vector3d from_truth = BatchLast(stereo, wo, q, q.truth);
  std::printf("batch from the truth: last frame %.4f px-equivalent from the truth\n",
              ErrorPx(stereo, q.truth[n - 1], from_truth));
  struct Case {
    int window;
    bool marginalize;
    double tolerance_px;  // last frame, window vs batch
  };
  // The batch is started from the window's own per-frame estimates, so that both look for the
  // same minimum. A window holding every frame is the batch problem itself (up to the solver's
  // tolerance); shorter windows differ by the linearisation of the marginal prior (marginalised)
  // or by the information thrown away (fixed).
  for (const Case& c : {Case{n, true, 0.005}, Case{3, true, 0.02}, Case{5, true, 0.02},
                        Case{3, false, 0.05}, Case{5, false, 0.05}}) {
    wo.window = c.window;
    wo.marginalize_oldest = c.marginalize;
    PhotometricWindow window(stereo, wo);
    window.Start(q.frames[0], q.truth[0], q.t_ns[0]);
    std::vector<Eigen::Vector3d> estimates = {q.truth[0]};
    PhotometricWindowStep step;
    double worst_px = 0.0;
    for (int k = 1; k < n; ++k) {
      step = window.Add(q.frames[k], q.t_ns[k]);
      ASSERT_TRUE(step.ok) << step.why;
      estimates.push_back(step.position);
      worst_px = std::max(worst_px, ErrorPx(stereo, q.truth[k], step.position));
    }
    const Eigen::Vector3d batch_last = BatchLast(stereo, wo, q, estimates);
    const double to_batch = ErrorPx(stereo, batch_last, step.position);
    const double to_truth = ErrorPx(stereo, q.truth[n - 1], step.position);
    std::printf("K=%d %s: last frame %.5f px-equivalent from the batch, %.4f from the truth "
                "(batch %.4f), worst frame %.4f\n",
                c.window, c.marginalize ? "marginalised" : "fixed", to_batch, to_truth,
                ErrorPx(stereo, q.truth[n - 1], batch_last), worst_px);
    EXPECT_LT(to_batch, c.tolerance_px) << "K=" << c.window << " marginalise " << c.marginalize;
    // Noisy images, 7 chained pairs: the error is a random walk of ~0.1 px per frame.
    EXPECT_LT(worst_px, 1.5);
  }
}

// The drift of the consecutive-pair chain (issue 6 Table 4.4: 3-5 mm over 90 book frames) and
// its cure, the key-frame residual: 20 noisy rendered frames, window 5, the same images for both.
// Measured at this commit: 0.81 px-equivalent without the key frame, 0.21 with it (no re-key).
constexpr double kKeyBoundPx = 0.4;
TEST(GeometryTrackerTest, KeyFrameResidualStopsTheDriftOver20Frames) {
  const int n = 20;
  const Sequence q = MakeSequence(n);
  const Rig stereo = Subset(Shared().three, {0, 1});
  double last_px[2] = {0.0, 0.0};
  for (int keyed = 0; keyed < 2; ++keyed) {
    PhotometricWindowOptions wo;
    wo.window = 5;
    wo.key_frame = keyed == 1;
    PhotometricWindow window(stereo, wo);
    window.Start(q.frames[0], q.truth[0], q.t_ns[0]);
    PhotometricWindowStep step;
    for (int k = 1; k < n; ++k) {
      step = window.Add(q.frames[k], q.t_ns[k]);
      ASSERT_TRUE(step.ok) << step.why;
    }
    last_px[keyed] = ErrorPx(stereo, q.truth[n - 1], step.position);
    std::printf("key frame %s: frame %d %.4f px-equivalent (%.4f mm) from the truth, %d re-keys\n",
                keyed ? "on" : "off", n - 1, last_px[keyed],
                1e3 * (step.position - q.truth[n - 1]).norm(), window.rekeys());
  }
  EXPECT_LT(last_px[1], kKeyBoundPx);
  EXPECT_GT(last_px[0], kKeyBoundPx);  // the drifting form exceeds the bound on the same images
}

TEST(GeometryTrackerTest, OptionsAreChecked) {
  GeometryTrackerOptions o;
  std::string error;
  EXPECT_TRUE(o.Check(&error));
  o.loss = "l2";
  EXPECT_FALSE(o.Check(&error));
  EXPECT_NE(error.find("loss"), std::string::npos);
  EXPECT_THROW(GeometryTracker(Subset(Shared().three, {0, 1}), o), InputError);
  EXPECT_EQ(GeometrySolverFromName("less"), GeometryTrackerOptions::Solver::kLess);
  EXPECT_THROW(GeometrySolverFromName("lk"), InputError);
  GeometryTracker t(Subset(Shared().three, {0, 1}), GeometryTrackerOptions());
  EXPECT_FALSE(t.started());
  EXPECT_FALSE(t.Track({}, 0).ok);
}

}  // namespace
}  // namespace collinear
