#include "estimation/robust.h"

#include <algorithm>
#include <cmath>
#include <set>

#include <Eigen/LU>
#include <glog/logging.h>

#include "estimation/errors.h"

namespace collinear {

const char* SnoopingTestName(SnoopingTest test) {
  switch (test) {
    case SnoopingTest::kMaxCoordinate:
      return "max_coordinate";
    case SnoopingTest::kChiSquare2:
      return "chi_square";
  }
  return "?";
}

SnoopingTest SnoopingTestFromName(const std::string& name) {
  if (name == "max_coordinate") return SnoopingTest::kMaxCoordinate;
  if (name == "chi_square") return SnoopingTest::kChiSquare2;
  throw InputError("", 0, "snooping_test",
                   "unknown snooping test '" + name + "' (max_coordinate, chi_square)");
}

bool SnoopingOptions::Check(std::string* error) const {
  auto fail = [error](const std::string& what) {
    if (error != nullptr) *error = what;
    return false;
  };
  if (!(critical_value > 0.0 && std::isfinite(critical_value))) {
    return fail("critical_value must be positive");
  }
  if (rejections_per_round < 1) return fail("rejections_per_round must be >= 1");
  if (!(max_rejected_fraction > 0.0 && max_rejected_fraction < 1.0)) {
    return fail("max_rejected_fraction must be in (0, 1)");
  }
  if (!(min_redundancy_number > 0.0 && min_redundancy_number < 1.0)) {
    return fail("min_redundancy_number must be in (0, 1)");
  }
  return true;
}

std::vector<ObservationTest> TestObservations(const AdjustmentResult& adjustment,
                                              const SnoopingOptions& options) {
  const double sigma0 = options.use_a_posteriori_sigma0 ? adjustment.sigma0_hat : 1.0;
  std::vector<ObservationTest> tests;
  tests.reserve(adjustment.residuals.size());
  for (const ObservationResidual& res : adjustment.residuals) {
    if (!res.has_qvv) {
      throw InputError("", 0, "compute_redundancy",
                       "data snooping needs an adjustment with compute_redundancy");
    }
    ObservationTest t;
    t.observation = res.observation;
    t.redundancy_number = res.qvv.diagonal();
    t.testable = sigma0 > 0.0 && t.redundancy_number.minCoeff() >= options.min_redundancy_number;
    if (t.testable) {
      for (int k = 0; k < 2; ++k) {
        t.w[k] = res.whitened[k] / (sigma0 * std::sqrt(t.redundancy_number[k]));
      }
      t.chi_square = res.whitened.dot(res.qvv.inverse() * res.whitened) / (sigma0 * sigma0);
      t.statistic = options.test == SnoopingTest::kMaxCoordinate
                        ? t.w.cwiseAbs().maxCoeff()
                        : std::sqrt(std::max(0.0, t.chi_square));
    }
    tests.push_back(t);
  }
  return tests;
}

SnoopingResult AdjustWithDataSnooping(const Network& network,
                                      const AdjustmentConfig& config,
                                      const SolveOptions& options,
                                      const SnoopingOptions& snooping) {
  std::string error;
  if (!snooping.Check(&error)) throw InputError("", 0, "snooping", error);
  AdjustmentConfig cfg = config;
  SolveOptions opt = options;
  opt.compute_covariance = true;
  opt.compute_redundancy = true;
  const int total = static_cast<int>(network.observations.size()) -
                    static_cast<int>(config.excluded_observations.size());
  const int max_rejected = static_cast<int>(std::floor(snooping.max_rejected_fraction * total));

  SnoopingResult out;
  Network current = network;  // re-solved from the previous solution
  bool robust_phase = options.loss != LossKind::kNone;
  while (true) {
    opt.loss = robust_phase ? options.loss : LossKind::kNone;
    AdjustmentResult adj = Adjust(current, cfg, opt);
    ++out.rounds;
    std::vector<ObservationTest> tests = TestObservations(adj, snooping);
    std::vector<const ObservationTest*> above;
    for (const ObservationTest& t : tests) {
      if (t.testable && t.statistic > snooping.critical_value) above.push_back(&t);
    }
    if (above.empty()) {
      if (robust_phase) {  // clean under the robust loss: confirm by least squares
        robust_phase = false;
        current = adj.network;
        continue;
      }
      out.num_untestable = static_cast<int>(
          std::count_if(tests.begin(), tests.end(), [](const auto& t) { return !t.testable; }));
      out.adjustment = std::move(adj);
      out.tests = std::move(tests);
      return out;
    }
    std::sort(above.begin(), above.end(),
              [](const ObservationTest* a, const ObservationTest* b) {
                return a->statistic > b->statistic;
              });
    // The worst first, at most one per point in a round: a blunder inflates the other rays of
    // its point most.
    std::set<int> points_this_round;
    int taken = 0;
    for (size_t k = 0; k < above.size() && taken < snooping.rejections_per_round; ++k) {
      if (!points_this_round.insert(network.observations[above[k]->observation].point).second) {
        continue;
      }
      ++taken;
      if (static_cast<int>(out.rejected.size()) >= max_rejected) {
        throw GeometryError("data snooping rejected " + std::to_string(out.rejected.size()) +
                            " of " + std::to_string(total) +
                            " observations and more remain above the critical value: the "
                            "network or its a priori sigmas are wrong");
      }
      const ObservationTest& t = *above[k];
      const NetworkObservation& obs = network.observations[t.observation];
      RejectedObservation r;
      r.observation = t.observation;
      r.photo = obs.photo;
      r.point = obs.point;
      r.statistic = t.statistic;
      r.w = t.w;
      r.round = out.rounds;
      out.rejected.push_back(r);
      cfg.excluded_observations.insert(t.observation);
      VLOG(1) << "data snooping: rejected observation " << t.observation << " (photo "
              << obs.photo << ", point " << obs.point << ") statistic " << t.statistic;
    }
    // A free point left with a single ray is no longer determined: drop that ray too.
    std::vector<std::set<int>> photos_of_point(network.points.size());
    std::vector<int> last_observation(network.points.size(), -1);
    for (int o = 0; o < static_cast<int>(network.observations.size()); ++o) {
      if (cfg.excluded_observations.count(o) != 0) continue;
      const NetworkObservation& obs = network.observations[o];
      photos_of_point[obs.point].insert(obs.photo);
      last_observation[obs.point] = o;
    }
    for (size_t j = 0; j < network.points.size(); ++j) {
      const NetworkPoint& pt = network.points[j];
      const bool held = cfg.fixed_points.count(static_cast<int>(j)) != 0 ||
                        (cfg.datum == DatumKind::kControl &&
                         pt.kind != NetworkPoint::Kind::kUnknown);
      if (!held && photos_of_point[j].size() == 1) {
        cfg.excluded_observations.insert(last_observation[j]);
        out.dropped_observations.push_back(last_observation[j]);
      }
    }
    current = adj.network;
  }
}

}  // namespace collinear
