#include "frontend/ncc.h"

#include <gtest/gtest.h>

#include <opencv2/imgproc.hpp>

#include "frontend/templates.h"

#include "tests/synthetic_images.h"

namespace collinear {
namespace {

cv::Mat RandomPatch(int rows, int cols, uint64_t seed) {
  cv::Mat m(rows, cols, CV_8UC1);
  cv::RNG rng(seed);
  rng.fill(m, cv::RNG::UNIFORM, 0, 256);
  return m;
}

TEST(NccTest, CorrelationCoefficientProperties) {
  const cv::Mat a = RandomPatch(15, 11, 1);
  EXPECT_NEAR(CorrelationCoefficient(a, a), 1.0, 1e-12);
  cv::Mat inverted = 255 - a;
  EXPECT_NEAR(CorrelationCoefficient(a, inverted), -1.0, 1e-12);
  // Invariant to gain and offset of either patch (the reason to normalise).
  cv::Mat f;
  a.convertTo(f, CV_32F, 0.37, 12.5);
  EXPECT_NEAR(CorrelationCoefficient(a, f), 1.0, 1e-6);
  // A hand-computed case: A = [1 2 3 4], B = [2 4 5 9]: g_A 2.5, g_B 5; sum eAeB = 1.5*3 + .5*1 +
  // .5*0 + 1.5*4 = 11; sum eA^2 = 5; sum eB^2 = 9 + 1 + 0 + 16 = 26; rho = 11 / sqrt(130).
  const cv::Mat pa = (cv::Mat_<float>(1, 4) << 1, 2, 3, 4);
  const cv::Mat pb = (cv::Mat_<float>(1, 4) << 2, 4, 5, 9);
  EXPECT_NEAR(CorrelationCoefficient(pa, pb), 11.0 / std::sqrt(130.0), 1e-12);
  // Independent noise: near 0, always within [-1, 1] (Eq. 2.41).
  const double rho = CorrelationCoefficient(RandomPatch(40, 40, 0x9e3779b97f4a7c15ull),
                                            RandomPatch(40, 40, 12345678901ull));
  EXPECT_LT(std::abs(rho), 0.1);
  EXPECT_EQ(CorrelationCoefficient(a, cv::Mat(15, 11, CV_8UC1, cv::Scalar(7))), 0.0);
  EXPECT_THROW(CorrelationCoefficient(a, RandomPatch(15, 12, 4)), std::invalid_argument);
}

TEST(NccTest, MatchTemplateEqualsEq240) {
  const cv::Mat image = testing::SineTexture(9).Render(90, 70);
  const cv::Mat templ = image(cv::Rect(31, 22, 17, 13)).clone();
  cv::Mat scores;
  NccMap(image, templ, 0.0, &scores);
  ASSERT_EQ(scores.cols, 90 - 17 + 1);
  ASSERT_EQ(scores.rows, 70 - 13 + 1);
  double worst = 0.0;
  for (int r = 0; r < scores.rows; r += 3) {
    for (int c = 0; c < scores.cols; c += 3) {
      const double direct = CorrelationCoefficient(image(cv::Rect(c, r, 17, 13)), templ);
      worst = std::max(worst, std::abs(direct - scores.at<float>(r, c)));
    }
  }
  EXPECT_LT(worst, 2e-4);
  EXPECT_NEAR(scores.at<float>(22, 31), 1.0, 1e-4);
}

// Eq. 2.40 over the pixels where mask != 0.
double MaskedRho(const cv::Mat& a, const cv::Mat& b, const cv::Mat& mask) {
  double n = 0, sa = 0, sb = 0;
  for (int r = 0; r < a.rows; ++r) {
    for (int c = 0; c < a.cols; ++c) {
      if (!mask.at<uchar>(r, c)) continue;
      n += 1;
      sa += a.at<uchar>(r, c);
      sb += b.at<uchar>(r, c);
    }
  }
  const double ma = sa / n, mb = sb / n;
  double saa = 0, sbb = 0, sab = 0;
  for (int r = 0; r < a.rows; ++r) {
    for (int c = 0; c < a.cols; ++c) {
      if (!mask.at<uchar>(r, c)) continue;
      const double ea = a.at<uchar>(r, c) - ma, eb = b.at<uchar>(r, c) - mb;
      saa += ea * ea;
      sbb += eb * eb;
      sab += ea * eb;
    }
  }
  return sab / std::sqrt(saa * sbb);
}

// Every result shape, including the 4 x 1 one on which OpenCV 4.6's masked matchTemplate throws
// (seen live: a 63 x 66 window for a 63 x 63 template near the border), and one beyond
// NccMapMasked's direct maps (more than 64 x 64 centres: OpenCV's).
TEST(NccTest, MaskedMapEqualsEq240OnTheMaskForEveryResultShape) {
  const cv::Mat templ = RandomPatch(21, 21, 5);
  cv::Mat mask = RandomPatch(21, 21, 6) > 100;
  for (const cv::Size size : {cv::Size(21, 24), cv::Size(21, 26), cv::Size(24, 21),
                              cv::Size(21, 21), cv::Size(30, 27),
                              cv::Size(90, 90)}) {  // 70 x 70 centres: OpenCV's map
    SCOPED_TRACE(::testing::Message() << size.width << " x " << size.height);
    const cv::Mat image = RandomPatch(size.height, size.width, 7 + size.area());
    cv::Mat scores;
    ASSERT_NO_THROW(NccMapMasked(image, templ, mask, cv::Mat(), &scores));
    ASSERT_EQ(scores.cols, size.width - 21 + 1);
    ASSERT_EQ(scores.rows, size.height - 21 + 1);
    for (int r = 0; r < scores.rows; ++r) {
      for (int c = 0; c < scores.cols; ++c) {
        EXPECT_NEAR(scores.at<float>(r, c),
                    MaskedRho(image(cv::Rect(c, r, 21, 21)), templ, mask), 2e-4);
      }
    }
  }
}

// cv::matchTemplate with TM_CCOEFF_NORMED and the mask (0 / 1 in CV_32F, so OpenCV does not
// threshold the caller's mask in place); no mask when empty.
cv::Mat OpenCvMap(const cv::Mat& image, const cv::Mat& templ, const cv::Mat& mask) {
  cv::Mat scores;
  if (mask.empty()) {
    cv::matchTemplate(image, templ, scores, cv::TM_CCOEFF_NORMED);
  } else {
    cv::Mat weights;
    cv::Mat(mask != 0).convertTo(weights, CV_32F, 1.0 / 255.0);
    cv::matchTemplate(image, templ, scores, cv::TM_CCOEFF_NORMED, weights);
  }
  return scores;
}

struct MapDifference {
  double to_opencv = 0.0;      // max |direct - OpenCV| over the map
  double to_eq240 = 0.0;       // max |direct - MaskedRho| (double, pixel by pixel)
  double opencv_eq240 = 0.0;   // max |OpenCV - MaskedRho|: OpenCV's own (float) error
  bool same_argmax = false;
};

MapDifference CompareDirect(const cv::Mat& image, const cv::Mat& templ, const cv::Mat& mask) {
  cv::Mat direct;
  NccMapDirect(image, templ, mask, &direct);
  const cv::Mat reference = OpenCvMap(image, templ, mask);
  EXPECT_EQ(direct.size(), reference.size());
  const cv::Mat all(templ.size(), CV_8UC1, cv::Scalar(255));
  MapDifference d;
  for (int r = 0; r < direct.rows; ++r) {
    for (int c = 0; c < direct.cols; ++c) {
      const double v = direct.at<float>(r, c);
      d.to_opencv = std::max(d.to_opencv, std::abs(v - reference.at<float>(r, c)));
      const double rho =
          MaskedRho(image(cv::Rect(c, r, templ.cols, templ.rows)), templ, mask.empty() ? all : mask);
      d.to_eq240 = std::max(d.to_eq240, std::abs(v - rho));
      d.opencv_eq240 = std::max(d.opencv_eq240, std::abs(reference.at<float>(r, c) - rho));
    }
  }
  cv::Point a, b;
  cv::minMaxLoc(direct, nullptr, nullptr, nullptr, &a);
  cv::minMaxLoc(reference, nullptr, nullptr, nullptr, &b);
  d.same_argmax = a == b;
  return d;
}

// The direct map against OpenCV's on random images (uniform noise, and blurred noise holding a
// copy of the template: a real peak), with random masks and the BWB bank's masks at the
// re-search's template sides and windows: rho as Eq. 2.40 in double, pixel by pixel, to float
// precision (1e-6; measured 3e-8), OpenCV's within its own float error (its DFT sums are off
// Eq. 2.40 by up to 3e-5 on these, mostly for the 13 px templates), the same best placement.
TEST(NccTest, DirectMapEqualsMatchTemplateWithTheMask) {
  TemplateBankOptions bank_options;  // sides 17 .. 61 px over the default working distances
  const TemplateBank bank(bank_options);
  double worst_opencv = 0.0, worst_eq240 = 0.0, worst_cv_eq240 = 0.0;
  int cases = 0;
  for (int s = 0; s < bank.num_scales(); s += 2) {
    for (int a : {0, 4, 13}) {
      const BwbTemplate& t = bank.at(s, a);
      const int side = t.image.cols;
      for (const int margin : {1, 7, 20}) {
        for (const bool blurred : {false, true}) {
          SCOPED_TRACE(::testing::Message() << "side " << side << " angle " << a << " margin "
                                            << margin << (blurred ? " blurred" : " uniform"));
          cv::Mat image = RandomPatch(side + 2 * margin, side + 2 * margin + 3, 100 + cases);
          if (blurred) {
            cv::GaussianBlur(image, image, cv::Size(0, 0), 2.0);
            // The template, with gain, offset and noise, a few pixels off the middle.
            cv::Mat copy;
            t.image.convertTo(copy, CV_8U, 0.6, 40.0);
            copy += RandomPatch(side, side, 7 + cases) / 16;
            copy.copyTo(image(cv::Rect(margin + margin / 3, margin - margin / 4, side, side)));
          }
          for (const cv::Mat& mask : {t.mask, cv::Mat(RandomPatch(side, side, cases) > 60)}) {
            const MapDifference d = CompareDirect(image, t.image, mask);
            EXPECT_LT(d.to_eq240, 1e-6);
            EXPECT_LT(d.to_opencv, 1e-4);
            EXPECT_LE(d.to_opencv, d.opencv_eq240 + 1e-6);  // the difference is OpenCV's error
            if (blurred) {
              EXPECT_TRUE(d.same_argmax);
            }
            worst_opencv = std::max(worst_opencv, d.to_opencv);
            worst_eq240 = std::max(worst_eq240, d.to_eq240);
            worst_cv_eq240 = std::max(worst_cv_eq240, d.opencv_eq240);
            ++cases;
          }
        }
      }
    }
  }
  std::printf(
      "%d cases: max |direct - matchTemplate| %.3g, |direct - Eq. 2.40| %.3g, "
      "|matchTemplate - Eq. 2.40| %.3g\n",
      cases, worst_opencv, worst_eq240, worst_cv_eq240);
}

// Without a mask: OpenCV's unmasked TM_CCOEFF_NORMED, its flat-window rule included (a constant
// window scores 0, as does a template without variance).
TEST(NccTest, DirectMapWithoutMaskEqualsMatchTemplate) {
  cv::Mat image = RandomPatch(70, 64, 11);
  cv::GaussianBlur(image, image, cv::Size(0, 0), 1.5);
  image(cv::Rect(0, 0, 30, 30)).setTo(90);  // flat: windows wholly inside score 0
  const cv::Mat templ = image(cv::Rect(33, 35, 25, 21)).clone();
  const MapDifference d = CompareDirect(image, templ, cv::Mat());
  EXPECT_LT(d.to_opencv, 1e-4);
  EXPECT_LE(d.to_opencv, d.opencv_eq240 + 1e-6);
  EXPECT_LT(d.to_eq240, 1e-6);
  EXPECT_TRUE(d.same_argmax);
  cv::Mat direct;
  NccMapDirect(image, templ, cv::Mat(), &direct);
  EXPECT_EQ(direct.at<float>(2, 3), 0.0f);
  EXPECT_NEAR(direct.at<float>(35, 33), 1.0f, 1e-6);
  NccMapDirect(image, cv::Mat(9, 9, CV_8UC1, cv::Scalar(7)), cv::Mat(), &direct);
  EXPECT_EQ(cv::countNonZero(direct), 0);
  EXPECT_THROW(NccMapDirect(templ, image, cv::Mat(), &direct), std::invalid_argument);
  EXPECT_THROW(NccMapDirect(image, templ, cv::Mat(3, 3, CV_8UC1), &direct),
               std::invalid_argument);
}

TEST(NccTest, FlatWindowsScoreZeroWithMinStddev) {
  cv::Mat image = testing::SineTexture(9).Render(80, 60);
  cv::RNG rng(5);
  cv::Mat flat(30, 30, CV_8UC1);
  rng.fill(flat, cv::RNG::UNIFORM, 100, 102);  // grey 100 or 101: stddev 0.5
  flat.copyTo(image(cv::Rect(40, 20, 30, 30)));
  const cv::Mat templ = RandomPatch(9, 9, 8);
  cv::Mat with, without;
  NccMap(image, templ, 2.0, &with);
  NccMap(image, templ, 0.0, &without);
  EXPECT_EQ(with.at<float>(25, 45), 0.0f);  // inside the flat square
  EXPECT_NE(without.at<float>(25, 45), 0.0f);
  EXPECT_EQ(with.at<float>(5, 5), without.at<float>(5, 5));  // textured: untouched
}

TEST(NccTest, PeaksBestFirstWithSuppressionAndSubpixel) {
  cv::Mat scores(60, 80, CV_32F, cv::Scalar(0.0f));
  // A parabolic peak at (20.3, 30.0) with value 0.9 and a smaller one near it, plus others.
  auto add_peak = [&](double pc, double pr, double height) {
    for (int r = 0; r < scores.rows; ++r) {
      for (int c = 0; c < scores.cols; ++c) {
        const double v = height - 0.05 * ((c - pc) * (c - pc) + (r - pr) * (r - pr));
        scores.at<float>(r, c) = std::max(scores.at<float>(r, c), static_cast<float>(v));
      }
    }
  };
  add_peak(20.3, 30.0, 0.9);
  add_peak(23.0, 30.0, 0.85);  // within the suppression radius of the first
  add_peak(60.0, 10.0, 0.7);
  add_peak(60.0, 50.0, 0.6);
  add_peak(5.0, 5.0, 0.2);  // below min_score
  PeakOptions options;
  const std::vector<NccPeak> peaks = FindPeaks(scores, options);
  ASSERT_EQ(peaks.size(), 3u);
  EXPECT_NEAR(peaks[0].point.c, 20.3, 0.02);
  EXPECT_NEAR(peaks[0].point.r, 30.0, 0.02);
  EXPECT_NEAR(peaks[1].point.c, 60.0, 1e-6);
  EXPECT_NEAR(peaks[1].point.r, 10.0, 1e-6);
  EXPECT_NEAR(peaks[1].score, 0.7, 1e-6);
  EXPECT_NEAR(peaks[2].point.r, 50.0, 1e-6);
  options.suppression_radius_px = 1;
  options.max_peaks = 2;
  const std::vector<NccPeak> close = FindPeaks(scores, options);
  ASSERT_EQ(close.size(), 2u);
  EXPECT_NEAR(close[1].point.c, 23.0, 0.05);  // no longer suppressed
  options.max_peaks = 0;
  std::string error;
  EXPECT_FALSE(options.Check(&error));
  EXPECT_NE(error.find("max_peaks"), std::string::npos);
}

}  // namespace
}  // namespace collinear
