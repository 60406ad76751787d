// LESS vs Ceres (issue 3, section 4): every problem of apps/less_vs_ceres.h through both paths,
// side by side: BM_<Problem>_Less and BM_<Problem>_Ceres with the same arguments. Each solve
// includes the covariance. Counters: iterations of the path, and (on both rows) the largest
// relative difference between the two paths' estimates and sigmas. `collinear bench` prints the
// same comparison as one table. Results in benchmarks/README.md, section "LESS vs Ceres".
//
//   build/bin/bench_less_vs_ceres --benchmark_repetitions=3
//
// BAL (Ceres only, LESS has no Snavely model) reads bal/problem-49-7776-pre.txt of the CMake
// cache variable COLLINEAR_SHARED_DATA_DIR, or BAL_PROBLEM; it is skipped when the file is absent.
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <fstream>
#include <map>
#include <memory>
#include <string>

#include "apps/less_vs_ceres.h"

namespace collinear {
namespace apps {
namespace {

const BenchSuiteOptions& Options() {
  static const BenchSuiteOptions options;
  return options;
}

struct Prepared {
  BenchCase c;
  PathDifference difference;
  bool compared = false;
};

// Builds each case once and compares the paths once.
const Prepared& Get(const std::string& key, const std::function<BenchCase()>& make) {
  static std::map<std::string, std::unique_ptr<Prepared>> cache;
  auto it = cache.find(key);
  if (it == cache.end()) {
    auto p = std::make_unique<Prepared>();
    p->c = make();
    if (p->c.less) {
      p->difference = ComparePaths(p->c.less(), p->c.ceres());
      p->compared = true;
    }
    it = cache.emplace(key, std::move(p)).first;
  }
  return *it->second;
}

void Run(benchmark::State& state, const Prepared& p, bool less) {
  const std::function<PathOutcome()>& solve = less ? p.c.less : p.c.ceres;
  int iterations = 0;
  for (auto _ : state) {
    const PathOutcome o = solve();
    iterations = o.iterations;
    benchmark::DoNotOptimize(o.estimates.data());
  }
  state.counters["iterations"] = iterations;
  if (p.compared) {
    state.counters["max_rel_est"] = p.difference.max_estimate_rel;
    state.counters["max_rel_sigma"] = p.difference.max_sigma_rel;
  }
  state.SetLabel(p.c.size);
}

const Prepared& Intersection(int n) {
  return Get("intersection" + std::to_string(n), [n] { return IntersectionCase(n, Options()); });
}
void BM_Intersection_Less(benchmark::State& s) { Run(s, Intersection(s.range(0)), true); }
void BM_Intersection_Ceres(benchmark::State& s) { Run(s, Intersection(s.range(0)), false); }
BENCHMARK(BM_Intersection_Less)
    ->DenseRange(2, 8, 2)
    ->Arg(3)
    ->Unit(benchmark::kMicrosecond)
    ->UseRealTime();
BENCHMARK(BM_Intersection_Ceres)
    ->DenseRange(2, 8, 2)
    ->Arg(3)
    ->Unit(benchmark::kMicrosecond)
    ->UseRealTime();

const Prepared& Resection() {
  return Get("resection", [] { return ResectionCase(Options()); });
}
void BM_Resection_Less(benchmark::State& s) { Run(s, Resection(), true); }
void BM_Resection_Ceres(benchmark::State& s) { Run(s, Resection(), false); }
BENCHMARK(BM_Resection_Less)->Unit(benchmark::kMicrosecond)->UseRealTime();
BENCHMARK(BM_Resection_Ceres)->Unit(benchmark::kMicrosecond)->UseRealTime();

const Prepared& Room() {
  return Get("room", [] { return RoomSurveyCase(Options()); });
}
void BM_RoomSurvey_Less(benchmark::State& s) { Run(s, Room(), true); }
void BM_RoomSurvey_Ceres(benchmark::State& s) { Run(s, Room(), false); }
BENCHMARK(BM_RoomSurvey_Less)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_RoomSurvey_Ceres)->Unit(benchmark::kMillisecond)->UseRealTime();

const Prepared& Calibration() {
  return Get("calibration", [] { return SelfCalibrationCase(Options()); });
}
void BM_SelfCalibration_Less(benchmark::State& s) { Run(s, Calibration(), true); }
void BM_SelfCalibration_Ceres(benchmark::State& s) { Run(s, Calibration(), false); }
BENCHMARK(BM_SelfCalibration_Less)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_SelfCalibration_Ceres)->Unit(benchmark::kMillisecond)->UseRealTime();

// Aerial blocks rows x cols (Options().network_grids); range(2): 1 with covariance, 0 solve only.
const Prepared& Block(benchmark::State& s) {
  const int rows = s.range(0), cols = s.range(1);
  const bool cov = s.range(2) != 0;
  return Get("network" + std::to_string(rows) + "x" + std::to_string(cols) + (cov ? "c" : ""),
             [rows, cols, cov] { return NetworkCase(rows, cols, Options(), cov); });
}
void BM_Network_Less(benchmark::State& s) { Run(s, Block(s), true); }
void BM_Network_Ceres(benchmark::State& s) { Run(s, Block(s), false); }
void NetworkArgs(benchmark::internal::Benchmark* b) {
  for (int cov : {1, 0}) {
    for (const auto& g : BenchSuiteOptions().network_grids) b->Args({g.first, g.second, cov});
  }
}
BENCHMARK(BM_Network_Less)->Apply(NetworkArgs)->Unit(benchmark::kMillisecond)->UseRealTime();
BENCHMARK(BM_Network_Ceres)->Apply(NetworkArgs)->Unit(benchmark::kMillisecond)->UseRealTime();

std::string BalPath() {
  if (const char* env = std::getenv("BAL_PROBLEM")) return env;
  // The CMake cache variable COLLINEAR_SHARED_DATA_DIR, as the tests use it.
  return std::string(COLLINEAR_SHARED_DATA_DIR) + "/bal/problem-49-7776-pre.txt";
}
// Ceres only: there is no BM_Bal_Less (LESS has no Snavely camera model).
void BM_Bal_Ceres(benchmark::State& s) {
  if (!std::ifstream(BalPath()).good()) {
    s.SkipWithError(("no BAL problem at " + BalPath()).c_str());
    for (auto _ : s) {
    }
    return;
  }
  Run(s, Get("bal", [] { return BalCase(BalPath(), Options()); }), false);
}
BENCHMARK(BM_Bal_Ceres)->Unit(benchmark::kMillisecond)->UseRealTime()->Iterations(1);

}  // namespace
}  // namespace apps
}  // namespace collinear

BENCHMARK_MAIN();
