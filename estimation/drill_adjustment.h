// The 3D drill adjustment: the BWB centre C and the unit chuck axis a (body -> bit) from the
// model-based image measurements of one or more cameras (estimation/drill_observation.h), and
// the tip C + bit_length a. Gauss-Markov (LESS, Eq. 2.1-2.8) iterated on 5 unknowns: dC (3) and
// the axis' update (u1, u2) in its tangent plane, a <- (a + u1 b1 + u2 b2) / |...| with (b1, b2)
// an orthonormal basis of the plane perpendicular to the current a.
//
// Observations, residuals in ideal (lens-corrected) photo coordinates, mm (Eq. 2.18), whitened
// with the a priori sigma of the *measured* pixel propagated through the lens correction as in
// network.h (WeightModel):
//   axis sample   the signed distance of its corrected ray from the plane through the camera's
//                 perspective centre O and the axis line: with m' = M ((C - O) x a) (M the
//                 camera's rotation, Eq. 2.9) and d = (x - xo, y - yo, -f),
//                     h = m'.d / |(m'_1, m'_2)|   (mm in the photo plane, 0 on the imaged axis).
//                 One scalar, sigma = sigma_px across the imaged axis.
//   edge sample   ideal - collinearity(E_j),  E_j = C + s_j a + r n(C, a, O)
//                 (drill_observation.h: the near crossing of stripe edge j with the plane of O
//                 and the axis), split along and across the imaged axis with sigma_px and
//                 across_sigma_px. Two scalars.
//   priors        optional: C ~ N(C0, D_C) (3 scalars) and a ~ a0 with sigma_rad per tangent
//                 component (2 scalars), e.g. the previous frame's fix.
//
// Robustness: samples whose normalised residual exceeds huber_k are down-weighted (iteratively
// reweighted, Huber); a camera whose (clipped) normalised residual rms exceeds max_camera_rms is dropped
// and the solve repeated while enough cameras remain (the worst first).
//
// Which covariance is reported: DrillAdjustmentOptions::covariance (default the a priori
// sigma0 = 1 one, N^-1, because with the calibrated sample sigmas it agrees with the measured
// scatter and, unlike sigma0_hat^2 N^-1, it does not shrink when a frame's samples happen to
// fit well: the per-image errors are correlated along the chuck's silhouette, which sigma0_hat
// from one image cannot see). Both are available (cofactor, sigma0_hat).
#ifndef COLLINEAR_ESTIMATION_DRILL_ADJUSTMENT_H_
#define COLLINEAR_ESTIMATION_DRILL_ADJUSTMENT_H_

#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "estimation/camera.h"
#include "estimation/drill_observation.h"
#include "estimation/network.h"

namespace collinear {

// The drill's dimensions the adjustment needs (frontend/scene.h DrillParams).
struct DrillGeometry {
  double radius_m = 0.025;        // chuck (stripe) radius r, m
  double stripe_width_m = 0.02;   // width w of each of the three stripes, m
  double bit_length_m = 0.30;     // BWB centre to tip along a, m

