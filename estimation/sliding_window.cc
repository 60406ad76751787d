#include "estimation/sliding_window.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include <Eigen/Dense>
#include <ceres/ceres.h>

#include "estimation/errors.h"
#include "estimation/residuals.h"

namespace collinear {

bool SlidingWindowOptions::Check(std::string* error) const {
  auto fail = [error](const std::string& what) {
    if (error != nullptr) *error = what;
    return false;
  };
  if (window_size < 2) return fail("window_size must be >= 2");
  if (max_iterations < 1) return fail("max_iterations must be >= 1");
  if (!(function_tolerance >= 0.0)) return fail("function_tolerance must be >= 0");
  if (!(gradient_tolerance >= 0.0)) return fail("gradient_tolerance must be >= 0");
  if (!(parameter_tolerance >= 0.0)) return fail("parameter_tolerance must be >= 0");
  if (num_threads < 1) return fail("num_threads must be >= 1");
  if (!(initial_trust_region_radius > 0.0)) {
    return fail("initial_trust_region_radius must be > 0");
  }
  return true;
}

const char* OldestPolicyName(SlidingWindowOptions::Oldest oldest) {
  return oldest == SlidingWindowOptions::Oldest::kMarginalize ? "marginalize" : "fix";
}

SlidingWindowOptions::Oldest OldestPolicyFromName(const std::string& name) {
  if (name == "marginalize") return SlidingWindowOptions::Oldest::kMarginalize;
  if (name == "fix") return SlidingWindowOptions::Oldest::kFix;
  throw InputError("", 0, "oldest", "unknown policy '" + name + "' (marginalize, fix)");
}

struct SlidingWindow::Frame {
  struct OwnedTerm {
    std::unique_ptr<ceres::CostFunction> cost;
    std::unique_ptr<ceres::LossFunction> loss;
  };
  int64_t t_ns = 0;
  Eigen::VectorXd state;
  std::vector<OwnedTerm> unary;
  OwnedTerm to_previous;  // cost null for the first frame ever
};

namespace {

// One residual term over window states, linearised into rows of a dense Jacobian over the states
// listed in `columns` (window index -> column offset, -1 when the state is not a column).
struct TermRef {
  const ceres::CostFunction* cost;
  const ceres::LossFunction* loss;
  std::vector<const double*> blocks;
  std::vector<int> window_index;
};

// Appends J and r of the terms, with the loss applied to first order (J and r scaled by
// sqrt(rho'), which keeps the information positive semi-definite).
void Linearize(const std::vector<TermRef>& terms,
               const std::vector<int>& column_of_window_index,
               int num_columns,
               int state_dim,
               Eigen::MatrixXd* j,
               Eigen::VectorXd* r) {
  int rows = 0;
  for (const TermRef& t : terms) rows += t.cost->num_residuals();
  j->setZero(rows, num_columns);
  r->setZero(rows);
  int row = 0;
  for (const TermRef& t : terms) {
    const int m = t.cost->num_residuals();
    const int nb = static_cast<int>(t.blocks.size());
    std::vector<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> jac(nb);
    std::vector<double*> jac_ptr(nb);
    for (int b = 0; b < nb; ++b) {
      jac[b].resize(m, state_dim);
      jac_ptr[b] = jac[b].data();
    }
    Eigen::VectorXd res(m);
    if (!t.cost->Evaluate(t.blocks.data(), res.data(), jac_ptr.data())) {
      throw GeometryError("sliding window: a residual cannot be evaluated at the estimate");
    }
    double scale = 1.0;
    if (t.loss != nullptr) {
      double rho[3];
      t.loss->Evaluate(res.squaredNorm(), rho);
      scale = std::sqrt(std::max(0.0, rho[1]));
    }
    r->segment(row, m) = scale * res;
    for (int b = 0; b < nb; ++b) {
      const int col = column_of_window_index[t.window_index[b]];
      if (col >= 0) j->block(row, col, m, state_dim) += scale * jac[b];
    }
    row += m;
  }
}

}  // namespace

SlidingWindow::SlidingWindow(int state_dim, const SlidingWindowOptions& options)
    : state_dim_(state_dim), options_(options) {
  std::string error;
  if (state_dim < 1) throw InputError("", 0, "state_dim", "state_dim must be >= 1");
  if (!options.Check(&error)) throw InputError("", 0, "sliding_window", error);
}

SlidingWindow::~SlidingWindow() = default;

Eigen::VectorXd SlidingWindow::State(int i) const { return frames_.at(i)->state; }
int64_t SlidingWindow::StateTime(int i) const { return frames_.at(i)->t_ns; }

bool SlidingWindow::AddFrame(FrameTerms terms) {
  if (terms.initial_state.size() != state_dim_) {
    throw InputError("", 0, "initial_state",
                     "initial state has " + std::to_string(terms.initial_state.size()) +
                         " values, the window's state " + std::to_string(state_dim_));
  }
  auto frame = std::make_unique<Frame>();
  frame->t_ns = terms.t_ns;
  frame->state = terms.initial_state;
  for (auto& t : terms.unary) {
    frame->unary.push_back({std::unique_ptr<ceres::CostFunction>(t.cost),
                            std::unique_ptr<ceres::LossFunction>(t.loss)});
  }
  if (!frames_.empty() || frames_added_ > 0) {
    frame->to_previous.cost.reset(terms.to_previous.cost);
    frame->to_previous.loss.reset(terms.to_previous.loss);
  } else {
    delete terms.to_previous.cost;
    delete terms.to_previous.loss;
  }
  frames_.push_back(std::move(frame));
  ++frames_added_;
  if (size() > options_.window_size) {
    if (options_.oldest == SlidingWindowOptions::Oldest::kMarginalize) {
      Marginalize();
    } else {
      frames_.pop_front();
      oldest_fixed_ = true;
    }
  }
  const std::vector<Eigen::VectorXd> before = [&] {
    std::vector<Eigen::VectorXd> s;
    for (const auto& f : frames_) s.push_back(f->state);
    return s;
  }();
  try {
    Solve();
  } catch (const GeometryError&) {
    for (size_t i = 0; i < frames_.size(); ++i) frames_[i]->state = before[i];
    return false;
  }
  return true;
}

void SlidingWindow::Marginalize() {
  // Terms touching the oldest state x_m: its unary terms, the prior on it, and the next frame's
  // link to it. The Markov blanket is the next state x_b.
  Frame& m = *frames_[0];
  Frame& b = *frames_[1];
  const int d = state_dim_;
  std::vector<TermRef> terms;
  for (const auto& t : m.unary) terms.push_back({t.cost.get(), t.loss.get(), {m.state.data()}, {0}});
  if (b.to_previous.cost) {
    terms.push_back({b.to_previous.cost.get(),
                     b.to_previous.loss.get(),
                     {m.state.data(), b.state.data()},
                     {0, 1}});
  }
  std::unique_ptr<LinearPriorCost> prior;
  if (has_prior_) {
    prior = std::make_unique<LinearPriorCost>(std::vector<int>{d}, prior_j_, prior_x0_, prior_r0_);
    terms.push_back({prior.get(), nullptr, {m.state.data()}, {0}});
  }
  Eigen::MatrixXd j;
  Eigen::VectorXd r;
  Linearize(terms, {0, d}, 2 * d, d, &j, &r);
  const Eigen::MatrixXd h = j.transpose() * j;
  const Eigen::VectorXd g = j.transpose() * r;
  // Schur complement onto x_b; H_mm by its pseudo-inverse (an unobserved direction of x_m
  // carries no information to pass on).
  const Eigen::MatrixXd hmm = h.topLeftCorner(d, d);
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig_mm(hmm);
  const Eigen::VectorXd ev = eig_mm.eigenvalues();
  const double tol = 1e-12 * std::max(1.0, ev.cwiseAbs().maxCoeff());
  Eigen::VectorXd inv_ev(d);
  for (int i = 0; i < d; ++i) inv_ev[i] = ev[i] > tol ? 1.0 / ev[i] : 0.0;
  const Eigen::MatrixXd hmm_inv =
      eig_mm.eigenvectors() * inv_ev.asDiagonal() * eig_mm.eigenvectors().transpose();
  const Eigen::MatrixXd hbm = h.bottomLeftCorner(d, d);
  const Eigen::MatrixXd hs = h.bottomRightCorner(d, d) - hbm * hmm_inv * hbm.transpose();
  const Eigen::VectorXd gs = g.tail(d) - hbm * hmm_inv * g.head(d);
  // H* = V D V^T -> S = D^1/2 V^T, r0 = D^-1/2 V^T g*: r = S dx + r0 has S^T S = H*, S^T r0 = g*.
  Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig((hs + hs.transpose()) / 2.0);
  const Eigen::VectorXd dv = eig.eigenvalues();
  const double tol_s = 1e-12 * std::max(1.0, dv.cwiseAbs().maxCoeff());
  std::vector<int> keep;
  for (int i = 0; i < d; ++i) {
    if (dv[i] > tol_s) keep.push_back(i);
  }
  has_prior_ = !keep.empty();
  if (has_prior_) {
    prior_j_.resize(keep.size(), d);
    prior_r0_.resize(keep.size());
    for (size_t k = 0; k < keep.size(); ++k) {
      const Eigen::VectorXd v = eig.eigenvectors().col(keep[k]);
      const double s = std::sqrt(dv[keep[k]]);
      prior_j_.row(k) = s * v.transpose();
      prior_r0_[k] = v.dot(gs) / s;
    }
    prior_x0_ = b.state;
  }
  frames_.pop_front();
}

void SlidingWindow::Solve() {
  ceres::Problem::Options problem_options;
  problem_options.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  problem_options.loss_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(problem_options);
  for (size_t i = 0; i < frames_.size(); ++i) {
    Frame& f = *frames_[i];
    problem.AddParameterBlock(f.state.data(), state_dim_);
    for (auto& t : f.unary) problem.AddResidualBlock(t.cost.get(), t.loss.get(), f.state.data());
    if (i > 0 && f.to_previous.cost) {
      problem.AddResidualBlock(f.to_previous.cost.get(), f.to_previous.loss.get(),
                               frames_[i - 1]->state.data(), f.state.data());
    }
  }
  std::unique_ptr<LinearPriorCost> prior;
  if (has_prior_) {
    prior = std::make_unique<LinearPriorCost>(std::vector<int>{state_dim_}, prior_j_, prior_x0_,
                                              prior_r0_);
    problem.AddResidualBlock(prior.get(), nullptr, frames_[0]->state.data());
  }
  if (oldest_fixed_) problem.SetParameterBlockConstant(frames_[0]->state.data());
  ceres::Solver::Options options;
  options.linear_solver_type = ceres::DENSE_QR;
  options.max_num_iterations = options_.max_iterations;
  options.function_tolerance = options_.function_tolerance;
  options.gradient_tolerance = options_.gradient_tolerance;
  options.parameter_tolerance = options_.parameter_tolerance;
  options.num_threads = options_.num_threads;
  options.initial_trust_region_radius = options_.initial_trust_region_radius;
  options.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);
  if (!summary.IsSolutionUsable()) {
    throw GeometryError("sliding window solve failed: " + summary.message);
  }
  last_iterations_ = static_cast<int>(summary.iterations.size()) - 1;
  last_cost_ = summary.final_cost;
}

