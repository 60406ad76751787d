#include "frontend/lucas_kanade.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <string>
#include <utility>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include "estimation/errors.h"
#include "tests/synthetic_images.h"

namespace collinear {
namespace {

using testing::GridPoints;
using testing::SineTexture;
using testing::WarpPoint;

constexpr int kCols = 640;
constexpr int kRows = 480;

struct Accuracy {
  double rms_px = 0.0;
  double max_px = 0.0;
  int tracked = 0;
};

Accuracy Measure(const std::vector<PixelPoint>& truth,
                 const std::vector<PixelPoint>& found,
                 const std::vector<bool>& ok) {
  Accuracy a;
  double sum = 0.0;
  for (size_t i = 0; i < truth.size(); ++i) {
    if (!ok[i]) continue;
    const double e = std::hypot(found[i].c - truth[i].c, found[i].r - truth[i].r);
    sum += e * e;
    a.max_px = std::max(a.max_px, e);
    ++a.tracked;
  }
  a.rms_px = a.tracked > 0 ? std::sqrt(sum / a.tracked) : 1e9;
  return a;
}

Accuracy Ours(const cv::Mat& a,
              const cv::Mat& b,
              const std::vector<PixelPoint>& points,
              const std::vector<PixelPoint>& truth,
              const LucasKanadeOptions& options) {
  const std::vector<LkTrack> tracks = TrackLucasKanade(a, b, points, options);
  std::vector<PixelPoint> found;
  std::vector<bool> ok;
  for (const LkTrack& t : tracks) {
    found.push_back(t.point);
    ok.push_back(t.tracked);
  }
  return Measure(truth, found, ok);
}

Accuracy OpenCv(const cv::Mat& a,
                const cv::Mat& b,
                const std::vector<PixelPoint>& points,
                const std::vector<PixelPoint>& truth,
                const LucasKanadeOptions& options) {
  std::vector<cv::Point2f> in, out;
  for (const PixelPoint& p : points) in.emplace_back(p.c, p.r);
  std::vector<uchar> status;
  std::vector<float> err;
  cv::calcOpticalFlowPyrLK(a, b, in, out, status, err,
                           cv::Size(options.window_size, options.window_size), options.max_level,
                           cv::TermCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS,
                                            options.max_iterations, options.epsilon_px));
  std::vector<PixelPoint> found;
  std::vector<bool> ok;
  for (size_t i = 0; i < out.size(); ++i) {
    found.push_back({out[i].x, out[i].y});
    ok.push_back(status[i] != 0);
  }
  return Measure(truth, found, ok);
}

TEST(LucasKanadeTest, SignOfItAgainstKnownShift) {
  // The content moves right by 2.3 px and up by 1.7 px; with It of the wrong sign the tracker
  // would move the other way (or diverge), so this pins A - B versus B - A.
  const SineTexture texture(7);
  const cv::Vec2d t(2.3, -1.7);
  const cv::Mat a = texture.Render(kCols, kRows);
  const cv::Mat b = texture.Render(kCols, kRows, cv::Matx22d::eye(), t, 0.0, 1);
  const std::vector<PixelPoint> points = GridPoints(kCols, kRows, 40, 6, 5);
  LucasKanadeOptions options;
  options.max_level = 0;  // no pyramid: the Newton steps alone must go the right way
  const std::vector<LkTrack> tracks = TrackLucasKanade(a, b, points, options);
  ASSERT_EQ(tracks.size(), points.size());
  for (size_t i = 0; i < points.size(); ++i) {
    ASSERT_TRUE(tracks[i].tracked) << i;
    EXPECT_NEAR(tracks[i].point.c, points[i].c + 2.3, 0.05) << i;
    EXPECT_NEAR(tracks[i].point.r, points[i].r - 1.7, 0.05) << i;
    EXPECT_LT(tracks[i].error, 1.0f) << i;  // grey levels, 8-bit rounding only
  }
}

TEST(LucasKanadeTest, IdenticalImagesStayPutWithZeroError) {
  const SineTexture texture(3);
  const cv::Mat a = texture.Render(kCols, kRows);
  const std::vector<PixelPoint> points = GridPoints(kCols, kRows, 30, 4, 4);
  const std::vector<LkTrack> tracks = TrackLucasKanade(a, a, points, LucasKanadeOptions());
  for (size_t i = 0; i < points.size(); ++i) {
    ASSERT_TRUE(tracks[i].tracked);
    EXPECT_NEAR(tracks[i].point.c, points[i].c, 1e-3);
    EXPECT_NEAR(tracks[i].point.r, points[i].r, 1e-3);
    EXPECT_LT(tracks[i].error, 1e-3f);
  }
}

// Known subpixel and large shifts, with noise: at least as accurate as OpenCV on the same points
// with the same window, levels and criteria.
TEST(LucasKanadeTest, ShiftsAtLeastAsAccurateAsOpenCv) {
  const SineTexture texture(11);
  const std::vector<cv::Vec2d> shifts = {{0.25, 0.0},  {0.5, -0.5}, {-1.37, 0.81},
                                         {3.71, 2.29}, {-9.6, 6.2}, {14.3, -11.8}};
  const std::vector<PixelPoint> points = GridPoints(kCols, kRows, 50, 12, 9);
  const LucasKanadeOptions options;
  // With noise of 2 grey levels, and without (8-bit rounding only).
  for (const double sigma : {2.0, 0.0}) {
    const cv::Mat a = texture.Render(kCols, kRows, cv::Matx22d::eye(), {0, 0}, sigma, 100);
    for (size_t s = 0; s < shifts.size(); ++s) {
      const cv::Mat b =
          texture.Render(kCols, kRows, cv::Matx22d::eye(), shifts[s], sigma, 200 + s);
      std::vector<PixelPoint> truth;
      for (const PixelPoint& p : points) {
        truth.push_back(WarpPoint(p, kCols, kRows, cv::Matx22d::eye(), shifts[s]));
      }
      const Accuracy ours = Ours(a, b, points, truth, options);
      const Accuracy cv_lk = OpenCv(a, b, points, truth, options);
      std::printf(
          "noise %.0f shift (%6.2f, %6.2f): ours rms %.4f max %.4f tracked %d | OpenCV rms "
          "%.4f max %.4f tracked %d\n",
          sigma, shifts[s][0], shifts[s][1], ours.rms_px, ours.max_px, ours.tracked,
          cv_lk.rms_px, cv_lk.max_px, cv_lk.tracked);
      EXPECT_EQ(ours.tracked, static_cast<int>(points.size()));
      EXPECT_GE(ours.tracked, cv_lk.tracked);
      EXPECT_LT(ours.rms_px, 0.05);
      EXPECT_LE(ours.rms_px, cv_lk.rms_px * 1.02 + 1e-4) << "shift " << s;
    }
  }
}

// Small rotations and scale changes (the window model is a pure shift, so both trackers carry a
// model error; ours must not be worse).
TEST(LucasKanadeTest, WarpsAtLeastAsAccurateAsOpenCv) {
  const SineTexture texture(5);
  const std::vector<PixelPoint> points = GridPoints(kCols, kRows, 60, 10, 8);
  const LucasKanadeOptions options;
  const cv::Mat a = texture.Render(kCols, kRows, cv::Matx22d::eye(), {0, 0}, 2.0, 300);
  const double angles_deg[] = {1.0, -3.0, 2.0};
  const double scales[] = {1.01, 0.98, 1.03};
  const cv::Vec2d shifts[] = {{1.3, 0.4}, {-4.2, 2.7}, {6.5, -3.3}};
  for (int k = 0; k < 3; ++k) {
    const double th = angles_deg[k] * CV_PI / 180.0;
    const cv::Matx22d m =
        scales[k] * cv::Matx22d(std::cos(th), -std::sin(th), std::sin(th), std::cos(th));
    const cv::Mat b = texture.Render(kCols, kRows, m, shifts[k], 2.0, 400 + k);
    std::vector<PixelPoint> truth;
    for (const PixelPoint& p : points) truth.push_back(WarpPoint(p, kCols, kRows, m, shifts[k]));
    const Accuracy ours = Ours(a, b, points, truth, options);
    const Accuracy cv_lk = OpenCv(a, b, points, truth, options);
    std::printf(
        "warp %d (%.0f deg, x%.2f): ours rms %.4f max %.4f tracked %d | OpenCV rms %.4f "
        "max %.4f tracked %d\n",
        k, angles_deg[k], scales[k], ours.rms_px, ours.max_px, ours.tracked, cv_lk.rms_px,
        cv_lk.max_px, cv_lk.tracked);
    EXPECT_GE(ours.tracked, cv_lk.tracked);
    EXPECT_LT(ours.rms_px, 0.25);
    EXPECT_LE(ours.rms_px, cv_lk.rms_px * 1.02 + 1e-4) << "warp " << k;
  }
}

TEST(LucasKanadeTest, CentralDifferenceGradientTracks) {
  const SineTexture texture(13);
  const cv::Vec2d t(-2.6, 4.1);
  const cv::Mat a = texture.Render(kCols, kRows, cv::Matx22d::eye(), {0, 0}, 1.0, 1);
  const cv::Mat b = texture.Render(kCols, kRows, cv::Matx22d::eye(), t, 1.0, 2);
  const std::vector<PixelPoint> points = GridPoints(kCols, kRows, 40, 6, 5);
  std::vector<PixelPoint> truth;
  for (const PixelPoint& p : points) truth.push_back({p.c + t[0], p.r + t[1]});
  LucasKanadeOptions options;
  options.gradient = LkGradient::kCentralDifference;
  const Accuracy ours = Ours(a, b, points, truth, options);
  EXPECT_EQ(ours.tracked, static_cast<int>(points.size()));
  EXPECT_LT(ours.rms_px, 0.05);
}

TEST(LucasKanadeTest, ReusedPyramidsAndInitialGuess) {
  const SineTexture texture(17);
  const cv::Vec2d t(25.0, -18.0);  // too far for a single level without a guess
  const cv::Mat a = texture.Render(kCols, kRows);
  const cv::Mat b = texture.Render(kCols, kRows, cv::Matx22d::eye(), t, 0.0, 1);
  const std::vector<PixelPoint> points = GridPoints(kCols, kRows, 80, 4, 3);
  LucasKanadeOptions options;
  options.max_level = 0;
  LkPyramid pa, pb;
  pa.Build(b, options);  // built once for another image, then rebuilt: buffers reused
  pa.Build(a, options);
  pb.Build(b, options);
  std::vector<PixelPoint> guess;
  for (const PixelPoint& p : points) guess.push_back({p.c + t[0] + 1.5, p.r + t[1] - 1.2});
  std::vector<LkTrack> tracks;
  TrackLucasKanade(pa, pb, points, options, &tracks, &guess);
  for (size_t i = 0; i < points.size(); ++i) {
    ASSERT_TRUE(tracks[i].tracked) << i;
    EXPECT_NEAR(tracks[i].point.c, points[i].c + t[0], 0.02);
    EXPECT_NEAR(tracks[i].point.r, points[i].r + t[1], 0.02);
  }
}

// The tracker's ROI pyramids: an ROI around the point (prev) and another around the guess
// (next), with the margin RoiHalfPx asks for, track exactly as the whole-image pyramids; a point
// whose motion leaves the ROI is not tracked; the ROI must be aligned.
TEST(LucasKanadeTest, RoiPyramidsTrackAsTheWholeImage) {
  const SineTexture texture(23);
  const cv::Vec2d t(9.3, -6.6);
  const cv::Mat a = texture.Render(kCols, kRows);
  const cv::Mat b = texture.Render(kCols, kRows, cv::Matx22d::eye(), t, 0.0, 1);
  const LucasKanadeOptions options;  // window 21, 3 levels above the image
  LkPyramid fa, fb;
  fa.Build(a, options);
  fb.Build(b, options);
  const int motion = 16;
  const int half = LkPyramid::RoiHalfPx(options, motion);
  EXPECT_EQ(half, (10 + 2 + 3) * 8 + motion);
  // Points inside, and near the image's corners (the ROI clipped there).
  const std::vector<PixelPoint> points = {
      {320.4, 240.7}, {150.2, 300.9}, {30.5, 20.1}, {620.3, 465.8}, {470.0, 101.6}};
  int compared = 0;
  for (const PixelPoint& p : points) {
    const PixelPoint guess{p.c + t[0] - 3.1, p.r + t[1] + 2.2};  // within `motion` of the truth
    std::vector<LkTrack> full, roi;
    TrackLucasKanade(fa, fb, {p}, options, &full, nullptr);
    const cv::Size size(kCols, kRows);
    auto box = [&](const PixelPoint& c, int h) {
      return cv::Rect(static_cast<int>(std::lround(c.c)) - h, static_cast<int>(std::lround(c.r)) - h,
                      2 * h + 1, 2 * h + 1);
    };
    const cv::Rect ra = LkPyramid::AlignRoi(box(p, half - motion), size, options);
    const cv::Rect rb = LkPyramid::AlignRoi(box(guess, half), size, options);
    ASSERT_EQ(ra.x % 8, 0);
    ASSERT_EQ(rb.y % 8, 0);
    LkPyramid pa, pb;
    pa.BuildRoi(a(ra), ra.tl(), size, options);
    cv::Mat b_roi = b(rb).clone();  // an owned copy, as the tracker's grey of a colour ROI
    pb.BuildRoi(b_roi, rb.tl(), size, options);
    ASSERT_EQ(pa.num_levels(), fa.num_levels());
    EXPECT_EQ(pa.roi(), ra);
    std::vector<PixelPoint> g = {guess}, g_full = {guess};
    TrackLucasKanade(pa, pb, {p}, options, &roi, &g);
    TrackLucasKanade(fa, fb, {p}, options, &full, &g_full);
    ASSERT_TRUE(full[0].tracked);
    ASSERT_TRUE(roi[0].tracked) << p.c << " " << p.r;
    EXPECT_NEAR(full[0].point.c, p.c + t[0], 0.05);
    EXPECT_NEAR(full[0].point.r, p.r + t[1], 0.05);
    EXPECT_NEAR(roi[0].point.c, full[0].point.c, 1e-4);
    EXPECT_NEAR(roi[0].point.r, full[0].point.r, 1e-4);
    EXPECT_NEAR(roi[0].error, full[0].error, 1e-3);
    EXPECT_EQ(roi[0].iterations, full[0].iterations);
    ++compared;
  }
  EXPECT_EQ(compared, 5);

  // A next ROI that does not reach the true position: not tracked (never a wrong "tracked").
  const PixelPoint p{320.4, 240.7};
  const cv::Rect ra = LkPyramid::AlignRoi(cv::Rect(200, 120, 240, 240), {kCols, kRows}, options);
  const cv::Rect far = LkPyramid::AlignRoi(cv::Rect(0, 0, 200, 200), {kCols, kRows}, options);
  LkPyramid pa, pb;
  pa.BuildRoi(a(ra), ra.tl(), {kCols, kRows}, options);
  pb.BuildRoi(b(far), far.tl(), {kCols, kRows}, options);
  std::vector<LkTrack> lost;
  TrackLucasKanade(pa, pb, {p}, options, &lost, nullptr);
  EXPECT_FALSE(lost[0].tracked);
  EXPECT_THROW(pb.BuildRoi(b(cv::Rect(4, 8, 100, 100)), {4, 8}, {kCols, kRows}, options),
               std::invalid_argument);
  EXPECT_THROW(pb.BuildRoi(b(cv::Rect(600, 8, 40, 100)), {608, 8}, {kCols, kRows}, options),
               std::invalid_argument);
}

TEST(LucasKanadeTest, StatusZeroForFlatWindowsAndPointsLeavingTheImage) {
  const SineTexture texture(19);
  cv::Mat a = texture.Render(kCols, kRows);
  a(cv::Rect(200, 200, 100, 100)).setTo(90);  // a flat square: no gradient
  const cv::Vec2d t(8.0, 0.0);
  cv::Mat b = texture.Render(kCols, kRows, cv::Matx22d::eye(), t, 0.0, 1);
  b(cv::Rect(208, 200, 100, 100)).setTo(90);
  const std::vector<PixelPoint> points = {{250, 250}, {300, 100}, {-200, 100}, {100, 100}};
  // The second point starts from a guess beyond the padded border of the next image.
  const std::vector<PixelPoint> guess = {{250, 250}, {kCols + 40.0, 100}, {-200, 100}, {100, 100}};
  LucasKanadeOptions options;
  LkPyramid pa, pb;
  pa.Build(a, options);
  pb.Build(b, options);
  std::vector<LkTrack> tracks;
  TrackLucasKanade(pa, pb, points, options, &tracks, &guess);
  EXPECT_FALSE(tracks[0].tracked);  // flat: the gradient matrix is singular
  EXPECT_FALSE(tracks[1].tracked);  // leaves the padded image
  EXPECT_FALSE(tracks[2].tracked);  // far outside from the start
  EXPECT_TRUE(tracks[3].tracked);
  EXPECT_NEAR(tracks[3].point.c, 108.0, 0.03);
  EXPECT_NEAR(tracks[3].point.r, 100.0, 0.03);
  EXPECT_TRUE(std::isinf(tracks[0].error));
  // Not a number in: status 0, not undefined behaviour.
  const std::vector<LkTrack> nan_track =
      TrackLucasKanade(a, b, {{std::nan(""), 100.0}}, LucasKanadeOptions());
  EXPECT_FALSE(nan_track[0].tracked);
}

TEST(LucasKanadeTest, OptionsCheckAndBadInput) {
  std::string error;
  LucasKanadeOptions options;
  EXPECT_TRUE(options.Check(&error));
  options.window_size = 20;
  EXPECT_FALSE(options.Check(&error));
  EXPECT_NE(error.find("window_size"), std::string::npos);
  options = LucasKanadeOptions();
  options.max_iterations = 0;
  EXPECT_FALSE(options.Check(&error));
  EXPECT_NE(error.find("max_iterations"), std::string::npos);
  EXPECT_EQ(LkGradientFromName("central"), LkGradient::kCentralDifference);
  EXPECT_STREQ(LkGradientName(LkGradient::kScharr), "scharr");
  EXPECT_THROW(LkGradientFromName("sobel"), InputError);
  EXPECT_EQ(LucasKanadeOptions().interpolation, LkInterpolation::kBilinear);  // OpenCV's
  EXPECT_EQ(LkInterpolationFromName("catmull_rom"), LkInterpolation::kCatmullRom);
  EXPECT_STREQ(LkInterpolationName(LkInterpolation::kBilinear), "bilinear");
  EXPECT_THROW(LkInterpolationFromName("cubic"), InputError);
  LkPyramid pyramid;
  EXPECT_THROW(pyramid.Build(cv::Mat(10, 10, CV_16UC1), LucasKanadeOptions()), InputError);
  EXPECT_THROW(pyramid.Build(cv::Mat(), LucasKanadeOptions()), InputError);
}

}  // namespace
}  // namespace collinear

