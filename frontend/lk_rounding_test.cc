// What the 6-point Lagrange sampler's "constant offset" on the lens-blurred book renders is
// (benchmarks/README.md "Session 7: lag7"): the 8-bit rounding of the template, not a bias of
// the sampler. LK's fixed point sum (A~ - B~(d)) g = 0 on 8-bit images A = Af + qA, B = Bf + qB
// (Af, Bf the unrounded images, q the rounding, ~ the sampler's interpolation at the window's
// sub-pixel positions, g LK's window gradients) is, to first order, off the true shift by
//   e = (sum g grad(Af)^T)^-1 sum (qA~ - qB~) g,
// whatever the gradient operator, plus the sampler's own interpolation error (its phase bias:
// pixel locking for bilinear). A chained track (LkPointTracker: frame k-1 -> k) telescopes: each
// frame's rounding enters once as target and once, opposite, as template, so only the first
// frame's template term stays: a constant offset of the whole track, a random draw of the start
// frame (it changes sign from one start frame to another), larger the weaker the gradients
// (more blur). On the PSF 2.5 px book render this term predicts the lagrange6 track's mean X
// offset from every start frame tried (-0.0174 mm predicted for frame 0, -0.0195 measured).
//
// Here on an exactly known band-limited texture (tests/synthetic_images.h, frequencies up to
// 0.095 cycles/px: like a blurred image), rounded to 8 bits, shifted by sub-pixel steps: the
// formula must account for lagrange6's whole error, and a chained lagrange6 track must carry the
// first frame's offset; bilinear's error is mostly its phase bias. And on the issue's own case,
// the PSF 2.5 px render of the book's first frame shifted exactly, at 1 and 4 pyramid levels.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <cstdio>
#include <functional>
#include <vector>

#include "estimation/rig_io.h"
#include "frontend/lucas_kanade.h"
#include "frontend/renderer.h"
#include "frontend/scene.h"
#include "frontend/trajectory.h"
#include "tests/render_fixtures.h"
#include "tests/synthetic_images.h"
#include "tests/test_support.h"

