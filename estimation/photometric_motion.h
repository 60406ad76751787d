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
// rank 2 with the translation warp; with the affine warp the patch's change of scale adds a
// ~1e-5 times weaker third direction, which is not trusted): the solver reports it and returns
// the minimum-norm solution across the ray. Two or more cameras with distinct rays make N full
// rank (checked by the eigenvalue ratio).
//
// Patch warp (PhotometricLessOptions::warp, see PhotometricWarp below): the default kAffine warps
// the previous patch into the next image through the target's local plane, so a motion in depth
// or an oblique surface no longer biases the 3D motion; kTranslation is the dissertation's model.
#ifndef COLLINEAR_ESTIMATION_PHOTOMETRIC_MOTION_H_
#define COLLINEAR_ESTIMATION_PHOTOMETRIC_MOTION_H_

#include <Eigen/Core>
#include <array>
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

// How a reference patch maps into another frame under a 3D translation of the target.
//   kTranslation: the dissertation's model (Eq. 4.18-4.21): the patch moves rigidly in the image
//     with the projection of its centre, I_k(s p(X_k) + o). Ignores the change of scale and shape
//     when the target moves in depth or is seen obliquely.
//   kAffine: each reference pixel offset o back-projects to a point X_ref + D_o on the target's
//     local plane through the patch centre; under the translation its image is p(X_k + D_o) (the
//     plane-induced homography). Used in its affine form at the patch centre,
//     I_k(s p(X_k) + A_k o), with the 2x2 map A_k taken through the images of the four plane
//     points that image at the centre +- h along c and r in the reference frame (h = the patch
//     half side): A_k e_c = (p(X_k + D_+c) - p(X_k + D_-c)) / 2h, likewise for r. A_ref = I
//     exactly; the central difference leaves no second-order term, and the homography's
//     non-affine part is proportional to the motion times (o / focal length)^2: negligible.
enum class PhotometricWarp { kTranslation, kAffine };
const char* PhotometricWarpName(PhotometricWarp warp);  // "translation", "affine"
// Throws InputError for an unknown name.
PhotometricWarp PhotometricWarpFromName(const std::string& name);

// The local plane of one patch seen from one camera in its reference frame: the 3D offsets from
// the patch centre of the plane points imaged at the centre +- half_px0 along c (0, 1) and r
// (2, 3). Constant while a factor lives (computed where the reference position is known).
struct PatchPlane {
  bool affine = false;   // false: translation warp (A = I)
  double half_px0 = 1;   // h, level-0 pixels
  std::array<Eigen::Vector3d, 4> offsets_m{};  // +c, -c, +r, -r, m
};

// The plane through `centre` with normal `normal_m` (any length; zero = facing the camera: the
// normal along the ray to the perspective centre). Returns false when the camera does not see
// the centre or a ray misses the plane (seen edge-on); `plane` then has affine = false.
bool MakePatchPlane(const Camera& camera,
                    const Eigen::Vector3d& centre,
                    const Eigen::Vector3d& normal_m,
                    double half_px0,
                    PhotometricWarp warp,
                    PatchPlane* plane);

// The warp of a patch whose centre moved to X: the centre pixel p(X) (level 0) with d p/dX, the
// affine map A (level px per level px, the same on every level) and dA/dX, column by column
// (d_a[0] = d(A e_c)/dX, d_a[1] = d(A e_r)/dX, per metre). Level-l position of offset o:
// 2^-l p(X) + A o, derivative 2^-l dp/dX + o_c d_a[0] + o_r d_a[1].
struct PatchWarp {
  PixelPoint centre;
  Eigen::Matrix<double, 2, 3> d_centre = Eigen::Matrix<double, 2, 3>::Zero();
  Eigen::Matrix2d a = Eigen::Matrix2d::Identity();
  std::array<Eigen::Matrix<double, 2, 3>, 2> d_a{Eigen::Matrix<double, 2, 3>::Zero(),
                                                 Eigen::Matrix<double, 2, 3>::Zero()};
  // Half side that the warped patch of half side half_px needs inside the image, level px.
  double Extent(double half_px) const {
    return half_px * a.cwiseAbs().rowwise().sum().maxCoeff();
  }
};
ProjectionStatus WarpPatch(const Camera& camera,
                           const Eigen::Vector3d& centre,
                           const PatchPlane& plane,
                           PatchWarp* warp);

// The same templated on the scalar (for ceres::Jet in tests): cr = p(X), a row-major A.
template <typename T>
bool WarpPatchT(const Camera& camera, const PatchPlane& plane, const T* point, T* cr, T* a) {
  if (!ProjectPixelT(camera, point, cr)) return false;
  a[0] = T(1.0);
  a[1] = T(0.0);
  a[2] = T(0.0);
  a[3] = T(1.0);
  if (!plane.affine) return true;
  T q[4][2];
  for (int i = 0; i < 4; ++i) {
    T x[3];
    for (int k = 0; k < 3; ++k) x[k] = point[k] + T(plane.offsets_m[i][k]);
    if (!ProjectPixelT(camera, x, q[i])) return false;
  }
  const double w = 0.5 / plane.half_px0;
  for (int r = 0; r < 2; ++r) {
    a[r * 2 + 0] = (q[0][r] - q[1][r]) * w;
    a[r * 2 + 1] = (q[2][r] - q[3][r]) * w;
  }
  return true;
}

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
  PhotometricWarp warp = PhotometricWarp::kAffine;  // patch warp (see PhotometricWarp)
  // Normal of the target's local surface at the point, object frame (any length); zero: facing
  // each camera. Used by the affine warp.
  Eigen::Vector3d surface_normal = Eigen::Vector3d::Zero();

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
