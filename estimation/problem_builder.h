// The Ceres problem builder for photogrammetric networks: bundle adjustment, resection,
// intersection and self-calibration of a Network (network.h) through one code path.
//
// Three layers as in COLMAP: the scene data (Network) knows nothing of Ceres; the residuals are
// header-only functors (residuals.h); this builder exposes SolveOptions (how to solve) and an
// AdjustmentConfig (what is free, how the datum is fixed, which IOP are shared) and hides the
// Ceres problem in problem_builder.cc.
//
// Statistics (Eq. 2.1-2.8). The residuals are whitened by the a priori weights, so the a priori
// reference variance sigma0^2 is 1 and Ceres' covariance is the cofactor matrix Q = N^-1. With
//   n = 2 (active observations) + (prior rows: weighted control, parameter priors)
//   u = free parameters (tangent dimension of every non-constant block)
// the redundancy is n - u (the datum is fixed, so A has full rank u) and
//   sigma0_hat^2 = e^T P e / (n - u) = 2 F / (n - u),
// F the final *non-robustified* cost. Dispersions: D = sigma0^2 Q (a priori) and
// sigma0_hat^2 Q (a posteriori).
#ifndef COLLINEAR_ESTIMATION_PROBLEM_BUILDER_H_
#define COLLINEAR_ESTIMATION_PROBLEM_BUILDER_H_

#include <bitset>
#include <functional>
#include <map>
#include <set>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "estimation/network.h"
#include "estimation/parameter_prior.h"

namespace collinear {

// ---- enums with string helpers (shared by flags and configuration files) ----

enum class LossKind { kNone, kHuber, kCauchy, kTukey };
const char* LossKindName(LossKind kind);  // "none", "huber", "cauchy", "tukey"
LossKind LossKindFromName(const std::string& name);  // throws InputError

enum class LinearSolverChoice {
  kAuto,                  // by size and structure, see SolveOptions::dense_max_photos
  kDenseQr,               // small problems without points to eliminate
  kDenseSchur,            // a few photos, points eliminated
  kSparseSchur,           // networks: points eliminated, SuiteSparse on the reduced camera system
  kSparseNormalCholesky,  // large problems without points to eliminate
};
const char* LinearSolverChoiceName(LinearSolverChoice choice);  // "auto", "dense_qr", ...
LinearSolverChoice LinearSolverChoiceFromName(const std::string& name);  // throws InputError

enum class CovarianceChoice {
  kAuto,       // DENSE_SVD up to SolveOptions::dense_covariance_max_parameters, else SPARSE_QR
  kDenseSvd,   // ceres::DENSE_SVD
  kSparseQr,   // ceres::SPARSE_QR (SuiteSparse)
};
const char* CovarianceChoiceName(CovarianceChoice choice);  // "auto", "dense_svd", "sparse_qr"
CovarianceChoice CovarianceChoiceFromName(const std::string& name);  // throws InputError

// One line of solver progress, reported after every iteration.
struct IterationProgress {
  int iteration = 0;
  double cost = 0.0;               // half the (robustified) weighted sum of squares
  double step_norm = 0.0;          // norm of the step, parameter units
  double gradient_max_norm = 0.0;  // max norm of the gradient
  double time_s = 0.0;             // wall time since the start of the solve, s
};

// How to solve. In-class defaults; Check() names a bad field.
struct SolveOptions {
  LinearSolverChoice linear_solver = LinearSolverChoice::kAuto;
  // kAuto: a dense solver for up to this many photos, Schur/sparse above.
  int dense_max_photos = 8;
  // kAuto without points to eliminate: DENSE_QR up to this many free parameters.
  int dense_max_parameters = 300;
  int num_threads = 2;        // Ceres threads for the solve and the covariance
  int max_iterations = 100;   // Levenberg-Marquardt iterations
  double function_tolerance = 1e-12;   // relative cost change at convergence
  double gradient_tolerance = 1e-14;   // max norm of the projected gradient at convergence
  double parameter_tolerance = 1e-12;  // relative step size at convergence
  LossKind loss = LossKind::kNone;     // on each 2D observation (squared norm of its block)
  // Loss scale in sigma units of the whitened residual: Huber is quadratic up to |W e| = scale.
  double loss_scale_sigma = 3.0;
  bool compute_covariance = true;
  CovarianceChoice covariance = CovarianceChoice::kAuto;
  int dense_covariance_max_parameters = 400;  // kAuto threshold, free parameters
  // Also compute, per observation, Q_vv = I - A_i Q A_i^T (2x2, whitened): the redundancy
  // numbers for data snooping (robust.h). Needs one more covariance block per observation.
  bool compute_redundancy = false;
  // Correlations with |rho| above this, among the IOP and EOP of a photo, are warned about.
  double correlation_warning_threshold = 0.95;
  // Called after every iteration when set (cost, step, time).
  std::function<void(const IterationProgress&)> progress;

