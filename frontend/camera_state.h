// The per-camera Detection <-> Tracking state machine of Figure 3.9, driven frame by frame by
// the real-time pipeline (one CameraFrontend per camera, on that camera's worker).
//
//   Detection: colour segmentation + BWB templates + NCC -> the top five candidates. A predicted
//     position (the refinement's projection of the 3D result into this camera, chapter 3.2.4)
//     restricts the search to a small window around it. The camera stays in detection until the
//     refinement picks its match (SetRefined): from the next frame on it tracks that point.
//   Tracking: pyramidal Lucas-Kanade from the previous frame, then NCC verification with the
//     template of the tracked scale and angle in a small window around the LK point (chapter
//     3.2.3). The tracked point is LK's, moved along the chuck axis onto the NCC peak: inside
//     the pattern LK sees parallel stripe edges only (the aperture problem), while across the
//     axis the template of the nearest scale set slides on a plateau of equal scores. A lost LK
//     track or a verification score below track_min_score sends the camera back to detection in the
//     following frame, as does SetLost() (the refinement rejected the observation).
//   Tracking works on a region of interest only: a fixed-size square around the starting
//   position (the prediction, else the last point) big enough for LK's window on the top pyramid
//   level, the largest template and track_motion_px of motion; only that square is converted to
//   grey (no colour work) and put into the pyramid (LkPyramid::BuildRoi: the same values as the
//   whole frame's pyramid there), and the verification NCC runs inside it. The buffers keep their
//   size from frame to frame: no allocation per frame.
//   A frame that did not arrive (Frame::status != kOk) changes nothing: tracking resumes from the
//   last good frame with the next good one.
#ifndef COLLINEAR_FRONTEND_CAMERA_STATE_H_
#define COLLINEAR_FRONTEND_CAMERA_STATE_H_

#include <memory>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "estimation/types.h"
#include "frontend/detector.h"
#include "frontend/frame.h"
#include "frontend/lucas_kanade.h"
#include "frontend/track_report.h"
#include "frontend/window_images.h"

namespace collinear {

enum class CameraMode { kDetection, kTracking };
const char* CameraModeName(CameraMode mode);  // "detection", "tracking"
// Throws InputError for an unknown name.
CameraMode CameraModeFromName(const std::string& name);

// What happened to a camera's frame.
enum class CameraStatus {
  kDetected,  // detection found candidates
  kNotFound,  // detection found no candidate
  kTracked,   // tracking followed the point and the verification score was good
  kLost,      // tracking failed (LK lost the point or the score was low): detection next frame
  kNoImage,   // the frame did not arrive or is unusable
};
const char* CameraStatusName(CameraStatus status);

struct CameraFrontendOptions {
  LucasKanadeOptions lk;
  DetectorOptions detector;
  // Tracking fails below this verification rho (Eq. 2.40).
  double track_min_score = 0.6;
  // Verification search: positions within this radius of the LK point, pixels, and angles within
  // this many template steps of the tracked one. The tracked point takes its component along the
  // chuck axis from the verified NCC peak and the rest from LK (see Process).
  int verify_radius_px = 3;
  int verify_angle_neighbours = 1;
  // Tracking: the largest image motion from the starting position (the prediction, else the last
  // point) to the target in the next frame that is tracked exactly, pixels; it sizes the tracked
  // region of interest. Farther, LK leaves the region and the camera returns to detection.
  int track_motion_px = 48;
  // Tracking on that region of interest; false: grey and pyramids of the whole frame every frame
  // (the reference the ROI is tested and benchmarked against).
  bool track_roi = true;
  // Half side of the detection window around a predicted position, pixels.
  int predicted_search_radius_px = 40;
  // Detection around a predicted position in a colour frame makes the window's images only
  // (frontend/window_images.h: the same candidates as the whole frame's), and SetRefined the
  // grey pixels tracking needs; false: grey and colour mask of the whole frame (the reference).
  bool local_detection = true;
  // SetRefined adopts the scale and angle of a candidate within this distance, pixels; farther
  // from every candidate, they are searched at the refined point.
  double refined_match_radius_px = 3.0;
  // ... and off every candidate, climb the angles from the nearest candidate's (or the last
  // tracked one's) to the nearest peak of rho (a few verifications); false: verify every angle
  // there (the reference, ~2 ms on the room's frames).
  bool refined_angle_climb = true;

  bool Check(std::string* error) const;
};

struct CameraResult {
  std::string camera;
  int64_t frame_id = -1;
  int64_t t_ns = 0;
  CameraMode mode = CameraMode::kDetection;  // the mode this frame was processed in
  CameraStatus status = CameraStatus::kNoImage;
  std::vector<Candidate> candidates;  // detection: best first, at most five
  std::optional<PixelPoint> point;    // tracking: the tracked point when kTracked
  double score = 0.0;  // tracking: verification rho; detection: the best candidate's rho
  CameraMode next_mode = CameraMode::kDetection;  // the mode the next frame will be processed in
  // tracking: the verified template's chuck-axis angle, deg in [0, 180), and scale, px per mm.
  double angle_deg = 0.0;
  double px_per_mm = 0.0;
  // Time spent in this frame's stages, ms (< 0: not run).
  CameraStageTimes times;
};

class CameraFrontend {
 public:
  // The detector (with its template bank) can be shared by the cameras: it is immutable.
  CameraFrontend(std::string camera,
                 const CameraFrontendOptions& options,
                 std::shared_ptr<const Detector> detector = nullptr);

