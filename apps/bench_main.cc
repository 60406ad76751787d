// collinear bench: the LESS vs Ceres suite (apps/less_vs_ceres.h) as one table: problem, size,
// time per solve of each path, their ratio, iterations of each, and the largest relative
// difference in estimates and in sigmas.
#include <gflags/gflags.h>
#include <sys/stat.h>

#include <iostream>
#include <set>
#include <sstream>
#include <string>

#include "apps/common_flags.h"
#include "apps/less_vs_ceres.h"
#include "apps/mains.h"
#include "estimation/atomic_file.h"
#include "estimation/errors.h"

DECLARE_int32(threads);  // bal_main.cc
DECLARE_string(input);   // bal_main.cc: here the BAL problem
DEFINE_string(bench_problems,
              "all",
              "comma list of intersection,resection,room,calibration,network,bal (or all)");
DEFINE_double(bench_min_time_s, 0.2, "time each path of each problem at least this long, s");
DEFINE_bool(bench_tight,
            false,
            "solve both paths at tolerances far below their defaults (agreement, not speed)");
DEFINE_int32(bench_max_photos, 300, "leave out synthetic networks with more photos than this");

namespace collinear {
namespace apps {
namespace {

bool FileExists(const std::string& path) {
  struct stat st;
  return stat(path.c_str(), &st) == 0 && S_ISREG(st.st_mode);
}

// <source>/../shared/data/bal/problem-49-7776-pre.txt (the project's default data folder), or
// <source>/../../shared/data for a worktree under <checkouts>/wt/, the source tree found as
// FindConfig does.
std::string DefaultBalProblem() {
  std::string src = ".";
  try {
    const std::string config = FindConfig("room_rig.yaml");  // <src>/configs/room_rig.yaml
    const size_t at = config.rfind("/configs/");
    if (at != std::string::npos && at > 0) src = config.substr(0, at);
  } catch (const InputError&) {
  }
  for (const char* up : {"/..", "/../.."}) {
    const std::string path = src + up + "/shared/data/bal/problem-49-7776-pre.txt";
    if (FileExists(path)) return path;
  }
  return "";
}

}  // namespace

int BenchMain() {
  std::set<std::string> problems;
  std::stringstream list(FLAGS_bench_problems);
  for (std::string item; std::getline(list, item, ',');) {
    static const std::set<std::string> kKnown = {"all",         "intersection", "resection", "room",
                                                 "calibration", "network",      "bal"};
    if (!kKnown.count(item)) {
      throw InputError("", 0, "bench_problems", "unknown problem '" + item + "'");
    }
    problems.insert(item);
  }
  auto wanted = [&](const std::string& p) { return problems.count("all") || problems.count(p); };
  if (!(FLAGS_bench_min_time_s >= 0.0)) {
    throw InputError("", 0, "bench_min_time_s", "must be >= 0");
  }

  BenchSuiteOptions options;
  options.seed = FLAGS_seed;
  options.sigma_px = FLAGS_sigma_px;
  options.ceres_threads = FLAGS_threads;
  options.max_network_photos = FLAGS_bench_max_photos;
  options.min_time_s = FLAGS_bench_min_time_s;
  options.tight = FLAGS_bench_tight;
  std::string error;
  if (!options.Check(&error)) throw InputError("", 0, "bench", error);

  std::vector<BenchCase> cases;
  if (wanted("intersection")) {
    for (int n : options.intersection_cameras) cases.push_back(IntersectionCase(n, options));
  }
  if (wanted("resection")) cases.push_back(ResectionCase(options));
  if (wanted("room")) cases.push_back(RoomSurveyCase(options));
  if (wanted("calibration")) cases.push_back(SelfCalibrationCase(options));
  if (wanted("network")) {
    for (const auto& g : options.network_grids) {
      if (g.first * g.second <= options.max_network_photos) {
        cases.push_back(NetworkCase(g.first, g.second, options, true));
      }
    }
    for (const auto& g : options.network_grids) {
      if (g.first * g.second <= options.max_network_photos) {
        cases.push_back(NetworkCase(g.first, g.second, options, false));
      }
    }
  }
  std::string bal_note;
  if (wanted("bal")) {
    const std::string path = FLAGS_input.empty() ? DefaultBalProblem() : FLAGS_input;
    if (path.empty()) {
      bal_note = "BAL: skipped, no problem file (pass --input=problem.txt)";
    } else {
      cases.push_back(BalCase(path, options));
    }
  }

  std::vector<BenchRow> rows;
  for (const BenchCase& c : cases) {
    if (!FLAGS_quiet) std::cerr << "bench: " << c.problem << ", " << c.size << "\n";
    rows.push_back(RunBenchCase(c, options.min_time_s));
  }
  std::ostringstream table;
  PrintBenchTable(table, rows);
  if (!bal_note.empty()) table << bal_note << "\n";
  table << "Ceres: " << options.ceres_threads << " thread(s) (--threads); LESS: one thread. "
        << (options.tight ? "Tight tolerances (--bench_tight).\n"
                          : "Each path at its default tolerances.\n");
  if (!FLAGS_output.empty()) WriteFileAtomic(FLAGS_output, table.str());
  if (!FLAGS_quiet || FLAGS_output.empty()) std::cout << table.str();
  return 0;
}

}  // namespace apps
}  // namespace collinear
