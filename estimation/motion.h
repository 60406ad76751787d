// The collinearity equations of motion (Lee 2014, Eq. 4.1-4.13): how the image of a point moves
// when the point moves by (Xdot, Ydot, Zdot) in front of a static camera, their linearisation in
// the 3D motion (the h-coefficients), and the space intersection of motion: the 3D motion from the
// image motions in 2..n cameras by Gauss-Markov least squares, chained frame after frame from a
// known start.
//
// Image motions here are *ideal* photo motions in mm: differences of lens-corrected photo
// coordinates (IdealPhotoMotion makes them from pixels), so that lens distortion is handled
// exactly, which the dissertation leaves as future work. Motions per frame (dt = 1), metres.
#ifndef COLLINEAR_ESTIMATION_MOTION_H_
#define COLLINEAR_ESTIMATION_MOTION_H_

#include <Eigen/Core>
#include <cstdint>
#include <string>
#include <vector>

#include "estimation/camera.h"
#include "estimation/camera_model.h"

namespace collinear {

namespace internal {
// (r, s, q) of the point and (rdot, sdot, qdot) of its motion (Eq. 4.1-4.3); false unless both
// the point and the moved point are in front of the camera (q < 0, q + qdot < 0).
template <typename T>
inline bool MotionInPhotoFrame(const T* eop,
                               const Eigen::Matrix<T, 3, 3>& m,
                               const T* point,
                               const T* motion,
                               Eigen::Matrix<T, 3, 1>* rsq,
                               Eigen::Matrix<T, 3, 1>* dot) {
  *rsq = PointInPhotoFrame(m, eop, point);
  *dot = m * Eigen::Matrix<T, 3, 1>(motion[0], motion[1], motion[2]);
  return ScalarPart((*rsq)[2]) < 0.0 && ScalarPart((*rsq)[2] + (*dot)[2]) < 0.0;
}
}  // namespace internal

// Eq. 4.9: the ideal photo motion (xdot, ydot), mm, of the point `point` (m) moving by `motion`
// (m), for the camera (iop, eop, m = M(omega, phi, kappa)). Exact for a finite displacement:
// it equals the difference of the collinearity projections of point + motion and point.
// False when either position is not in front of the camera.
template <typename T>
inline bool PhotoMotion(const T* iop,
                        const T* eop,
                        const Eigen::Matrix<T, 3, 3>& m,
                        const T* point,
                        const T* motion,
                        T* xy_dot) {
  Eigen::Matrix<T, 3, 1> rsq, dot;
  if (!internal::MotionInPhotoFrame(eop, m, point, motion, &rsq, &dot)) return false;
  const T f = iop[kIopF];
  const T denominator = rsq[2] * (rsq[2] + dot[2]);
  xy_dot[0] = -f * (dot[0] * rsq[2] - rsq[0] * dot[2]) / denominator;
  xy_dot[1] = -f * (dot[1] * rsq[2] - rsq[1] * dot[2]) / denominator;
  return true;
}

// Eq. 4.12: the h-coefficients, d(xdot, ydot)/d(Xdot, Ydot, Zdot) at the motion `motion`,
// row-major 2x3, mm/m: h1j = f [m3j (r + rdot) - m1j (q + qdot)] / (q + qdot)^2 and likewise
// h2j with s and m2j. False when a position is not in front of the camera.
template <typename T>
inline bool MotionJacobian(const T* iop,
                           const T* eop,
                           const Eigen::Matrix<T, 3, 3>& m,
                           const T* point,
                           const T* motion,
                           T* h) {
  Eigen::Matrix<T, 3, 1> rsq, dot;
  if (!internal::MotionInPhotoFrame(eop, m, point, motion, &rsq, &dot)) return false;
  const Eigen::Matrix<T, 3, 1> next = rsq + dot;
  const T fq2 = iop[kIopF] / (next[2] * next[2]);
  for (int j = 0; j < 3; ++j) {
    h[j] = fq2 * (m(2, j) * next[0] - m(0, j) * next[2]);
    h[3 + j] = fq2 * (m(2, j) * next[1] - m(1, j) * next[2]);
  }
  return true;
}

// The ideal photo motion, mm, of an image point observed at pixel `prev` and then at `next`:
// CorrectPhoto(PixelToPhoto(next)) - CorrectPhoto(PixelToPhoto(prev)).
PhotoPoint IdealPhotoMotion(const Camera& camera, const PixelPoint& prev, const PixelPoint& next);

struct MotionObservation {
  int camera = -1;        // index into Rig::cameras
  PhotoPoint xy_dot_mm;   // ideal photo motion (Eq. 4.9), mm
  double sigma_mm = 1.0;  // standard deviation of each component, mm (> 0)
};

struct MotionIntersectionOptions {
  int max_iterations = 20;     // Gauss-Newton iterations (>= 1)
  double tolerance_m = 1e-14;  // converged when the update is below this, m (>= 0)
  double sigma0 = 1.0;         // a priori reference standard deviation (> 0)
  // Smallest accepted ratio of the normal matrix' smallest to largest eigenvalue (> 0); below it
  // the geometry cannot separate the three components of the motion.
  double min_condition = 1e-12;