  // One frame. predicted: the refinement's projection of the current 3D estimate into this camera
  // (detection searches around it; tracking starts LK from it). distance_m: the pattern's
  // distance from this camera when known, which selects the template scale.
  // detect false (a budgeted set, TrackerOptions::failing_detection_every): in detection mode
  // the frame is kept as after a detection that found nothing (SetRefined and a re-search in it
  // work as usual) but not searched; in tracking mode it changes nothing.
  CameraResult Process(const Frame& frame,
                       const std::optional<PixelPoint>& predicted = std::nullopt,
                       std::optional<double> distance_m = std::nullopt, bool detect = true);

  // The refinement's feedback for the last processed frame: the target is at `point` in it (a
  // chosen candidate, a match found around a projection, or a corrected tracked point). The next
  // frame is tracked from there. found: candidates found in that frame after Process (the
  // re-search's), whose templates are adopted like detection's candidates'.
  void SetRefined(const PixelPoint& point, const std::vector<Candidate>& found = {});
  // The refinement rejected this camera's observation of the last frame: detect next frame.
  void SetLost();

  CameraMode mode() const { return mode_; }
  const std::string& camera() const { return camera_; }
  const Detector& detector() const { return *detector_; }
  // The region of interest of the last tracked frame, pixels (for tests and diagnostics).
  const cv::Rect& last_track_roi() const { return last_track_roi_; }
  // When the last Process ran detection on a usable frame: that frame's whole grey image and
  // body mask (empty for grey frames) as detection used them, for a re-search in the same frame
  // at no cost; false otherwise (a tracked frame has the region of interest's grey only).
  bool DetectionImages(cv::Mat* grey, cv::Mat* mask) const {
    if (!last_detected_) return false;
    *grey = last_grey_;
    *mask = last_mask_;
    return true;
  }

 private:
  // Grey image of a frame, and with want_mask the body mask for colour frames (detection only:
  // tracking needs no colour); false when the frame is unusable.
  bool Prepare(const Frame& frame, bool want_mask, cv::Mat* grey, cv::Mat* mask) const;
  // Tracking mode's frame (Process), on the region of interest.
  void Track(const Frame& frame, const std::optional<PixelPoint>& predicted, CameraResult* result);
  // The grey pixels of roi into roi_grey_ (roi_buffer_'s pixels); false when unusable.
  bool PrepareRoi(const Frame& frame, const cv::Rect& roi);
  // The tracked region of interest around a point, level-0 pixels, in an image of `size`.
  cv::Rect TrackRoi(const PixelPoint& centre, const cv::Size& size) const;

  std::string camera_;
  CameraFrontendOptions options_;
  std::shared_ptr<const Detector> detector_;
  CameraMode mode_ = CameraMode::kDetection;
  // The last good frame: its grey image, its pyramid when built, and its detection candidates.
  cv::Mat last_grey_;
  LkPyramid prev_pyramid_, next_pyramid_;
  bool prev_pyramid_valid_ = false;
  // last_grey_'s first column and row in the frame: (0, 0) after detection (the whole frame),
  // the region of interest's origin after tracking.
  cv::Point last_origin_{0, 0};
  // The last Process detected on a usable frame: last_grey_ is its whole grey image and
  // last_mask_ its body mask (DetectionImages).
  bool last_detected_ = false;
  cv::Mat last_mask_;
  // The last Process detected in a window's images only (local_detection): last_grey_ is
  // window_'s grey, valid in the window; SetRefined adds the tracked region's pixels from
  // last_frame_ (which shares the frame's pixels until the next Process).
  bool last_local_ = false;
  Frame last_frame_;
  WindowImages window_;
  // Tracking's buffers, kept between frames.
  cv::Mat roi_buffer_, roi_grey_, roi_rgb_;
  std::vector<PixelPoint> lk_from_, lk_guess_;
  std::vector<LkTrack> lk_tracks_;
  cv::Rect last_track_roi_;
  int track_need_px_ = 0;  // half side the tracked ROI needs around the point, without motion
  std::vector<Candidate> last_candidates_;
  std::optional<double> last_distance_m_;
  // The tracked target: position in the last good frame and its template.
  PixelPoint point_;
  int scale_index_ = 0;
  int angle_index_ = 0;
  bool angle_known_ = false;  // angle_index_ was set from an image (tracking or SetRefined)
};

}  // namespace collinear

#endif  // COLLINEAR_FRONTEND_CAMERA_STATE_H_