namespace collinear {
namespace {

// Window gradients (sampled patch, then the kernel) against the independent order: OpenCV's
// filter over the whole padded level, then bilinear sampling at the window's positions.
double Bilinear(const cv::Mat& m, double x, double y) {
  const int ix = static_cast<int>(std::floor(x)), iy = static_cast<int>(std::floor(y));
  const double a = x - ix, b = y - iy;
  return (1 - a) * (1 - b) * m.at<float>(iy, ix) + a * (1 - b) * m.at<float>(iy, ix + 1) +
         (1 - a) * b * m.at<float>(iy + 1, ix) + a * b * m.at<float>(iy + 1, ix + 1);
}

// Catmull-Rom as the cubic Hermite spline through the samples with central-difference slopes
// (the form of ceres::BiCubicInterpolator), independent of the tracker's weight polynomials.
double Hermite(double f_1, double f0, double f1, double f2, double t) {
  const double m0 = 0.5 * (f1 - f_1), m1 = 0.5 * (f2 - f0);
  const double t2 = t * t, t3 = t2 * t;
  return (2 * t3 - 3 * t2 + 1) * f0 + (t3 - 2 * t2 + t) * m0 + (-2 * t3 + 3 * t2) * f1 +
         (t3 - t2) * m1;
}
double CatmullRom(const cv::Mat& m, double x, double y) {
  const int ix = static_cast<int>(std::floor(x)), iy = static_cast<int>(std::floor(y));
  double row[4];
  for (int j = -1; j <= 2; ++j) {
    const float* p = m.ptr<float>(iy + j) + ix;
    row[j + 1] = Hermite(p[-1], p[0], p[1], p[2], x - ix);
  }
  return Hermite(row[0], row[1], row[2], row[3], y - iy);
}

// Both interpolations: the kernels commute with the Catmull-Rom spline as with bilinear
// sampling (both are shift-invariant linear filters at a fixed offset).
TEST(LucasKanadeTest, WindowGradientsEqualSampledGradientImages) {
  const cv::Mat a = testing::SineTexture(23).Render(200, 150);
  for (const auto& [kind, interpolation] :
       {std::pair{LkGradient::kScharr, LkInterpolation::kBilinear},
        std::pair{LkGradient::kCentralDifference, LkInterpolation::kBilinear},
        std::pair{LkGradient::kScharr, LkInterpolation::kCatmullRom}}) {
    const bool cubic = interpolation == LkInterpolation::kCatmullRom;
    auto sample = [cubic](const cv::Mat& m, double x, double y) {
      return cubic ? CatmullRom(m, x, y) : Bilinear(m, x, y);
    };
    LucasKanadeOptions options;
    options.gradient = kind;
    options.interpolation = interpolation;
    LkPyramid pyramid;
    pyramid.Build(a, options);
    ASSERT_EQ(pyramid.num_levels(), 3);  // level 3 (25 x 19) would be smaller than the window
    for (int l = 0; l < pyramid.num_levels(); ++l) {
      const LkPyramid::Level& level = pyramid.level(l);
      EXPECT_EQ(level.image.cols, level.cols + 2 * options.BorderPx());
      cv::Mat image, gx, gy;
      level.image.convertTo(image, CV_32F);
      if (kind == LkGradient::kScharr) {
        cv::Scharr(image, gx, CV_32F, 1, 0, 1.0 / 32.0);
        cv::Scharr(image, gy, CV_32F, 0, 1, 1.0 / 32.0);
      } else {
        cv::Sobel(image, gx, CV_32F, 1, 0, 1, 0.5);
        cv::Sobel(image, gy, CV_32F, 0, 1, 1, 0.5);
      }
      const int b = pyramid.border_px();
      for (const PixelPoint centre :
           {PixelPoint{20.3, 17.8}, PixelPoint{level.cols * 0.5 + 0.71, level.rows * 0.4 + 0.05}}) {
        LkWindow window;
        ASSERT_TRUE(SampleLkWindow(level, b, centre, options, &window));
        const int half = (options.window_size - 1) / 2;
        double worst = 0.0, from_bilinear = 0.0;
        for (int j = 0; j < window.size; ++j) {
          for (int i = 0; i < window.size; ++i) {
            const double x = centre.c - half + i + b, y = centre.r - half + j + b;
            const int k = j * window.stride + i;
            worst = std::max(worst, std::abs(window.image[k] - sample(image, x, y)));
            worst = std::max(worst, std::abs(window.grad_x[k] - sample(gx, x, y)));
            worst = std::max(worst, std::abs(window.grad_y[k] - sample(gy, x, y)));
            from_bilinear =
                std::max(from_bilinear, std::abs(window.image[k] - Bilinear(image, x, y)));
          }
        }
        const std::string what = "level " + std::to_string(l) + " " + LkGradientName(kind) +
                                 " " + LkInterpolationName(interpolation);
        EXPECT_LT(worst, 1e-3) << what;
        // The Catmull-Rom windows are not the bilinear ones.
        if (cubic) {
          EXPECT_GT(from_bilinear, 0.1) << what;
        }
      }
    }
  }
}

// Sub-pixel shifts of a smooth texture, noise-free (8-bit rounding only): both interpolations
// track to a few hundredths of a pixel, and Catmull-Rom, whose response depends less on the
// sub-pixel offset, is the more accurate.
TEST(LucasKanadeTest, CatmullRomTracksSubPixelShifts) {
  const SineTexture texture(11);
  const std::vector<PixelPoint> points = GridPoints(kCols, kRows, 50, 12, 9);
  const cv::Mat a = texture.Render(kCols, kRows);
  for (const cv::Vec2d& shift : {cv::Vec2d(0.25, 0.0), cv::Vec2d(0.5, -0.5),
                                cv::Vec2d(-1.37, 0.81), cv::Vec2d(3.71, 2.29)}) {
    const cv::Mat b = texture.Render(kCols, kRows, cv::Matx22d::eye(), shift, 0.0, 1);
    std::vector<PixelPoint> truth;
    for (const PixelPoint& p : points) {
      truth.push_back(WarpPoint(p, kCols, kRows, cv::Matx22d::eye(), shift));
    }
    LucasKanadeOptions options;
    options.epsilon_px = 1e-4;
    const Accuracy bilinear = Ours(a, b, points, truth, options);
    options.interpolation = LkInterpolation::kCatmullRom;
    const Accuracy cubic = Ours(a, b, points, truth, options);
    options.interpolation = LkInterpolation::kLagrange6;
    const Accuracy quintic = Ours(a, b, points, truth, options);
    std::printf("shift (%5.2f, %5.2f): bilinear rms %.4f max %.4f | catmull-rom rms %.4f max %.4f | "
                "lagrange6 rms %.4f max %.4f\n",
                shift[0], shift[1], bilinear.rms_px, bilinear.max_px, cubic.rms_px, cubic.max_px,
                quintic.rms_px, quintic.max_px);
    EXPECT_EQ(cubic.tracked, static_cast<int>(points.size()));
    EXPECT_LT(cubic.rms_px, 0.01);
    EXPECT_LT(cubic.rms_px, bilinear.rms_px);
    // The 6-point Lagrange sampler (t44): tracks every point, within 0.01 px rms and closer than
    // Catmull-Rom (measured 0.0042-0.0047 px against 0.0053-0.0072).
    EXPECT_EQ(quintic.tracked, static_cast<int>(points.size()));
    EXPECT_LT(quintic.rms_px, 0.01);
    EXPECT_LT(quintic.rms_px, cubic.rms_px);
    EXPECT_EQ(LkInterpolationFromName(LkInterpolationName(LkInterpolation::kLagrange6)),
              LkInterpolation::kLagrange6);
  }
}

}  // namespace
}  // namespace collinear
