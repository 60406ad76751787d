#include "estimation/less.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include <Eigen/Eigenvalues>

#include "estimation/errors.h"

namespace collinear {

bool LessOptions::Check(std::string* error) const {
  if (max_iterations < 1) {
    *error = "max_iterations must be >= 1";
    return false;
  }
  if (!(tolerance_sigma > 0.0)) {
    *error = "tolerance_sigma must be > 0";
    return false;
  }
  if (max_growing_updates < 1) {
    *error = "max_growing_updates must be >= 1";
    return false;
  }
  if (!(rank_tolerance > 0.0 && rank_tolerance < 1.0)) {
    *error = "rank_tolerance must be in (0, 1)";
    return false;
  }
  return true;
}

namespace {

// 1 / sqrt(N_ii), or 0 for an unobserved parameter (caught by the pivot test).
Eigen::VectorXd JacobiScale(const Eigen::MatrixXd& n) {
  Eigen::VectorXd s(n.rows());
  for (int i = 0; i < n.rows(); ++i) s[i] = n(i, i) > 0.0 ? 1.0 / std::sqrt(n(i, i)) : 0.0;
  return s;
}

}  // namespace

void ThrowRankDefect(const Eigen::MatrixXd& n,
                     double rank_tolerance,
                     const ParameterNamer& namer,
                     const std::string& what) {
  const int u = static_cast<int>(n.rows());
  std::ostringstream msg;
  msg << what << ": the normal matrix is rank deficient, ";
  // Parameters that no observation touches.
  std::vector<int> unobserved;
  for (int i = 0; i < u; ++i) {
    if (!(n(i, i) > 0.0) || !std::isfinite(n(i, i))) unobserved.push_back(i);
  }
  if (!unobserved.empty()) {
    msg << "not observed at all:";
    for (size_t k = 0; k < unobserved.size() && k < 12; ++k) msg << " " << namer(unobserved[k]);
    if (unobserved.size() > 12) msg << " ... (" << unobserved.size() << " in all)";
    throw GeometryError(msg.str());
  }
  // The null space of the Jacobi-scaled matrix names the undetermined combinations.
  const Eigen::VectorXd s = JacobiScale(n);
  const Eigen::MatrixXd scaled = s.asDiagonal() * n * s.asDiagonal();
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(scaled);
  const Eigen::VectorXd& lambda = eig.eigenvalues();
  const double lmax = std::max(lambda.maxCoeff(), 1.0);
  int defect = 0;
  std::vector<double> weight(u, 0.0);
  for (int k = 0; k < u; ++k) {
    if (lambda[k] > rank_tolerance * lmax) continue;
    ++defect;
    for (int i = 0; i < u; ++i) weight[i] += eig.eigenvectors()(i, k) * eig.eigenvectors()(i, k);
  }
  if (defect == 0) defect = 1;  // the LDLT failed on a barely positive matrix
  msg << "rank " << (u - defect) << " of " << u << " (defect " << defect
      << "); not determined, in combination:";
  std::vector<int> order(u);
  for (int i = 0; i < u; ++i) order[i] = i;
  std::sort(order.begin(), order.end(), [&](int a, int b) { return weight[a] > weight[b]; });
  int listed = 0;
  for (int i : order) {
    if (weight[i] < 1e-3 || listed >= 12) break;
    msg << (listed ? ", " : " ") << namer(i);
    ++listed;
  }
  if (listed == 0) msg << " (ill-conditioned throughout)";
  throw GeometryError(msg.str());
}

NormalFactor::NormalFactor(const Eigen::MatrixXd& n,
                           double rank_tolerance,
                           const ParameterNamer& namer,
                           const std::string& what)
    : scale_(JacobiScale(n)) {
  const Eigen::MatrixXd scaled = scale_.asDiagonal() * n * scale_.asDiagonal();
  ldlt_.compute(scaled);
  bool ok = ldlt_.info() == Eigen::Success && scale_.minCoeff() > 0.0;
  if (ok) {
    const Eigen::VectorXd d = ldlt_.vectorD();
    ok = d.allFinite() && d.minCoeff() > rank_tolerance;
  }
  if (!ok) ThrowRankDefect(n, rank_tolerance, namer, what);
}

Eigen::VectorXd NormalFactor::Solve(const Eigen::VectorXd& c) const {
  return scale_.asDiagonal() * ldlt_.solve(scale_.asDiagonal() * c);
}

Eigen::MatrixXd NormalFactor::Inverse() const {
  const int u = size();
  Eigen::MatrixXd inv = ldlt_.solve(Eigen::MatrixXd::Identity(u, u));
  return scale_.asDiagonal() * inv * scale_.asDiagonal();
}

double EstimatedSigma0(double weighted_ssr, int redundancy) {
  if (redundancy <= 0) return std::numeric_limits<double>::quiet_NaN();
  return std::sqrt(weighted_ssr / redundancy);
}

GaussMarkovSolution SolveGaussMarkov(const Eigen::MatrixXd& a,
                                     const Eigen::VectorXd& y,
                                     const Eigen::MatrixXd& p,
                                     const ParameterNamer& namer,
                                     const std::string& what) {
  const int n = static_cast<int>(a.rows()), u = static_cast<int>(a.cols());
  if (y.size() != n || (p.size() != 0 && (p.rows() != n || p.cols() != n))) {
    throw GeometryError(what + ": inconsistent sizes of A, y and P");
  }
  if (n < u) {
    std::ostringstream msg;
    msg << what << ": " << n << " observations for " << u << " unknowns";
    throw GeometryError(msg.str());
  }
  const bool unit = p.size() == 0;
  // Eq. 2.3-2.4.
  const Eigen::MatrixXd pa = unit ? a : Eigen::MatrixXd(p * a);
  const Eigen::MatrixXd nmat = a.transpose() * pa;
  const Eigen::VectorXd c = pa.transpose() * y;
  const NormalFactor factor(nmat, 1e-10, namer, what);
  GaussMarkovSolution s;
  s.xi = factor.Solve(c);
  s.cofactor = factor.Inverse();
  s.residuals = y - a * s.xi;  // Eq. 2.5
  s.weighted_ssr = unit ? s.residuals.squaredNorm() : s.residuals.dot(p * s.residuals);
  s.redundancy = n - u;
  s.sigma0_hat = EstimatedSigma0(s.weighted_ssr, s.redundancy);  // Eq. 2.6
  return s;
}

IterationControl::IterationControl(const LessOptions& options, std::string what)
    : options_(options), what_(std::move(what)) {}

bool IterationControl::Step(double update_norm_sigma) {
  ++iterations_;
  if (!std::isfinite(update_norm_sigma)) {
    throw GeometryError(what_ + ": the update is not finite at iteration " +
                        std::to_string(iterations_));
  }
  if (update_norm_sigma <= options_.tolerance_sigma) return true;
  if (iterations_ > 1 && update_norm_sigma > last_norm_) {
    if (++growing_ >= options_.max_growing_updates) {
      std::ostringstream msg;
      msg << what_ << ": diverged (" << growing_ << " growing updates in a row, the last "
          << update_norm_sigma << " sigma at iteration " << iterations_
          << "); check the observations and the initial values";
      throw GeometryError(msg.str());
    }
  } else {
    growing_ = 0;
  }
  last_norm_ = update_norm_sigma;
  if (iterations_ >= options_.max_iterations) {
    std::ostringstream msg;
    msg << what_ << ": did not converge in " << iterations_ << " iterations (last update "
        << update_norm_sigma << " sigma, tolerance " << options_.tolerance_sigma << ")";
    throw GeometryError(msg.str());
  }
  return false;
}

LessSolution SolveLess(GaussMarkovProblem* problem,
                       const LessOptions& options,
                       const std::string& what) {
  std::string error;
  if (!options.Check(&error)) throw InputError("LESS options: " + error);
  const int n = problem->NumObservations(), u = problem->NumParameters();
  if (n < u) {
    std::ostringstream msg;
    msg << what << ": " << n << " observations for " << u << " unknowns";
    throw GeometryError(msg.str());
  }
  const ParameterNamer namer = [problem](int i) { return problem->ParameterName(i); };
  IterationControl control(options, what);
  Eigen::VectorXd y(n);
  Eigen::MatrixXd a(n, u);
  while (true) {
    problem->Linearize(&y, &a);
    const Eigen::MatrixXd nmat = a.transpose() * a;
    const Eigen::VectorXd c = a.transpose() * y;
    const NormalFactor factor(nmat, options.rank_tolerance, namer, what);
    const Eigen::VectorXd dx = factor.Solve(c);
    problem->Update(dx);
    const double norm = std::sqrt(std::max(0.0, dx.dot(c)));  // sqrt(dx^T N dx)
    if (control.Step(norm)) {
      LessSolution s;
      s.cofactor = factor.Inverse();
      s.residuals = y - a * dx;
      s.weighted_ssr = s.residuals.squaredNorm();
      s.redundancy = n - u;
      s.sigma0_hat = EstimatedSigma0(s.weighted_ssr, s.redundancy);
      s.iterations = control.iterations();
      return s;
    }
  }
}

}  // namespace collinear
