// The sliding-window track smoother against the truth of synthetic trajectories projected exactly
// into the room rig (configs/room_rig.yaml) with Gaussian pixel noise, against per-frame
// intersection, against a batch Ceres solve of the same problem built independently here, and
// against the Monte Carlo scatter of trajectories drawn from its own motion model.
#include "estimation/track_smoother.h"

#include <cmath>
#include <functional>
#include <iostream>
#include <memory>
#include <random>

#include <ceres/ceres.h>
#include <gtest/gtest.h>

#include "estimation/errors.h"
#include "estimation/intersection.h"
#include "estimation/residuals.h"
#include "estimation/rig_io.h"
#include "tests/test_support.h"

namespace collinear {
namespace {

constexpr double kDt = 1.0 / 30.0;  // s
constexpr int64_t kDtNs = 33333333;
const Eigen::Vector3d kCentre(149.8, 246.7, 351.4);  // middle of the room volume, m

Rig RoomRig() { return ReadRig(testing::ConfigPath("room_rig.yaml")); }

// A smooth trajectory through the room volume: speeds up to ~0.5 m/s, accelerations ~1 m/s^2.
Eigen::Vector3d Smooth(double t) {
  return kCentre + Eigen::Vector3d(0.30 * std::sin(1.3 * t), 0.25 * std::sin(1.7 * t + 0.5),
                                   0.15 * std::sin(2.1 * t + 1.0));
}

// Exact projections of X + offset(camera) into the listed cameras, plus N(0, sigma_px^2) noise.
std::vector<SmootherObservation> Observe(
    const Rig& rig, const Eigen::Vector3d& x, double sigma_px, std::mt19937* rng,
    const std::vector<int>& cameras = {0, 1, 2, 3},
    const std::function<Eigen::Vector3d(int)>& offset = nullptr) {
  std::normal_distribution<double> g(0.0, sigma_px);
  std::vector<SmootherObservation> obs;
  for (int c : cameras) {
    const Eigen::Vector3d p = offset ? Eigen::Vector3d(x + offset(c)) : x;
    PixelPoint px;
    if (rig.cameras[c].ProjectToPixel(p, &px) != ProjectionStatus::kOk) continue;
    if (!rig.cameras[c].InImage(px)) continue;
    SmootherObservation o;
    o.camera = c;
    o.pixel = {px.c + g(*rng), px.r + g(*rng)};
    o.sigma_px = sigma_px;
    obs.push_back(o);
  }
  return obs;
}

// Per-frame intersection: the baseline.
Eigen::Vector3d IntersectFrame(const Rig& rig, const std::vector<SmootherObservation>& obs) {
  std::vector<IntersectionObservation> io;
  for (const SmootherObservation& o : obs) {
    const Camera& cam = rig.cameras[o.camera];
    io.push_back({o.camera, cam.PixelToPhoto(o.pixel), o.sigma_px * cam.pixel_size_mm()});
  }
  return IntersectPoint(rig, io).point;
}

// Independent batch model: one 3D point per frame, plain collinearity (residuals.h), the start
// velocity and second-difference terms written out here with autodiff.
struct StartVelocity {
  double inv;  // 1 / (sigma_v0 dt)
  template <typename T>
  bool operator()(const T* x0, const T* x1, T* r) const {
    for (int i = 0; i < 3; ++i) r[i] = (x1[i] - x0[i]) * T(inv);
    return true;
  }
};
struct SecondDifference {
  double dt1, dt2, sigma_a;
  template <typename T>
  bool operator()(const T* x0, const T* x1, const T* x2, T* r) const {
    for (int i = 0; i < 3; ++i) {
      const T accel = ((x2[i] - x1[i]) / T(dt2) - (x1[i] - x0[i]) / T(dt1)) / T(0.5 * (dt1 + dt2));
      r[i] = accel / T(sigma_a);
    }
    return true;
  }
};

struct BatchResult {
  std::vector<Eigen::Vector3d> points;
  Eigen::Matrix3d last_covariance;
};

BatchResult SolveBatch(const Rig& rig, const std::vector<int64_t>& t_ns,
                       const std::vector<std::vector<SmootherObservation>>& frames,
                       const std::vector<Eigen::Vector3d>& initial,
                       const TrackSmootherOptions& options) {
  const int n = static_cast<int>(frames.size());
  std::vector<Eigen::Vector3d> x = initial;
  ceres::Problem problem;
  for (int k = 0; k < n; ++k) {
    problem.AddParameterBlock(x[k].data(), 3);
    for (const SmootherObservation& o : frames[k]) {
      const Camera& cam = rig.cameras[o.camera];
      const PhotoPoint photo = cam.PixelToPhoto(o.pixel);
      const Eigen::Matrix2d w = ObservationSqrtInformation(
          cam, photo, o.sigma_px * cam.pixel_size_mm(), WeightModel::kPropagated);
      problem.AddResidualBlock(new CollinearityFixedCameraCost<3>(cam.iop(), cam.eop(), photo, w),
                               nullptr, x[k].data());
    }
    if (k == 1) {
      const double dt = (t_ns[1] - t_ns[0]) * 1e-9;
      problem.AddResidualBlock(
          new ceres::AutoDiffCostFunction<StartVelocity, 3, 3, 3>(
              new StartVelocity{1.0 / (options.initial_velocity_sigma_mps * dt)}),
          nullptr, x[0].data(), x[1].data());
    }
    if (k >= 2) {
      const double dt1 = (t_ns[k - 1] - t_ns[k - 2]) * 1e-9, dt2 = (t_ns[k] - t_ns[k - 1]) * 1e-9;
      problem.AddResidualBlock(new ceres::AutoDiffCostFunction<SecondDifference, 3, 3, 3, 3>(
                                   new SecondDifference{dt1, dt2, options.accel_sigma_mps2}),
                               nullptr, x[k - 2].data(), x[k - 1].data(), x[k].data());
    }
  }
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_QR;
  so.max_num_iterations = 100;
  so.function_tolerance = 1e-16;
  so.gradient_tolerance = 1e-20;
  so.parameter_tolerance = 1e-16;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  EXPECT_TRUE(summary.IsSolutionUsable()) << summary.BriefReport();
  ceres::Covariance::Options co;
  co.algorithm_type = ceres::DENSE_SVD;
  ceres::Covariance cov(co);
  const double* last = x.back().data();
  const std::vector<std::pair<const double*, const double*>> blocks = {{last, last}};
  EXPECT_TRUE(cov.Compute(blocks, &problem));
  BatchResult result;
  Eigen::Matrix<double, 3, 3, Eigen::RowMajor> c;
  cov.GetCovarianceBlock(last, last, c.data());
  result.last_covariance = c;
  result.points = x;
  return result;
}

TrackSmootherOptions Precise(TrackSmootherOptions o) {
  // Solved to machine precision, so that comparisons measure the model, not the convergence.
  o.max_iterations = 50;
  o.function_tolerance = 1e-16;
  o.gradient_tolerance = 1e-20;
  o.parameter_tolerance = 1e-16;
  return o;
}

TEST(TrackSmoother, OptionsCheckNamesTheBadField) {
  std::string error;
  EXPECT_TRUE(TrackSmootherOptions().Check(&error));
  TrackSmootherOptions o;
  o.window = 1;
  EXPECT_FALSE(o.Check(&error));
  EXPECT_NE(error.find("window"), std::string::npos);
  o = TrackSmootherOptions();
  o.accel_sigma_mps2 = 0.0;
  EXPECT_FALSE(o.Check(&error));
  EXPECT_NE(error.find("accel_sigma_mps2"), std::string::npos);
  o = TrackSmootherOptions();
  o.link_sigma_m = -1.0;
  EXPECT_FALSE(o.Check(&error));
  EXPECT_NE(error.find("link_sigma_m"), std::string::npos);
  o = TrackSmootherOptions();
  o.max_gap_s = std::nan("");
  EXPECT_FALSE(o.Check(&error));
  EXPECT_NE(error.find("max_gap_s"), std::string::npos);
  o = TrackSmootherOptions();
  o.window = 0;
  EXPECT_THROW(TrackSmoother(RoomRig(), o), InputError);
  EXPECT_EQ(SmootherKindFromName("window"), SmootherKind::kWindow);
  EXPECT_EQ(SmootherKindFromName("none"), SmootherKind::kNone);
  EXPECT_STREQ(SmootherKindName(SmootherKind::kWindow), "window");
  EXPECT_THROW(SmootherKindFromName("kalman"), InputError);
}

TEST(TrackSmoother, RejectsBadInput) {
  const Rig rig = RoomRig();
  TrackSmoother s(rig, TrackSmootherOptions());
  std::mt19937 rng(3);
  std::vector<SmootherObservation> obs = Observe(rig, kCentre, 0.3, &rng);
  ASSERT_TRUE(s.AddFrame(0, obs).has_estimate);
  EXPECT_THROW(s.AddFrame(0, obs), InputError);  // not after the previous frame
  std::vector<SmootherObservation> bad = obs;
  bad[0].camera = 7;
  EXPECT_THROW(s.AddFrame(kDtNs, bad), InputError);
  bad = obs;
  bad[1].sigma_px = 0.0;
  EXPECT_THROW(s.AddFrame(kDtNs, bad), InputError);
}

TEST(TrackSmoother, CostJacobiansMatchNumericDifferentiation) {
  const Rig rig = RoomRig();
  std::mt19937 rng(5);
  SmootherObservation o = Observe(rig, kCentre, 0.3, &rng, {2}).at(0);
  o.offset_m = Eigen::Vector3d(0.01, -0.02, 0.005);
  TrackSmootherOptions options;
  std::vector<std::unique_ptr<ceres::CostFunction>> costs;
  costs.emplace_back(
      track_smoother_internal::NewObservationCost(rig.cameras[2], o, WeightModel::kPropagated));
  costs.emplace_back(track_smoother_internal::NewLinkCost(0.03, 0.05, false, options));
  costs.emplace_back(track_smoother_internal::NewLinkCost(0.0, 0.05, true, options));
  costs.emplace_back(track_smoother_internal::NewFirstStateCost(1e-3));
  Eigen::VectorXd s0(6), s1(6);
  s0 << kCentre + Eigen::Vector3d(0.01, 0.02, -0.03), kCentre;
  s1 << kCentre + Eigen::Vector3d(0.03, 0.01, -0.02), kCentre + Eigen::Vector3d(0.011, 0.0, 0.0);
  for (size_t c = 0; c < costs.size(); ++c) {
    const ceres::CostFunction& cost = *costs[c];
    const int nb = static_cast<int>(cost.parameter_block_sizes().size());
    const int m = cost.num_residuals();
    const std::vector<Eigen::VectorXd> blocks = nb == 1 ? std::vector<Eigen::VectorXd>{s1}
                                                        : std::vector<Eigen::VectorXd>{s0, s1};
    std::vector<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> jac(nb);
    std::vector<double*> jp(nb);
    std::vector<const double*> bp(nb);
    for (int b = 0; b < nb; ++b) {
      jac[b].resize(m, 6);
      jp[b] = jac[b].data();
      bp[b] = blocks[b].data();
    }
    Eigen::VectorXd r(m);
    ASSERT_TRUE(cost.Evaluate(bp.data(), r.data(), jp.data()));
    for (int b = 0; b < nb; ++b) {
      const Eigen::MatrixXd numeric = testing::NumericJacobian(
          [&](const Eigen::VectorXd& x) {
            std::vector<const double*> p = bp;
            p[b] = x.data();
            Eigen::VectorXd out(m);
            EXPECT_TRUE(cost.Evaluate(p.data(), out.data(), nullptr));
            return out;
          },
          blocks[b]);
      EXPECT_LT((numeric - Eigen::MatrixXd(jac[b])).norm(), 1e-6 * (1.0 + numeric.norm()))
          << "cost " << c << " block " << b;
    }
  }
}

// With the window as long as the sequence (nothing dropped), every estimate equals the batch
// solve of the frames so far, through a frame with one camera, one with none and a gap of three
// frame intervals.
TEST(TrackSmoother, EqualsBatchSolveWhenNothingIsDropped) {
  const Rig rig = RoomRig();
  const int n = 24;
  TrackSmootherOptions options = Precise(TrackSmootherOptions());
  options.window = n;
  options.oldest = SlidingWindowOptions::Oldest::kFix;  // never reached
  TrackSmoother smoother(rig, options);
  std::mt19937 rng(11);
  std::vector<int64_t> t_ns;
  std::vector<std::vector<SmootherObservation>> frames;
  std::vector<Eigen::Vector3d> initial;
  int64_t t = 1000;
  for (int k = 0; k < n; ++k) {
    t += (k == 14 ? 3 : 1) * kDtNs;  // a gap: two frame sets lost
    std::vector<int> cams = {0, 1, 2, 3};
    if (k == 5) cams = {1};        // one camera
    if (k == 9) cams = {};         // none
    if (k == 12) cams = {0, 3};    // two
    const std::vector<SmootherObservation> obs = Observe(rig, Smooth(t * 1e-9), 0.5, &rng, cams);
    const SmootherEstimate est = smoother.AddFrame(t, obs);
    ASSERT_TRUE(est.has_estimate) << "frame " << k << " " << est.status;
    EXPECT_EQ(est.window_size, k + 1);
    t_ns.push_back(t);
    frames.push_back(obs);
    initial.push_back(kCentre);
    const BatchResult batch = SolveBatch(rig, t_ns, frames, initial, options);
    EXPECT_LT((est.xyz - batch.points.back()).norm(), 1e-6) << "frame " << k;
    EXPECT_LT((est.covariance - batch.last_covariance).norm(), 1e-4 * batch.last_covariance.norm())
        << "frame " << k;
    if (k >= 1) {
      ASSERT_TRUE(est.has_lag1);
      EXPECT_EQ(est.lag1_t_ns, t_ns[k - 1]);
      EXPECT_LT((est.lag1_xyz - batch.points[k - 1]).norm(), 1e-6) << "frame " << k;
    }
  }
  // Every smoothed state of the last window.
  options.output_smoothed = true;
  TrackSmoother again(rig, options);
  SmootherEstimate last;
  for (int k = 0; k < n; ++k) last = again.AddFrame(t_ns[k], frames[k]);
  const BatchResult batch = SolveBatch(rig, t_ns, frames, initial, options);
  ASSERT_EQ(last.smoothed_xyz.size(), static_cast<size_t>(n));
  for (int k = 0; k < n; ++k) {
    EXPECT_EQ(last.smoothed_t_ns[k], t_ns[k]);
    EXPECT_LT((last.smoothed_xyz[k] - batch.points[k]).norm(), 1e-6) << "state " << k;
  }
}

struct RmseRun {
  Eigen::Vector3d smoother_rms = Eigen::Vector3d::Zero();      // filtered newest, per axis, m
  Eigen::Vector3d lag1_rms = Eigen::Vector3d::Zero();          // lag-1 smoothed, per axis, m
  Eigen::Vector3d lag2_rms = Eigen::Vector3d::Zero();          // window state 2 frames back, m
  Eigen::Vector3d intersection_rms = Eigen::Vector3d::Zero();  // per axis, m
};

double Norm3(const Eigen::Vector3d& axis_rms) { return axis_rms.norm(); }  // 3D RMSE

RmseRun RunSmooth(int window, SlidingWindowOptions::Oldest oldest) {
  const Rig rig = RoomRig();
  TrackSmootherOptions options;
  options.window = window;
  options.oldest = oldest;
  // About the trajectory's RMS acceleration (0.36, 0.51, 0.47 m/s^2 on X, Y, Z).
  options.accel_sigma_mps2 = 0.5;
  options.output_smoothed = true;
  TrackSmoother smoother(rig, options);
  std::mt19937 rng(21);
  RmseRun run;
  int count = 0;
  const int n = 300, skip = 10;
  for (int k = 0; k < n; ++k) {
    const int64_t t = k * kDtNs;
    const Eigen::Vector3d truth = Smooth(t * 1e-9);
    const std::vector<SmootherObservation> obs = Observe(rig, truth, 0.5, &rng);
    const SmootherEstimate est = smoother.AddFrame(t, obs);
    EXPECT_TRUE(est.has_estimate);
    if (k < skip) continue;
    run.smoother_rms += (est.xyz - truth).cwiseAbs2();
    run.intersection_rms += (IntersectFrame(rig, obs) - truth).cwiseAbs2();
    run.lag1_rms += (est.lag1_xyz - Smooth(est.lag1_t_ns * 1e-9)).cwiseAbs2();
    const size_t i2 = est.smoothed_xyz.size() - 3;
    run.lag2_rms += (est.smoothed_xyz[i2] - Smooth(est.smoothed_t_ns[i2] * 1e-9)).cwiseAbs2();
    ++count;
  }
  run.smoother_rms = (run.smoother_rms / count).cwiseSqrt();
  run.intersection_rms = (run.intersection_rms / count).cwiseSqrt();
  run.lag1_rms = (run.lag1_rms / count).cwiseSqrt();
  run.lag2_rms = (run.lag2_rms / count).cwiseSqrt();
  return run;
}

// A smooth trajectory (30 Hz, 0.5 px, sigma_a set to its RMS acceleration), window of 5. At 30 Hz
// a frame interval's acceleration (sigma_a dt^2 = 0.56 mm) is comparable to a frame's
// intersection error (~1 mm per axis), so the prior helps the newest (filtered) estimate only
// modestly: measured 3D RMSE 0.87-0.88 of the intersection's (both policies); it helps the
// smoothed states behind it a lot: 0.53-0.54 one frame back, 0.52-0.53 two frames back. The test
// holds 0.92, 0.60 and 0.56, and every axis better than the intersection.
TEST(TrackSmoother, LowerRmseThanPerFrameIntersection) {
  for (auto oldest : {SlidingWindowOptions::Oldest::kMarginalize,
                      SlidingWindowOptions::Oldest::kFix}) {
    const RmseRun run = RunSmooth(5, oldest);
    std::cout << OldestPolicyName(oldest) << ": RMSE per axis (mm) filtered "
              << 1e3 * run.smoother_rms.transpose() << ", lag-1 " << 1e3 * run.lag1_rms.transpose()
              << ", lag-2 " << 1e3 * run.lag2_rms.transpose() << ", intersection "
              << 1e3 * run.intersection_rms.transpose() << "; 3D ratios to the intersection "
              << Norm3(run.smoother_rms) / Norm3(run.intersection_rms) << ", "
              << Norm3(run.lag1_rms) / Norm3(run.intersection_rms) << ", "
              << Norm3(run.lag2_rms) / Norm3(run.intersection_rms) << "\n";
    for (int i = 0; i < 3; ++i) {
      EXPECT_LT(run.smoother_rms[i], run.intersection_rms[i]) << "axis " << i;
      EXPECT_LT(run.lag1_rms[i], run.smoother_rms[i]) << "axis " << i;
    }
    EXPECT_LT(Norm3(run.smoother_rms), 0.92 * Norm3(run.intersection_rms));
    EXPECT_LT(Norm3(run.lag1_rms), 0.60 * Norm3(run.intersection_rms));
    EXPECT_LT(Norm3(run.lag2_rms), 0.56 * Norm3(run.intersection_rms));
  }
}

// Trajectories drawn from the smoother's own motion model (velocity N(0, 0.3^2) at the start,
// mean accelerations N(0, 2^2) per axis), 30 Hz, 0.5 px: the reported sigmas of the filtered and
// the lag-1 estimates agree with the Monte Carlo scatter within 20% on every axis.
TEST(TrackSmoother, SigmasAgreeWithMonteCarloScatter) {
  const Rig rig = RoomRig();
  TrackSmootherOptions options;
  options.window = 5;
  options.accel_sigma_mps2 = 2.0;
  options.initial_velocity_sigma_mps = 0.3;
  std::mt19937 rng(31);
  std::normal_distribution<double> g(0.0, 1.0);
  const int trials = 150, n = 20;
  Eigen::Vector3d z2 = Eigen::Vector3d::Zero(), z2_lag = Eigen::Vector3d::Zero();
  int count = 0;
  for (int trial = 0; trial < trials; ++trial) {
    TrackSmoother smoother(rig, options);
    Eigen::Vector3d x = kCentre;
    Eigen::Vector3d v = 0.3 * Eigen::Vector3d(g(rng), g(rng), g(rng));
    Eigen::Vector3d previous = x;
    for (int k = 0; k < n; ++k) {
      if (k > 0) {
        previous = x;
        x += v * kDt;
        v += 2.0 * kDt * Eigen::Vector3d(g(rng), g(rng), g(rng));
      }
      const SmootherEstimate est = smoother.AddFrame(k * kDtNs, Observe(rig, x, 0.5, &rng));
      ASSERT_TRUE(est.has_estimate);
      if (k < 2) continue;
      for (int i = 0; i < 3; ++i) {
        z2[i] += std::pow(est.xyz[i] - x[i], 2) / est.covariance(i, i);
        z2_lag[i] += std::pow(est.lag1_xyz[i] - previous[i], 2) / est.lag1_covariance(i, i);
      }
      ++count;
    }
  }
  const Eigen::Vector3d nrms = (z2 / count).cwiseSqrt();
  const Eigen::Vector3d nrms_lag = (z2_lag / count).cwiseSqrt();
  std::cout << "scatter / reported sigma per axis: filtered " << nrms.transpose() << ", lag-1 "
            << nrms_lag.transpose() << " (" << count << " estimates)\n";
  for (int i = 0; i < 3; ++i) {
    EXPECT_GT(nrms[i], 0.8) << "axis " << i;
    EXPECT_LT(nrms[i], 1.2) << "axis " << i;
    EXPECT_GT(nrms_lag[i], 0.8) << "axis " << i;
    EXPECT_LT(nrms_lag[i], 1.2) << "axis " << i;
  }
}

// A first frame with fewer than two cameras waits; frames with one or no camera are carried by
// the prior (the uncertainty grows while nothing is seen); a gap longer than max_gap_s restarts.
TEST(TrackSmoother, WaitsCarriesMissingCamerasAndRestartsAfterALongGap) {
  const Rig rig = RoomRig();
  TrackSmootherOptions options;
  options.max_gap_s = 0.3;
  TrackSmoother smoother(rig, options);
  std::mt19937 rng(41);
  auto truth = [](int k) { return Smooth(k * kDt); };
  SmootherEstimate est = smoother.AddFrame(0, Observe(rig, truth(0), 0.5, &rng, {2}));
  EXPECT_EQ(est.status, "waiting");
  EXPECT_FALSE(est.has_estimate);
  est = smoother.AddFrame(kDtNs, {});
  EXPECT_EQ(est.status, "waiting");
  EXPECT_FALSE(smoother.started());
  est = smoother.AddFrame(2 * kDtNs, Observe(rig, truth(2), 0.5, &rng));
  EXPECT_EQ(est.status, "ok");
  ASSERT_TRUE(est.has_estimate);
  EXPECT_FALSE(est.has_lag1);
  // The second frame of the track with one camera: the start velocity prior determines it.
  est = smoother.AddFrame(3 * kDtNs, Observe(rig, truth(3), 0.5, &rng, {1}));
  ASSERT_TRUE(est.has_estimate);
  for (int k = 4; k < 20; ++k) {
    est = smoother.AddFrame(k * kDtNs, Observe(rig, truth(k), 0.5, &rng));
    ASSERT_TRUE(est.has_estimate);
  }
  // Four frames with no camera: estimates from the prior, the covariance growing.
  double previous_trace = est.covariance.trace();
  for (int k = 20; k < 24; ++k) {
    est = smoother.AddFrame(k * kDtNs, {});
    ASSERT_TRUE(est.has_estimate) << k;
    EXPECT_EQ(est.num_observations, 0);
    EXPECT_GT(est.covariance.trace(), previous_trace) << k;
    previous_trace = est.covariance.trace();
    const Eigen::Vector3d e = est.xyz - truth(k);
    for (int i = 0; i < 3; ++i) EXPECT_LT(std::abs(e[i]), 4.0 * std::sqrt(est.covariance(i, i)));
  }
  // One camera again: the estimate is pulled back.
  est = smoother.AddFrame(24 * kDtNs, Observe(rig, truth(24), 0.5, &rng, {3}));
  ASSERT_TRUE(est.has_estimate);
  EXPECT_LT(est.covariance.trace(), previous_trace);
  EXPECT_LT((est.xyz - truth(24)).norm(), 4.0 * std::sqrt(est.covariance.trace()));
  // 0.4 s without observations (> max_gap_s): the next frame starts a new track.
  for (int k = 25; k < 37; ++k) smoother.AddFrame(k * kDtNs, {});
  est = smoother.AddFrame(37 * kDtNs, Observe(rig, truth(37), 0.5, &rng));
  EXPECT_EQ(est.status, "restarted");
  ASSERT_TRUE(est.has_estimate);
  EXPECT_EQ(est.window_size, 1);
  EXPECT_LT((est.xyz - truth(37)).norm(), 0.005);
}

// The appearance-model hook: observations of X + offset_i (the BWB's visible centre is not its
// centre); with the matching offset function the smoother recovers X, without it the estimate is
// biased by millimetres.
TEST(TrackSmoother, OffsetFunctionPlugsIntoTheObservationModel) {
  const Rig rig = RoomRig();
  // 1 cm across each camera's line of sight (an offset along it would not show in the image),
  // in alternating directions.
  auto towards_camera = [&rig](int c, const Eigen::Vector3d& x) -> Eigen::Vector3d {
    const Eigen::Vector3d ray = (rig.cameras[c].center() - x).normalized();
    return (c % 2 == 0 ? 0.01 : -0.01) * ray.cross(Eigen::Vector3d::UnitZ()).normalized();
  };
  for (bool with_offset : {true, false}) {
    TrackSmootherOptions options;
    if (with_offset) {
      options.offset = [&](const Camera&, int c, const Eigen::Vector3d& x) {
        return towards_camera(c, x);
      };
    }
    TrackSmoother smoother(rig, options);
    std::mt19937 rng(51);
    double sum2 = 0.0;
    int count = 0;
    for (int k = 0; k < 60; ++k) {
      const Eigen::Vector3d truth = Smooth(k * kDt);
      const auto obs = Observe(rig, truth, 0.3, &rng, {0, 1, 2, 3},
                               [&](int c) { return towards_camera(c, truth); });
      const SmootherEstimate est = smoother.AddFrame(k * kDtNs, obs);
      ASSERT_TRUE(est.has_estimate);
      if (k < 5) continue;
      sum2 += (est.xyz - truth).squaredNorm();
      ++count;
    }
    const double rmse = std::sqrt(sum2 / count);
    if (with_offset) {
      EXPECT_LT(rmse, 0.001);
    } else {
      EXPECT_GT(rmse, 0.003);
    }
  }
}

}  // namespace
}  // namespace collinear
