#include "frontend/camera_state.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <opencv2/imgproc.hpp>

#include "estimation/errors.h"
#include "tests/synthetic_images.h"

namespace collinear {
namespace {

using testing::Background;
using testing::DrawDrill;

constexpr double kDistanceM = 2.0;
const double kPxPerMm = 5.0 / (kDistanceM * 1000.0 * 0.0035);

// One RGB8 frame: the static room with distractors, and the drill at `at` (none when nullopt).
Frame MakeFrame(int64_t id, const std::optional<PixelPoint>& at, double angle_deg) {
  static const cv::Mat background = [] {
    cv::Mat bg = Background(480, 360, 7);
    // Distractors: a yellow box with one black bar, and a BWB on a blue object.
    cv::rectangle(bg, cv::Rect(40, 280, 70, 40), cv::Scalar(235, 195, 25), cv::FILLED);
    cv::rectangle(bg, cv::Rect(70, 285, 7, 30), cv::Scalar(15, 15, 15), cv::FILLED);
    DrawDrill(&bg, {400.3, 80.6}, 20.0, kPxPerMm, 10.0, 20.0, cv::Scalar(30, 60, 200));
    return bg;
  }();
  Frame f;
  f.camera = "CAM0";
  f.frame_id = id;
  f.t_ns = id * 100000000;
  f.format = PixelFormat::kRgb8;
  f.image = background.clone();
  if (at.has_value()) DrawDrill(&f.image, *at, angle_deg, kPxPerMm, 10.0, 20.0);
  return f;
}

PixelPoint Truth(int k) { return {150.4 + 3.3 * k, 170.2 - 1.7 * k}; }
double Angle(int k) { return 30.0 + 2.0 * k; }

TEST(CameraFrontendTest, DetectTrackLoseAndDetectAgain) {
  CameraFrontend frontend("CAM0", CameraFrontendOptions());
  EXPECT_EQ(frontend.mode(), CameraMode::kDetection);

  // Frame 0: detection finds the drill as the best candidate; the mode stays detection until
  // the refinement picks it.
  CameraResult r = frontend.Process(MakeFrame(0, Truth(0), Angle(0)), std::nullopt, kDistanceM);
  EXPECT_EQ(r.mode, CameraMode::kDetection);
  ASSERT_EQ(r.status, CameraStatus::kDetected);
  ASSERT_FALSE(r.candidates.empty());
  EXPECT_NEAR(r.candidates[0].point.c, Truth(0).c, 1.0);
  EXPECT_NEAR(r.candidates[0].point.r, Truth(0).r, 1.0);
  EXPECT_EQ(r.next_mode, CameraMode::kDetection);
  EXPECT_EQ(frontend.mode(), CameraMode::kDetection);
  frontend.SetRefined(r.candidates[0].point);
  EXPECT_EQ(frontend.mode(), CameraMode::kTracking);

  // Frames 1..8: tracking follows the drill moving (3.3, -1.7) px and turning 2 degrees a frame.
  for (int k = 1; k <= 8; ++k) {
    r = frontend.Process(MakeFrame(k, Truth(k), Angle(k)));
    EXPECT_EQ(r.mode, CameraMode::kTracking) << k;
    ASSERT_EQ(r.status, CameraStatus::kTracked) << k << " score " << r.score;
    ASSERT_TRUE(r.point.has_value());
    EXPECT_NEAR(r.point->c, Truth(k).c, 1.0) << k;
    EXPECT_NEAR(r.point->r, Truth(k).r, 1.0) << k;
    // Along the chuck axis the pattern pins the point; across it the stripes are uniform.
    const double th = Angle(k) * CV_PI / 180.0;
    const double dc = r.point->c - Truth(k).c, dr = r.point->r - Truth(k).r;
    const double along = dc * std::cos(th) + dr * std::sin(th);
    const double across = -dc * std::sin(th) + dr * std::cos(th);
    std::printf("frame %d: error along %+.3f across %+.3f px, score %.3f\n", k, along, across,
                r.score);
    EXPECT_LT(std::abs(along), 0.5) << k;
    EXPECT_GT(r.score, 0.6) << k;
    EXPECT_EQ(r.next_mode, CameraMode::kTracking);
    EXPECT_EQ(r.frame_id, k);
  }

  // A missing frame changes nothing.
  Frame missing;
  missing.status = FrameStatus::kMissing;
  r = frontend.Process(missing);
  EXPECT_EQ(r.status, CameraStatus::kNoImage);
  EXPECT_EQ(frontend.mode(), CameraMode::kTracking);

  // Frame 9: the drill is occluded (gone): the verification score is low, back to detection.
  r = frontend.Process(MakeFrame(9, std::nullopt, 0.0));
  EXPECT_EQ(r.mode, CameraMode::kTracking);
  EXPECT_EQ(r.status, CameraStatus::kLost);
  EXPECT_LT(r.score, 0.6);
  EXPECT_EQ(r.next_mode, CameraMode::kDetection);
  EXPECT_EQ(frontend.mode(), CameraMode::kDetection);

  // Frame 10: it is back elsewhere; detection finds it again.
  const PixelPoint back{300.7, 250.1};
  r = frontend.Process(MakeFrame(10, back, 75.0));
  EXPECT_EQ(r.mode, CameraMode::kDetection);
  ASSERT_EQ(r.status, CameraStatus::kDetected);
  EXPECT_NEAR(r.candidates[0].point.c, back.c, 1.0);
  EXPECT_NEAR(r.candidates[0].point.r, back.r, 1.0);
}

TEST(CameraFrontendTest, PredictionRestrictsDetectionAndRefinedPointWithoutCandidate) {
  CameraFrontendOptions options;
  options.predicted_search_radius_px = 30;
  CameraFrontend frontend("CAM0", options);
  // Grey frame (no colour segmentation): around the prediction only the drill is found, not the
  // blue object's BWB.
  Frame f = MakeFrame(0, Truth(0), Angle(0));
  cv::Mat grey;
  cv::cvtColor(f.image, grey, cv::COLOR_RGB2GRAY);
  f.image = grey;
  f.format = PixelFormat::kMono8;
  CameraResult r = frontend.Process(f, PixelPoint{160.0, 160.0}, kDistanceM);
  ASSERT_EQ(r.status, CameraStatus::kDetected);
  for (const Candidate& c : r.candidates) {
    EXPECT_LE(std::abs(c.point.c - 160.0), 30.0);
    EXPECT_LE(std::abs(c.point.r - 160.0), 30.0);
  }
  EXPECT_NEAR(r.candidates[0].point.c, Truth(0).c, 1.0);
  // A refined point given by the refinement (not one of the candidates' positions exactly):
  // tracking starts from it with the best template found there.
  frontend.SetRefined({Truth(0).c + 0.2, Truth(0).r - 0.3});
  Frame g = MakeFrame(1, Truth(1), Angle(1));
  r = frontend.Process(g);
  ASSERT_EQ(r.status, CameraStatus::kTracked) << r.score;
  EXPECT_NEAR(r.point->c, Truth(1).c + 0.2, 1.0);
  // The refinement rejects this camera's observation: detection next frame.
  frontend.SetLost();
  r = frontend.Process(MakeFrame(2, Truth(2), Angle(2)));
  EXPECT_EQ(r.mode, CameraMode::kDetection);
}

// A refined point that is not one of detection's candidates (the refinement's re-search found
// the drill): the re-search's candidate's template is adopted when the point is that candidate;
// a few pixels from it, the angles are climbed from the candidate's to the peak of rho, the
// same template as verifying every angle there (refined_angle_climb off, the reference).
TEST(CameraFrontendTest, RefinedPointTakesTheReSearchsTemplateOrClimbsToTheBestAngle) {
  const Frame f0 = MakeFrame(0, Truth(0), Angle(0));
  const Frame f1 = MakeFrame(1, Truth(1), Angle(1));
  const PixelPoint refined{Truth(0).c + 0.2, Truth(0).r - 0.3};
  auto track_from = [&](const std::vector<Candidate>& found, bool climb = true) {
    CameraFrontendOptions options;
    options.refined_angle_climb = climb;
    CameraFrontend f("CAM0", options);
    // Detection in a window away from the drill: no candidate of its own.
    const CameraResult d = f.Process(f0, PixelPoint{400.0, 300.0}, kDistanceM);
    EXPECT_EQ(d.status, CameraStatus::kNotFound);
    f.SetRefined(refined, found);
    return f.Process(f1);
  };
  CameraFrontend probe("CAM0", CameraFrontendOptions());
  const TemplateBank& bank = probe.detector().bank();
  const double step_deg = 180.0 / bank.num_angles();
  // A candidate two angle steps off the drill's (30 deg), at `offset` px along the rows.
  auto found_at = [&](double offset) {
    Candidate c;
    c.point = {refined.c + offset, refined.r};
    c.scale_index = bank.ScaleForDistance(kDistanceM);
    c.angle_index = static_cast<int>(std::lround(Angle(0) / step_deg)) + 2;
    c.angle_deg = c.angle_index * step_deg;
    c.score = 0.7;
    return c;
  };
  const CameraResult reference = track_from({found_at(6.0)}, false);
  const CameraResult climbed = track_from({found_at(6.0)});
  const CameraResult adopted = track_from({found_at(1.0)});
  std::printf("frame 1 verified at %.0f / %.0f / %.0f deg, rho %.3f / %.3f / %.3f (every angle / "
              "climbed / adopted)\n",
              reference.angle_deg, climbed.angle_deg, adopted.angle_deg, reference.score,
              climbed.score, adopted.score);
  ASSERT_EQ(reference.status, CameraStatus::kTracked) << reference.score;
  // The drill's angle (32 deg in frame 1) within the verification's +-1 step of the template.
  EXPECT_NEAR(reference.angle_deg, Angle(1), step_deg);
  ASSERT_EQ(climbed.status, CameraStatus::kTracked) << climbed.score;
  EXPECT_EQ(climbed.angle_deg, reference.angle_deg);
  EXPECT_EQ(climbed.score, reference.score);
  EXPECT_EQ(climbed.point->c, reference.point->c);
  EXPECT_EQ(climbed.point->r, reference.point->r);
  // Adopted: frame 1 is verified with the candidate's angle +-1 step, not the drill's.
  EXPECT_GE(adopted.angle_deg, found_at(1.0).angle_deg - step_deg - 1e-9) << adopted.score;
}

// Tracking on the region of interest gives exactly what tracking on the whole frame gives (the
// ROI pyramid equals the whole frame's there, and the NCC runs on the same pixels), in RGB8, Mono8
// and BayerRG8 frames larger than the ROI, with and without predictions, and the drill far from
// the image centre (the ROI shifted against the border).
TEST(CameraFrontendTest, RegionOfInterestTracksAsTheWholeFrame) {
  const cv::Mat background = Background(1100, 800, 11);
  auto frame = [&](int k, PixelFormat format) {
    Frame f;
    f.camera = "CAM0";
    f.frame_id = k;
    f.format = PixelFormat::kRgb8;
    f.image = background.clone();
    DrawDrill(&f.image, {900.3 + 4.1 * k, 150.8 - 2.3 * k}, 40.0 + 1.5 * k, kPxPerMm, 10.0, 20.0);
    if (format == PixelFormat::kMono8) {
      cv::cvtColor(f.image, f.image, cv::COLOR_RGB2GRAY);
    } else if (format == PixelFormat::kBayerRg8) {
      // R G / G B mosaic of the RGB image.
      cv::Mat bayer(f.image.rows, f.image.cols, CV_8UC1);
      for (int r = 0; r < bayer.rows; ++r) {
        for (int c = 0; c < bayer.cols; ++c) {
          const int ch = r % 2 == 0 ? (c % 2 == 0 ? 0 : 1) : (c % 2 == 0 ? 1 : 2);
          bayer.at<uchar>(r, c) = f.image.at<cv::Vec3b>(r, c)[ch];
        }
      }
      f.image = bayer;
    }
    f.format = format;
    return f;
  };
  for (PixelFormat format : {PixelFormat::kRgb8, PixelFormat::kMono8, PixelFormat::kBayerRg8}) {
    CameraFrontendOptions whole_options;
    whole_options.track_roi = false;
    CameraFrontend roi("CAM0", CameraFrontendOptions());
    CameraFrontend whole("CAM0", whole_options);
    const PixelPoint start{900.3, 150.8};
    for (CameraFrontend* f : {&roi, &whole}) {
      f->Process(frame(0, format), start, kDistanceM);
      f->SetRefined(start);
    }
    int tracked = 0;
    for (int k = 1; k <= 8; ++k) {
      const Frame f = frame(k, format);
      // Every other frame with the prediction a pixel off the truth.
      std::optional<PixelPoint> predicted;
      if (k % 2 == 0) predicted = PixelPoint{900.3 + 4.1 * k + 1.0, 150.8 - 2.3 * k - 0.5};
      const CameraResult a = roi.Process(f, predicted);
      const CameraResult b = whole.Process(f, predicted);
      ASSERT_EQ(a.status, b.status) << PixelFormatName(format) << " " << k;
      EXPECT_GE(a.times.ms[CameraStageTimes::kPyramid], 0.0);
      EXPECT_LT(a.times.ms[CameraStageTimes::kDetection], 0.0);  // no detection in tracking
      // The ROI is a fixed square well inside the frame, the whole frame without it.
      const cv::Rect r = roi.last_track_roi();
      EXPECT_EQ(r.width, r.height);
      EXPECT_LT(r.area(), f.image.cols * f.image.rows / 4);
      EXPECT_EQ(whole.last_track_roi(), cv::Rect(0, 0, f.image.cols, f.image.rows));
      if (a.status != CameraStatus::kTracked) continue;
      ++tracked;
      EXPECT_TRUE(r.contains(cv::Point(static_cast<int>(a.point->c), static_cast<int>(a.point->r))));
      EXPECT_NEAR(a.point->c, b.point->c, 1e-4) << PixelFormatName(format) << " " << k;
      EXPECT_NEAR(a.point->r, b.point->r, 1e-4) << PixelFormatName(format) << " " << k;
      EXPECT_NEAR(a.score, b.score, 1e-6);
      EXPECT_NEAR(a.point->c, 900.3 + 4.1 * k, 1.5) << k;
      EXPECT_NEAR(a.point->r, 150.8 - 2.3 * k, 1.5) << k;
    }
    EXPECT_EQ(tracked, 8) << PixelFormatName(format);
  }
}

TEST(CameraFrontendTest, BayerRg8IsDemosaicedWithRedFirst) {
  // A solid red scene in GenICam BayerRG8: R at even rows and columns.
  cv::Mat bayer(8, 8, CV_8UC1, cv::Scalar(0));
  for (int r = 0; r < 8; r += 2) {
    for (int c = 0; c < 8; c += 2) bayer.at<uchar>(r, c) = 200;
  }
  DetectorOptions options;
  options.hsv_low = cv::Scalar(0, 100, 100);  // red
  options.hsv_high = cv::Scalar(8, 255, 255);
  CameraFrontendOptions fo;
  fo.detector = options;
  fo.detector.templates.max_distance_m = 2.0;  // a small bank: this test is about colour
  CameraFrontend frontend("CAM0", fo);
  cv::Mat rgb;
  cv::cvtColor(bayer, rgb, cv::COLOR_BayerBG2RGB);
  EXPECT_GT(rgb.at<cv::Vec3b>(4, 4)[0], 150);                // red channel
  EXPECT_LT(rgb.at<cv::Vec3b>(4, 4)[2], 50);                 // blue channel
  const cv::Mat mask = frontend.detector().ColourMask(rgb);  // 2 x 2 cells of 4 px
  ASSERT_EQ(mask.size(), cv::Size(2, 2));
  EXPECT_EQ(mask.at<uchar>(1, 1), 255);
}

TEST(CameraFrontendTest, NamesAndOptions) {
  EXPECT_STREQ(CameraModeName(CameraMode::kTracking), "tracking");
  EXPECT_EQ(CameraModeFromName("detection"), CameraMode::kDetection);
  EXPECT_THROW(CameraModeFromName("tracked"), InputError);
  EXPECT_STREQ(CameraStatusName(CameraStatus::kLost), "lost");
  CameraFrontendOptions options;
  options.track_min_score = 2.0;
  std::string error;
  EXPECT_FALSE(options.Check(&error));
  EXPECT_NE(error.find("track_min_score"), std::string::npos);
  EXPECT_THROW(CameraFrontend("CAM0", options), InputError);
}

}  // namespace
}  // namespace collinear
