#include "frontend/detector.h"

#include <gtest/gtest.h>

#include <cmath>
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
  EXPECT_EQ(t0.at<uchar>(m, m), 255);     // white stripe in the middle
  EXPECT_EQ(t0.at<uchar>(m, m + 10), 0);  // black, one stripe along the axis (+c)
  EXPECT_EQ(t0.at<uchar>(m, m - 10), 0);
  EXPECT_EQ(t0.at<uchar>(m + 15, m), 255);  // across the axis: still white, within the radius
  // Rotated 90 degrees: the axis runs along +r.
  const cv::Mat t90 = RenderBwbTemplate(bwb, ppm, 90.0);
  EXPECT_EQ(t90.at<uchar>(m + 10, m), 0);
  EXPECT_EQ(t90.at<uchar>(m, m + 15), 255);
  // Outside the pattern: its mean (1/3 white), so it adds nothing to the correlation.
  EXPECT_NEAR(t0.at<uchar>(0, 0), 85, 1);
}

// Shortened along the axis (an oblique chuck): stripes half as wide, the width across unchanged,
// the side (shared by all templates of a scale) unchanged.
TEST(TemplateBankTest, ForeshortenedTemplateHasNarrowerStripes) {
  BwbGeometry bwb;
  const cv::Mat side_on = RenderBwbTemplate(bwb, 1.0, 0.0);
  cv::Mat mask;
  const cv::Mat t = RenderBwbTemplate(bwb, 1.0, 0.0, 8, &mask, 0.5);
  ASSERT_EQ(t.size(), side_on.size());
  const int m = t.cols / 2;
  EXPECT_EQ(t.at<uchar>(m, m), 255);    // white stripe, now 5 px wide
  EXPECT_EQ(t.at<uchar>(m, m + 5), 0);  // black from 2.5 to 7.5 px
  EXPECT_EQ(t.at<uchar>(m, m - 5), 0);
  EXPECT_EQ(mask.at<uchar>(m, m + 7), 255);
  EXPECT_EQ(mask.at<uchar>(m, m + 9), 0);     // the pattern ends at 7.5 px (15 side-on)
  EXPECT_EQ(mask.at<uchar>(m + 19, m), 255);  // across: still 20 px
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

// The detector for the synthetic drill of tests/synthetic_images.h (DrawDrill): a body 8 stripes
// (80 mm) long and 1.3 chuck radii (26 mm) in radius.
DetectorOptions SyntheticDrill() {
  DetectorOptions o;
  o.body_radius_mm = 26.0;
  o.body_length_mm = 80.0;
  return o;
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
  const Detector detector{SyntheticDrill()};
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

// The body blob's principal axis is the chuck axis, its width the body's diameter (the scale).
TEST(DetectorTest, BodyBlobGivesAxisAndScale) {
  const Detector detector{SyntheticDrill()};
  for (const double angle : {12.0, 35.0, 97.0, 152.0}) {
    const Scene s = MakeScene(angle, {300.4, 210.7}, 2.5);
    const std::vector<Detector::Blob> blobs = detector.BodyBlobs(detector.ColourMask(s.rgb));
    // The drill's body: behind the chuck, 5.5 stripes (55 mm) from its centre along the axis.
    const double th = angle * CV_PI / 180.0, ppm = PxPerMm(2.5);
    const PixelPoint body{300.4 - 55.0 * ppm * std::cos(th), 210.7 - 55.0 * ppm * std::sin(th)};
    const Detector::Blob* drill = nullptr;
    for (const Detector::Blob& b : blobs) {
      if (std::hypot(b.centroid.c - body.c, b.centroid.r - body.r) < 4.0) drill = &b;
    }
    ASSERT_NE(drill, nullptr) << angle;
    EXPECT_LE(AngleDiff(drill->angle_deg, angle), 3.0) << angle;
    EXPECT_NEAR(drill->px_per_mm / ppm, 1.0, 0.15) << angle;
    EXPECT_NEAR(drill->length_px / (80.0 * ppm), 1.0, 0.15) << angle;
  }
}

// A blob that looks foreshortened (the synthetic body is shorter than the room drill's the
// default options expect) is also matched with shortened templates, drawn per blob: they must
// not be drawn into the bank's shared templates (a bug found this way: the verification then
// used shortened masks).
TEST(DetectorTest, ShortenedTemplatesLeaveTheBankAlone) {
  const Detector detector{DetectorOptions()};
  const Scene s = MakeScene(35.0, {300.4, 210.7}, 3.0);
  const int scale = detector.bank().ScaleForDistance(3.0);
  std::vector<cv::Mat> before;
  for (int a = 0; a < detector.bank().num_angles(); ++a) {
    before.push_back(detector.bank().at(scale, a).mask.clone());
  }
  const std::vector<Candidate> c = detector.Detect(s.grey, detector.ColourMask(s.rgb), 3.0);
  ASSERT_FALSE(c.empty());
  EXPECT_NEAR(c[0].point.c, 300.4, 1.5);
  EXPECT_NEAR(c[0].point.r, 210.7, 1.5);
  for (int a = 0; a < detector.bank().num_angles(); ++a) {
    // Bit for bit: NccMapMasked no longer lets cv::matchTemplate threshold the shared CV_8U
    // mask to 0 / 1 in place either.
    EXPECT_EQ(cv::countNonZero(before[a] != detector.bank().at(scale, a).mask), 0) << a;
  }
}

// The coarse-to-fine search (half resolution first) finds what the full-resolution one finds.
TEST(DetectorTest, CoarseToFineAgreesWithFullResolution) {
  DetectorOptions options = SyntheticDrill();
  options.blob_search = false;  // the coarse-to-fine search is the everywhere-search's
  const Detector coarse{options};
  options.coarse_min_stripe_px = 0.0;
  const Detector full{options};
  const Scene s = MakeScene(122.0, {333.6, 222.3}, 2.4);  // stripes 6 px: the coarse path
  const cv::Mat mask = coarse.ColourMask(s.rgb);
  const std::vector<Candidate> a = coarse.Detect(s.grey, mask, 2.4);
  const std::vector<Candidate> b = full.Detect(s.grey, mask, 2.4);
  ASSERT_FALSE(a.empty());
  ASSERT_FALSE(b.empty());
  EXPECT_NEAR(a[0].point.c, b[0].point.c, 0.3);
  EXPECT_NEAR(a[0].point.r, b[0].point.r, 0.3);
  EXPECT_NEAR(a[0].score, b[0].score, 0.02);
  EXPECT_EQ(a[0].angle_index, b[0].angle_index);
  EXPECT_NEAR(a[0].point.c, 333.6, 1.0);
  EXPECT_NEAR(a[0].point.r, 222.3, 1.0);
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
