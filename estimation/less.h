// LESS: the least-squares Gauss-Markov engine shared by intersection, resection and bundle
// adjustment (Eq. 2.1-2.8).
//
//   y = A xi + e,  e ~ (0, sigma0^2 P^-1)
//   N = A^T P A,  c = A^T P y,  xi = N^-1 c,  e~ = y - A xi
//   sigma0_hat^2 = e~^T P e~ / r,  r = n - rank(A)
//   D{xi} = sigma0^2 N^-1 (a priori sigma0 = 1) or sigma0_hat^2 N^-1 (estimated)
//
// The non-linear models (collinearity) are solved by iterating the linearised model about the
// current estimate (y = observed - model, A = d model / d parameters) until the update is
// negligible. Every solver whitens its observations first (W y, W A with W^T W = P, see
// network.h), so that the engine works with P = I.
#ifndef COLLINEAR_ESTIMATION_LESS_H_
#define COLLINEAR_ESTIMATION_LESS_H_

#include <functional>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Cholesky>

namespace collinear {

// Iteration and rank control, shared by every LESS solver.
struct LessOptions {
  // Upper bound on the number of linearise-and-solve iterations; reaching it without convergence
  // is a GeometryError.
  int max_iterations = 20;
  // Convergence: the update dxi is negligible when its norm in the metric of the normal matrix,
  // sqrt(dxi^T N dxi), is below this (dimensionless, in units of the a priori sigma0). This bounds
  // every component: |dxi_i| <= tolerance_sigma * sigma(xi_i), so it is scale-free across metres,
  // radians and the IOP's mm^-k.
  double tolerance_sigma = 1e-6;
  // Divergence: this many consecutive growing updates (after the first iteration) is a
  // GeometryError.
  int max_growing_updates = 3;
  // Rank check: a pivot of the Jacobi-scaled normal matrix (unit diagonal) below this is a rank
  // defect (dimensionless).
  double rank_tolerance = 1e-10;

  bool Check(std::string* error) const;
};

// Names parameter i of a solve, for messages ("point P7 X", "photo IMG_3 kappa").
using ParameterNamer = std::function<std::string(int)>;

// A factorised symmetric positive definite normal matrix N, after the rank check. Factors the
// Jacobi-scaled matrix S N S (S = diag(N)^-1/2) so that the pivot test is scale-free.
class NormalFactor {
 public:
  // Throws GeometryError naming the undetermined parameters (via `namer`) when N is rank
  // deficient; `what` names the solve ("intersection", "resection of CAM0", ...).
  NormalFactor(const Eigen::MatrixXd& n,
               double rank_tolerance,
               const ParameterNamer& namer,
               const std::string& what);

  Eigen::VectorXd Solve(const Eigen::VectorXd& c) const;
  // N^-1, the cofactor matrix of the estimate.
  Eigen::MatrixXd Inverse() const;
  int size() const { return static_cast<int>(scale_.size()); }

 private:
  Eigen::VectorXd scale_;
  Eigen::LDLT<Eigen::MatrixXd> ldlt_;
};

// Throws GeometryError for a rank-deficient N (not factorisable, or a pivot of the Jacobi-scaled
// matrix below rank_tolerance), naming the parameters of its null space. Used by NormalFactor and
// by the fixed-size and sparse paths once they have found a defect.
[[noreturn]] void ThrowRankDefect(const Eigen::MatrixXd& n,
                                  double rank_tolerance,
                                  const ParameterNamer& namer,
                                  const std::string& what);

// sqrt(weighted_ssr / redundancy), or NaN when redundancy == 0 (the reference variance is then
// not estimable; callers document the NaN).
double EstimatedSigma0(double weighted_ssr, int redundancy);

// The solution of one linear Gauss-Markov model.
struct GaussMarkovSolution {
  Eigen::VectorXd xi;           // estimate
  Eigen::MatrixXd cofactor;     // N^-1: D{xi} with the a priori sigma0 = 1
  Eigen::VectorXd residuals;    // e~ = y - A xi (observation units)
  double weighted_ssr = 0.0;    // e~^T P e~
  int redundancy = 0;           // n - rank(A) (= n - u after the rank check)
  double sigma0_hat = 0.0;      // NaN when redundancy == 0

  // D{xi} with the a priori sigma0.
  Eigen::MatrixXd Dispersion(double sigma0_a_priori = 1.0) const {
    return sigma0_a_priori * sigma0_a_priori * cofactor;
  }
  // D{xi} with the estimated sigma0_hat (NaN when redundancy == 0).
  Eigen::MatrixXd EstimatedDispersion() const { return sigma0_hat * sigma0_hat * cofactor; }
};

// Eq. 2.1-2.8 for a linear model. p is the weight matrix (n x n); pass an empty matrix for P = I.
// Throws GeometryError when the model has fewer observations than unknowns or N is rank
// deficient.
GaussMarkovSolution SolveGaussMarkov(const Eigen::MatrixXd& a,
                                     const Eigen::VectorXd& y,
                                     const Eigen::MatrixXd& p,
                                     const ParameterNamer& namer,
                                     const std::string& what);

// A non-linear least-squares model in whitened form: observations y(x) = W (observed - model(x)),
// design matrix A = W d model / dx.
class GaussMarkovProblem {
 public:
  virtual ~GaussMarkovProblem() = default;
  virtual int NumParameters() const = 0;
  virtual int NumObservations() const = 0;
  // Linearises at the current estimate: fills whitened y (NumObservations) and A
  // (NumObservations x NumParameters). Throws GeometryError when the model cannot be evaluated
  // (a point behind a camera).
  virtual void Linearize(Eigen::VectorXd* y, Eigen::MatrixXd* a) = 0;
  // x <- x + dx.
  virtual void Update(const Eigen::VectorXd& dx) = 0;
  virtual std::string ParameterName(int i) const = 0;
};

// Keeps the iteration honest: counts, detects convergence, growing updates and non-finite
// updates, and throws GeometryError with `what` in the message.
class IterationControl {
 public:
  IterationControl(const LessOptions& options, std::string what);
  // Call once per solved update with sqrt(dx^T N dx). Returns true when converged; throws on
  // divergence, a non-finite update or too many iterations.
  bool Step(double update_norm_sigma);
  int iterations() const { return iterations_; }

 private:
  LessOptions options_;
  std::string what_;
  int iterations_ = 0;
  int growing_ = 0;
  double last_norm_ = 0.0;
};

struct LessSolution {
  Eigen::MatrixXd cofactor;   // N^-1 at the solution: D{xi} with the a priori sigma0 = 1
  Eigen::VectorXd residuals;  // whitened residuals W (observed - model) at the solution
  double weighted_ssr = 0.0;  // residuals^T residuals
  int redundancy = 0;         // NumObservations - NumParameters
  double sigma0_hat = 0.0;    // NaN when redundancy == 0
  int iterations = 0;
};

// Iterates the linearised model to convergence (Eq. 2.1-2.8 per step). The problem holds the
// estimate. The residuals and N are those of the last linearisation, predicted to the final
// estimate (e~ = y - A dx), exact to second order in the last, negligible, update.
LessSolution SolveLess(GaussMarkovProblem* problem,
                       const LessOptions& options,
                       const std::string& what);

}  // namespace collinear

#endif  // COLLINEAR_ESTIMATION_LESS_H_
