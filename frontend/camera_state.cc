#include "frontend/camera_state.h"

#include <algorithm>
#include <chrono>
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
  if (track_motion_px < 0) return fail("track_motion_px must be >= 0");
  if (predicted_search_radius_px < 1) return fail("predicted_search_radius_px must be >= 1");
  if (!(refined_match_radius_px >= 0.0)) return fail("refined_match_radius_px must be >= 0");
  return true;
}

namespace {
using Clock = std::chrono::steady_clock;
double MsSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

// Whether a frame has pixels of its format.
bool Usable(const Frame& frame) {
  if (frame.status != FrameStatus::kOk || frame.image.empty()) return false;
  return frame.format == PixelFormat::kRgb8 ? frame.image.type() == CV_8UC3
                                            : frame.image.type() == CV_8UC1;
}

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
                                    : std::make_shared<const Detector>(options.detector)) {
  // The tracked ROI holds LK's window on the top level and the verification of the largest
  // template within verify_radius_px (plus a pixel for the sub-pixel peak).
  int side = 0;
  for (int k = 0; k < detector_->bank().num_scales(); ++k) {
    side = std::max(side, detector_->bank().side_px(k));
  }
  track_need_px_ = std::max(LkPyramid::RoiHalfPx(options_.lk, 0),
                            side / 2 + options_.verify_radius_px + 2);
}

cv::Rect CameraFrontend::TrackRoi(const PixelPoint& centre, const cv::Size& size) const {
  const cv::Rect image(0, 0, size.width, size.height);
  if (!options_.track_roi) return image;
  // A fixed side (so that the buffers keep their size), shifted to lie inside the image, its
  // origin aligned for the pyramid: it holds centre +- (need + motion).
  const int half = track_need_px_ + options_.track_motion_px;
  const int align = LkPyramid::RoiAlignPx(options_.lk);
  const int side = 2 * half + align;
  if (!std::isfinite(centre.c) || !std::isfinite(centre.r)) return cv::Rect();
  auto start = [&](double c, int extent) {
    if (side >= extent) return 0;
    const int lo = static_cast<int>(std::floor(c)) - half;
    return std::clamp(lo, 0, extent - side) / align * align;
  };
  return cv::Rect(start(centre.c, size.width), start(centre.r, size.height), side, side) & image;
}

bool CameraFrontend::PrepareRoi(const Frame& frame, const cv::Rect& roi) {
  if (roi_buffer_.rows < roi.height || roi_buffer_.cols < roi.width) {
    roi_buffer_.create(roi.height, roi.width, CV_8UC1);
  }
  roi_grey_ = roi_buffer_(cv::Rect(0, 0, roi.width, roi.height));
  switch (frame.format) {
    case PixelFormat::kMono8:
      // Copied: last_grey_ outlives the frame, whose pixels belong to the source.
      frame.image(roi).copyTo(roi_grey_);
      return true;
    case PixelFormat::kRgb8:
      cv::cvtColor(frame.image(roi), roi_grey_, cv::COLOR_RGB2GRAY);
      return true;
    case PixelFormat::kBayerRg8:
      // The ROI's origin is even: the same Bayer phase as the whole frame (see Prepare).
      cv::cvtColor(frame.image(roi), roi_rgb_, cv::COLOR_BayerBG2RGB);
      cv::cvtColor(roi_rgb_, roi_grey_, cv::COLOR_RGB2GRAY);
      return true;
  }
  return false;
}

bool CameraFrontend::Prepare(const Frame& frame,
                             bool want_mask,
                             cv::Mat* grey,
                             cv::Mat* mask) const {
  mask->release();
  cv::Mat rgb;
  if (!FrameGrey(frame, grey, want_mask ? &rgb : nullptr)) return false;
  if (want_mask && !rgb.empty()) *mask = detector_->ColourMask(rgb);
  return true;
}