  bool Check(std::string* error) const;
};

struct MotionIntersectionResult {
  Eigen::Vector3d motion_m = Eigen::Vector3d::Zero();  // (Xdot, Ydot, Zdot), m per frame
  // Dispersion sigma0^2 N^-1 with the a priori sigma0, m^2.
  Eigen::Matrix3d covariance_m2 = Eigen::Matrix3d::Zero();
  // Estimated reference standard deviation sqrt(e^T P e / redundancy); 0 when redundancy is 0.
  double sigma0_hat = 0.0;
  int redundancy = 0;  // rows - 3
  int iterations = 0;
  bool converged = false;
  std::vector<Eigen::Vector2d> residuals_mm;  // per observation, observed - computed
  // Dispersion with the estimated sigma0 (equal to covariance_m2 scaled by (sigma0_hat/sigma0)^2).
  Eigen::Matrix3d EstimatedCovariance(double sigma0) const;
};

// Space intersection of motion (Eq. 4.13): the 3D motion of the point at `point` (m, known) from
// its ideal photo motions in two or more cameras of the rig, by iterated Gauss-Markov least
// squares on Eq. 4.9 with the h-coefficients as design matrix, starting from initial_motion.
// Throws InputError for bad options or a camera index outside the rig, GeometryError for fewer
// than two cameras, a point behind a camera, a normal matrix too ill-conditioned to solve, or a
// non-finite update.
MotionIntersectionResult IntersectMotion(
    const Rig& rig,
    const Eigen::Vector3d& point,
    const std::vector<MotionObservation>& observations,
    const MotionIntersectionOptions& options = {},
    const Eigen::Vector3d& initial_motion = Eigen::Vector3d::Zero());

// Chains the space intersection of motion from a known start: each frame's image motions give a
// 3D motion, which moves the position for the next frame (Section 4.3.2). Errors accumulate, as
// Figure 4.6 shows.
class MotionChain {
 public:
  MotionChain(const Rig& rig,
              const Eigen::Vector3d& start,
              const MotionIntersectionOptions& options = {});

  // The motion from the current position to the next frame's, from that frame's observations;
  // moves the position by it. The previous frame's motion is the initial value.
  const MotionIntersectionResult& Advance(const std::vector<MotionObservation>& observations);

  const Eigen::Vector3d& position() const { return position_; }
  int frames_advanced() const { return frames_; }
  const MotionIntersectionResult& last() const { return last_; }

 private:
  Rig rig_;  // a copy: the chain outlives no caller's rig
  MotionIntersectionOptions options_;
  Eigen::Vector3d position_;
  MotionIntersectionResult last_;
  int frames_ = 0;
};

// The simulation of Table 4.3: a point moving on a straight line at constant speed, seen by every
// camera of the rig that sees both ends of each step; exact image motions (or with Gaussian noise
// per pixel component), recovered by MotionChain from the true start.
struct MotionSimOptions {
  Eigen::Vector3d from_m = Eigen::Vector3d(140.0, 249.0, 352.0);  // position of frame 0, m
  Eigen::Vector3d to_m = Eigen::Vector3d(144.0, 245.5, 350.5);    // position of the last frame, m
  int frames = 553;       // positions, frame 0 .. frames - 1 (>= 2)
  double noise_px = 0.0;  // standard deviation of each image-motion component, pixels (>= 0)
  uint32_t seed = 1;      // for the noise
  MotionIntersectionOptions intersection;

  bool Check(std::string* error) const;
};

struct MotionSimFrame {
  int frame = 0;
  Eigen::Vector3d position_true_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d position_est_m = Eigen::Vector3d::Zero();
  Eigen::Vector3d motion_true_m = Eigen::Vector3d::Zero();  // into this frame (0 at frame 0)
  Eigen::Vector3d motion_est_m = Eigen::Vector3d::Zero();
  double motion_error_m = 0.0;    // |motion_est - motion_true|
  double position_error_m = 0.0;  // |position_est - position_true|
  // Dispersion of motion_est (a priori sigma0 = 1, observation sigma = noise_px, or 1 px
  // without noise), m^2.
  Eigen::Matrix3d motion_covariance_m2 = Eigen::Matrix3d::Zero();
  int n_cameras = 0;
  int iterations = 0;
  double sigma0_hat = 0.0;
};

// Throws InputError for bad options, GeometryError when a step is seen by fewer than two cameras
// (the message names the frame).
std::vector<MotionSimFrame> SimulateLineMotion(const Rig& rig, const MotionSimOptions& options);

}  // namespace collinear

#endif  // COLLINEAR_ESTIMATION_MOTION_H_
