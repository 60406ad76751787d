#include "frontend/detector.h"

#include <cmath>

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include "estimation/errors.h"
#include "tests/synthetic_images.h"

namespace collinear {
namespace {

using testing::Background;
using testing::DrawDrill;

// Pixels per mm of the pattern at a distance, with the default camera (f 5 mm, 0.0035 mm).
double PxPerMm(double distance_m) { return 5.0 / (distance_m * 1000.0 * 0.0035); }

double AngleDiff(double a, double b) {
  double d = std::fmod(std::abs(a - b), 180.0);
  return std::min(d, 180.0 - d);
}

TEST(TemplateBankTest, ScalesSpanTheWorkingDistances) {
  const TemplateBank bank{TemplateBankOptions()};
  EXPECT_EQ(bank.num_angles(), 18);  // every 10 degrees over a half turn
  EXPECT_NEAR(bank.px_per_mm(0), PxPerMm(1.5), 1e-9);
  EXPECT_NEAR(bank.DistanceM(0), 1.5, 1e-9);
  EXPECT_GE(bank.DistanceM(bank.num_scales() - 1), 6.0);
  EXPECT_LT(bank.DistanceM(bank.num_scales() - 2), 6.0);
  for (int s = 1; s < bank.num_scales(); ++s) {
    EXPECT_NEAR(bank.px_per_mm(s - 1) / bank.px_per_mm(s), 1.2, 1e-9);
  }
  EXPECT_EQ(bank.ScaleForDistance(1.0), 0);
  EXPECT_EQ(bank.ScaleForDistance(1.5 * 1.2 * 1.2), 2);
  EXPECT_EQ(bank.ScaleForDistance(100.0), bank.num_scales() - 1);
  EXPECT_EQ(bank.at(2, 3).angle_deg, 30.0);
}

TEST(TemplateBankTest, TemplateShowsBlackWhiteBlackAlongTheAxis) {
  BwbGeometry bwb;
  const double ppm = 1.0;  // stripes 10 px, chuck 40 px across
  const cv::Mat t0 = RenderBwbTemplate(bwb, ppm, 0.0);
  ASSERT_EQ(t0.cols % 2, 1);
  EXPECT_EQ(t0.cols, 2 * static_cast<int>(std::ceil(std::hypot(15.0, 20.0))) + 1);
  const int m = t0.cols / 2;
  EXPECT_EQ(t0.at<uchar>(m, m), 255);       // white stripe in the middle
  EXPECT_EQ(t0.at<uchar>(m, m + 10), 0);    // black, one stripe along the axis (+c)
  EXPECT_EQ(t0.at<uchar>(m, m - 10), 0);
  EXPECT_EQ(t0.at<uchar>(m + 15, m), 255);  // across the axis: still white, within the radius
  // Rotated 90 degrees: the axis runs along +r.
  const cv::Mat t90 = RenderBwbTemplate(bwb, ppm, 90.0);
  EXPECT_EQ(t90.at<uchar>(m + 10, m), 0);
  EXPECT_EQ(t90.at<uchar>(m, m + 15), 255);
  // Outside the pattern: its mean (1/3 white), so it adds nothing to the correlation.
  EXPECT_NEAR(t0.at<uchar>(0, 0), 85, 1);
}

TEST(TemplateBankTest, BadOptionsNameTheField) {
  TemplateBankOptions options;
  options.angle_step_deg = 7.0;
  std::string error;
  EXPECT_FALSE(options.Check(&error));
  EXPECT_NE(error.find("angle_step_deg"), std::string::npos);
  options = TemplateBankOptions();
  options.bwb.stripe_width_mm = 0.0;
  EXPECT_THROW(TemplateBank{options}, InputError);
}

struct Scene {
  cv::Mat rgb, grey;
  PixelPoint truth;
  double angle_deg;
  double distance_m;
};

// The drill at 3 m among distractors: a yellow box with a single black bar, a yellow box with
// white-black-white stripes, and a true BWB pattern on a blue object (no body colour near it).
Scene MakeScene(double angle_deg, const PixelPoint& truth, double distance_m) {
  Scene s;
  s.rgb = Background(640, 480, 3);
  s.truth = truth;
  s.angle_deg = angle_deg;
  s.distance_m = distance_m;
  const double ppm = PxPerMm(distance_m);
  DrawDrill(&s.rgb, truth, angle_deg, ppm, 10.0, 20.0);
  cv::rectangle(s.rgb, cv::Rect(60, 60, 70, 40), cv::Scalar(235, 195, 25), cv::FILLED);
  cv::rectangle(s.rgb, cv::Rect(90, 65, 6, 30), cv::Scalar(15, 15, 15), cv::FILLED);
  cv::rectangle(s.rgb, cv::Rect(480, 330, 80, 50), cv::Scalar(235, 195, 25), cv::FILLED);
  cv::rectangle(s.rgb, cv::Rect(505, 335, 5, 40), cv::Scalar(240, 240, 240), cv::FILLED);
  cv::rectangle(s.rgb, cv::Rect(510, 335, 5, 40), cv::Scalar(15, 15, 15), cv::FILLED);
  cv::rectangle(s.rgb, cv::Rect(515, 335, 5, 40), cv::Scalar(240, 240, 240), cv::FILLED);
  DrawDrill(&s.rgb, {520.6, 110.2}, 120.0, ppm, 10.0, 20.0, cv::Scalar(30, 60, 200));
  cv::cvtColor(s.rgb, s.grey, cv::COLOR_RGB2GRAY);
  return s;
}

TEST(DetectorTest, FindsTheBwbAmongDistractors) {
  const Detector detector{DetectorOptions()};
  const int expected_scale = detector.bank().ScaleForDistance(3.0);
  for (const double angle : {0.0, 35.0, 97.0, 152.0}) {
    const Scene s = MakeScene(angle, {300.4, 210.7}, 3.0);
    const cv::Mat mask = detector.ColourMask(s.rgb);
    // All scale sets for two of the angles (slower), the scale from the distance for all.
    for (const bool known_distance : {false, true}) {
      if (!known_distance && (angle == 0.0 || angle == 97.0)) continue;
      const std::vector<Candidate> c =
          detector.Detect(s.grey, mask, known_distance ? std::optional<double>(3.0) : std::nullopt);
      ASSERT_FALSE(c.empty()) << angle;
      EXPECT_LE(c.size(), 5u);
      EXPECT_NEAR(c[0].point.c, s.truth.c, 1.0) << angle;
      EXPECT_NEAR(c[0].point.r, s.truth.r, 1.0) << angle;
      EXPECT_LE(AngleDiff(c[0].angle_deg, angle), 5.0 + 1e-9) << angle;
      EXPECT_LE(std::abs(c[0].scale_index - expected_scale), 1) << angle;
      EXPECT_GT(c[0].score, 0.7) << angle;
      for (size_t i = 1; i < c.size(); ++i) {
        EXPECT_LE(c[i].score, c[i - 1].score);
        // The blue object's pattern is outside the body-colour search space.
        EXPECT_GT(std::hypot(c[i].point.c - 520.6, c[i].point.r - 110.2), 10.0);
      }
    }
  }
}

TEST(DetectorTest, WithoutColourBothPatternsAreCandidates) {
  const Detector detector{DetectorOptions()};
  const Scene s = MakeScene(35.0, {300.4, 210.7}, 3.0);
  const std::vector<Candidate> c = detector.Detect(s.grey, cv::Mat(), 3.0);
  ASSERT_GE(c.size(), 2u);
  auto found = [&](double pc, double pr) {
    for (const Candidate& k : c) {
      if (std::hypot(k.point.c - pc, k.point.r - pr) < 1.5) return true;
    }
    return false;
  };
  EXPECT_TRUE(found(300.4, 210.7));
  EXPECT_TRUE(found(520.6, 110.2));
}

TEST(DetectorTest, SearchWindowAndVerify) {
  const Detector detector{DetectorOptions()};
  const Scene s = MakeScene(60.0, {250.3, 300.6}, 2.2);
  const int scale = detector.bank().ScaleForDistance(2.2);
  // Restricted to a window around the prediction, grey only.
  const std::vector<Candidate> c =
      detector.Detect(s.grey, cv::Mat(), 2.2, cv::Rect(200, 250, 100, 100));
  ASSERT_FALSE(c.empty());
  EXPECT_NEAR(c[0].point.c, 250.3, 1.0);
  EXPECT_NEAR(c[0].point.r, 300.6, 1.0);
  // Verification at the true position with the right template scores high, a wrong place low.
  const Candidate good = detector.Verify(s.grey, {250.3, 300.6}, scale, 6);
  EXPECT_GT(good.score, 0.7);
  EXPECT_NEAR(good.point.c, 250.3, 1.0);
  const Candidate bad = detector.Verify(s.grey, {400.0, 400.0}, scale, 6);
  EXPECT_LT(bad.score, 0.5);
  const Candidate outside = detector.Verify(s.grey, {2.0, 2.0}, scale, 6);
  EXPECT_EQ(outside.score, 0.0);
}

TEST(DetectorTest, BadOptionsNameTheField) {
  DetectorOptions options;
  options.hsv_low = cv::Scalar(40, 0, 0);
  options.hsv_high = cv::Scalar(30, 255, 255);
  std::string error;
  EXPECT_FALSE(options.Check(&error));
  EXPECT_NE(error.find("hsv"), std::string::npos);
  EXPECT_THROW(Detector{options}, InputError);
}

}  // namespace
}  // namespace collinear
