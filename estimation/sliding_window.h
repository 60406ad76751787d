// A sliding-window estimator over a time series: one state block per frame (a 3D point, point +
// velocity, ...), residuals on each frame's state (observations) and between consecutive states
// (motion priors), the last K frames kept. When a frame arrives beyond K the oldest is either
//   kMarginalize: linearised at the current estimate and eliminated into a prior on its
//                 neighbour (Schur complement of the information H = J^T J on the residuals that
//                 touch it, written as the linear residual  S (x - x0) + S^-T b  with S^T S the
//                 Schur complement and b the matching gradient, as basalt and VINS-Mono do), or
//   kFix:         dropped, the next state held at its estimate (cheaper, forgets its uncertainty).
// Every solve starts from the previous solution (the new state from its given initial value).
//
// The chain structure (residuals on one state or on two consecutive ones) keeps the prior on the
// oldest state only. For a linear-Gaussian model the window's estimates equal the batch
// estimates of all frames exactly; for nonlinear residuals they differ by the linearisation of
// the marginalised frames (sliding_window_test quantifies it for collinearity).
#ifndef COLLINEAR_ESTIMATION_SLIDING_WINDOW_H_
#define COLLINEAR_ESTIMATION_SLIDING_WINDOW_H_

#include <cstdint>
#include <deque>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace ceres {
class CostFunction;
class LossFunction;
}  // namespace ceres

namespace collinear {

struct SlidingWindowOptions {
  enum class Oldest { kMarginalize, kFix };
  int window_size = 5;                 // K frames kept, >= 2
  Oldest oldest = Oldest::kMarginalize;
  int max_iterations = 20;             // Levenberg-Marquardt iterations per frame
  double function_tolerance = 1e-12;   // relative cost change at convergence
  double gradient_tolerance = 1e-14;   // max norm of the gradient at convergence
  double parameter_tolerance = 1e-12;  // relative step size at convergence
  int num_threads = 1;                 // small problems: threads cost more than they save
  // Levenberg-Marquardt's first trust region (Ceres' default 1e4). A large one starts with
  // Gauss-Newton steps, which a window with very stiff residuals (track_smoother.h) needs: the
  // damping is scaled by diag(J^T J), which the stiff rows dominate.
  double initial_trust_region_radius = 1e4;

  bool Check(std::string* error) const;
};
const char* OldestPolicyName(SlidingWindowOptions::Oldest oldest);  // "marginalize", "fix"
SlidingWindowOptions::Oldest OldestPolicyFromName(const std::string& name);  // throws InputError

// The residuals that come with a frame. The window takes ownership of the cost and loss functions
// (a loss may be null; each loss object belongs to one term).
struct FrameTerms {
  struct Term {
    ceres::CostFunction* cost = nullptr;
    ceres::LossFunction* loss = nullptr;
  };
  int64_t t_ns = 0;
  Eigen::VectorXd initial_state;  // state_dim values
  std::vector<Term> unary;        // on this frame's state only
  Term to_previous;               // on (previous state, this state); ignored for the first frame
};

class SlidingWindow {
 public:
  SlidingWindow(int state_dim, const SlidingWindowOptions& options);  // throws InputError
  ~SlidingWindow();
  SlidingWindow(const SlidingWindow&) = delete;
  SlidingWindow& operator=(const SlidingWindow&) = delete;

  // Adds a frame, marginalises or fixes the oldest beyond the window size, and solves. Returns
  // false when the solve fails (the states keep the previous values).
  bool AddFrame(FrameTerms terms);

  int size() const { return static_cast<int>(frames_.size()); }
  int64_t frames_added() const { return frames_added_; }
  int state_dim() const { return state_dim_; }
  // State i of the window, 0 the oldest, size() - 1 the newest.
  Eigen::VectorXd State(int i) const;
  int64_t StateTime(int i) const;
  Eigen::VectorXd Newest() const { return State(size() - 1); }
  // Covariance of the newest state from the window's information (prior included), with the a
  // priori sigma0 = 1 of whitened residuals. Throws GeometryError when singular.
  Eigen::MatrixXd NewestCovariance() const;
  // Iterations and final cost of the last solve.
  int last_iterations() const { return last_iterations_; }
  double last_cost() const { return last_cost_; }

 private:
  struct Frame;
  void Marginalize();
  void Solve();

  int state_dim_;
  SlidingWindowOptions options_;
  std::deque<std::unique_ptr<Frame>> frames_;
  // The marginalisation prior on the oldest state: r = j (x - x0) + r0.
  bool has_prior_ = false;
  Eigen::MatrixXd prior_j_;
  Eigen::VectorXd prior_x0_;
  Eigen::VectorXd prior_r0_;
  bool oldest_fixed_ = false;
  int64_t frames_added_ = 0;
  int last_iterations_ = 0;
  double last_cost_ = 0.0;
};

}  // namespace collinear

#endif  // COLLINEAR_ESTIMATION_SLIDING_WINDOW_H_
