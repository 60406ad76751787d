// Tracking from geometry (Lee 2014 ch. 4, issue 6 §2): a 3D point followed directly through the
// image gradients of every rig camera, with no 2D tracking and no triangulation. Two solvers:
//   kLess   the dissertation's form, Eq. 4.21-4.27: one 3x3 normal system per frame pair
//           (estimation/photometric_motion.h), chained from frame to frame;
//   kCeres  the photometric sliding window over the last K frames with lens distortion, robust
//           loss, affine brightness and a constant-velocity prior
//           (estimation/photometric_window.h).
// This class converts the OpenCV images into float pyramids (cv::pyrDown, the Lucas-Kanade
// convention: level-l pixel = level-0 pixel / 2^l) and keeps the state between frames.
#ifndef COLLINEAR_FRONTEND_GEOMETRY_TRACKER_H_
#define COLLINEAR_FRONTEND_GEOMETRY_TRACKER_H_

#include <Eigen/Core>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "estimation/camera.h"
#include "estimation/photometric_image.h"
#include "estimation/photometric_window.h"

namespace collinear {

struct GeometryTrackerOptions {
  enum class Solver { kLess, kCeres };
  Solver solver = Solver::kCeres;
  int window = 5;              // frames in the sliding window (Ceres); LESS uses pairs
  int patch_half_px = 7;       // patch half side, px
  int pyramid_levels = 3;
  bool affine_brightness = true;   // Ceres only
  std::string loss = "huber";  // none|huber|cauchy (Ceres only)
  double loss_scale = 10.0;    // grey levels
  bool marginalize_oldest = true;  // false: fix the oldest frame
  double accel_sigma_m_per_s2 = 5.0;  // constant-velocity prior
  // Extensions (compatible): 3D offsets (m) of further patch centres on the rigid target from the
  // tracked point (Ceres only; empty = one patch at the point); Ceres iterations per level.
  std::vector<Eigen::Vector3d> patch_offsets_m;
  int max_iterations = 10;
  // Ceres: residuals against a key frame too, re-keyed over this raw rms (photometric_window.h).
  bool key_frame = true;
  double rekey_rms_ratio = 3.0;  // key rms / newest pair rms
  // Normal of the target's surface at the tracked point (object frame, any length) for the
  // affine patch warp; zero: the patch faces each camera (photometric_motion.h, PatchPlane).
  Eigen::Vector3d surface_normal = Eigen::Vector3d::Zero();

  bool Check(std::string* error) const;
};
const char* GeometrySolverName(GeometryTrackerOptions::Solver solver);  // "less", "ceres"
// Throws InputError for an unknown name.
GeometryTrackerOptions::Solver GeometrySolverFromName(const std::string& name);

struct GeometryStep {
  bool ok = false;
  std::string why;                                 // why not ok
  Eigen::Vector3d X = Eigen::Vector3d::Zero();     // m
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();  // m^2
  std::vector<std::optional<PixelPoint>> pixels;   // per rig camera: projection of X (empty if not seen)
  std::vector<double> photometric_rms;             // per camera, grey levels
  double sigma0 = 0;
  int iterations = 0;
  double solve_ms = 0;
};

// The float pyramid of one grey image (CV_8UC1, CV_8UC3 BGR or CV_32FC1), `levels` levels.
// Throws InputError for another type.
std::shared_ptr<PhotometricPyramid> BuildPhotometricPyramid(const cv::Mat& grey, int levels);

class GeometryTracker {
 public:
  // Throws InputError for bad options.
  GeometryTracker(const Rig& rig, const GeometryTrackerOptions& options);
  // grey: CV_8U or CV_32F per rig camera (empty Mat: camera missing this frame). Starts the track
  // at 3D point X (m) in this frame (its projections are the initial 2D positions).
  void Start(const std::vector<cv::Mat>& grey, const Eigen::Vector3d& X, int64_t t_ns);
  GeometryStep Track(const std::vector<cv::Mat>& grey, int64_t t_ns);
  // The same from pyramids the caller made (null: camera missing this frame), e.g. of a region
  // around the target only (frontend/geometry_stage.cc): level 0 must be the whole frame's size
  // in the camera's pixel coordinates.
  // (Named apart from Start/Track: a braced list of images would be ambiguous.)
  void StartPyramids(const PhotometricFrame& frame, const Eigen::Vector3d& X, int64_t t_ns);
  GeometryStep TrackPyramids(const PhotometricFrame& frame, int64_t t_ns);
  bool started() const { return started_; }
  const GeometryTrackerOptions& options() const { return options_; }

 private:
  PhotometricFrame Pyramids(const std::vector<cv::Mat>& grey) const;
  void FillPixels(const PhotometricFrame& frame, GeometryStep* step) const;

  Rig rig_;
  GeometryTrackerOptions options_;
  std::unique_ptr<PhotometricWindow> window_;  // kCeres
  // kLess: the previous frame, position and motion per second.
  PhotometricFrame prev_;
  Eigen::Vector3d X_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d velocity_m_per_s_ = Eigen::Vector3d::Zero();
  int64_t t_prev_ns_ = 0;
  bool started_ = false;
};

}  // namespace collinear

#endif  // COLLINEAR_FRONTEND_GEOMETRY_TRACKER_H_
