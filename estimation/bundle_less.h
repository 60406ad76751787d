// Bundle adjustment by LESS (Eq. 2.24) on a Network: 6 unknowns per photo, 3 per unknown or
// weighted-control point, fixed control held, optionally a subset of the IOP per camera group
// (self-calibration). Same residual and weights as the Ceres path (network.h):
//   e = CorrectPhoto(measured; iop) - (xo - f r/q, yo - f s/q),  whitened W e,
// W computed once from the initial IOP and held constant (as a Ceres cost function built once);
// a weighted control point adds the prior e = xyz_prior - xyz, whitened by 1/sigma_m.
//
// Block structure: the point unknowns are eliminated per point (3x3 blocks); the reduced camera
// system (photos + IOP) is solved by a sparse LDLT after Jacobi scaling and its rank is checked;
// the points are back-substituted. Covariances: photo 6x6 and IOP blocks from the inverse of the
// reduced system, point 3x3 blocks from V^-1 + V^-1 W^T S^-1 W V^-1.
#ifndef COLLINEAR_ESTIMATION_BUNDLE_LESS_H_
#define COLLINEAR_ESTIMATION_BUNDLE_LESS_H_

#include <string>
#include <vector>

#include <Eigen/Core>

#include "estimation/less.h"
#include "estimation/network.h"

namespace collinear {

struct BundleLessOptions {
  // Iteration, convergence (sigma-scaled update norm), divergence and rank control.
  LessOptions less;
  // IOP unknowns per camera group, as IopIndex values (f, xo, yo, k1..p3: any subset); empty
  // holds the IOP.
  std::vector<int> estimate_iop;
  // Photos whose EOP is held (indices into Network::photos), e.g. to fix a gauge by photos.
  std::vector<int> fixed_photos;
  // Compute the covariance blocks (needs the inverse of the reduced camera system).
  bool compute_covariance = true;

  bool Check(std::string* error) const;
};

struct BundleLessResult {
  std::vector<Eop> eops;              // per photo (held photos unchanged)
  std::vector<Iop> iops;              // per camera group (held IOP unchanged)
  std::vector<Eigen::Vector3d> points;  // per network point (fixed control unchanged), m
  // Covariance blocks, D = sigma0^2 N^-1 with the a priori sigma0 = 1 (zero for held blocks):
  std::vector<Eigen::Matrix<double, 6, 6>> photo_covariance;  // EopIndex order
  std::vector<Eigen::Matrix3d> point_covariance;              // m^2
  std::vector<Eigen::MatrixXd> iop_covariance;  // per group, estimate_iop x estimate_iop
  double sigma0_hat = 0.0;  // NaN when redundancy == 0
  int redundancy = 0;       // 2 n_obs + 3 n_weighted_control - n_unknowns
  int num_unknowns = 0;
  int iterations = 0;
  double weighted_ssr = 0.0;  // e^T P e at the solution
  // Per network observation: corrected measured - model at the estimate, mm.
  std::vector<Eigen::Vector2d> residuals_mm;
  // Per network point: prior - estimate for weighted control, else zero, m.
  std::vector<Eigen::Vector3d> control_residuals_m;
};

// d(model - ideal)/d iop of one observation (row-major 2x9, IopIndex order): the design-matrix
// columns of the IOP unknowns in a self-calibration, for e = ideal(measured; iop) - model(iop).
// m = RotationMatrix of eop. The point must be in front of the camera.
void IopJacobian(const double* iop,
                 const double* eop,
                 const Eigen::Matrix3d& m,
                 const double* point,
                 const PhotoPoint& measured,
                 double* d_iop);

// Throws GeometryError for a datum (gauge) defect or any rank-deficient normal matrix (naming
// the undetermined photos / points / IOP), a point behind a photo, divergence; InputError for bad
// indices or sigmas in the network.
BundleLessResult BundleAdjustLess(const Network& network, const BundleLessOptions& options = {});

}  // namespace collinear

#endif  // COLLINEAR_ESTIMATION_BUNDLE_LESS_H_
