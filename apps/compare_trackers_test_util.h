// Reading back the per-frame CSV of collinear compare-trackers in its tests, and scoring it
// against the dataset's truth.csv independently of the job's own summary.
#ifndef COLLINEAR_APPS_COMPARE_TRACKERS_TEST_UTIL_H_
#define COLLINEAR_APPS_COMPARE_TRACKERS_TEST_UTIL_H_

#include <cmath>
#include <fstream>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "estimation/csv.h"
#include "frontend/track_report.h"

namespace collinear {
namespace testing {

struct TrackedFrame {
  int64_t frame = -1;
  bool ok = false;
  Eigen::Vector3d X = Eigen::Vector3d::Zero();
};

// (tracker, window) -> frames in file order.
using TrackedRuns = std::map<std::pair<std::string, int>, std::vector<TrackedFrame>>;

inline TrackedRuns ReadPerFrame(const std::string& path) {
  TrackedRuns runs;
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);  // header
  while (std::getline(in, line)) {
    const std::vector<std::string> f = SplitCsvLine(line);
    if (f.size() < 7) continue;
    TrackedFrame t;
    t.frame = std::stoll(f[0]);
    t.ok = f[3] == "1";
    if (t.ok) t.X = {std::stod(f[4]), std::stod(f[5]), std::stod(f[6])};
    runs[{f[1], std::stoi(f[2])}].push_back(t);
  }
  return runs;
}

struct Score {
  int frames = 0;     // tracked frames (the start excluded)
  int success = 0;    // with a fix within the threshold
  int fixes = 0;
  double rmse_m = 0;  // over the fixes
};

// Scores frames after the first (the start, given from the truth).
inline Score ScoreRun(const std::vector<TrackedFrame>& run,
                      const std::map<int64_t, TruthRecord>& truth, double threshold_m) {
  Score s;
  double sse = 0.0;
  for (size_t i = 1; i < run.size(); ++i) {
    ++s.frames;
    if (!run[i].ok) continue;
    const double e = (run[i].X - truth.at(run[i].frame).bwb).norm();
    ++s.fixes;
    s.success += e <= threshold_m;
    sse += e * e;
  }
  s.rmse_m = s.fixes ? std::sqrt(sse / s.fixes) : INFINITY;
  return s;
}

}  // namespace testing
}  // namespace collinear

#endif  // COLLINEAR_APPS_COMPARE_TRACKERS_TEST_UTIL_H_
