// Statistical blunder detection after an adjustment: Baarda's data snooping with standardised
// residuals, reject-the-worst-and-re-solve, reusable by the survey job and by the tracker's
// refinement (a single-point intersection is a Network with held photos and one free point).
//
// For an observation i with whitened residual v_i (2 rows, P = I) and Q_vv,i = I - A_i Q A_i^T
// (its 2x2 block of the residual cofactor matrix; the diagonal are the redundancy numbers r_i):
//   kMaxCoordinate  w = max(|v_x| / sqrt(q_xx), |v_y| / sqrt(q_yy)) / sigma0, Baarda's w-test on
//                   each coordinate, the observation's statistic the larger one. Critical value
//                   3.29 (two-sided alpha 0.001 per coordinate; for the pair the false-alarm rate
//                   is at most twice that).
//   kChiSquare2     T = v^T Q_vv^-1 v / sigma0^2 ~ chi2(2) under H0, the rigorous test of the 2D
//                   observation; the statistic is sqrt(T) so that it compares with a critical
//                   value in the same "sigma" units (sqrt(-2 ln alpha), 3.717 for alpha 0.001).
// sigma0 is the a priori 1 (Baarda) or, with use_a_posteriori_sigma0, the estimate (Pope's tau,
// whose exact distribution is not the normal one: treat the critical value as approximate).
//
// Only the image observations are tested; prior rows (weighted control, parameter priors) are
// not (a blunder in a surveyed coordinate shows as large residuals of that point's rays).
//
// The loop: solve (with SolveOptions::loss, which keeps blunders from dragging the solution and
// masking themselves), test, reject the worst observation above the critical value, re-solve from
// the previous solution, repeat; when none is above, a final least-squares solve (no loss) is
// tested again until clean. The returned adjustment is that final least-squares solve.
#ifndef COLLINEAR_ESTIMATION_ROBUST_H_
#define COLLINEAR_ESTIMATION_ROBUST_H_

#include <string>
#include <vector>

#include <Eigen/Core>

#include "estimation/problem_builder.h"

namespace collinear {

enum class SnoopingTest { kMaxCoordinate, kChiSquare2 };
const char* SnoopingTestName(SnoopingTest test);             // "max_coordinate", "chi_square"
SnoopingTest SnoopingTestFromName(const std::string& name);  // throws InputError

struct SnoopingOptions {
  SnoopingTest test = SnoopingTest::kMaxCoordinate;
  // Observations whose statistic exceeds this are rejected (sigma units, see above).
  double critical_value = 3.29;
  bool use_a_posteriori_sigma0 = false;
  // Observations rejected per round (the worst first, at most one per point): 1 is Baarda's
  // one-at-a-time. More is faster on networks with many blunders, at some risk of rejecting a
  // good observation that a blunder inflated.
  int rejections_per_round = 1;
  // Stop rejecting when this fraction of the observations is rejected (a GeometryError then).
  double max_rejected_fraction = 0.3;
  // Observations with a redundancy number below this cannot be tested (their residual says
  // nothing): never rejected, counted in SnoopingResult::num_untestable.
  double min_redundancy_number = 1e-3;

  bool Check(std::string* error) const;
};

// The test of one observation.
struct ObservationTest {
  int observation = -1;  // index into Network::observations
  Eigen::Vector2d w = Eigen::Vector2d::Zero();  // standardised residuals of x and y
  Eigen::Vector2d redundancy_number = Eigen::Vector2d::Zero();  // diag Q_vv
  double chi_square = 0.0;  // v^T Q_vv^-1 v / sigma0^2
  double statistic = 0.0;   // the test's statistic (see SnoopingTest)
  bool testable = false;
};

struct RejectedObservation {
  int observation = -1;  // index into Network::observations
  int photo = -1;
  int point = -1;
  double statistic = 0.0;  // at rejection
  Eigen::Vector2d w = Eigen::Vector2d::Zero();
  int round = 0;           // 1-based round in which it was rejected
};

struct SnoopingResult {
  AdjustmentResult adjustment;  // the final least-squares adjustment without the rejected ones
  std::vector<ObservationTest> tests;  // of the final adjustment, one per active observation
  std::vector<RejectedObservation> rejected;
  // Observations left out because a rejection left their free point with a single ray (the
  // point is then not determined and is dropped from the adjustment).
  std::vector<int> dropped_observations;
  int rounds = 0;               // adjustments solved
  int num_untestable = 0;       // in the final adjustment
};

// Tests every observation of an adjustment computed with SolveOptions::compute_redundancy.
std::vector<ObservationTest> TestObservations(const AdjustmentResult& adjustment,
                                              const SnoopingOptions& options);

// Data snooping on a network (see the top of this file). config.excluded_observations are left
// out from the start; options.compute_covariance and compute_redundancy are switched on.
SnoopingResult AdjustWithDataSnooping(const Network& network,
                                      const AdjustmentConfig& config,
                                      const SolveOptions& options,
                                      const SnoopingOptions& snooping);

}  // namespace collinear

#endif  // COLLINEAR_ESTIMATION_ROBUST_H_
