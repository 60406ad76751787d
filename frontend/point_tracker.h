// The LK-then-triangulation reference tracker for a point target (issue 6 §2, the dissertation's
// comparison path of Table 4.4): per camera pyramidal Lucas-Kanade (frontend/lucas_kanade.h,
// Table 2.3) moves the target's 2D position from frame to frame, then LESS space intersection
// (estimation/intersection.h, Eq. 2.19-2.21) gives the 3D point. It has the Start/Track shape of
// the geometry tracker (frontend/geometry_tracker.h), so the two can run side by side on the same
// frames (collinear compare-trackers).
//
// Choices (documented because they decide the comparison):
// - A camera whose LK track is lost (status 0, or its point leaves the image) is re-seeded from
//   the projection of the latest 3D fix in the next frame, as the real-time pipeline's refinement
//   does (chapter 3.2.4); it does not contribute to the frame it was lost in.
// - Outliers: after the intersection, while more than two cameras are used and the largest image
//   residual exceeds max_residual_px, that camera is dropped for the frame (and re-seeded from the
//   3D fix); with two cameras the intersection has no redundancy and nothing can be rejected.
// - A frame without two tracked cameras has no fix (ok = false); tracking continues from the
//   cameras' last good points.
#ifndef COLLINEAR_FRONTEND_POINT_TRACKER_H_
#define COLLINEAR_FRONTEND_POINT_TRACKER_H_

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "estimation/camera.h"
#include "estimation/intersection.h"
#include "estimation/types.h"
#include "frontend/frame.h"
#include "frontend/lucas_kanade.h"

namespace collinear {

struct PointTrackerOptions {
  LucasKanadeOptions lk;
  IntersectionOptions intersection;
  // A priori sigma of a tracked image point, px (the intersection's weights).
  double sigma_px = 0.3;
  // A camera whose image residual after the intersection is larger than this is dropped for the
  // frame when more than two cameras remain, px.
  double max_residual_px = 3.0;
  // LK error (mean absolute grey-level difference of the windows) above which a track is lost,
  // grey levels.
  double max_lk_error = 40.0;

  bool Check(std::string* error) const;
};

// One frame's outcome; the fields mirror GeometryStep.
struct PointStep {
  bool ok = false;
  std::string why;  // "" when ok, else the reason there is no fix
  Eigen::Vector3d X = Eigen::Vector3d::Zero();             // m
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();   // m^2 (a priori sigma0 = 1)
  std::vector<std::optional<PixelPoint>> pixels;           // per rig camera: the tracked point
  double sigma0 = 0.0;   // estimated sqrt of the reference variance (0 without redundancy)
  int cameras_used = 0;
  double solve_ms = 0.0;  // LK plus intersection, wall time, ms
};

class LkPointTracker {
 public:
  // Every rig camera needs image geometry. Throws InputError for bad options.
  LkPointTracker(const Rig& rig, const PointTrackerOptions& options);

  // grey: one image per rig camera (CV_8UC1 or CV_8UC3), an empty Mat for a missing camera. The
  // 2D start in each camera is the projection of X (through the lens model).
  void Start(const std::vector<cv::Mat>& grey, const Eigen::Vector3d& X, int64_t t_ns);
  // The same with measured 2D starts (e.g. a template detection), nullopt where not seen.
  void Start(const std::vector<cv::Mat>& grey,
             const std::vector<std::optional<PixelPoint>>& pixels,
             const Eigen::Vector3d& X,
             int64_t t_ns);
  PointStep Track(const std::vector<cv::Mat>& grey, int64_t t_ns);
  bool started() const { return started_; }

 private:
  Rig rig_;
  PointTrackerOptions options_;
  bool started_ = false;
  Eigen::Vector3d X_ = Eigen::Vector3d::Zero();
  int64_t t_ns_ = 0;
  std::vector<LkPyramid> prev_, next_;
  std::vector<bool> prev_valid_;
  std::vector<std::optional<PixelPoint>> points_;  // per camera, in its last good image
};

// Detection of the stereo book's quadrant marker (Figure 4.7; scene.h: a disc with white and
// black quadrants) in one grey image, for the trackers' 2D start: NCC (frontend/ncc.h, Eq. 2.40)
// of square X-corner templates (the pattern inside the disc, no surround) at several in-image
// rotations and sizes over the whole image; the best peak, sub-pixel. The pattern is
// point-symmetric about its centre, so the peak is its centre whatever the perspective.
struct MarkerDetectionOptions {
  std::vector<int> half_sizes_px = {6, 9, 13, 18};  // template half sides, px
  int angle_step_deg = 10;                          // rotations 0 .. 180 - step
  double min_score = 0.7;                           // no detection below this rho

  bool Check(std::string* error) const;
};
struct MarkerDetection {
  PixelPoint centre;
  double score = 0.0;  // rho
  int half_size_px = 0;
  int angle_deg = 0;
};
// nullopt when no template scores min_score anywhere. Throws InputError for bad options or a
// non-CV_8UC1 image.
std::optional<MarkerDetection> DetectQuadrantMarker(const cv::Mat& grey,
                                                    const MarkerDetectionOptions& options = {});

// The grey images of a frame set for the point trackers, in rig order: Mono8 as is, RGB8 and
// BayerRG8 (GenICam R G / G B, OpenCV's BayerBG) converted; an empty Mat for a frame that did not
// arrive or has the wrong type for its format.
std::vector<cv::Mat> GreyImages(const FrameSet& set);

}  // namespace collinear

#endif  // COLLINEAR_FRONTEND_POINT_TRACKER_H_
