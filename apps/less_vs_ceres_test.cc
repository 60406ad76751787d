// The LESS vs Ceres suite (apps/less_vs_ceres.h): the two paths agree on a small network of tie
// points (issue 3, section 6: 1e-8 relative in estimates, 1e-6 in sigmas) and on the suite's
// tiny problems; the comparison itself finds a planted difference. The room survey and the
// self-calibration ring are compared in estimation/less_agreement_test.cc.
#include "apps/less_vs_ceres.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>

#include "tests/test_support.h"

namespace collinear {
namespace apps {
namespace {

PathOutcome Outcome(std::vector<double> estimates, std::vector<double> sigmas) {
  PathOutcome o;
  o.estimates = estimates;
  o.floors.assign(estimates.size(), 1.0);
  o.angles.assign(estimates.size(), false);
  o.sigmas = sigmas;
  return o;
}

TEST(ComparePaths, FindsThePlantedDifferences) {
  PathOutcome a = Outcome({100.0, 0.5, 3.0}, {0.01, 0.0, 2e-3});
  PathOutcome b = Outcome({100.0 + 2e-5, 0.5, 3.0}, {0.01, 0.0, 2e-3 * (1 + 4e-6)});
  PathDifference d = ComparePaths(a, b);
  EXPECT_NEAR(d.max_estimate_rel, 2e-5 / (100.0 + 2e-5), 1e-15);
  EXPECT_EQ(d.worst_estimate, 0);
  EXPECT_NEAR(d.max_sigma_rel, 4e-6 / (1 + 4e-6), 1e-15);
  EXPECT_EQ(d.worst_sigma, 2);
  // Below the floor the difference is absolute: 0.5 vs 0.5 + 1e-7 with floor 1 -> 1e-7.
  b.estimates[1] += 1e-7;
  d = ComparePaths(a, b);
  EXPECT_EQ(d.worst_estimate, 0);
  b.estimates[0] = 100.0;
  d = ComparePaths(a, b);
  EXPECT_EQ(d.worst_estimate, 1);
  EXPECT_NEAR(d.max_estimate_rel, 1e-7, 1e-15);
  // Angles: pi - 1e-6 and -pi + 1e-6 differ by 2e-6 rad, not 2 pi.
  PathOutcome c = Outcome({M_PI - 1e-6}, {1.0});
  PathOutcome e = Outcome({-M_PI + 1e-6}, {1.0});
  c.angles[0] = e.angles[0] = true;
  EXPECT_NEAR(ComparePaths(c, e).max_estimate_rel, 2e-6 / M_PI, 1e-12);
  // NaN is the worst difference, never hidden.
  e.estimates[0] = std::nan("");
  EXPECT_TRUE(std::isnan(ComparePaths(c, e).max_estimate_rel));
  EXPECT_THROW(ComparePaths(a, c), std::invalid_argument);
}

// A 3 x 3 aerial block: 9 photos (Ceres picks Schur), about a hundred tie points, 10 % control.
TEST(LessVsCeres, SmallNetworkAgreesTo1e8InEstimatesAnd1e6InSigmas) {
  const Network net = AerialBlock(3, 3, 0.5, 42);
  ASSERT_EQ(net.photos.size(), 9u);
  int tie = 0;
  for (const NetworkPoint& p : net.points) tie += p.kind == NetworkPoint::Kind::kUnknown;
  ASSERT_GT(tie, 50);
  BenchSuiteOptions tight;
  tight.tight = true;
  tight.ceres_threads = 1;
  BundleLessOptions lo;
  lo.less = SuiteLessOptions(tight);
  const PathOutcome less = LessNetworkOutcome(net, lo);
  const PathOutcome ceres = CeresNetworkOutcome(net, {}, SuiteSolveOptions(tight));
  ASSERT_EQ(less.estimates.size(), 6 * 9 + 3 * net.points.size());
  // The solves moved the start (perturbed by 3 mrad / 3 cm) and the sigmas are real.
  int free_sigmas = 0;
  for (double s : ceres.sigmas) free_sigmas += s > 0.0;
  EXPECT_EQ(free_sigmas, 6 * 9 + 3 * tie);
  EXPECT_GE(less.iterations, 2);
  EXPECT_GE(ceres.iterations, 2);
  const PathDifference d = ComparePaths(less, ceres);
  EXPECT_LE(d.max_estimate_rel, 1e-8) << "estimate " << d.worst_estimate;
  EXPECT_LE(d.max_sigma_rel, 1e-6) << "sigma " << d.worst_sigma;
  std::cout << "3x3 block: max relative difference, estimates " << d.max_estimate_rel << ", sigmas "
            << d.max_sigma_rel << "\n";
}

// The suite's tiny problems, at each path's default tolerances: intersection and resection.
TEST(LessVsCeres, SuiteIntersectionAndResectionAgree) {
  BenchSuiteOptions options;
  options.ceres_threads = 1;
  for (int n : {2, 8}) {
    const BenchCase c = IntersectionCase(n, options);
    const PathDifference d = ComparePaths(c.less(), c.ceres());
    EXPECT_LE(d.max_estimate_rel, 1e-8) << n << " cameras";
    EXPECT_LE(d.max_sigma_rel, 1e-6) << n << " cameras";
  }
  const BenchCase r = ResectionCase(options);
  const PathDifference d = ComparePaths(r.less(), r.ceres());
  EXPECT_LE(d.max_estimate_rel, 1e-8);
  EXPECT_LE(d.max_sigma_rel, 1e-6);
}

// `collinear bench` prints one row per problem with both times and the differences; a bad
// problem name is bad input (exit status 2).
TEST(BenchSubcommand, WritesTheTableAndRefusesUnknownProblems) {
  const std::string dir = testing::MakeTempDir("bench");
  const std::string table = dir + "/table.txt";
  std::string output;
  ASSERT_EQ(testing::RunCommand(testing::CollinearBinary() +
                                    " bench --bench_problems=intersection,resection "
                                    "--bench_min_time_s=0 --threads=1 --quiet --output=" +
                                    table,
                                &output),
            0)
      << output;
  std::ifstream in(table);
  ASSERT_TRUE(in.good());
  int intersections = 0, resections = 0;
  for (std::string line; std::getline(in, line);) {
    if (line.empty() || line[0] == ' ') continue;  // the notes under the table
    std::istringstream fields(line);
    std::string problem;
    fields >> problem;
    if (problem != "intersection" && problem != "resection") continue;
    (problem == "intersection" ? intersections : resections)++;
    EXPECT_NE(line.find(" us "), std::string::npos) << line;  // both times, microseconds
    EXPECT_EQ(line.find(" - "), std::string::npos) << line;   // nothing missing
  }
  EXPECT_EQ(intersections, 5);
  EXPECT_EQ(resections, 1);
  EXPECT_EQ(
      testing::RunCommand(testing::CollinearBinary() + " bench --bench_problems=nope", &output), 2);
  EXPECT_NE(output.find("bench_problems"), std::string::npos) << output;
}

}  // namespace
}  // namespace apps
}  // namespace collinear
