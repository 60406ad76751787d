// BAL: `collinear bal`'s solve (estimation/bal.h) against a plain Ceres program written the way
// Ceres' own examples/bundle_adjuster.cc writes it, with the same options: SPARSE_SCHUR on
// SuiteSparse, points eliminated first, Levenberg-Marquardt, no loss, 2 threads, the same
// tolerances and iteration bound. Both time problem construction plus ceres::Solve on a fresh
// copy of the parameters; the file is parsed once, outside the timing.
//
//   build/bin/bench_bal --benchmark_repetitions=5 --benchmark_enable_random_interleaving=true
//
// The problem file defaults to bal/problem-49-7776-pre.txt in the CMake cache variable
// COLLINEAR_SHARED_DATA_DIR; set BAL_PROBLEM to use another. Results are in benchmarks/README.md, section "BAL".
#include <benchmark/benchmark.h>

#include <time.h>

#include <cstdlib>
#include <iostream>
#include <string>

#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include "estimation/bal.h"

namespace {

std::string ProblemPath() {
  if (const char* env = std::getenv("BAL_PROBLEM")) return env;
  // The CMake cache variable COLLINEAR_SHARED_DATA_DIR, as the tests use it.
  return std::string(COLLINEAR_SHARED_DATA_DIR) + "/bal/problem-49-7776-pre.txt";
}

// CPU time of the whole process (every thread), s: on a shared machine the wall time mostly
// measures the other jobs, this the work done.
double ProcessCpuSeconds() {
  timespec t;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &t);
  return t.tv_sec + 1e-9 * t.tv_nsec;
}

const collinear::BalProblem& Problem() {
  static const collinear::BalProblem* problem =
      new collinear::BalProblem(collinear::ReadBalProblem(ProblemPath()));
  return *problem;
}

// The plain program's own residual, as in Ceres' examples/snavely_reprojection_error.h.
struct PlainSnavelyError {
  PlainSnavelyError(double observed_x, double observed_y) : observed_x(observed_x), observed_y(observed_y) {}
  template <typename T>
  bool operator()(const T* const camera, const T* const point, T* residuals) const {
    T p[3];
    ceres::AngleAxisRotatePoint(camera, point, p);
    p[0] += camera[3];
    p[1] += camera[4];
    p[2] += camera[5];
    const T xp = -p[0] / p[2];
    const T yp = -p[1] / p[2];
    const T r2 = xp * xp + yp * yp;
    const T distortion = 1.0 + r2 * (camera[7] + camera[8] * r2);
    residuals[0] = camera[6] * distortion * xp - observed_x;
    residuals[1] = camera[6] * distortion * yp - observed_y;
    return true;
  }
  double observed_x;
  double observed_y;
};

// range(0): threads; range(1): 0 analytic Jacobians (the default of `collinear bal`), 1 ceres::Jet.
void BM_BalCollinear(benchmark::State& state) {
  const collinear::BalProblem& original = Problem();
  collinear::BalSolveOptions options;
  options.jacobian = state.range(1) == 0 ? collinear::BalJacobian::kAnalytic
                                         : collinear::BalJacobian::kAutomatic;
  options.num_threads = static_cast<int>(state.range(0));
  double final_cost = 0.0, cpu_s = 0.0;
  int iterations = 0;
  for (auto _ : state) {
    state.PauseTiming();
    collinear::BalProblem problem = original;
    state.ResumeTiming();
    const double cpu0 = ProcessCpuSeconds();
    const collinear::BalSolveSummary s = collinear::SolveBal(options, &problem);
    cpu_s += ProcessCpuSeconds() - cpu0;
    final_cost = s.final_cost;
    iterations = s.iterations;
  }
  state.counters["final_cost"] = final_cost;
  state.counters["iterations"] = iterations;
  state.counters["process_cpu_s"] = cpu_s / state.iterations();
}

void BM_BalPlainCeres(benchmark::State& state) {
  const collinear::BalProblem& original = Problem();
  double final_cost = 0.0, cpu_s = 0.0;
  int iterations = 0;
  for (auto _ : state) {
    state.PauseTiming();
    std::vector<double> cameras = original.cameras;
    std::vector<double> points = original.points;
    state.ResumeTiming();
    const double cpu0 = ProcessCpuSeconds();
    ceres::Problem problem;
    for (const collinear::BalObservation& o : original.observations) {
      problem.AddResidualBlock(
          new ceres::AutoDiffCostFunction<PlainSnavelyError, 2, 9, 3>(
              new PlainSnavelyError(o.x, o.y)),
          nullptr, cameras.data() + 9 * o.camera, points.data() + 3 * o.point);
    }
    ceres::Solver::Options options;
    options.linear_solver_type = ceres::SPARSE_SCHUR;
    options.sparse_linear_algebra_library_type = ceres::SUITE_SPARSE;
    options.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
    options.num_threads = static_cast<int>(state.range(0));
    options.max_num_iterations = 50;
    options.function_tolerance = 1e-6;
    options.gradient_tolerance = 1e-10;
    options.parameter_tolerance = 1e-8;
    options.logging_type = ceres::SILENT;
    auto* ordering = new ceres::ParameterBlockOrdering;
    for (int p = 0; p < original.num_points; ++p) ordering->AddElementToGroup(points.data() + 3 * p, 0);
    for (int c = 0; c < original.num_cameras; ++c) {
      ordering->AddElementToGroup(cameras.data() + 9 * c, 1);
    }
    options.linear_solver_ordering.reset(ordering);
    ceres::Solver::Summary summary;
    ceres::Solve(options, &problem, &summary);
    cpu_s += ProcessCpuSeconds() - cpu0;
    final_cost = summary.final_cost;
    iterations = summary.num_successful_steps + summary.num_unsuccessful_steps;
  }
  state.counters["final_cost"] = final_cost;
  state.counters["iterations"] = iterations;
  state.counters["process_cpu_s"] = cpu_s / state.iterations();
}

BENCHMARK(BM_BalCollinear)->Args({2, 0})->Args({2, 1})->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(3);
BENCHMARK(BM_BalPlainCeres)->Arg(2)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(3);

}  // namespace

BENCHMARK_MAIN();
