// Where a flat-template match of the BWB stripes lies on the striped chuck (a cylinder of radius
// r whose axis a is the drill direction), and the intersection of the BWB centre with that model.
//
// A camera sees the half of each stripe-edge circle that faces it. With n the unit component,
// perpendicular to a, of the direction from the chuck centre C towards the camera's perspective
// centre O, and b = a x n, the visible edge points are C_edge + r (cos(phi) n + sin(phi) b),
// |phi| <= 90 deg. Their image lies off the projected edge centre along the projected axis by
// r cos(theta) cos(phi) (theta: angle between the axis and the viewing ray), so the stripes'
// image, and with it the best flat template, is centred on the image of a point off C towards
// the camera:
//   X_i = C + k r n_i(C, a),   n_i = P (O_i - C) / |P (O_i - C)|,   P = I - a a^T.
// Averaged uniformly over the width of the image (u = sin(phi)), cos(phi) has the mean pi/4;
// the value of k for the project's NCC matcher is measured on rendered images (see the default).
// The component of k r n_i along the viewing ray does not move the image; only its along-axis
// part does, so the model is exact for any camera position and needs the axis, not the roll.
//
// IntersectBwbCentre is the space intersection of Eq. 2.19-2.21 with that model in place of the
// plain collinearity point: e_i = CorrectPhoto(measured_i) - collinearity(X_i(C)), Gauss-Markov
// (LESS) iterated, with the observations weighted as in intersection.h / network.h, except that
// a match's sigma is split along and across the projected axis (BwbModelOptions).
#ifndef COLLINEAR_ESTIMATION_BWB_MODEL_H_
#define COLLINEAR_ESTIMATION_BWB_MODEL_H_

#include <cmath>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "estimation/camera.h"
#include "estimation/intersection.h"
#include "estimation/refinement.h"
#include "estimation/tip.h"

namespace collinear {

struct BwbModelOptions {
  double radius_m = 0.025;  // chuck radius r, m
  // Offset of the matched centre towards the camera, in chuck radii (dimensionless). pi/4 = 0.785
  // is the mean of cos(phi) over the visible width; the default is the value measured for the
  // masked NCC matcher (Detector::Verify) on the rendered room sequence (room.yaml, 1022 frames,
  // every 3rd frame, 745 matches with rho >= 0.6 and theta 50-90 deg: least-squares k = 0.883,
  // 0.82-0.91 by theta), seeded at the true centre's projection.
  double k = 0.88;
  // The matches scatter unequally along and across the projected axis (the flat template fits
  // the stripe edges well, the chuck's silhouette less so): a match's sigma_px is split into
  // sigma_px * along_sigma_scale along the projected axis and sigma_px * across_sigma_scale
  // across it (dimensionless; both 1: isotropic). Measured on the rendered room sequence: 0.17 px
  // along and 0.63 px across, i.e. 0.37 and 1.37 of their rms 0.46 px.
  double along_sigma_scale = 0.37;
  double across_sigma_scale = 1.37;
  // Upper bound on Gauss-Markov iterations after the plain intersection's start.
  int max_iterations = 20;
  double tolerance_m = 1e-9;  // converged when every update component is below this, m

