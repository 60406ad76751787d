// Space resection by LESS (Eq. 2.22-2.23): the EOP of one calibrated camera from control points.
// Unknowns d omega, d phi, d kappa, dXL, dYL, dZL; two rows per control point from the
// b-coefficients, weighted by the shared observation convention of network.h.
//
// No initial EOP is needed: the start is the DLT for six or more non-coplanar points, else the
// best P3P solution over a few well-spread triples (also for a planar control field), and LESS
// refines it.
#ifndef COLLINEAR_ESTIMATION_RESECTION_H_
#define COLLINEAR_ESTIMATION_RESECTION_H_

#include <string>
#include <vector>

#include <Eigen/Core>

#include "estimation/camera.h"
#include "estimation/less.h"
#include "estimation/network.h"
#include "estimation/types.h"

namespace collinear {

// (omega, phi, kappa) of M = R3(kappa) R2(phi) R1(omega) (camera_model.h), with phi in
// [-pi/2, pi/2] and omega, kappa in (-pi, pi]. m must be a rotation.
Eigen::Vector3d OpkFromRotation(const Eigen::Matrix3d& m);

struct ResectionObservation {
  Eigen::Vector3d point = Eigen::Vector3d::Zero();  // control point, object frame, m
  PhotoPoint measured;                               // measured (distorted) photo coordinates, mm
  double sigma_mm = 0.0;                             // a priori sigma of x and of y, mm (> 0)
  std::string name;                                  // control point name, for messages
};

struct ResectionOptions {
  // Iteration, convergence (sigma-scaled update norm), divergence and rank control.
  LessOptions less;
  // How sigma_mm becomes the weight of the corrected coordinates (network.h).
  WeightModel weight_model = WeightModel::kPropagated;
  // Collinear / coplanar control: a singular value of the centred control points below this
  // fraction of the largest is zero, dimensionless.
  double min_spread_ratio = 1e-6;

  bool Check(std::string* error) const;
};

struct ResectionResult {
  Eop eop;  // omega, phi, kappa (normalised as OpkFromRotation), XL, YL, ZL
  // D = sigma0^2 N^-1 with the a priori sigma0 = 1, in EopIndex order, rad^2, rad m, m^2.
  Eigen::Matrix<double, 6, 6> covariance = Eigen::Matrix<double, 6, 6>::Zero();
  double sigma0_hat = 0.0;  // NaN when redundancy == 0
  int redundancy = 0;       // 2n - 6
  int iterations = 0;       // LESS iterations after the closed-form start
  // Per observation, in input order: corrected measured - model at the estimate, mm.
  std::vector<Eigen::Vector2d> residuals_mm;
};

// camera: its IOP and name are used, its EOP ignored. Throws GeometryError for fewer than three
// control points, collinear control, no start found, divergence or a rank-deficient normal
// matrix (naming the camera and points); InputError for a bad sigma.
ResectionResult ResectCamera(const Camera& camera,
                             const std::vector<ResectionObservation>& obs,
                             const ResectionOptions& options = {});

}  // namespace collinear

#endif  // COLLINEAR_ESTIMATION_RESECTION_H_
