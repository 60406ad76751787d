// Data snooping against known blunders: 10-50 px blunders in 10% of the observations of a room
// survey all found, the estimates within their sigmas of the blunder-free solution; a blunder in
// a single-point intersection (the tracker's refinement case) found by both tests.
#include "estimation/robust.h"

#include <algorithm>
#include <iostream>
#include <random>
#include <set>

#include <gtest/gtest.h>

#include "estimation/errors.h"
#include "tests/builder_fixtures.h"

namespace collinear {
namespace {

// Adds a blunder of length_px in a random direction to observation o (pixels -> mm).
void AddBlunder(Network* net, int o, double length_px, std::mt19937* rng) {
  std::uniform_real_distribution<double> angle(0.0, 2.0 * M_PI);
  const double a = angle(*rng);
  NetworkObservation& obs = net->observations[o];
  const double ps = net->photos[obs.photo].pixel_size_mm();
  obs.measured.x += length_px * ps * std::cos(a);
  obs.measured.y += length_px * ps * std::sin(a);
}

struct BlunderCase {
  Network truth, clean, blundered;
  std::set<int> blunders;
};

// Room survey, 60 points (every other one seen by all four cameras a tie point), 0.3 px noise; 10% of the observations
// (at most one per point, so that no tie point loses its intersection) get 10-50 px blunders.
BlunderCase MakeBlunderCase(unsigned seed) {
  BlunderCase c;
  c.clean = testing::RoomSurvey(60, 0.3, seed);
  c.truth = c.clean;
  std::mt19937 rng(seed + 1);
  std::vector<std::set<int>> photos(c.clean.points.size());
  for (const auto& o : c.clean.observations) photos[o.point].insert(o.photo);
  for (size_t j = 0; j < c.clean.points.size(); j += 2) {
    if (photos[j].size() < 4) continue;  // tie points seen by all four: three rays after a blunder
    c.clean.points[j].kind = NetworkPoint::Kind::kUnknown;
    c.clean.points[j].xyz += Eigen::Vector3d(0.01, -0.01, 0.01);
  }
  c.blundered = c.clean;
  const int n = static_cast<int>(c.clean.observations.size());
  const int want = n / 10;
  std::vector<int> order(n);
  for (int i = 0; i < n; ++i) order[i] = i;
  std::shuffle(order.begin(), order.end(), rng);
  std::set<int> points_hit;
  std::uniform_real_distribution<double> length(10.0, 50.0);
  for (int o : order) {
    if (static_cast<int>(c.blunders.size()) == want) break;
    if (!points_hit.insert(c.clean.observations[o].point).second) continue;
    AddBlunder(&c.blundered, o, length(rng), &rng);
    c.blunders.insert(o);
  }
  return c;
}

void ExpectBlundersFoundAndEstimatesUnaffected(const BlunderCase& c,
                                               const SnoopingResult& snoop,
                                               const AdjustmentResult& clean) {
  const Network& truth = c.truth;
  std::set<int> rejected;
  for (const auto& r : snoop.rejected) {
    rejected.insert(r.observation);
    EXPECT_GT(r.statistic, 3.29);
    EXPECT_EQ(r.photo, c.blundered.observations[r.observation].photo);
  }
  for (int o : c.blunders) EXPECT_EQ(rejected.count(o), 1u) << "blunder " << o << " not found";
  const int false_rejections = static_cast<int>(rejected.size()) - static_cast<int>(c.blunders.size());
  EXPECT_LE(false_rejections, 3);
  // The final adjustment is clean and its estimates are within their sigmas of the blunder-free
  // solution.
  for (const auto& t : snoop.tests) {
    if (t.testable) {
      EXPECT_LE(t.statistic, 3.29);
    }
  }
  // Removing 10% of the rays moves an estimate by about sqrt(1/0.9 - 1) = 0.33 of its sigma
  // (standard deviation); over ~110 components allow 1.5 sigma.
  double max_ratio = 0.0;
  for (int p = 0; p < 4; ++p) {
    const Eop s = snoop.adjustment.EopSigma(p, false);
    for (int i = 0; i < 6; ++i) {
      const double d =
          std::abs(snoop.adjustment.network.photos[p].eop()[i] - clean.network.photos[p].eop()[i]);
      max_ratio = std::max(max_ratio, d / s[i]);
      EXPECT_LT(d, 1.5 * s[i]) << "photo " << p << " " << EopName(i);
    }
  }
  // A point that lost a good ray to a false rejection is legitimately changed: it is checked
  // against the truth instead (4 sigma).
  std::set<int> points_with_false_rejection;
  for (const auto& r : snoop.rejected) {
    if (c.blunders.count(r.observation) == 0) points_with_false_rejection.insert(r.point);
  }
  for (size_t j = 0; j < c.clean.points.size(); ++j) {
    const Eigen::Vector3d s = snoop.adjustment.PointSigma(static_cast<int>(j), false);
    if (points_with_false_rejection.count(static_cast<int>(j)) != 0) {
      for (int k = 0; k < 3; ++k) {
        if (s[k] == 0.0) continue;  // control
        EXPECT_LT(std::abs(snoop.adjustment.network.points[j].xyz[k] - truth.points[j].xyz[k]),
                  4.0 * s[k]);
      }
      continue;
    }
    for (int k = 0; k < 3; ++k) {
      if (s[k] == 0.0) continue;
      const double d =
          std::abs(snoop.adjustment.network.points[j].xyz[k] - clean.network.points[j].xyz[k]);
      max_ratio = std::max(max_ratio, d / s[k]);
      EXPECT_LT(d, 1.5 * s[k]) << "point " << j;
    }
  }
  std::cout << "blunders " << c.blunders.size() << " rejected " << snoop.rejected.size()
            << " rounds " << snoop.rounds << " max |estimate - blunder-free| / sigma "
            << max_ratio << "\n";
  EXPECT_GT(snoop.adjustment.sigma0_hat, 0.8);
  EXPECT_LT(snoop.adjustment.sigma0_hat, 1.2);
}

TEST(DataSnooping, FindsEveryBlunderWithARobustStart) {
  for (unsigned seed : {21u, 22u}) {
    const BlunderCase c = MakeBlunderCase(seed);
    ASSERT_GE(c.blunders.size(), 15u);
    const AdjustmentResult clean = Adjust(c.clean, AdjustmentConfig(), SolveOptions());
    SolveOptions options;
    options.loss = LossKind::kCauchy;
    options.loss_scale_sigma = 3.0;
    const SnoopingResult snoop =
        AdjustWithDataSnooping(c.blundered, AdjustmentConfig(), options, SnoopingOptions());
    ExpectBlundersFoundAndEstimatesUnaffected(c, snoop, clean);
    RecordProperty("rounds_" + std::to_string(seed), snoop.rounds);
  }
}

TEST(DataSnooping, FindsEveryBlunderByLeastSquaresAloneAndByTheChiSquareTest) {
  const BlunderCase c = MakeBlunderCase(23);
  const AdjustmentResult clean = Adjust(c.clean, AdjustmentConfig(), SolveOptions());
  const SnoopingResult ls =
      AdjustWithDataSnooping(c.blundered, AdjustmentConfig(), SolveOptions(), SnoopingOptions());
  ExpectBlundersFoundAndEstimatesUnaffected(c, ls, clean);
  SnoopingOptions chi;
  chi.test = SnoopingTest::kChiSquare2;
  chi.critical_value = std::sqrt(-2.0 * std::log(0.001));  // 3.717
  chi.rejections_per_round = 3;
  SolveOptions huber;
  huber.loss = LossKind::kHuber;
  const SnoopingResult res = AdjustWithDataSnooping(c.blundered, AdjustmentConfig(), huber, chi);
  std::set<int> rejected;
  for (const auto& r : res.rejected) rejected.insert(r.observation);
  for (int o : c.blunders) {
    double stat = -1.0;
    for (const auto& t : res.tests) {
      if (t.observation == o) stat = t.statistic;
    }
    EXPECT_EQ(rejected.count(o), 1u) << "blunder " << o << " final statistic " << stat
                                     << " dropped " << res.dropped_observations.size();
  }
  EXPECT_LE(rejected.size(), c.blunders.size() + 3);
  EXPECT_LT(res.rounds, ls.rounds);  // three per round
}

// The tracker's case: one point, four held cameras, one observation 20 px off.
TEST(DataSnooping, SinglePointIntersectionRejectsTheWrongRay) {
  std::mt19937 rng(31);
  for (int trial = 0; trial < 10; ++trial) {
    Network net;
    net.photos = testing::RoomCameras();
    Eigen::Vector3d truth;
    do {  // a point all four cameras see
      truth = testing::RoomVolumePoints(1, &rng)[0];
      net.points = testing::MakePoints({truth}, NetworkPoint::Kind::kUnknown);
      net.observations.clear();
      testing::Observe(&net, 0.3, &rng);
    } while (net.observations.size() < 4);
    const int bad = trial % 4;
    AddBlunder(&net, bad, 20.0, &rng);
    net.points[0].xyz += Eigen::Vector3d(0.05, -0.05, 0.03);  // initial value
    AdjustmentConfig config;
    config.free_eop = EopMask();  // cameras held
    for (SnoopingTest test : {SnoopingTest::kMaxCoordinate, SnoopingTest::kChiSquare2}) {
      SnoopingOptions snooping;
      snooping.test = test;
      snooping.critical_value = test == SnoopingTest::kMaxCoordinate ? 3.29 : 3.717;
      snooping.max_rejected_fraction = 0.5;
      const SnoopingResult res = AdjustWithDataSnooping(net, config, SolveOptions(), snooping);
      ASSERT_EQ(res.rejected.size(), 1u) << "trial " << trial;
      EXPECT_EQ(res.rejected[0].observation, bad);
      EXPECT_EQ(res.adjustment.redundancy, 2 * 3 - 3);
      const Eigen::Vector3d s = res.adjustment.PointSigma(0, false);
      const Eigen::Vector3d err = res.adjustment.network.points[0].xyz - truth;
      for (int k = 0; k < 3; ++k) EXPECT_LT(std::abs(err[k]), 4.0 * s[k]);
    }
  }
}

TEST(DataSnooping, TooManyRejectionsIsAGeometryError) {
  Network net = testing::RoomSurvey(20, 0.3, 41);
  // A priori sigmas ten times too small: everything looks like a blunder.
  for (auto& o : net.observations) o.sigma_mm /= 10.0;
  EXPECT_THROW(AdjustWithDataSnooping(net, AdjustmentConfig(), SolveOptions(), SnoopingOptions()),
               GeometryError);
  SnoopingOptions bad;
  bad.critical_value = 0.0;
  std::string error;
  EXPECT_FALSE(bad.Check(&error));
  EXPECT_NE(error.find("critical_value"), std::string::npos);
  EXPECT_EQ(SnoopingTestFromName("chi_square"), SnoopingTest::kChiSquare2);
  EXPECT_THROW(SnoopingTestFromName("tau"), InputError);
}

}  // namespace
}  // namespace collinear