  // Offset k r along n_i, m.
  double offset_m() const { return k * radius_m; }
  bool Check(std::string* error) const;
};

// X_i = C + offset_m n_i(C, a) for a camera at camera_centre; `axis` must be a unit vector (its
// sign does not matter). When the camera looks along the axis (|P (O - C)| ~ 0, the pattern is
// seen end-on and not matched anyway) the offset is dropped. Templated for ceres::Jet (the
// smoother's residuals may differentiate through it with respect to the centre and the axis).
template <typename T>
Eigen::Matrix<T, 3, 1> ApparentBwbCentre(const Eigen::Matrix<T, 3, 1>& centre,
                                         const Eigen::Matrix<T, 3, 1>& axis,
                                         const Eigen::Vector3d& camera_centre,
                                         double offset_m) {
  using std::sqrt;
  const Eigen::Matrix<T, 3, 1> v = camera_centre.cast<T>() - centre;
  const Eigen::Matrix<T, 3, 1> p = v - axis * axis.dot(v);
  const T norm2 = p.squaredNorm();
  if (!(norm2 > T(1e-18))) return centre;
  return centre + p * (T(offset_m) / sqrt(norm2));
}

// The double version with d X_i / d C (3x3, analytic): I - offset (P - n n^T) / |P (O - C)|.
Eigen::Vector3d ApparentBwbCentre(const Eigen::Vector3d& centre,
                                  const Eigen::Vector3d& axis,
                                  const Eigen::Vector3d& camera_centre,
                                  double offset_m,
                                  Eigen::Matrix3d* d_centre);

// The per-camera observation model (for the tracker and the sliding-window smoother): the
// ideal (lens-corrected) photo coordinates, mm, that camera `camera` should see for a chuck
// centred at `centre` with unit axis `axis`, and optionally their 2x3 Jacobian with respect to
// the centre, mm/m. False when the apparent point is behind the camera.
bool PredictBwbIdealPhoto(const Camera& camera,
                          const Eigen::Vector3d& centre,
                          const Eigen::Vector3d& axis,
                          const BwbModelOptions& options,
                          Eigen::Vector2d* ideal_mm,
                          Eigen::Matrix<double, 2, 3>* d_centre = nullptr);

// The measured (distorted) pixel of the same, through the camera's projection policy.
ProjectionStatus PredictBwbPixel(const Camera& camera,
                                 const Eigen::Vector3d& centre,
                                 const Eigen::Vector3d& axis,
                                 const BwbModelOptions& options,
                                 PixelPoint* pixel);

// The BWB centre from two or more matched centres with the model above. The observations are
// those of IntersectPoint (measured photo coordinates and their sigmas); the start is the plain
// intersection, whose degenerate-geometry checks apply. IntersectionResult's fields keep their
// meaning: covariance a priori (sigma0 = 1), m^2; sigma0_hat, redundancy 2n - 3; residuals_mm
// corrected measured - model at the estimate. Throws GeometryError on degenerate geometry or
// divergence, InputError for a bad axis, camera index, sigma or options.
IntersectionResult IntersectBwbCentre(const Rig& rig,
                                      const std::vector<IntersectionObservation>& obs,
                                      const Eigen::Vector3d& axis,
                                      const BwbModelOptions& options,
                                      const IntersectionOptions& intersection = {});

// Re-adjusts a fix of RefineMatches (refinement.h) with the model: the used cameras' final
// pixels and a priori sigmas, intersected by IntersectBwbCentre with the unit axis. Replaces
// point, covariance (a priori, from the matches' sigmas), sigma0_px (unit weights of 1 px, as
// the refinement's test) and the used cameras' residual_px. Returns false and leaves `ref`
// untouched when it has no fix or the model's adjustment fails (GeometryError).
bool ApplyBwbModel(const Rig& rig,
                   const Eigen::Vector3d& axis,
                   const BwbModelOptions& options,
                   RefinementResult* ref);

// One camera's 2D axis: a point on the imaged chuck axis (the matched centre) and the axis'
// direction in the image (Candidate::angle_deg: from the +c axis toward +r, any half turn).
struct BwbAxisObservation {
  int camera = -1;       // index into the rig
  PixelPoint point;      // px
  double angle_deg = 0;  // deg
};

// The 3D axis direction from the back-projected planes of two or more 2D axes (as the bit's
// direction in tip.h), unit, sign arbitrary. std::nullopt (with the reason in *why when given)
// when fewer than two planes are usable or they are nearly parallel.
std::optional<Eigen::Vector3d> EstimateBwbAxis(const Rig& rig,
                                               const std::vector<BwbAxisObservation>& obs,
                                               const TipOptions& options = {},
                                               std::string* why = nullptr);

}  // namespace collinear

#endif  // COLLINEAR_ESTIMATION_BWB_MODEL_H_