CameraResult CameraFrontend::Process(const Frame& frame,
                                     const std::optional<PixelPoint>& predicted,
                                     std::optional<double> distance_m,
                                     bool detect) {
  CameraResult result;
  result.camera = camera_;
  result.frame_id = frame.frame_id;
  result.t_ns = frame.t_ns;
  result.mode = mode_;
  last_detected_ = false;
  last_local_ = false;
  last_frame_ = Frame();
  if (!Usable(frame)) {
    result.status = CameraStatus::kNoImage;
    result.next_mode = mode_;
    return result;
  }
  if (distance_m.has_value()) last_distance_m_ = distance_m;

  if (mode_ == CameraMode::kTracking) {
    if (distance_m.has_value()) scale_index_ = detector_->bank().ScaleForDistance(*distance_m);
    Track(frame, predicted, &result);
    return result;
  }

  const Clock::time_point t_detect = Clock::now();
  // Detection (chapter 3.2.2), in a window around the prediction when there is one.
  cv::Rect search;
  if (predicted.has_value()) {
    const int rad = options_.predicted_search_radius_px;
    search = cv::Rect(static_cast<int>(std::lround(predicted->c)) - rad,
                      static_cast<int>(std::lround(predicted->r)) - rad, 2 * rad + 1, 2 * rad + 1);
    search &= cv::Rect(0, 0, frame.image.cols, frame.image.rows);
  }
  last_origin_ = cv::Point(0, 0);  // last_grey_ below is frame-sized
  if (!detect && options_.local_detection && WindowImages::Applies(*detector_, frame)) {
    // Budgeted out: no images made now; SetRefined adds the grey pixels it needs (as after a
    // local detection), a re-search makes its window's.
    if (!window_.AddGrey(frame, cv::Rect())) {
      result.status = CameraStatus::kNoImage;
      result.next_mode = mode_;
      return result;
    }
    last_grey_ = window_.grey();
    last_frame_ = frame;
    last_local_ = true;
  } else if (options_.local_detection && !search.empty() &&
             WindowImages::Applies(*detector_, frame)) {
    // The window's images only: the same candidates as the whole frame's.
    if (!window_.Make(frame, *detector_, search)) {
      result.status = CameraStatus::kNoImage;
      result.next_mode = mode_;
      return result;
    }
    result.candidates = detector_->Detect(window_.grey(), window_.mask(), last_distance_m_, search);
    last_grey_ = window_.grey();
    last_frame_ = frame;
    last_local_ = true;
  } else {
    cv::Mat grey, mask;
    if (!Prepare(frame, true, &grey, &mask)) {
      result.status = CameraStatus::kNoImage;
      result.next_mode = mode_;
      return result;
    }
    result.candidates = !detect || (predicted.has_value() && search.empty())
                            ? std::vector<Candidate>()
                            : detector_->Detect(grey, mask, last_distance_m_, search);
    last_grey_ = grey.data == frame.image.data ? grey.clone() : grey;
    last_mask_ = mask;
    last_detected_ = true;
  }
  last_candidates_ = result.candidates;
  prev_pyramid_valid_ = false;
  result.status = result.candidates.empty() ? CameraStatus::kNotFound : CameraStatus::kDetected;
  result.score = result.candidates.empty() ? 0.0 : result.candidates[0].score;
  result.next_mode = mode_;  // stays in detection until the refinement picks a candidate
  if (detect) result.times.ms[CameraStageTimes::kDetection] = MsSince(t_detect);
  return result;
}

void CameraFrontend::Track(const Frame& frame,
                           const std::optional<PixelPoint>& predicted,
                           CameraResult* result) {
  // Table 2.3 from the last good frame, then verification by image matching (chapter 3.2.3), on
  // the region of interest around where LK starts.
  CameraStageTimes& times = result->times;
  Clock::time_point t = Clock::now();
  const cv::Size size = frame.image.size();
  const PixelPoint start = predicted.has_value() ? *predicted : point_;
  const cv::Rect roi = TrackRoi(start, size);
  last_track_roi_ = roi;
  auto lost = [&] {
    result->status = CameraStatus::kLost;
    mode_ = CameraMode::kDetection;
    result->next_mode = mode_;
  };
  if (roi.empty() || !PrepareRoi(frame, roi)) {
    lost();
    return;
  }
  times.ms[CameraStageTimes::kGrey] = MsSince(t);
  t = Clock::now();
  // The previous pyramid must hold the window around point_ (it does when point_ lies within
  // track_motion_px of where the last frame's LK started). After detection it is built from the
  // whole last frame.
  const cv::Rect image(0, 0, size.width, size.height);
  const int need = track_need_px_;
  const cv::Rect around_point =
      cv::Rect(static_cast<int>(std::floor(point_.c)) - need,
               static_cast<int>(std::floor(point_.r)) - need, 2 * need + 2, 2 * need + 2) &
      image;
  const bool covered = prev_pyramid_valid_ && prev_pyramid_.full_size() == size &&
                       (around_point & prev_pyramid_.roi()) == around_point;
  if (!covered) {
    if (last_origin_ != cv::Point(0, 0) || last_grey_.size() != size) {
      lost();  // tracked far outside the last region (or the image size changed)
      prev_pyramid_valid_ = false;
      return;
    }
    const cv::Rect prev_roi = TrackRoi(point_, size);
    prev_pyramid_.BuildRoi(last_grey_(prev_roi), prev_roi.tl(), size, options_.lk);
  }
  next_pyramid_.BuildRoi(roi_grey_, roi.tl(), size, options_.lk);
  times.ms[CameraStageTimes::kPyramid] = MsSince(t);
  t = Clock::now();
  lk_from_.assign(1, point_);
  if (predicted.has_value()) lk_guess_.assign(1, *predicted);
  TrackLucasKanade(prev_pyramid_, next_pyramid_, lk_from_, options_.lk, &lk_tracks_,
                   predicted.has_value() ? &lk_guess_ : nullptr);
  times.ms[CameraStageTimes::kLk] = MsSince(t);
  std::swap(prev_pyramid_, next_pyramid_);
  prev_pyramid_valid_ = true;
  // Kept for SetRefined after a loss (roi_buffer_'s pixels, overwritten by the next frame only).
  last_grey_ = roi_grey_;
  last_origin_ = roi.tl();
  last_candidates_.clear();  // they belong to an earlier frame
  const LkTrack& track = lk_tracks_[0];
  if (track.tracked) {
    t = Clock::now();
    const PixelPoint at{track.point.c - roi.x, track.point.r - roi.y};
    Candidate v = detector_->Verify(roi_grey_, at, scale_index_, angle_index_,
                                    options_.verify_radius_px, options_.verify_angle_neighbours);
    v.point.c += roi.x;
    v.point.r += roi.y;
    times.ms[CameraStageTimes::kVerify] = MsSince(t);
    result->score = v.score;
    if (v.score >= options_.track_min_score) {
      // Along the chuck axis the verified NCC peak anchors the point (no drift from frame to
      // frame); across it, where the stripes are uniform and a template of a neighbouring
      // scale slides on a plateau, LK's motion is kept.
      const double th = v.angle_deg * CV_PI / 180.0;
      const double ux = std::cos(th), uy = std::sin(th);
      const double along = (v.point.c - track.point.c) * ux + (v.point.r - track.point.r) * uy;
      point_ = {track.point.c + along * ux, track.point.r + along * uy};
      angle_index_ = v.angle_index;  // the drill turns: follow the best angle
      result->status = CameraStatus::kTracked;
      result->point = point_;
      result->angle_deg = v.angle_deg;
      result->px_per_mm = v.px_per_mm;
      result->next_mode = mode_;
      return;
    }
  }
  lost();
}