  // s_j of stripe edge j (0..3): (-1.5, -0.5, 0.5, 1.5) w, m.
  double EdgeOffset(int edge) const { return (edge - 1.5) * stripe_width_m; }
  bool Check(std::string* error) const;
};

// How the reported covariances are scaled.
enum class DrillCovariance {
  kAPriori,    // N^-1 (sigma0 = 1): from the samples' a priori sigmas
  kEstimated,  // sigma0_hat^2 N^-1
  kLarger,     // max(1, sigma0_hat^2) N^-1: never below the a priori one
};
const char* DrillCovarianceName(DrillCovariance c);  // "a_priori", "estimated", "larger"
// Throws InputError for an unknown name.
DrillCovariance DrillCovarianceFromName(const std::string& name);

// Errors shared by all axis / edge samples of one image (per camera, independent between
// cameras), in the reported covariance of a fix of at least min_cameras measured cameras: the
// sandwich Sigma_x = N^-1 (A^T W (s^2 Sigma_samples + Sigma_common) W A) N^-1 of the estimate
// made with the samples' own weights W = Sigma_samples^-1 (s = independent_scale, the
// silhouette half-widths, BWB centres and priors with their own sigmas), instead of a scalar on
// the image samples' information (image_covariance_scale): a scalar scales every direction
// alike, whereas an error common to one image moves the 3D point along the directions the
// cameras' geometry gives it (two cameras: no redundancy averages it out). The four components
// of one camera's common error, each with its sigma (0: not modelled):
//   across_px  the imaged axis line's offset normal to itself (every axis sample), px
//   tilt_rad   its angle, about the stripe edges' mean (the chuck; the axis samples' mean
//              without edges): an axis sample t px along from there moves by t tilt, rad
//   along_px   the stripe edges' shift along the imaged axis (every edge sample), px
//   scale      the stripe edges' spacing scale (edge at t px from the edges' mean: t scale)
// Measured against the truth on the rendered room sequences (benchmarks/README.md, "Session 8:
// sig8"); the tracker's values are TrackerOptions::drill_common_errors.
struct DrillCommonErrors {
  double across_px = 0.0;
  double tilt_rad = 0.0;
  double along_px = 0.0;
  double scale = 0.0;
  // The image samples' own sigmas times this in the sandwich (dimensionless, > 0).
  double independent_scale = 1.0;
  // Fixes with fewer measured cameras (axis planes) keep image_covariance_scale, >= 1.
  int min_cameras = 2;
  bool enabled() const {
    return across_px > 0.0 || tilt_rad > 0.0 || along_px > 0.0 || scale > 0.0;
  }
  bool Check(std::string* error) const;
};

struct DrillAdjustmentOptions {
  DrillGeometry geometry;
  WeightModel weight_model = WeightModel::kPropagated;
  // Upper bound on Gauss-Markov iterations per solve; reaching it is a GeometryError.
  int max_iterations = 20;
  // Converged when sqrt(dx^T N dx) is below this (in a priori sigmas, less.h), dimensionless.
  double tolerance_sigma = 1e-6;
  // Huber threshold on a sample's normalised residual (whitened, dimensionless); 0: no
  // down-weighting.
  double huber_k = 3.0;
  // Reweighting passes after the first solve (each solve to convergence).
  int max_reweightings = 3;
  // A camera whose normalised residual rms (dimensionless, 1 expected), each residual clipped at
  // huber_k (when > 0: a few gross samples do not condemn a camera, most of them must misfit),
  // exceeds this is dropped (the worst first) and the rest re-solved, while enough remain;
  // 0: never drop. With huber_k = 3 the clipped rms is at most 3.
  double max_camera_rms = 2.0;
  // Without an axis prior, the axis planes of the cameras (through O and the measured imaged
  // axis) must be at least this far apart (the largest angle between two of them), rad.
  double min_plane_angle_rad = 0.035;  // 2 deg
  // A camera is dropped only when, without an axis prior, the remaining cameras' axis planes are
  // at least this far apart, rad: with nearly parallel planes the rest cannot tell a wrong
  // camera from a right one.
  double min_drop_plane_angle_rad = 0.26;  // 15 deg
  DrillCovariance covariance = DrillCovariance::kAPriori;
  // The reported covariances (and cofactor) take the measured cameras' axis and edge samples
  // with their sigmas times this (dimensionless, > 0); the silhouette half-widths, the BWB
  // centres (DrillCentreObservation) and the priors with their own. The estimate and the robust
  // thresholds stay on the samples' own sigmas. Why: one image's samples share errors along the
  // chuck's silhouette (their scatter within the image does not show them; the tracker's
  // TrackerOptions::drill_sigma_scale, measured on room1022), whereas a half-width's sigma is its
  // own measured scatter (DrillMeasureOptions::width_sigma_floor_px) and a prior's is a motion
  // model's: scaling the whole covariance made single-camera fixes, whose depth rests on the
  // width and the prior, too conservative (room150 BayerRG8: rms(err/sigma) 0.44 along the ray).
  double image_covariance_scale = 1.0;
  // The reported covariance of fixes of two or more measured cameras with errors shared within
  // each image (see DrillCommonErrors; disabled by default: a scalar image_covariance_scale).
  DrillCommonErrors common;
  // A fix of exactly two measured cameras (axis planes) whose weighted residuals' chi-square
  // sigma0_hat^2 r exceeds its (1 - this) quantile (r = redundancy) is a GeometryError: with two
  // cameras no camera can be left out to find the wrong one (DrillAdjustmentOptions::
  // max_camera_rms needs the rest to fit), and the a priori covariance would claim the fix as
  // good as any (b200 frame 342: 9 mm off, sigma 0.7 mm, sigma0_hat 2.56 at r ~ 40; the other
  // two-camera fixes of the Bayer sets stay below 1.33). 0: no gate; in (0, 0.5).
  double two_camera_gate_probability = 0.0;
  // A single camera without an axis prior is adjusted when it gives at least this many
  // silhouette half-widths (DrillAxisSample::half_width_px), >= 1.
  int min_monocular_widths = 1;

