#include "frontend/camera_state.h"

#include <cmath>
#include <limits>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "estimation/errors.h"

namespace collinear {

const char* CameraModeName(CameraMode mode) {
  return mode == CameraMode::kTracking ? "tracking" : "detection";
}

CameraMode CameraModeFromName(const std::string& name) {
  if (name == "detection") return CameraMode::kDetection;
  if (name == "tracking") return CameraMode::kTracking;
  throw InputError("", 0, "mode", "unknown camera mode '" + name + "' (detection, tracking)");
}

const char* CameraStatusName(CameraStatus status) {
  switch (status) {
    case CameraStatus::kDetected:
      return "detected";
    case CameraStatus::kNotFound:
      return "not_found";
    case CameraStatus::kTracked:
      return "tracked";
    case CameraStatus::kLost:
      return "lost";
    case CameraStatus::kNoImage:
      return "no_image";
  }
  return "?";
}

bool CameraFrontendOptions::Check(std::string* error) const {
  if (!lk.Check(error) || !detector.Check(error)) return false;
  auto fail = [error](const std::string& what) {
    if (error != nullptr) *error = what;
    return false;
  };
  if (!(track_min_score >= -1.0 && track_min_score <= 1.0)) {
    return fail("track_min_score must be in [-1, 1]");
  }
  if (verify_radius_px < 0) return fail("verify_radius_px must be >= 0");
  if (verify_angle_neighbours < 0) return fail("verify_angle_neighbours must be >= 0");
  if (predicted_search_radius_px < 1) return fail("predicted_search_radius_px must be >= 1");
  if (!(refined_match_radius_px >= 0.0)) return fail("refined_match_radius_px must be >= 0");
  return true;
}

namespace {
const CameraFrontendOptions& Checked(const CameraFrontendOptions& options) {
  std::string error;
  if (!options.Check(&error)) {
    throw InputError("", 0, error.substr(0, error.find(' ')), "camera frontend: " + error);
  }
  return options;
}
}  // namespace

CameraFrontend::CameraFrontend(std::string camera,
                               const CameraFrontendOptions& options,
                               std::shared_ptr<const Detector> detector)
    : camera_(std::move(camera)),
      options_(Checked(options)),
      detector_(detector != nullptr ? std::move(detector)
                                    : std::make_shared<const Detector>(options.detector)) {}

bool CameraFrontend::Prepare(const Frame& frame,
                             bool want_mask,
                             cv::Mat* grey,
                             cv::Mat* mask) const {
  if (frame.status != FrameStatus::kOk || frame.image.empty()) return false;
  mask->release();
  switch (frame.format) {
    case PixelFormat::kMono8:
      if (frame.image.type() != CV_8UC1) return false;
      *grey = frame.image;
      return true;
    case PixelFormat::kRgb8:
      if (frame.image.type() != CV_8UC3) return false;
      cv::cvtColor(frame.image, *grey, cv::COLOR_RGB2GRAY);
      if (want_mask) *mask = detector_->ColourMask(frame.image);
      return true;
    case PixelFormat::kBayerRg8: {
      if (frame.image.type() != CV_8UC1) return false;
      // GenICam BayerRG8 (R G / G B) is what OpenCV calls BayerBG (CameraFrontendTest.BayerRg8).
      cv::Mat rgb;
      cv::cvtColor(frame.image, rgb, cv::COLOR_BayerBG2RGB);
      cv::cvtColor(rgb, *grey, cv::COLOR_RGB2GRAY);
      if (want_mask) *mask = detector_->ColourMask(rgb);
      return true;
    }
  }
  return false;
}

CameraResult CameraFrontend::Process(const Frame& frame,
                                     const std::optional<PixelPoint>& predicted,
                                     std::optional<double> distance_m) {
  CameraResult result;
  result.camera = camera_;
  result.frame_id = frame.frame_id;
  result.t_ns = frame.t_ns;
  result.mode = mode_;
  cv::Mat grey, mask;
  if (!Prepare(frame, mode_ == CameraMode::kDetection, &grey, &mask)) {
    result.status = CameraStatus::kNoImage;
    result.next_mode = mode_;
    return result;
  }
  if (distance_m.has_value()) last_distance_m_ = distance_m;

  if (mode_ == CameraMode::kTracking) {
    // Table 2.3 from the last good frame, then verification by image matching (chapter 3.2.3).
    if (!prev_pyramid_valid_) prev_pyramid_.Build(last_grey_, options_.lk);
    next_pyramid_.Build(grey, options_.lk);
    std::vector<LkTrack> tracks;
    const std::vector<PixelPoint> from = {point_};
    std::vector<PixelPoint> guess;
    if (predicted.has_value()) guess.push_back(*predicted);
    TrackLucasKanade(prev_pyramid_, next_pyramid_, from, options_.lk, &tracks,
                     predicted.has_value() ? &guess : nullptr);
    std::swap(prev_pyramid_, next_pyramid_);
    prev_pyramid_valid_ = true;
    // Kept for SetRefined after a loss; a Mono8 frame's pixels belong to the source.
    last_grey_ = grey.data == frame.image.data ? grey.clone() : grey;
    if (distance_m.has_value()) scale_index_ = detector_->bank().ScaleForDistance(*distance_m);
    const LkTrack& track = tracks[0];
    if (track.tracked) {
      const Candidate v =
          detector_->Verify(grey, track.point, scale_index_, angle_index_,
                            options_.verify_radius_px, options_.verify_angle_neighbours);
      result.score = v.score;
      if (v.score >= options_.track_min_score) {
        // Along the chuck axis the verified NCC peak anchors the point (no drift from frame to
        // frame); across it, where the stripes are uniform and a template of a neighbouring
        // scale slides on a plateau, LK's motion is kept.
        const double th = v.angle_deg * CV_PI / 180.0;
        const double ux = std::cos(th), uy = std::sin(th);
        const double along = (v.point.c - track.point.c) * ux + (v.point.r - track.point.r) * uy;
        point_ = {track.point.c + along * ux, track.point.r + along * uy};
        angle_index_ = v.angle_index;  // the drill turns: follow the best angle
        result.status = CameraStatus::kTracked;
        result.point = point_;
        result.angle_deg = v.angle_deg;
        result.px_per_mm = v.px_per_mm;
        result.next_mode = mode_;
        return result;
      }
    }
    result.status = CameraStatus::kLost;
    mode_ = CameraMode::kDetection;
    result.next_mode = mode_;
    return result;
  }

  // Detection (chapter 3.2.2), in a window around the prediction when there is one.
  cv::Rect search;
  if (predicted.has_value()) {
    const int rad = options_.predicted_search_radius_px;
    search = cv::Rect(static_cast<int>(std::lround(predicted->c)) - rad,
                      static_cast<int>(std::lround(predicted->r)) - rad, 2 * rad + 1, 2 * rad + 1);
    search &= cv::Rect(0, 0, grey.cols, grey.rows);
  }
  result.candidates = predicted.has_value() && search.empty()
                          ? std::vector<Candidate>()
                          : detector_->Detect(grey, mask, last_distance_m_, search);
  last_candidates_ = result.candidates;
  last_grey_ = grey.data == frame.image.data ? grey.clone() : grey;
  prev_pyramid_valid_ = false;
  result.status = result.candidates.empty() ? CameraStatus::kNotFound : CameraStatus::kDetected;
  result.score = result.candidates.empty() ? 0.0 : result.candidates[0].score;
  result.next_mode = mode_;  // stays in detection until the refinement picks a candidate
  return result;
}

void CameraFrontend::SetRefined(const PixelPoint& point) {
  if (last_grey_.empty()) throw std::logic_error("SetRefined before any good frame");
  if (mode_ == CameraMode::kDetection) {
    // The template of the chosen candidate, or the best one at the refined point.
    const Candidate* nearest = nullptr;
    double best = std::numeric_limits<double>::infinity();
    for (const Candidate& c : last_candidates_) {
      const double d = std::hypot(c.point.c - point.c, c.point.r - point.r);
      if (d < best) {
        best = d;
        nearest = &c;
      }
    }
    if (nearest != nullptr && best <= options_.refined_match_radius_px) {
      scale_index_ = nearest->scale_index;
      angle_index_ = nearest->angle_index;
    } else {
      const TemplateBank& bank = detector_->bank();
      std::vector<int> scales;
      if (last_distance_m_.has_value()) {
        scales.push_back(bank.ScaleForDistance(*last_distance_m_));
      } else {
        for (int s = 0; s < bank.num_scales(); ++s) scales.push_back(s);
      }
      double top = -2.0;
      for (int s : scales) {
        for (int a = 0; a < bank.num_angles(); ++a) {
          const Candidate v = detector_->Verify(last_grey_, point, s, a, 0, 0);
          if (v.score > top) {
            top = v.score;
            scale_index_ = s;
            angle_index_ = a;
          }
        }
      }
    }
  }
  point_ = point;
  mode_ = CameraMode::kTracking;
}

void CameraFrontend::SetLost() { mode_ = CameraMode::kDetection; }

}  // namespace collinear