Eigen::MatrixXd SlidingWindow::NewestCovariance() const {
  const int k = size();
  if (k == 0) throw GeometryError("sliding window is empty");
  const int d = state_dim_;
  std::vector<TermRef> terms;
  for (int i = 0; i < k; ++i) {
    const Frame& f = *frames_[i];
    for (const auto& t : f.unary) terms.push_back({t.cost.get(), t.loss.get(), {f.state.data()}, {i}});
    if (i > 0 && f.to_previous.cost) {
      terms.push_back({f.to_previous.cost.get(),
                       f.to_previous.loss.get(),
                       {frames_[i - 1]->state.data(), f.state.data()},
                       {i - 1, i}});
    }
  }
  std::unique_ptr<LinearPriorCost> prior;
  if (has_prior_) {
    prior = std::make_unique<LinearPriorCost>(std::vector<int>{d}, prior_j_, prior_x0_, prior_r0_);
    terms.push_back({prior.get(), nullptr, {frames_[0]->state.data()}, {0}});
  }
  // A fixed oldest state is no unknown: no column.
  std::vector<int> column(k);
  int n = 0;
  for (int i = 0; i < k; ++i) {
    column[i] = (i == 0 && oldest_fixed_) ? -1 : n;
    if (column[i] >= 0) n += d;
  }
  Eigen::MatrixXd j;
  Eigen::VectorXd r;
  Linearize(terms, column, n, d, &j, &r);
  const Eigen::MatrixXd h = j.transpose() * j;
  Eigen::FullPivLU<Eigen::MatrixXd> lu(h);
  if (lu.rank() < n) throw GeometryError("sliding window: the newest state is not determined");
  return lu.inverse().bottomRightCorner(d, d);
}

}  // namespace collinear