  bool Check(std::string* error) const;
};

// A camera that has no drill measurement but a matched BWB centre (the tracker's template match,
// refined by the refinement): the image of the apparent centre C + offset n(C, a, O)
// (estimation/bwb_model.h), with its sigmas along and across the imaged axis. Two scalars, like
// an edge sample at s = 0 with radius offset_m.
struct DrillCentreObservation {
  int camera = -1;               // index into the rig
  PixelPoint pixel;              // measured (distorted) pixel, px
  double along_sigma_px = 0.2;   // px
  double across_sigma_px = 0.6;  // px
  double offset_m = 0.022;       // k r of BwbModelOptions, m
};

// Optional prior knowledge (e.g. the previous frame's fix, widened by the motion since).
struct DrillPrior {
  std::optional<Eigen::Vector3d> centre;  // C0, m
  Eigen::Matrix3d centre_covariance = Eigen::Matrix3d::Identity() * 1e-4;  // D_C, m^2
  std::optional<Eigen::Vector3d> axis;    // a0, unit (its sign is taken from the measurement)
  double axis_sigma_rad = 0.02;           // sigma of each tangent component of a - a0, rad
};

// One camera's share of the adjustment.
struct DrillCameraFit {
  int camera = -1;
  int num_axis = 0;    // axis samples given
  int num_edges = 0;   // edge samples given
  bool centre_only = false;  // a DrillCentreObservation's camera
  bool used = false;   // in the final solve
  // Normalised (whitened) residual rms over its scalar residuals at the final estimate (a
  // dropped camera: at the estimate without it), dimensionless.
  double rms = 0.0;
  std::string why;     // why it was dropped, "" when used
};

struct DrillAdjustmentResult {
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();  // C, m
  Eigen::Vector3d axis = Eigen::Vector3d::UnitZ();   // a, unit, body -> bit
  Eigen::Vector3d tip = Eigen::Vector3d::Zero();     // C + bit_length a, m
  // Reported covariances (DrillAdjustmentOptions::covariance), m^2 and rad^2 (the axis': of a's
  // components, rank 2).
  Eigen::Matrix3d centre_covariance = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d axis_covariance = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d tip_covariance = Eigen::Matrix3d::Zero();
  // N^-1 of (C, u1, u2) at the solution (a priori sigma0 = 1), with the tangent basis used; with
  // DrillAdjustmentOptions::common (and enough cameras) the sandwich covariance instead.
  Eigen::Matrix<double, 5, 5> cofactor = Eigen::Matrix<double, 5, 5>::Zero();
  Eigen::Matrix<double, 3, 2> tangent = Eigen::Matrix<double, 3, 2>::Zero();
  double sigma0_hat = 0.0;  // estimated, from the (robustly weighted) residuals; NaN if r == 0
  double covariance_scale = 1.0;  // the factor applied to N^-1 in the reported covariances
  bool common_errors = false;     // the cofactor is DrillCommonErrors' sandwich
  int redundancy = 0;       // scalar observations (incl. priors) - 5
  int num_observations = 0;
  int iterations = 0;       // over all solves
  int num_downweighted = 0;  // samples with a Huber weight below 1 in the final solve
  int num_widths = 0;        // silhouette half-widths in the final solve
  // One camera with axis samples in the final solve, no BWB centres (then the depth rests on
  // its silhouette widths and edges, and on the prior when one is given).
  bool monocular = false;
  // One per input observation, in input order: the drill observations, then the BWB centres.
  std::vector<DrillCameraFit> cameras;
  int num_cameras_used() const;
};

// Throws InputError for bad options, camera indices, sigmas or non-finite samples (naming the
// camera); GeometryError for degenerate geometry: no camera with axis samples, a single camera
// without an axis prior and without min_monocular_widths silhouette half-widths (with them its
// fix is monocular: the depth from the parts' apparent size, the tilt from the stripes'
// foreshortening and the silhouettes' taper; see DrillAdjustmentResult::monocular), no edge samples without a centre prior, axis planes nearly parallel
// without an axis prior (naming the cameras), the axis seen end-on, the model behind a camera,
// divergence. `centres` adds cameras seen only as matched BWB centres (they constrain C and, a
// little, a; they give no axis plane). centre_guess and axis_guess start the iteration (the axis' sign is taken from the
// measured image directions when they are given, else from axis_guess).
DrillAdjustmentResult AdjustDrill(const Rig& rig,
                                  const std::vector<DrillImageObservation>& obs,
                                  const Eigen::Vector3d& centre_guess,
                                  const Eigen::Vector3d& axis_guess,
                                  const DrillAdjustmentOptions& options = {},
                                  const DrillPrior& prior = {},
                                  const std::vector<DrillCentreObservation>& centres = {});

// --- The model, for the tests, the tracker's feedback and the smoother. ---

// E_j = C + s a + r n(C, a, O), n the unit component of O - C perpendicular to a. When the camera
// looks along the axis (|P (O - C)| ~ 0) n is undefined: returns C + s a.
template <typename T>
Eigen::Matrix<T, 3, 1> DrillEdgePoint(const Eigen::Matrix<T, 3, 1>& centre,
                                      const Eigen::Matrix<T, 3, 1>& axis,
                                      const Eigen::Vector3d& camera_centre,
                                      double s_m,
                                      double radius_m) {
  using std::sqrt;
  const Eigen::Matrix<T, 3, 1> v = camera_centre.cast<T>() - centre;
  const Eigen::Matrix<T, 3, 1> p = v - axis * axis.dot(v);
  const T norm2 = p.squaredNorm();
  if (!(norm2 > T(1e-18))) return centre + axis * T(s_m);
  return centre + axis * T(s_m) + p * (T(radius_m) / sqrt(norm2));
}

// The axis sample's residual h (mm, see above) of an ideal photo point for a camera with the
// given iop/eop. False when the axis plane passes through the camera's optical axis direction
// degenerately (|(m'_1, m'_2)| ~ 0: the axis is seen end-on).
template <typename T>
bool DrillAxisDistance(const T* iop,
                       const T* eop,
                       const Eigen::Matrix<T, 3, 1>& centre,
                       const Eigen::Matrix<T, 3, 1>& axis,
                       const T* ideal_xy,
                       T* h_mm) {
  using std::sqrt;
  const Eigen::Matrix<T, 3, 3> m = RotationMatrix(eop[kEopOmega], eop[kEopPhi], eop[kEopKappa]);
  const Eigen::Matrix<T, 3, 1> w(centre[0] - eop[kEopXL], centre[1] - eop[kEopYL],
                                 centre[2] - eop[kEopZL]);
  const Eigen::Matrix<T, 3, 1> mp = m * w.cross(axis);
  const T s2 = mp[0] * mp[0] + mp[1] * mp[1];
  if (!(internal::ScalarPart(s2) > 1e-30)) return false;
  const T g = mp[0] * (ideal_xy[0] - iop[kIopXo]) + mp[1] * (ideal_xy[1] - iop[kIopYo]) -
              iop[kIopF] * mp[2];
  *h_mm = g / sqrt(s2);
  return true;
}

// The half-width (mm, in the ideal photo plane) of a cylinder of radius_m around the axis line
// (C, a) at the ideal photo point ideal_xy: half the chord, through ideal_xy along the normal of
// the imaged axis, between the images of the two planes through the perspective centre O tangent
// to the cylinder (the silhouettes; they converge towards the axis' vanishing point, so the
// chord is not the sum of the perpendicular distances). The planes touch the cylinder along the
// generators C + R (cos(al) n +- sin(al) t), cos(al) = R / d, with d, n the distance and
// direction from the axis to O and t = a x n; each contains its generator and a. ideal_xy should
// lie between the silhouettes (on the imaged axis). False when O is inside the cylinder or a
// plane is seen edge-on.
template <typename T>
bool DrillHalfWidth(const T* iop,
                    const T* eop,
                    const Eigen::Matrix<T, 3, 1>& centre,
                    const Eigen::Matrix<T, 3, 1>& axis,
                    double radius_m,
                    const T* ideal_xy,
                    T* half_width_mm) {
  using std::sqrt;
  const Eigen::Matrix<T, 3, 3> m = RotationMatrix(eop[kEopOmega], eop[kEopPhi], eop[kEopKappa]);
  const Eigen::Matrix<T, 3, 1> o(eop[kEopXL], eop[kEopYL], eop[kEopZL]);
  const Eigen::Matrix<T, 3, 1> v = o - centre;
  const Eigen::Matrix<T, 3, 1> p = v - axis * axis.dot(v);
  const T d2 = p.squaredNorm();
  if (!(internal::ScalarPart(d2) > radius_m * radius_m * (1.0 + 1e-9))) return false;
  const T d = sqrt(d2);
  const Eigen::Matrix<T, 3, 1> n = p / d;
  const Eigen::Matrix<T, 3, 1> t = axis.cross(n);
  const T cos_al = T(radius_m) / d;
  const T sin_al = sqrt(T(1.0) - cos_al * cos_al);
  const Eigen::Matrix<T, 3, 1> dp(ideal_xy[0] - iop[kIopXo], ideal_xy[1] - iop[kIopYo],
                                  -iop[kIopF]);
  // The image line of the plane through O, the point g and the direction a: m' . dp = 0 with
  // m' = M ((g - O) x a); its unit normal in the photo plane and the signed distance of dp.
  auto line = [&](const Eigen::Matrix<T, 3, 1>& g, Eigen::Matrix<T, 2, 1>* normal, T* dist) {
    const Eigen::Matrix<T, 3, 1> mp = m * (g - o).cross(axis);
    const T s2 = mp[0] * mp[0] + mp[1] * mp[1];
    if (!(internal::ScalarPart(s2) > 1e-30)) return false;
    const T s = sqrt(s2);
    *normal = Eigen::Matrix<T, 2, 1>(mp[0] / s, mp[1] / s);
    *dist = mp.dot(dp) / s;
    return true;
  };
  Eigen::Matrix<T, 2, 1> nu;
  T unused;
  if (!line(centre, &nu, &unused)) return false;
  T sum = T(0.0);
  for (int side = -1; side <= 1; side += 2) {
    const Eigen::Matrix<T, 3, 1> g =
        centre + (n * cos_al + t * (sin_al * T(side))) * T(radius_m);
    Eigen::Matrix<T, 2, 1> normal;
    T h;
    if (!line(g, &normal, &h)) return false;
    // Along nu from dp to the line: h / (normal . nu).
    const T c = normal.dot(nu);
    if (!(std::abs(internal::ScalarPart(c)) > 1e-6)) return false;
    const T chord = h / c;
    sum += internal::ScalarPart(chord) < 0.0 ? T(-chord) : chord;
  }
  *half_width_mm = sum * T(0.5);
  return true;
}

// The same for a Camera, with the analytic derivatives (1x3 each) with respect to C and to the
// components of a (ambient, not the tangent update).
bool DrillAxisDistance(const Camera& camera,
                       const Eigen::Vector3d& centre,
                       const Eigen::Vector3d& axis,
                       const Eigen::Vector2d& ideal_mm,
                       double* h_mm,
                       Eigen::RowVector3d* d_centre,
                       Eigen::RowVector3d* d_axis);

// The ideal photo coordinates (mm) of E (s_m along the axis) in a camera, with the analytic
// 2x3 derivatives with respect to C and to a's components. False when E is behind the camera.
bool DrillEdgeIdealPhoto(const Camera& camera,
                         const Eigen::Vector3d& centre,
                         const Eigen::Vector3d& axis,
                         double s_m,
                         double radius_m,
                         Eigen::Vector2d* ideal_mm,
                         Eigen::Matrix<double, 2, 3>* d_centre,
                         Eigen::Matrix<double, 2, 3>* d_axis);

// The (1 - p) quantile of the chi-square distribution with r > 0 degrees of freedom
// (Wilson-Hilferty, within 1 % of the exact one for r >= 10 and p >= 1e-6), p in (0, 0.5).
double ChiSquareQuantile(int r, double p);

// An orthonormal basis (columns) of the plane perpendicular to the unit vector a.
Eigen::Matrix<double, 3, 2> TangentBasis(const Eigen::Vector3d& a);

// d tip / d (dC, u1, u2) at the solution, tip = C + L (a + B u) / |a + B u| with B = tangent
// (3x5: [I, L B], the normalisation's derivative vanishing on the tangent plane). With the
// cofactor it gives DrillAdjustmentResult::tip_covariance = k J N^-1 J^T.
Eigen::Matrix<double, 3, 5> DrillTipJacobian(const Eigen::Matrix<double, 3, 2>& tangent,
                                             double bit_length_m);

}  // namespace collinear

#endif  // COLLINEAR_ESTIMATION_DRILL_ADJUSTMENT_H_