namespace collinear {
namespace {

constexpr int kCols = 320;
constexpr int kRows = 240;

// Per-axis weights of the samples at -2 .. 3 (bilinear: 0 .. 1) around floor(x) for x's offset:
// written out here, independently of the tracker's code.
void Weights(LkInterpolation interpolation, double t, double w[6]) {
  for (int k = 0; k < 6; ++k) w[k] = 0.0;
  if (interpolation == LkInterpolation::kBilinear) {
    w[2] = 1.0 - t;
    w[3] = t;
    return;
  }
  // The Lagrange basis on the nodes -2 .. 3 at t in [0, 1), in closed form.
  const double tm2 = t + 2, tm1 = t + 1, t1 = t - 1, t2 = t - 2, t3 = t - 3;
  w[0] = -tm1 * t * t1 * t2 * t3 / 120.0;
  w[1] = tm2 * t * t1 * t2 * t3 / 24.0;
  w[2] = -tm2 * tm1 * t1 * t2 * t3 / 12.0;
  w[3] = tm2 * tm1 * t * t2 * t3 / 12.0;
  w[4] = -tm2 * tm1 * t * t1 * t3 / 24.0;
  w[5] = tm2 * tm1 * t * t1 * t2 / 120.0;
}

// The rounding of a rendered image: image - the texture it shows (shifted by t), DN.
cv::Mat Rounding(const testing::SineTexture& texture, const cv::Mat& image, const cv::Vec2d& t) {
  cv::Mat q(image.size(), CV_64F);
  for (int r = 0; r < image.rows; ++r) {
    for (int c = 0; c < image.cols; ++c) {
      q.at<double>(r, c) = image.at<uchar>(r, c) - texture.At(c - t[0], r - t[1]);
    }
  }
  return q;
}

double Interpolate(const cv::Mat& q, double c, double r, LkInterpolation interpolation) {
  const int c0 = static_cast<int>(std::floor(c)), r0 = static_cast<int>(std::floor(r));
  double wc[6], wr[6];
  Weights(interpolation, c - c0, wc);
  Weights(interpolation, r - r0, wr);
  double v = 0.0;
  for (int j = 0; j < 6; ++j) {
    for (int i = 0; i < 6; ++i) {
      if (wc[i] != 0.0 && wr[j] != 0.0) v += wc[i] * wr[j] * q.at<double>(r0 - 2 + j, c0 - 2 + i);
    }
  }
  return v;
}

// The gradient of the unrounded template at a position, DN per pixel.
using Gradient = std::function<Eigen::Vector2d(double c, double r)>;

// The texture's exact gradient.
Gradient TextureGradient(const testing::SineTexture& texture) {
  return [&texture](double c, double r) {
    constexpr double h = 1e-4;
    return Eigen::Vector2d((texture.At(c + h, r) - texture.At(c - h, r)) / (2 * h),
                           (texture.At(c, r + h) - texture.At(c, r - h)) / (2 * h));
  };
}

// The first-order error of LK from a (rounding qa, point p) to b (rounding qb, point p + t),
// with LK's own window gradients g of a and the unrounded template's gradient (null: g itself).
Eigen::Vector2d RoundingError(const Gradient* exact_gradient,
                              const cv::Mat& a,
                              const cv::Mat& qa,
                              const cv::Mat& qb,
                              const PixelPoint& p,
                              const cv::Vec2d& t,
                              const LucasKanadeOptions& options) {
  LkPyramid pyramid;
  pyramid.Build(a, options);
  LkWindow window;
  EXPECT_TRUE(SampleLkWindow(pyramid.level(0), pyramid.border_px(), p, options, &window));
  const int half = (options.window_size - 1) / 2;
  Eigen::Matrix2d m = Eigen::Matrix2d::Zero();
  Eigen::Vector2d s = Eigen::Vector2d::Zero();
  for (int j = 0; j < options.window_size; ++j) {
    for (int i = 0; i < options.window_size; ++i) {
      const double c = p.c - half + i, r = p.r - half + j;
      const Eigen::Vector2d g(window.grad_x[j * window.stride + i],
                              window.grad_y[j * window.stride + i]);
      m += g * (exact_gradient != nullptr ? (*exact_gradient)(c, r) : g).transpose();
      s += (Interpolate(qa, c, r, options.interpolation) -
            Interpolate(qb, c + t[0], r + t[1], options.interpolation)) *
           g;
    }
  }
  return m.lu().solve(s);
}

struct Errors {
  double rms_error = 0.0;     // LK - truth, px (per axis, over points and shifts)
  double rms_residual = 0.0;  // LK - truth - the rounding's first-order error, px
  double max_residual = 0.0;
};

TEST(LkRoundingTest, Lagrange6ErrorIsTheEightBitRoundingOfItsWindows) {
  const testing::SineTexture texture(7);
  const cv::Mat a = texture.Render(kCols, kRows);
  const cv::Mat qa = Rounding(texture, a, {0, 0});
  const Gradient gradient = TextureGradient(texture);
  const std::vector<PixelPoint> points = testing::GridPoints(kCols, kRows, 40, 5, 4);
  auto measure = [&](LkInterpolation interpolation) {
    LucasKanadeOptions options;
    options.interpolation = interpolation;
    options.epsilon_px = 1e-6;
    options.max_iterations = 100;
    Errors out;
    int n = 0;
    for (int k = 0; k < 10; ++k) {
      // Column and row phases over the whole pixel.
      const cv::Vec2d t(0.1 * k + 0.05, 0.7 * (0.1 * k + 0.05) - 0.3);
      const cv::Mat b = texture.Render(kCols, kRows, cv::Matx22d::eye(), t, 0.0, 1);
      const cv::Mat qb = Rounding(texture, b, t);
      const std::vector<LkTrack> tracks = TrackLucasKanade(a, b, points, options);
      for (size_t i = 0; i < points.size(); ++i) {
        EXPECT_TRUE(tracks[i].tracked);
        const Eigen::Vector2d e(tracks[i].point.c - points[i].c - t[0],
                                tracks[i].point.r - points[i].r - t[1]);
        const Eigen::Vector2d res = e - RoundingError(&gradient, a, qa, qb, points[i], t, options);
        out.rms_error += e.squaredNorm();
        out.rms_residual += res.squaredNorm();
        out.max_residual = std::max(out.max_residual, res.cwiseAbs().maxCoeff());
        n += 2;
      }
    }
    out.rms_error = std::sqrt(out.rms_error / n);
    out.rms_residual = std::sqrt(out.rms_residual / n);
    std::printf("%-9s LK - truth rms %.5f px; after the rounding's first-order error rms %.5f, "
                "max %.5f px\n",
                LkInterpolationName(interpolation), out.rms_error, out.rms_residual,
                out.max_residual);
    return out;
  };
  const Errors quintic = measure(LkInterpolation::kLagrange6);
  const Errors linear = measure(LkInterpolation::kBilinear);
  // lagrange6: the 8-bit rounding is its whole error (measured rms 0.00065 px; the rest 0.00002
  // px: its interpolation error at these frequencies, second-order terms, float sums). A
  // sampler bias (e.g. its taps at -3 .. 2 instead of -2 .. 3) would remain here.
  EXPECT_GT(quintic.rms_error, 0.0003);
  EXPECT_LT(quintic.rms_residual, 0.0002);
  EXPECT_LT(quintic.max_residual, 0.0005);
  EXPECT_LT(quintic.rms_residual, 0.2 * quintic.rms_error);
  // bilinear: the same rounding term plus its phase bias (pixel locking), which dominates.
  EXPECT_GT(linear.rms_residual, 10.0 * quintic.rms_residual);
  EXPECT_GT(linear.rms_residual, 0.5 * linear.rms_error);
}

// A chained track (as LkPointTracker: each frame to the next) of a point over sub-pixel steps:
// the intermediate frames' rounding terms cancel, so its lagrange6 error at frame k is the first
// frame's template term plus frame k's own target term, and the part common to every frame (the
// constant offset of the book tracks) is the first frame's template term.
TEST(LkRoundingTest, ChainedLagrange6TrackCarriesTheFirstFramesRounding) {
  const testing::SineTexture texture(3);
  const std::vector<PixelPoint> points = testing::GridPoints(kCols, kRows, 50, 4, 3);
  LucasKanadeOptions options;
  options.interpolation = LkInterpolation::kLagrange6;
  options.epsilon_px = 1e-6;
  options.max_iterations = 100;
  constexpr int kFrames = 13;
  const cv::Vec2d step(0.83, -0.61);  // px per frame, as the book in CAM4 (-0.88, -0.73)
  std::vector<cv::Mat> frames, rounding;
  for (int k = 0; k < kFrames; ++k) {
    frames.push_back(texture.Render(kCols, kRows, cv::Matx22d::eye(), k * step, 0.0, 1));
    rounding.push_back(Rounding(texture, frames.back(), k * step));
  }
  const cv::Mat zero = cv::Mat::zeros(rounding[0].size(), CV_64F);
  const Gradient gradient = TextureGradient(texture);
  double max_residual = 0.0, rms_error = 0.0, rms_start = 0.0, max_offset_vs_start = 0.0;
  int n = 0;
  for (const PixelPoint& p0 : points) {
    // Frame 0's template term: its rounding against an unrounded target.
    const Eigen::Vector2d start =
        RoundingError(&gradient, frames[0], rounding[0], zero, p0, {0, 0}, options);
    rms_start += start.squaredNorm();
    PixelPoint p = p0;
    Eigen::Vector2d offset = Eigen::Vector2d::Zero();
    for (int k = 1; k < kFrames; ++k) {
      const cv::Vec2d t = k * step;
      const LkTrack chained = TrackLucasKanade(frames[k - 1], frames[k], {p}, options)[0];
      ASSERT_TRUE(chained.tracked);
      p = chained.point;
      const Eigen::Vector2d e(p.c - p0.c - t[0], p.r - p0.r - t[1]);
      // Frame k's target term (at the true position).
      const Eigen::Vector2d target =
          RoundingError(&gradient, frames[0], zero, rounding[k], p0, t, options);
      max_residual = std::max(max_residual, (e - start - target).cwiseAbs().maxCoeff());
      rms_error += e.squaredNorm();
      n += 2;
      // What stays when each frame's own term is taken off.
      offset += (e - target) / (kFrames - 1);
    }
    max_offset_vs_start = std::max(max_offset_vs_start, (offset - start).cwiseAbs().maxCoeff());
  }
  rms_error = std::sqrt(rms_error / n);
  rms_start = std::sqrt(rms_start / (2.0 * points.size()));
  std::printf("chained lagrange6 - truth rms %.5f px; frame 0's template term rms %.5f px; "
              "error - (frame 0's term + frame k's term) max %.5f px; the common part - frame "
              "0's term max %.5f px\n",
              rms_error, rms_start, max_residual, max_offset_vs_start);
  // The first frame's term is most of the chained track's error (measured rms 0.0028 of 0.0038
  // px)...
  EXPECT_GT(rms_start, 0.5 * rms_error);
  // ...the two terms are nearly all of it (measured max 0.0008 px: the steps' own second-order
  // and interpolation errors, 0.00006 px rms each in the test above, add up along the chain)...
  EXPECT_LT(max_residual, 0.4 * rms_start);
  // ...and the part common to all frames is frame 0's term (measured within 0.0004 px).
  EXPECT_LT(max_offset_vs_start, 0.2 * rms_start);
}

// img shifted by (dc, dr) px: the phase ramp exp(-2 pi i (fu dc + fv dr)) on its spectrum, exact
// for a band-limited periodic image (the blurred render's crop, away from the crop's edges).
cv::Mat ShiftedBySpectrum(const cv::Mat& img, double dc, double dr) {
  cv::Mat spectrum, ramp(img.size(), CV_64FC2), product, shifted;
  cv::dft(img, spectrum, cv::DFT_COMPLEX_OUTPUT);
  auto frequency = [](int k, int n) { return (k < n / 2 ? k : k - n) / static_cast<double>(n); };
  for (int v = 0; v < img.rows; ++v) {
    for (int u = 0; u < img.cols; ++u) {
      const double phase =
          -2.0 * CV_PI * (frequency(u, img.cols) * dc + frequency(v, img.rows) * dr);
      ramp.at<cv::Vec2d>(v, u) = cv::Vec2d(std::cos(phase), std::sin(phase));
    }
  }
  cv::mulSpectrums(spectrum, ramp, product, 0);
  cv::idft(product, shifted, cv::DFT_SCALE | cv::DFT_REAL_OUTPUT);
  return shifted;
}

// The case of the issue: frame 0 of the book sequence in CAM4, lens-blurred render (PSF 2.5 px,
// 2 samples/px, clean; unrounded, RenderOptions::float_output), a 128 x 128 crop around the
// marker shifted exactly through both sub-pixel phases, both rounded to 8 bits. With 1 pyramid
// level or 4, lagrange6's error is the rounding term alone, on both axes; bilinear's is not.
TEST(LkRoundingTest, Lagrange6OnTheBlurredBookRenderIsTheRoundingAtOneAndFourLevels) {
  const Scene scene = ReadScene(testing::ConfigPath("scenes/stereo.yaml"));
  const Rig stereo = ReadRig(testing::ConfigPath("stereo_rig.yaml"));
  TrajectoryOptions trajectory;
  trajectory.kind = TrajectoryKind::kBook;
  const TargetPose pose = MakeTrajectory(scene, stereo, trajectory).at(0).pose;
  Rig rig = stereo;
  rig.cameras.resize(1);  // CAM4
  Renderer renderer(scene, rig, testing::NoiseFreeBlurRender(2.5, /*float_output=*/true));
  SceneState state;
  state.target = pose;
  state.target_end = pose;
  std::vector<cv::Mat> images;
  renderer.Render(state, 0, &images);
  PixelPoint marker;
  ASSERT_EQ(rig.cameras[0].ProjectToPixel(pose.position, &marker), ProjectionStatus::kOk);
  const cv::Rect crop(static_cast<int>(marker.c) - 64, static_cast<int>(marker.r) - 64, 128, 128);
  const PixelPoint p{marker.c - crop.x, marker.r - crop.y};
  cv::Mat af, a, qa;
  images[0](crop).convertTo(af, CV_64F);
  af.convertTo(a, CV_8U);
  a.convertTo(qa, CV_64F);
  qa -= af;
  for (const int levels : {0, 3}) {
    double rms[2] = {0, 0}, rms_error[2] = {0, 0}, max_residual[2] = {0, 0};
    for (const auto interpolation : {LkInterpolation::kLagrange6, LkInterpolation::kBilinear}) {
      const int m = interpolation == LkInterpolation::kLagrange6 ? 0 : 1;
      LucasKanadeOptions options;
      options.interpolation = interpolation;
      options.max_level = levels;
      options.epsilon_px = 1e-6;
      options.max_iterations = 100;
      constexpr int kShifts = 10;
      for (int k = 0; k < kShifts; ++k) {
        const double dc = 0.1 * k + 0.05, dr = 0.7 * dc - 0.3;
        cv::Mat bf = ShiftedBySpectrum(af, dc, dr), b, qb;
        bf.convertTo(b, CV_8U);
        b.convertTo(qb, CV_64F);
        qb -= bf;
        const LkTrack track = TrackLucasKanade(a, b, {p}, options)[0];
        ASSERT_TRUE(track.tracked);
        const Eigen::Vector2d e(track.point.c - p.c - dc, track.point.r - p.r - dr);
        const Eigen::Vector2d res = e - RoundingError(nullptr, a, qa, qb, p, {dc, dr}, options);
        rms[m] += res.squaredNorm() / (2 * kShifts);
        rms_error[m] += e.squaredNorm() / (2 * kShifts);
        max_residual[m] = std::max(max_residual[m], res.cwiseAbs().maxCoeff());
      }
      rms[m] = std::sqrt(rms[m]);
      rms_error[m] = std::sqrt(rms_error[m]);
      std::printf("levels 0..%d %-9s LK - exact shift rms %.5f px; after the rounding term rms "
                  "%.5f, max %.5f px\n",
                  levels, LkInterpolationName(interpolation), rms_error[m], rms[m],
                  max_residual[m]);
    }
    // lagrange6 (measured rms 0.0016 px -> 0.00004 at either level): nothing but the rounding;
    // bilinear keeps its phase bias (measured 0.0009 px).
    EXPECT_GT(rms_error[0], 0.0005);
    EXPECT_LT(rms[0], 0.0002);
    EXPECT_LT(max_residual[0], 0.0004);
    EXPECT_GT(rms[1], 5.0 * rms[0]);
  }
}

}  // namespace
}  // namespace collinear
