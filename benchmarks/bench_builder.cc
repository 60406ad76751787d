// The Ceres problem builder's kernels and solves: autodiff vs analytic collinearity, the room
// survey, data snooping on a single-point intersection (the tracker's refinement case), and one
// sliding-window step. Results in benchmarks/README.md, section "builder".
#include <random>

#include <benchmark/benchmark.h>

#include "estimation/network.h"
#include "estimation/problem_builder.h"
#include "estimation/residuals.h"
#include "estimation/robust.h"
#include "estimation/sliding_window.h"
#include "tests/builder_fixtures.h"

namespace collinear {
namespace {

struct Kernel {
  Camera cam = testing::RoomCameras()[1];
  Eigen::Vector3d point{149.5, 246.5, 351.2};
  PhotoPoint measured;
  Eigen::Matrix2d w;
  Kernel() {
    cam.ProjectToPhoto(point, &measured);
    measured.x += 0.002;
    w = ObservationSqrtInformation(cam, measured, 0.0035, WeightModel::kPropagated);
  }
};

// Residual and Jacobians of one observation, all three blocks by automatic differentiation.
void BM_CollinearityAutodiff(benchmark::State& state) {
  const Kernel k;
  std::unique_ptr<ceres::CostFunction> cost(CollinearityResidual::Create(k.measured, k.w));
  const double* blocks[3] = {k.cam.iop().data(), k.cam.eop().data(), k.point.data()};
  double r[2], j0[18], j1[12], j2[6];
  double* jac[3] = {j0, j1, j2};
  const bool with_jacobians = state.range(0) != 0;
  for (auto _ : state) {
    cost->Evaluate(blocks, r, with_jacobians ? jac : nullptr);
    benchmark::DoNotOptimize(r);
    benchmark::DoNotOptimize(j1);
  }
}
BENCHMARK(BM_CollinearityAutodiff)->Arg(0)->Arg(1);

// The same with the IOP held: analytic b-coefficients (the builder's fixed-IOP path).
void BM_CollinearityFixedIopAnalytic(benchmark::State& state) {
  const Kernel k;
  const CollinearityFixedIopCost cost(k.cam.iop(), k.measured, k.w);
  const double* blocks[2] = {k.cam.eop().data(), k.point.data()};
  double r[2], j1[12], j2[6];
  double* jac[2] = {j1, j2};
  const bool with_jacobians = state.range(0) != 0;
  for (auto _ : state) {
    cost.Evaluate(blocks, r, with_jacobians ? jac : nullptr);
    benchmark::DoNotOptimize(r);
    benchmark::DoNotOptimize(j1);
  }
}
BENCHMARK(BM_CollinearityFixedIopAnalytic)->Arg(0)->Arg(1);

// With the IOP held but autodiff on EOP and point only (what a fixed-IOP autodiff functor costs).
struct FixedIopAutodiff {
  Iop iop;
  double ideal[2];
  Eigen::Matrix2d w;
  template <typename T>
  bool operator()(const T* eop, const T* point, T* residual) const {
    T iop_t[kNumIop];
    for (int i = 0; i < kNumIop; ++i) iop_t[i] = T(iop[i]);
    T proj[2];
    if (!ProjectIdeal(iop_t, eop, point, proj)) return false;
    const T e0 = T(ideal[0]) - proj[0], e1 = T(ideal[1]) - proj[1];
    residual[0] = T(w(0, 0)) * e0 + T(w(0, 1)) * e1;
    residual[1] = T(w(1, 0)) * e0 + T(w(1, 1)) * e1;
    return true;
  }
};
void BM_CollinearityFixedIopAutodiff(benchmark::State& state) {
  const Kernel k;
  auto* functor = new FixedIopAutodiff{k.cam.iop(), {}, k.w};
  const PhotoPoint ideal = k.cam.CorrectPhoto(k.measured);
  functor->ideal[0] = ideal.x;
  functor->ideal[1] = ideal.y;
  ceres::AutoDiffCostFunction<FixedIopAutodiff, 2, 6, 3> cost(functor);
  const double* blocks[2] = {k.cam.eop().data(), k.point.data()};
  double r[2], j1[12], j2[6];
  double* jac[2] = {j1, j2};
  for (auto _ : state) {
    cost.Evaluate(blocks, r, jac);
    benchmark::DoNotOptimize(r);
    benchmark::DoNotOptimize(j1);
  }
}
BENCHMARK(BM_CollinearityFixedIopAutodiff);

// The room survey: CAM0..CAM3, 82 fixed control points, 0.5 px noise, EOP from a perturbed start;
// solve + covariance.
void BM_RoomSurveyAdjust(benchmark::State& state) {
  Network net = testing::RoomSurvey(82, 0.5, 1);
  for (Camera& cam : net.photos) {
    Eop e = cam.eop();
    e[0] += 0.01;
    e[3] += 0.05;
    cam.set_eop(e);
  }
  SolveOptions options;
  options.num_threads = 1;
  for (auto _ : state) {
    const AdjustmentResult res = Adjust(net, AdjustmentConfig(), options);
    benchmark::DoNotOptimize(res.sigma0_hat);
  }
  state.counters["observations"] = static_cast<double>(net.observations.size());
}
BENCHMARK(BM_RoomSurveyAdjust)->Unit(benchmark::kMillisecond);

// Data snooping of a 4-camera single-point intersection with one 20 px blunder (two solves).
void BM_SnoopingSinglePoint(benchmark::State& state) {
  std::mt19937 rng(3);
  Network net;
  net.photos = testing::RoomCameras();
  net.points = testing::MakePoints({Eigen::Vector3d(149.5, 246.5, 351.2)},
                                   NetworkPoint::Kind::kUnknown);
  testing::Observe(&net, 0.3, &rng);
  net.observations[1].measured.x += 20 * 0.0035;
  net.points[0].xyz += Eigen::Vector3d(0.02, 0.02, -0.02);
  AdjustmentConfig config;
  config.free_eop = EopMask();
  SolveOptions options;
  options.num_threads = 1;
  SnoopingOptions snooping;
  snooping.max_rejected_fraction = 0.5;
  for (auto _ : state) {
    const SnoopingResult res = AdjustWithDataSnooping(net, config, options, snooping);
    benchmark::DoNotOptimize(res.rejected.size());
  }
}
BENCHMARK(BM_SnoopingSinglePoint)->Unit(benchmark::kMicrosecond);

// One sliding-window step (add a frame, marginalise the oldest, solve) for a point + velocity
// state seen by four cameras, window K.
void BM_SlidingWindowStep(benchmark::State& state) {
  const std::vector<Camera> cams = testing::RoomCameras();
  SlidingWindowOptions options;
  options.window_size = static_cast<int>(state.range(0));
  SlidingWindow window(6, options);
  Eigen::Vector3d x(149.2, 246.0, 351.0);
  const Eigen::Vector3d v(0.3, 0.2, -0.05);
  int64_t k = 0;
  auto add = [&]() {
    x += 0.1 * v;
    FrameTerms terms;
    terms.t_ns = k++ * 100000000LL;
    Eigen::VectorXd x0(6);
    x0 << x, v;
    terms.initial_state = x0;
    for (const Camera& cam : cams) {
      PhotoPoint p;
      if (cam.ProjectToPhoto(x, &p) != ProjectionStatus::kOk) continue;
      const Eigen::Matrix2d w =
          ObservationSqrtInformation(cam, p, 0.3 * 0.0035, WeightModel::kPropagated);
      terms.unary.push_back({new CollinearityFixedCameraCost<6>(cam.iop(), cam.eop(), p, w), nullptr});
    }
    terms.to_previous = {ConstantVelocityPrior::Create(0.1, 0.002, 0.02), nullptr};
    window.AddFrame(std::move(terms));
  };
  for (int i = 0; i < options.window_size + 1; ++i) add();
  for (auto _ : state) add();
}
BENCHMARK(BM_SlidingWindowStep)->Arg(2)->Arg(5)->Arg(10)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace collinear

BENCHMARK_MAIN();
