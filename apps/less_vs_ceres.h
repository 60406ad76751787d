// The benchmark suite "LESS vs Ceres" (issue 3, section 4): the same problems solved by the LESS
// solvers (estimation/intersection.h, resection.h, bundle_less.h) and by the Ceres problem builder
// (estimation/problem_builder.h), timed, with the iterations of each and the largest relative
// difference between their estimates and between their sigmas. Used by `collinear bench`
// (apps/bench_main.cc), by benchmarks/bench_less_vs_ceres.cc (Google Benchmark) and by the
// agreement test apps/less_vs_ceres_test.cc.
//
// Both paths solve the same Network with the same residual and weights (network.h); where LESS
// needs no start (intersection: linear start, resection: DLT / P3P) it is given none, Ceres starts
// from the truth perturbed. Sigmas are the a priori ones (sigma0 = 1) of both.
//
// Relative difference of two values a, b: |a - b| / max(|a|, |b|, floor), the floor 1 for EOP
// (rad, m) and point coordinates (m), 1e-3 for IOP (mm, mm^-k), so that a value near zero is
// compared absolutely; angle differences are wrapped to (-pi, pi]. Sigmas: |a - b| / max(a, b).
#ifndef COLLINEAR_APPS_LESS_VS_CERES_H_
#define COLLINEAR_APPS_LESS_VS_CERES_H_

#include <functional>
#include <ostream>
#include <string>
#include <vector>

#include "estimation/bundle_less.h"
#include "estimation/network.h"
#include "estimation/problem_builder.h"

namespace collinear {
namespace apps {

// The flattened outcome of one solve: estimates and sigmas in one fixed order per problem.
struct PathOutcome {
  int iterations = 0;
  std::vector<double> estimates;
  std::vector<double> floors;  // per estimate, the floor of its relative difference
  std::vector<bool> angles;    // per estimate: an angle (difference wrapped to (-pi, pi])
  std::vector<double> sigmas;  // a priori sigmas; 0 for held components (skipped)
};

struct PathDifference {
  double max_estimate_rel = 0.0;
  double max_sigma_rel = 0.0;
  int worst_estimate = -1;  // index into PathOutcome::estimates
  int worst_sigma = -1;
};

// Throws std::invalid_argument when the two outcomes have different lengths.
PathDifference ComparePaths(const PathOutcome& less, const PathOutcome& ceres);

// One problem, both paths. `less` is empty when LESS has no model for it (BAL).
struct BenchCase {
  std::string problem;  // "intersection", "resection", "room survey", "self-calibration", ...
  std::string size;     // "4 cameras", "30 photos, 600 points, 3500 obs"
  std::function<PathOutcome()> less;
  std::function<PathOutcome()> ceres;
  std::string note;
};

struct BenchSuiteOptions {
  int seed = 1;                  // seed of every synthetic scene
  double sigma_px = 0.5;         // image noise and a priori sigma, pixels
  int ceres_threads = 2;         // SolveOptions::num_threads
  int max_network_photos = 300;  // networks above this many photos are left out
  std::vector<int> intersection_cameras = {2, 3, 4, 6, 8};
  // Networks: aerial blocks of rows x cols photos ("growing in photos and points").
  std::vector<std::pair<int, int>> network_grids = {{3, 3}, {4, 6}, {6, 10}, {10, 15}, {15, 20}};
  double min_time_s = 0.2;  // RunBenchCase: time each path at least this long
  std::string bal_problem;  // BAL file; empty: no BAL row
  // Both paths at tolerances far below their defaults (Ceres: function and parameter 1e-16,
  // gradient 1e-20; LESS: update below 1e-8 sigma, intersection 1e-12 m): for the agreement of
  // the estimates, not for speed. False: each path at its defaults.
  bool tight = false;

  bool Check(std::string* error) const;
};

// ---- the problems (seeded, deterministic) ----

// Up to 8 cameras (CAM0..CAM3 of the room rig, then 4 more on the walls) and one room point seen
// by the first num_cameras of them; the point starts 2 cm off for Ceres.
BenchCase IntersectionCase(int num_cameras, const BenchSuiteOptions& options);
// CAM0 of the demo's room (apps/room_survey.h) from the control targets it sees.
BenchCase ResectionCase(const BenchSuiteOptions& options);
// The demo's room: 4 cameras, 82 fixed control targets, EOP estimated (bundle, IOP held).
BenchCase RoomSurveyCase(const BenchSuiteOptions& options);
// 20 photos of one camera around a 3D target field of 60 fixed points, f, xo, yo, k1, k2, p1, p2
// estimated with the EOP (tests/builder_fixtures.h: CalibrationRing).
BenchCase SelfCalibrationCase(const BenchSuiteOptions& options);
// An aerial block: rows x cols nadir photos (60 % / 50 % overlap) over a field of tie points
// (about 12 new points per photo) with every 10th point fixed control.
Network AerialBlock(int rows, int cols, double sigma_px, unsigned seed);
// covariance false: both paths solve only (no sigmas compared), the rows "network, no cov".
BenchCase NetworkCase(int rows, int cols, const BenchSuiteOptions& options, bool covariance);
// The BAL problem, Ceres only (LESS has no Snavely camera model).
BenchCase BalCase(const std::string& path, const BenchSuiteOptions& options);

// The options each path solves with under `options` (tight or default tolerances).
SolveOptions SuiteSolveOptions(const BenchSuiteOptions& options);
LessOptions SuiteLessOptions(const BenchSuiteOptions& options);

// Every case of the suite, in table order.
std::vector<BenchCase> LessVsCeresCases(const BenchSuiteOptions& options);

// The outcome of the two Ceres/LESS solvers of a Network (shared by the cases; exposed for the
// agreement test). estimate_iop as BundleLessOptions (IopIndex values, one camera group).
PathOutcome LessNetworkOutcome(const Network& net, const BundleLessOptions& options);
PathOutcome CeresNetworkOutcome(const Network& net,
                                const std::vector<int>& estimate_iop,
                                const SolveOptions& options);

struct BenchRow {
  std::string problem, size, note;
  // Median wall time per solve (covariance included), s; < 0: none. A solve longer than 2 s is
  // timed once.
  double less_s = -1.0;
  double ceres_s = -1.0;
  int less_iterations = -1;
  int ceres_iterations = -1;
  double max_estimate_rel = -1.0;  // < 0: not compared
  double max_sigma_rel = -1.0;
};

// Median wall time of single calls of fn, s: at least 3 calls and min_time_s in all, or one call
// when it takes longer than 2 s.
double MedianSecondsPerCall(const std::function<void()>& fn, double min_time_s);

BenchRow RunBenchCase(const BenchCase& c, double min_time_s);

// problem, size, LESS time, Ceres time, ratio (Ceres / LESS), iterations, differences.
void PrintBenchTable(std::ostream& out, const std::vector<BenchRow>& rows);

}  // namespace apps
}  // namespace collinear

#endif  // COLLINEAR_APPS_LESS_VS_CERES_H_