void CameraFrontend::SetRefined(const PixelPoint& point, const std::vector<Candidate>& found) {
  if (last_grey_.empty()) throw std::logic_error("SetRefined before any good frame");
  if (last_local_ && mode_ == CameraMode::kDetection) {
    // Detected in a window's images: the grey pixels the verification below and the next
    // frame's tracking (its previous pyramid, TrackRoi around point) read, with a margin.
    const cv::Rect roi = TrackRoi(point, last_frame_.image.size());
    window_.AddGrey(last_frame_, cv::Rect(roi.x - 8, roi.y - 8, roi.width + 16, roi.height + 16));
    last_grey_ = window_.grey();
    last_local_ = false;
  }
  if (mode_ == CameraMode::kDetection) {
    // The template of the chosen candidate (detection's or the re-search's), or the best one at
    // the refined point.
    const Candidate* nearest = nullptr;
    double best = std::numeric_limits<double>::infinity();
    for (const std::vector<Candidate>* list :
         std::initializer_list<const std::vector<Candidate>*>{&last_candidates_, &found}) {
      for (const Candidate& c : *list) {
        const double d = std::hypot(c.point.c - point.c, c.point.r - point.r);
        if (d < best) {
          best = d;
          nearest = &c;
        }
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
      // last_grey_ may be the tracked region of interest (a loss in tracking).
      const PixelPoint at{point.c - last_origin_.x, point.r - last_origin_.y};
      const int num_angles = bank.num_angles();
      double top = -2.0;
      for (int s : scales) {
        std::vector<double> score(num_angles, -3.0);  // -3: not verified yet
        auto verify = [&](int a) {
          a = ((a % num_angles) + num_angles) % num_angles;
          if (score[a] < -2.5) score[a] = detector_->Verify(last_grey_, at, s, a, 0, 0).score;
          return score[a];
        };
        // Verifying all the rotations costs ~2 ms. The pattern's angle at the point is within
        // a few steps of that of the frame's nearest candidate (a few pixels away in the same
        // image), or of the angle tracked up to a loss: climb from it to the nearest local peak
        // of rho over the angles (they wrap at 180 deg). From a candidate that peak is taken; from
        // the last tracked angle (an earlier frame) only when it passes the tracking threshold;
        // else all the angles are verified.
        int peak = -1;
        if (options_.refined_angle_climb && scales.size() == 1 &&
            (nearest != nullptr || angle_known_)) {
          peak = nearest != nullptr ? nearest->angle_index : angle_index_;
          for (int steps = 0; steps < num_angles; ++steps) {
            const double here = verify(peak);
            const double down = verify(peak - 1), up = verify(peak + 1);
            if (here >= down && here >= up) break;
            peak = (peak + (down > up ? num_angles - 1 : 1)) % num_angles;
          }
          if (nearest == nullptr && !(verify(peak) >= options_.track_min_score)) peak = -1;
        }
        if (peak >= 0) {
          if (score[peak] > top) {
            top = score[peak];
            scale_index_ = s;
            angle_index_ = peak;
          }
          continue;
        }
        for (int a = 0; a < num_angles; ++a) {
          if (verify(a) > top) {
            top = score[a];
            scale_index_ = s;
            angle_index_ = a;
          }
        }
      }
    }
  }
  point_ = point;
  angle_known_ = true;
  mode_ = CameraMode::kTracking;
}

void CameraFrontend::SetLost() { mode_ = CameraMode::kDetection; }

}  // namespace collinear
