// The Ceres builder and the LESS bundle adjustment (engineer "less", estimation/bundle_less.h)
// on the same Network: estimates to 1e-8 relative, sigmas to 1e-6 relative (issue 3, section 6).
// Both use the residual and weight convention of network.h.
#if __has_include("estimation/bundle_less.h")
#define COLLINEAR_HAVE_BUNDLE_LESS 1
#include "estimation/bundle_less.h"
#endif

#include <cmath>
#include <iostream>
#include <random>

#include <gtest/gtest.h>

#include "estimation/problem_builder.h"
#include "tests/builder_fixtures.h"

namespace collinear {
namespace {

#ifdef COLLINEAR_HAVE_BUNDLE_LESS

SolveOptions Tight() {
  SolveOptions o;
  o.function_tolerance = 1e-16;
  o.gradient_tolerance = 1e-20;
  o.parameter_tolerance = 1e-16;
  o.max_iterations = 200;
  return o;
}

// |a - b| <= tol * max(|a|, |b|, floor): relative, with a floor for values near zero.
void ExpectRelative(double a, double b, double tol, double floor, const std::string& what) {
  EXPECT_LE(std::abs(a - b), tol * std::max({std::abs(a), std::abs(b), floor})) << what << ": "
                                                                                 << a << " vs " << b;
}

struct Agreement {
  double max_estimate_rel = 0.0;
  double max_sigma_rel = 0.0;
};

void Compare(const Network& net,
             const AdjustmentResult& ceres_result,
             const BundleLessResult& less,
             const std::vector<int>& estimate_iop,
             Agreement* agreement) {
  EXPECT_EQ(ceres_result.redundancy, less.redundancy);
  EXPECT_EQ(ceres_result.num_parameters, less.num_unknowns);
  ExpectRelative(ceres_result.sigma0_hat, less.sigma0_hat, 1e-6, 0.0, "sigma0_hat");
  auto note = [&](double a, double b, double floor, double* max_rel) {
    *max_rel = std::max(*max_rel, std::abs(a - b) / std::max({std::abs(a), std::abs(b), floor}));
  };
  for (size_t p = 0; p < net.photos.size(); ++p) {
    const Eop& c = ceres_result.network.photos[p].eop();
    const Eop sc = ceres_result.EopSigma(static_cast<int>(p), false);
    for (int i = 0; i < kNumEop; ++i) {
      const std::string what = net.photos[p].name() + " " + EopName(i);
      ExpectRelative(c[i], less.eops[p][i], 1e-8, 1.0, what);
      note(c[i], less.eops[p][i], 1.0, &agreement->max_estimate_rel);
      const double sl = std::sqrt(less.photo_covariance[p](i, i));
      ExpectRelative(sc[i], sl, 1e-6, 0.0, what + " sigma");
      note(sc[i], sl, 1e-300, &agreement->max_sigma_rel);
    }
  }
  for (size_t j = 0; j < net.points.size(); ++j) {
    const Eigen::Vector3d s = ceres_result.PointSigma(static_cast<int>(j), false);
    for (int k = 0; k < 3; ++k) {
      const double a = ceres_result.network.points[j].xyz[k], b = less.points[j][k];
      ExpectRelative(a, b, 1e-8, 1.0, "point " + std::to_string(j));
      note(a, b, 1.0, &agreement->max_estimate_rel);
      const double sl = std::sqrt(std::max(0.0, less.point_covariance[j](k, k)));
      ExpectRelative(s[k], sl, 1e-6, 1e-15, "point sigma " + std::to_string(j));
      if (sl > 0.0) note(s[k], sl, 1e-300, &agreement->max_sigma_rel);
    }
  }
  if (!estimate_iop.empty()) {
    const Iop& c = ceres_result.network.photos[0].iop();
    const Iop sc = ceres_result.IopSigma(0, false);
    for (size_t k = 0; k < estimate_iop.size(); ++k) {
      const int i = estimate_iop[k];
      ExpectRelative(c[i], less.iops[0][i], 1e-8, 1e-3, IopName(i));
      note(c[i], less.iops[0][i], 1e-3, &agreement->max_estimate_rel);
      const double sl = std::sqrt(less.iop_covariance[0](k, k));
      ExpectRelative(sc[i], sl, 1e-6, 0.0, std::string(IopName(i)) + " sigma");
      note(sc[i], sl, 1e-300, &agreement->max_sigma_rel);
    }
  }
}

TEST(LessAgreement, RoomSurveyWithTieAndWeightedControl) {
  Network net = testing::RoomSurvey(60, 0.5, 3);
  std::vector<int> photos_of_point(net.points.size(), 0);
  for (const auto& o : net.observations) ++photos_of_point[o.point];
  for (size_t j = 0; j < net.points.size(); ++j) {
    if (j % 3 == 1 && photos_of_point[j] >= 2) {
      net.points[j].kind = NetworkPoint::Kind::kUnknown;
      net.points[j].xyz += Eigen::Vector3d(0.01, -0.01, 0.005);
    } else if (j % 3 == 2) {
      net.points[j].kind = NetworkPoint::Kind::kWeightedControl;
      net.points[j].sigma_m = Eigen::Vector3d(0.002, 0.002, 0.003);
    }
  }
  for (Camera& cam : net.photos) {
    Eop e = cam.eop();
    e[0] += 0.005;
    e[4] -= 0.02;
    cam.set_eop(e);
  }
  const AdjustmentResult c = Adjust(net, AdjustmentConfig(), Tight());
  BundleLessOptions lo;
  lo.less.tolerance_sigma = 1e-8;
  lo.less.max_iterations = 50;
  const BundleLessResult l = BundleAdjustLess(net, lo);
  Agreement a;
  Compare(net, c, l, {}, &a);
  std::cout << "room survey: max relative difference, estimates " << a.max_estimate_rel
            << ", sigmas " << a.max_sigma_rel << "\n";
}

TEST(LessAgreement, SelfCalibrationRing) {
  Network net = testing::CalibrationRing(10, 60, 0.3, 5);
  for (Camera& cam : net.photos) {
    Iop iop = cam.iop();
    iop.f() += 0.02;
    iop[kIopK1] = 0.0;
    cam.set_iop(iop);
    Eop e = cam.eop();
    e[1] += 0.003;
    e[5] += 0.02;
    cam.set_eop(e);
  }
  const std::vector<int> estimate = {kIopF, kIopXo, kIopYo, kIopK1, kIopK2, kIopP1, kIopP2};
  AdjustmentConfig config;
  for (int i : estimate) config.free_iop.set(i);
  const AdjustmentResult c = Adjust(net, config, Tight());
  BundleLessOptions lo;
  lo.less.tolerance_sigma = 1e-8;
  lo.less.max_iterations = 50;
  lo.estimate_iop = estimate;
  const BundleLessResult l = BundleAdjustLess(net, lo);
  Agreement a;
  Compare(net, c, l, estimate, &a);
  std::cout << "self-calibration: max relative difference, estimates " << a.max_estimate_rel
            << ", sigmas " << a.max_sigma_rel << "\n";
}

#else

TEST(LessAgreement, RoomSurveyWithTieAndWeightedControl) {
  GTEST_SKIP() << "estimation/bundle_less.h (engineer \"less\") is not on this branch yet";
}

#endif  // COLLINEAR_HAVE_BUNDLE_LESS

}  // namespace
}  // namespace collinear
