// Tracking from geometry, LESS form (Lee 2014, Eq. 4.14-4.27): the 3D motion dX of a point X from
// the image gradients of every camera that sees it, with no 2D tracking and no triangulation.
//
// Per camera k the patch of half side h (level pixels) around the projection p_k(X) in the
// previous image is compared with the next image around p_k(X + dX): the patch moves rigidly in
// the image with the projection of the point (the dissertation's model, Eq. 4.18-4.21). Per
// pixel o of the patch one optical-flow row (Eq. 4.22-4.26)
//
//     g_k(o)^T  dp_k/dX (X + dX)  delta = -(I_next(p_k(X + dX) + o) - I_prev(p_k(X) + o))
//
// with g the bicubic gradient of the next image at the warped position (forward-additive
// Gauss-Newton, so each iteration re-warps every camera's patch by the current estimate) and
// dp/dX the projection Jacobian *including lens distortion*: the b-coefficients of Eq. 2.12 at
// X + dX (equal to the h-coefficients of Eq. 4.12 of the motion dX at X), mapped through the
// inverse of the lens-correction Jacobian and the pixel scale (diag(1/PS, -1/PS), Eq. 2.15). The
// dissertation leaves distortion out and names it as future work. All pixels of all cameras
// give one 3x3 normal system N delta = c (Eq. 4.27), iterated to convergence on each pyramid
// level from the coarsest down (Table 2.3; the estimate dX is 3D, so no doubling going down).
//
// Observability: one camera constrains only the two components of dX across its ray (N has
// rank 2): the solver detects this (eigenvalue ratio) and reports it, returning the minimum-norm
// solution. Two or more cameras with distinct rays make N full rank.
#ifndef COLLINEAR_ESTIMATION_PHOTOMETRIC_MOTION_H_
#define COLLINEAR_ESTIMATION_PHOTOMETRIC_MOTION_H_

#include <Eigen/Core>
#include <string>
#include <vector>

#include "estimation/camera.h"
#include "estimation/photometric_image.h"

namespace collinear {

// The pixel (level 0) of an object point with its Jacobian d(c, r)/d(X, Y, Z), pixels per metre,
// lens distortion included; follows the projection policy of camera.h. jacobian may be null.
ProjectionStatus ProjectPixelWithJacobian(const Camera& camera,
                                          const Eigen::Vector3d& point,
                                          PixelPoint* pixel,
                                          Eigen::Matrix<double, 2, 3>* jacobian);

// The same projection templated on the scalar (double or ceres::Jet), for automatic
// differentiation in tests: collinearity (Eq. 2.9), DistortPhoto (inverse of Eq. 2.18) with the
// camera's domain, pixel coordinates (Eq. 2.15). False when not projectable.
template <typename T>
bool ProjectPixelT(const Camera& camera, const T* point, T* cr) {
  T iop[kNumIop], eop[kNumEop];
  for (int i = 0; i < kNumIop; ++i) iop[i] = T(camera.iop()[i]);
  for (int i = 0; i < kNumEop; ++i) eop[i] = T(camera.eop()[i]);
  T ideal[2], measured[2];
  if (!ProjectIdeal(iop, eop, point, ideal)) return false;
  if (!DistortPhoto(iop, ideal, measured, camera.distort_options())) return false;
  const double ps = camera.pixel_size_mm();
  cr[0] = measured[0] / ps + T(camera.image_size().cols / 2.0);
  cr[1] = T(camera.image_size().rows / 2.0) - measured[1] / ps;
  return true;
}

// The "px-equivalent" of a 3D displacement of a point: the largest image displacement,
// max_c |J_c displacement| with J_c the projection Jacobian, over the rig's cameras where the
// point projects (pixels). How the tests and the benchmark state 3D errors.
double PxEquivalent(const Rig& rig, const Eigen::Vector3d& point, const Eigen::Vector3d& displacement);

// Pixel offsets (level pixels) of a square patch of half side half_px, row by row.
std::vector<Eigen::Vector2d> PatchOffsets(int half_px);

struct PhotometricLessOptions {
  int patch_half_px = 7;     // patch half side, level pixels (>= 1)
  int pyramid_levels = 3;    // levels used, coarsest first (>= 1; at most what the pyramids hold)
  int max_iterations = 30;   // Gauss-Newton iterations per level (>= 1)
  // Converged on a level when the step moves no camera's projection by more than this, level px.
  double tolerance_px = 1e-4;
  // Smallest accepted ratio of the normal matrix' smallest to largest eigenvalue (> 0); below it
  // the motion is not observable (one camera, or rays nearly parallel).
  double min_condition = 1e-8;
  double sigma0 = 1.0;       // a priori standard deviation of a grey level (> 0)

  bool Check(std::string* error) const;
};

// One camera's images for a motion step: prev at the time X is known, next at the time sought.
struct PhotometricView {
  int camera = -1;  // index into the rig
  const PhotometricPyramid* prev = nullptr;
  const PhotometricPyramid* next = nullptr;
};

struct PhotometricLessResult {
  bool ok = false;
  std::string why;        // why not ok
  bool rank_deficient = false;  // N singular: one camera, or rays nearly parallel
  Eigen::Vector3d motion_m = Eigen::Vector3d::Zero();  // dX, m
  // sigma0_hat^2 N^-1 (estimated reference variance), m^2; zero when rank deficient.
  Eigen::Matrix3d covariance_m2 = Eigen::Matrix3d::Zero();
  // Same with the a priori sigma0.
  Eigen::Matrix3d covariance_apriori_m2 = Eigen::Matrix3d::Zero();
  double sigma0_hat = 0.0;  // sqrt(e^T e / (n - 3)), grey levels
  int iterations = 0;       // total over the levels
  std::vector<int> cameras_used;            // rig indices with a full patch in both images
  std::vector<double> photometric_rms;      // per rig camera, grey levels (0 when unused)
  double condition = 0.0;                   // smallest / largest eigenvalue of N
};

// The 3D motion of the point X (m) from prev to next in the given views (Eq. 4.27), starting
// from initial_motion. Throws InputError for bad options or a camera index outside the rig.
PhotometricLessResult SolvePhotometricMotionLess(const Rig& rig,
                                                 const Eigen::Vector3d& point,
                                                 const std::vector<PhotometricView>& views,
                                                 const PhotometricLessOptions& options,
                                                 const Eigen::Vector3d& initial_motion);

}  // namespace collinear

#endif  // COLLINEAR_ESTIMATION_PHOTOMETRIC_MOTION_H_
