// The sliding window against a batch solve of all frames: equal for a linear-Gaussian model
// (marginalisation is exact there), close for the collinearity of a moving point.
#include "estimation/sliding_window.h"

#include <iostream>
#include <random>

#include <ceres/ceres.h>
#include <gtest/gtest.h>

#include "estimation/errors.h"
#include "estimation/network.h"
#include "estimation/residuals.h"
#include "tests/builder_fixtures.h"

namespace collinear {
namespace {

// A linear time series: x_k = x_{k-1} + w, w ~ N(0, 0.05^2 I); each frame observes some of the
// components of x_k directly (sigma 0.1).
struct LinearSeries {
  std::vector<std::vector<ParameterPriorCost::Component>> observations;
  Eigen::Vector3d walk_sigma = Eigen::Vector3d::Constant(0.05);
};

LinearSeries MakeLinearSeries(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  LinearSeries s;
  Eigen::Vector3d x(1.0, -2.0, 0.5);
  for (int k = 0; k < n; ++k) {
    x += 0.05 * Eigen::Vector3d(g(rng), g(rng), g(rng));
    std::vector<ParameterPriorCost::Component> obs;
    for (int i = 0; i < 3; ++i) {
      if (k > 0 && (k + i) % 3 == 2) continue;  // later frames see two of the three components
      obs.push_back({i, x[i] + 0.1 * g(rng), 0.1});
    }
    s.observations.push_back(obs);
  }
  return s;
}

// Batch solve of all frames; returns the states and the covariance of the last one.
std::vector<Eigen::VectorXd> SolveBatch(const std::vector<std::vector<ceres::CostFunction*>>& unary,
                                        const std::vector<ceres::CostFunction*>& links,
                                        std::vector<Eigen::VectorXd> states,
                                        Eigen::MatrixXd* last_covariance) {
  ceres::Problem problem;
  for (size_t k = 0; k < states.size(); ++k) {
    problem.AddParameterBlock(states[k].data(), static_cast<int>(states[k].size()));
    for (auto* c : unary[k]) problem.AddResidualBlock(c, nullptr, states[k].data());
    if (k > 0) problem.AddResidualBlock(links[k], nullptr, states[k - 1].data(), states[k].data());
  }
  ceres::Solver::Options options;
  options.linear_solver_type = ceres::DENSE_QR;
  options.max_num_iterations = 100;
  options.function_tolerance = 1e-16;
  options.gradient_tolerance = 1e-20;
  options.parameter_tolerance = 1e-16;
  ceres::Solver::Summary summary;
  ceres::Solve(options, &problem, &summary);
  EXPECT_TRUE(summary.IsSolutionUsable()) << summary.BriefReport();
  if (last_covariance != nullptr) {
    ceres::Covariance::Options co;
    co.algorithm_type = ceres::DENSE_SVD;
    ceres::Covariance cov(co);
    const double* last = states.back().data();
    const std::vector<std::pair<const double*, const double*>> blocks = {{last, last}};
    EXPECT_TRUE(cov.Compute(blocks, &problem));
    const int d = static_cast<int>(states.back().size());
    Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> c(d, d);
    cov.GetCovarianceBlock(last, last, c.data());
    *last_covariance = c;
  }
  return states;
}

TEST(SlidingWindow, MarginalisationEqualsBatchForALinearModel) {
  const int n = 20;
  const LinearSeries s = MakeLinearSeries(n, 1);
  SlidingWindowOptions options;
  options.window_size = 4;
  // Solved to machine precision, so that the comparison measures the marginalisation alone.
  options.max_iterations = 50;
  options.function_tolerance = 1e-16;
  options.gradient_tolerance = 1e-20;
  options.parameter_tolerance = 1e-16;
  SlidingWindow window(3, options);
  std::vector<Eigen::VectorXd> initial(n, Eigen::Vector3d::Zero());
  for (int k = 0; k < n; ++k) {
    FrameTerms terms;
    terms.t_ns = k * 100000000LL;
    terms.initial_state = k == 0 ? Eigen::VectorXd(Eigen::Vector3d::Zero()) : window.Newest();
    terms.unary.push_back({new ParameterPriorCost(3, s.observations[k]), nullptr});
    terms.to_previous = {RandomWalkPrior<3>::Create(s.walk_sigma), nullptr};
    ASSERT_TRUE(window.AddFrame(std::move(terms)));
    EXPECT_EQ(window.size(), std::min(k + 1, 4));
    EXPECT_EQ(window.StateTime(window.size() - 1), k * 100000000LL);

    // The batch of frames 0..k (it owns its own cost functions): every window state equals the
    // batch one.
    Eigen::MatrixXd batch_cov;
    std::vector<std::vector<ceres::CostFunction*>> u;
    std::vector<ceres::CostFunction*> l;
    for (int i = 0; i <= k; ++i) {
      u.push_back({new ParameterPriorCost(3, s.observations[i])});
      l.push_back(i == 0 ? nullptr : RandomWalkPrior<3>::Create(s.walk_sigma));
    }
    std::vector<Eigen::VectorXd> x0(initial.begin(), initial.begin() + k + 1);
    const std::vector<Eigen::VectorXd> batch = SolveBatch(u, l, x0, &batch_cov);
    for (int i = 0; i < window.size(); ++i) {
      const Eigen::VectorXd& b = batch[k + 1 - window.size() + i];
      // States ~1, sigmas ~0.05: 1e-8 is the solvers' convergence, not the marginalisation.
      EXPECT_LT((window.State(i) - b).norm(), 1e-8) << "frame " << k << " state " << i;
    }
    EXPECT_LT((window.NewestCovariance() - batch_cov).norm(), 1e-9 * batch_cov.norm());
  }
}

// A point moving at about 0.3 m/s through the room volume, seen by the four room cameras at
// 10 Hz with 0.3 px noise; state {X, Y, Z, VX, VY, VZ} with a constant-velocity prior.
struct MovingPoint {
  std::vector<Camera> cameras = testing::RoomCameras();
  std::vector<std::vector<std::pair<int, PhotoPoint>>> observations;  // per frame
  std::vector<Eigen::Vector3d> truth;
  double dt_s = 0.1;
  double sigma_mm = 0.3 * 0.0035;
};

MovingPoint MakeMovingPoint(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> g(0.0, 1.0);
  MovingPoint m;
  Eigen::Vector3d x(149.2, 246.0, 351.0), v(0.3, 0.2, -0.05);
  for (int k = 0; k < n; ++k) {
    v += 0.02 * Eigen::Vector3d(g(rng), g(rng), g(rng));  // white-noise acceleration
    x += v * m.dt_s;
    m.truth.push_back(x);
    std::vector<std::pair<int, PhotoPoint>> obs;
    for (int c = 0; c < 4; ++c) {
      PixelPoint px;
      if (m.cameras[c].ProjectToPixel(x, &px) != ProjectionStatus::kOk) continue;
      if (!m.cameras[c].InImage(px)) continue;
      px.c += 0.3 * g(rng);
      px.r += 0.3 * g(rng);
      obs.emplace_back(c, m.cameras[c].PixelToPhoto(px));
    }
    m.observations.push_back(obs);
  }
  return m;
}

std::vector<ceres::CostFunction*> FrameCosts(const MovingPoint& m, int k) {
  std::vector<ceres::CostFunction*> costs;
  for (const auto& [c, photo] : m.observations[k]) {
    const Eigen::Matrix2d w =
        ObservationSqrtInformation(m.cameras[c], photo, m.sigma_mm, WeightModel::kPropagated);
    costs.push_back(new CollinearityFixedCameraCost<6>(m.cameras[c].iop(), m.cameras[c].eop(),
                                                        photo, w));
  }
  return costs;
}

ceres::CostFunction* Link(const MovingPoint& m) {
  // Position residual of the discretised white-noise acceleration, velocity change 0.02 m/s.
  return ConstantVelocityPrior::Create(m.dt_s, 0.002, 0.02);
}

struct NonlinearRun {
  double max_ratio = 0.0;      // max over frames of |window - batch| / sigma_batch (position)
  double max_truth_ratio = 0.0;  // max over frames of |window - truth| / sigma_window
};

NonlinearRun RunNonlinear(SlidingWindowOptions::Oldest oldest, int n, int k_window) {
  const MovingPoint m = MakeMovingPoint(n, 7);
  SlidingWindowOptions options;
  options.window_size = k_window;
  options.oldest = oldest;
  SlidingWindow window(6, options);
  NonlinearRun run;
  std::vector<Eigen::VectorXd> batch_init;
  for (int k = 0; k < n; ++k) {
    FrameTerms terms;
    terms.t_ns = static_cast<int64_t>(k) * 100000000LL;
    Eigen::VectorXd x0(6);
    if (k == 0) {
      x0 << m.truth[0] + Eigen::Vector3d(0.05, -0.05, 0.05), 0.0, 0.0, 0.0;
    } else {
      x0 = window.Newest();
      x0.head(3) += m.dt_s * x0.tail(3);  // predicted
    }
    terms.initial_state = x0;
    batch_init.push_back(x0);
    for (auto* c : FrameCosts(m, k)) terms.unary.push_back({c, nullptr});
    terms.to_previous = {Link(m), nullptr};
    EXPECT_TRUE(window.AddFrame(std::move(terms)));
    if (k < 3) continue;
    std::vector<std::vector<ceres::CostFunction*>> u;
    std::vector<ceres::CostFunction*> l;
    for (int i = 0; i <= k; ++i) {
      u.push_back(FrameCosts(m, i));
      l.push_back(Link(m));
    }
    delete l[0];
    l[0] = nullptr;
    Eigen::MatrixXd cov;
    const std::vector<Eigen::VectorXd> batch = SolveBatch(u, l, batch_init, &cov);
    const Eigen::VectorXd d = window.Newest() - batch.back();
    const Eigen::MatrixXd wcov = window.NewestCovariance();
    for (int i = 0; i < 3; ++i) {
      run.max_ratio = std::max(run.max_ratio, std::abs(d[i]) / std::sqrt(cov(i, i)));
      run.max_truth_ratio = std::max(
          run.max_truth_ratio, std::abs(window.Newest()[i] - m.truth[k][i]) / std::sqrt(wcov(i, i)));
    }
  }
  return run;
}

TEST(SlidingWindow, MarginalisationAgreesWithBatchForCollinearity) {
  const NonlinearRun run = RunNonlinear(SlidingWindowOptions::Oldest::kMarginalize, 30, 5);
  std::cout << "marginalise K=5: max |window - batch| / sigma = " << run.max_ratio
            << ", max |window - truth| / sigma = " << run.max_truth_ratio << "\n";
  RecordProperty("max_window_batch_over_sigma", std::to_string(run.max_ratio));
  EXPECT_LT(run.max_ratio, 1e-4);  // measured 1.4e-6
  EXPECT_LT(run.max_truth_ratio, 4.5);
}

TEST(SlidingWindow, FixingTheOldestStaysConsistentWithTheTruth) {
  const NonlinearRun run = RunNonlinear(SlidingWindowOptions::Oldest::kFix, 30, 5);
  std::cout << "fix K=5: max |window - batch| / sigma = " << run.max_ratio
            << ", max |window - truth| / sigma = " << run.max_truth_ratio << "\n";
  RecordProperty("fix_max_window_batch_over_sigma", std::to_string(run.max_ratio));
  // Fixing forgets the oldest state's uncertainty: farther from the batch than marginalising,
  // still within a few sigmas.
  EXPECT_LT(run.max_ratio, 0.05);  // measured 3.2e-3
  EXPECT_LT(run.max_truth_ratio, 4.5);
}

TEST(SlidingWindow, BadOptionsAndStatesAreInputErrors) {
  SlidingWindowOptions options;
  options.window_size = 1;
  std::string error;
  EXPECT_FALSE(options.Check(&error));
  EXPECT_NE(error.find("window_size"), std::string::npos);
  EXPECT_THROW(SlidingWindow(3, options), InputError);
  SlidingWindow window(3, SlidingWindowOptions());
  FrameTerms terms;
  terms.initial_state = Eigen::VectorXd::Zero(2);
  EXPECT_THROW(window.AddFrame(std::move(terms)), InputError);
  EXPECT_EQ(OldestPolicyFromName("fix"), SlidingWindowOptions::Oldest::kFix);
  EXPECT_THROW(OldestPolicyFromName("drop"), InputError);
}

}  // namespace
}  // namespace collinear
