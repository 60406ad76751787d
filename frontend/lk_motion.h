// Like-for-like tracking from geometry against LK-then-triangulation (issue 6 §3, Table 4.4).
//
// The dissertation's tracking from geometry in its LESS form (Eq. 4.21-4.27) is Lucas-Kanade's
// normal equations carried into 3D: per camera k the LK window gives the gradient matrix G_k
// (Eq. 2.35) and the mismatch vector b_k = sum (A - B) [Ix, Iy] (Eq. 2.36); the 3D motion delta
// of the point enters through the projection Jacobian J_k = d p_k / dX, so one 3x3 system
//     (sum_k J_k^T G_k J_k) delta = sum_k J_k^T b_k                               (Eq. 4.27)
// replaces the per-camera 2x2 systems G_k d_k = b_k. This tracker evaluates exactly LK's window
// (frontend/lucas_kanade.h: SampleLkWindow: the same pixels, interpolation, Scharr gradients of
// the previous image, pyramid, convergence test), so the only differences from LK followed by a
// triangulation are
//   (1) the weighting: at convergence sum_k J_k^T b_k = 0, which to first order in the residual
//       image motion (b_k ~ G_k (p_k* - p_k(X)), p_k* the converged LK point) is the triangulation
//       of the LK points weighted by G_k; LkPointTracker weighs every camera alike (sigma_px);
//   (2) the chaining: LkPointTracker moves each camera's 2D point on from its own last estimate,
//       whose triangulation residual (the epipolar disagreement) is carried along, while here
//       every frame starts from the projections of the last 3D position.
// The modes separate the two (collinear compare-trackers runs them side by side):
//   kJoint          the 3D LESS solve above (tracking from geometry with LK's machinery);
//   kReseededEqual  per camera 2D LK from the projection of the last 3D position, then the
//                   intersection with equal weights (LkPointTracker without (2));
//   kReseededGradient  the same 2D LK points triangulated with the weights G_k (no (1) or (2)).
#ifndef COLLINEAR_FRONTEND_LK_MOTION_H_
#define COLLINEAR_FRONTEND_LK_MOTION_H_

#include <Eigen/Core>
#include <cstdint>
#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "estimation/camera.h"
#include "frontend/lucas_kanade.h"

namespace collinear {

enum class LkMotionMode { kJoint, kReseededEqual, kReseededGradient };
const char* LkMotionModeName(LkMotionMode mode);  // "joint", "reseeded_equal", "reseeded_gradient"
// Throws InputError for an unknown name.
LkMotionMode LkMotionModeFromName(const std::string& name);

struct LkMotionOptions {
  LucasKanadeOptions lk;  // window, levels, iterations, epsilon (level px), gradient, interpolation
  LkMotionMode mode = LkMotionMode::kJoint;
  // Smallest accepted ratio of the 3D normal matrix' smallest to largest eigenvalue (kJoint).
  double min_condition = 1e-10;

  bool Check(std::string* error) const;  // false with a message naming the bad field
};

struct LkMotionStep {
  bool ok = false;
  std::string why;                                // why not ok
  Eigen::Vector3d X = Eigen::Vector3d::Zero();    // m
  std::vector<std::optional<PixelPoint>> pixels;  // per rig camera: p_k(X), or the LK point
  int cameras_used = 0;
  int iterations = 0;   // kJoint: on level 0
  double solve_ms = 0;  // wall time, ms
};

// The gradient matrix G (Eq. 2.35) of an LK window, (grey levels / level px)^2, in double.
Eigen::Matrix2d LkGradientMatrix(const LkWindow& window);
// b = sum (A - B) [Ix, Iy] (Eq. 2.36) of the window A (with its gradients) against the samples B
// of the next image (a window of the same size and stride), grey levels^2 / level px.
Eigen::Vector2d LkMismatch(const LkWindow& a, const std::vector<float>& b);

class LkMotionTracker {
 public:
  // Every rig camera needs image geometry. Throws InputError for bad options.
  LkMotionTracker(const Rig& rig, const LkMotionOptions& options);
  // grey: CV_8UC1 or CV_8UC3 per rig camera (empty Mat: missing). Starts at the 3D point X (m).
  void Start(const std::vector<cv::Mat>& grey, const Eigen::Vector3d& X, int64_t t_ns);
  LkMotionStep Track(const std::vector<cv::Mat>& grey, int64_t t_ns);
  bool started() const { return started_; }

 private:
  LkMotionStep Joint(const std::vector<int>& cams);
  LkMotionStep Reseeded(const std::vector<int>& cams);

  Rig rig_;
  LkMotionOptions options_;
  bool started_ = false;
  Eigen::Vector3d X_ = Eigen::Vector3d::Zero();
  std::vector<LkPyramid> prev_, next_;
  std::vector<bool> prev_valid_;
};

}  // namespace collinear

#endif  // COLLINEAR_FRONTEND_LK_MOTION_H_