  bool Check(std::string* error) const;
};

using IopMask = std::bitset<kNumIop>;  // bit i set: IOP component i (IopIndex) is free
using EopMask = std::bitset<kNumEop>;  // bit i set: EOP component i (EopIndex) is free
// "f,xo,yo,k1,k2" -> mask; "all" and "none" too. Throws InputError naming the bad entry.
IopMask IopMaskFromNames(const std::string& names);
EopMask EopMaskFromNames(const std::string& names);
std::string IopMaskNames(const IopMask& mask);  // "f,xo,yo" or "none"

enum class DatumKind {
  // Control as the network says: kFixedControl points held, kWeightedControl points with their
  // sigmas as priors; held EOP components and parameter priors also contribute.
  kControl,
  // A minimal constraint: all EOP of minimal_datum_photo held and, for the scale, the coordinate
  // of minimal_scale_photo's perspective centre along the largest component of its baseline to
  // the first. Control points become unknowns (their coordinates only initial values).
  kMinimalConstraint,
};
const char* DatumKindName(DatumKind kind);  // "control", "minimal"
DatumKind DatumKindFromName(const std::string& name);  // throws InputError

// A prior value +- sigma on a subset of the components of one block.
struct ParameterPrior {
  enum class Block { kIop, kEop, kPoint };
  Block block = Block::kEop;
  int index = 0;  // camera group (kIop; the photo when IOP are not shared), photo, or point
  std::vector<PriorComponent> components;
};

// What is estimated and how the datum is defined.
struct AdjustmentConfig {
  // IOP components estimated for every IOP block (none: IOP held, each photo keeping its own).
  IopMask free_iop;
  std::map<int, IopMask> free_iop_by_group;  // overrides free_iop per camera group
  // One IOP block per camera group (Network::photo_camera_group); false: one per photo.
  bool share_iop = true;
  EopMask free_eop = EopMask().set();        // EOP components estimated for every photo
  std::map<int, EopMask> free_eop_by_photo;  // overrides free_eop per photo
  std::set<int> fixed_points;   // unknown points (kUnknown) held at their values
  DatumKind datum = DatumKind::kControl;
  int minimal_datum_photo = 0;  // kMinimalConstraint: photo whose EOP are all held
  int minimal_scale_photo = 1;  // kMinimalConstraint: photo whose centre fixes the scale
  // Camera::iop_sigma / eop_sigma of the network's photos as priors on their free components.
  bool rig_sigmas_as_priors = false;
  std::vector<ParameterPrior> priors;
  // Observations left out (indices into Network::observations): data snooping's rejections.
  std::set<int> excluded_observations;

  bool Check(std::string* error) const;
  IopMask FreeIop(int group) const;
  EopMask FreeEop(int photo) const;
};

// Per observation after the adjustment.
struct ObservationResidual {
  int observation = -1;                          // index into Network::observations
  Eigen::Vector2d e_mm = Eigen::Vector2d::Zero();  // CorrectPhoto(measured) - collinearity, mm
  Eigen::Vector2d whitened = Eigen::Vector2d::Zero();  // W e (sigma units)
  // Q_vv = I - A_i Q A_i^T of the whitened residual (SolveOptions::compute_redundancy): its
  // diagonal are the redundancy numbers r_i of x and y (they sum to the redundancy over all rows).
  Eigen::Matrix2d qvv = Eigen::Matrix2d::Zero();
  bool has_qvv = false;
};

struct AdjustmentResult {
  Network network;  // the input with adjusted IOP, EOP and points
  // Solver.
  bool converged = false;
  int iterations = 0;
  double initial_cost = 0.0;  // Ceres cost (robustified), half the weighted sum of squares
  double final_cost = 0.0;
  double solve_time_s = 0.0;
  std::string linear_solver;  // the solver used, e.g. "DENSE_SCHUR"
  std::string solver_report;  // ceres::Solver::Summary::BriefReport()
  // Statistics (see the top of this file).
  int num_observations = 0;   // active 2D observations
  int num_prior_rows = 0;     // weighted control and parameter prior rows
  int num_parameters = 0;     // free parameters u
  int redundancy = 0;         // 2 num_observations + num_prior_rows - num_parameters
  double weighted_sum_of_squares = 0.0;  // e^T P e, not robustified, priors included
  double sigma0_hat = 0.0;    // a posteriori sigma0; 0 when redundancy is 0
  // Covariances with the a priori sigma0 = 1 (multiply by sigma0_hat^2 for the a posteriori
  // ones), rows and columns of held components zero. Empty when compute_covariance is false.
  bool has_covariance = false;
  std::vector<int> iop_block_of_photo;  // IOP block index of each photo, -1 when IOP held
  std::vector<Eigen::Matrix<double, kNumIop, kNumIop>> iop_covariance;  // per IOP block
  std::vector<Eigen::Matrix<double, kNumEop, kNumEop>> eop_covariance;  // per photo
  std::vector<Eigen::Matrix<double, kNumIop, kNumEop>> iop_eop_covariance;  // per photo
  std::vector<Eigen::Matrix3d> point_covariance;                          // per point
  std::vector<ObservationResidual> residuals;  // one per active observation
  std::vector<std::string> warnings;           // also logged

  // Sigmas: a priori (sigma0 = 1) or a posteriori (sigma0_hat), 0 for held components.
  Iop IopSigma(int photo, bool a_posteriori) const;
  Eop EopSigma(int photo, bool a_posteriori) const;
  Eigen::Vector3d PointSigma(int point, bool a_posteriori) const;
  // Correlation matrix of the 15 parameters {iop[9], eop[6]} of a photo; rows of held
  // components are zero (with 1 on the diagonal).
  Eigen::Matrix<double, kNumIop + kNumEop, kNumIop + kNumEop> PhotoCorrelation(int photo) const;
};

// Throws GeometryError when the held and weighted parameters leave any of the 7 degrees of
// freedom of a similarity transformation (translation, rotation, scale) of the network free,
// saying which; InputError for indices out of range or a bad config.
void CheckDatum(const Network& network, const AdjustmentConfig& config);

// Builds the Ceres problem, solves it, and computes the statistics and covariances. Throws
// InputError for a bad config or network, GeometryError for a missing datum, a failed solve or a
// rank-deficient normal matrix.
AdjustmentResult Adjust(const Network& network,
                        const AdjustmentConfig& config,
                        const SolveOptions& options);

}  // namespace collinear

#endif  // COLLINEAR_ESTIMATION_PROBLEM_BUILDER_H_
