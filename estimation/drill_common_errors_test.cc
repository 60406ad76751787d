// The drill adjustment's covariance with errors shared by all samples of one image
// (DrillAdjustmentOptions::common, DrillCommonErrors) against an independent computation: a
// Monte Carlo of the adjustment whose observations carry, besides the samples' independent
// noise, per camera a common offset of the imaged axis across itself, a common tilt of it and a
// common shift of the stripe edges along it, drawn from the model. The reported covariance must
// match the sample covariance of the estimates within the band of the trial count (per axis and
// the Mahalanobis d^2), and the independent-only covariance N^-1 must fail it (the test can
// fail). Also the two-camera sigma0 gate (two_camera_gate_probability) and ChiSquareQuantile.
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <cmath>
#include <random>
#include <vector>

#include "estimation/drill_adjustment.h"
#include "estimation/errors.h"
#include "estimation/rig_io.h"
#include "tests/drill_fixtures.h"
#include "tests/test_support.h"

namespace collinear {
namespace {

using testing::DrillNoise;
using testing::SimulateDrill;

const Eigen::Vector3d kCentre(149.8, 246.7, 351.3);
Eigen::Vector3d Axis() { return Eigen::Vector3d(0.66, 0.74, -0.15).normalized(); }
const DrillNoise kNoise{0.2, 0.1, 1.0};

// Moves one camera's samples by its common errors: the axis samples across the imaged axis by
// across_px + tilt_rad t (t px along it from the edge samples' mean, the chuck), the edge
// samples along it by along_px (plus scale t, t from the edges' mean). The image directions
// from the observation.
void AddCommonErrors(double across_px, double tilt_rad, double along_px, double scale,
                     DrillImageObservation* o) {
  const Eigen::Vector2d u(o->axis_dc, o->axis_dr), v(-o->axis_dr, o->axis_dc);
  Eigen::Vector2d mean_edge = Eigen::Vector2d::Zero();
  for (const DrillEdgeSample& s : o->edges) mean_edge += Eigen::Vector2d(s.pixel.c, s.pixel.r);
  mean_edge /= static_cast<double>(o->edges.size());
  for (DrillAxisSample& s : o->axis) {
    const double t = u.dot(Eigen::Vector2d(s.pixel.c, s.pixel.r) - mean_edge);
    const Eigen::Vector2d d = v * (across_px + tilt_rad * t);
    s.pixel.c += d.x();
    s.pixel.r += d.y();
  }
  for (DrillEdgeSample& s : o->edges) {
    const double t = u.dot(Eigen::Vector2d(s.pixel.c, s.pixel.r) - mean_edge);
    const Eigen::Vector2d d = u * (along_px + scale * t);
    s.pixel.c += d.x();
    s.pixel.r += d.y();
  }
}

struct MonteCarloResult {
  Eigen::Vector3d ratio_common;  // per axis: sample variance / mean reported (common model)
  Eigen::Vector3d ratio_plain;   // the same for the independent-only N^-1
  double d2_common = 0.0;        // mean e^T C^-1 e with the common model's C
  double d2_plain = 0.0;
  int trials = 0;
};

MonteCarloResult RunMonteCarlo(const std::vector<int>& cameras, const DrillCommonErrors& model,
                               int trials, uint32_t seed) {
  const Rig rig = ReadRig(testing::ConfigPath("room_rig.yaml"));
  std::mt19937 rng(seed);
  std::normal_distribution<double> gauss(0.0, 1.0);
  DrillAdjustmentOptions common;
  common.common = model;
  common.huber_k = 0.0;  // the Monte Carlo's errors are Gaussian: no down-weighting
  common.max_camera_rms = 0.0;
  DrillAdjustmentOptions plain = common;
  plain.common = DrillCommonErrors();
  MonteCarloResult out;
  Eigen::Vector3d sq = Eigen::Vector3d::Zero(), var_c = Eigen::Vector3d::Zero(),
                  var_p = Eigen::Vector3d::Zero();
  for (int t = 0; t < trials; ++t) {
    std::vector<DrillImageObservation> obs;
    for (int k : cameras) {
      DrillImageObservation o = SimulateDrill(rig.cameras[k], k, kCentre, Axis(), DrillGeometry(),
                                              kNoise, &rng, true);
      AddCommonErrors(model.across_px * gauss(rng), model.tilt_rad * gauss(rng),
                      model.along_px * gauss(rng), model.scale * gauss(rng), &o);
      obs.push_back(o);
    }
    const Eigen::Vector3d guess = kCentre + Eigen::Vector3d(0.01, -0.01, 0.01);
    const DrillAdjustmentResult rc = AdjustDrill(rig, obs, guess, Axis(), common);
    const DrillAdjustmentResult rp = AdjustDrill(rig, obs, guess, Axis(), plain);
    EXPECT_TRUE(rc.common_errors);
    EXPECT_FALSE(rp.common_errors);
    // The estimate does not depend on the covariance model.
    EXPECT_LT((rc.centre - rp.centre).norm(), 1e-9);
    const Eigen::Vector3d e = rc.centre - kCentre;
    sq += e.cwiseAbs2();
    var_c += rc.centre_covariance.diagonal();
    var_p += rp.centre_covariance.diagonal();
    out.d2_common += e.dot(rc.centre_covariance.ldlt().solve(e));
    out.d2_plain += e.dot(rp.centre_covariance.ldlt().solve(e));
  }
  out.ratio_common = sq.cwiseQuotient(var_c);
  out.ratio_plain = sq.cwiseQuotient(var_p);
  out.d2_common /= trials;
  out.d2_plain /= trials;
  out.trials = trials;
  return out;
}

void ExpectWithinBand(const MonteCarloResult& r, const char* what) {
  // A sample variance of n Gaussian draws: relative standard error sqrt(2 / n); the mean d^2 of
  // chi-square(3): 3 +- sqrt(6 / n). 3 standard errors.
  const double band = 3.0 * std::sqrt(2.0 / r.trials);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(r.ratio_common[i], 1.0, band) << what << " axis " << i;
  }
  EXPECT_NEAR(r.d2_common, 3.0, 3.0 * std::sqrt(6.0 / r.trials)) << what;
  // Without the common errors the covariance is too small, by more than the band somewhere.
  EXPECT_GT(r.ratio_plain.maxCoeff(), 1.0 + 2.0 * band) << what;
  EXPECT_GT(r.d2_plain, 3.0 + 3.0 * 3.0 * std::sqrt(6.0 / r.trials)) << what;
  std::printf("%s: %d trials, var ratio (common model) %.3f / %.3f / %.3f, d2 %.2f; "
              "independent only %.3f / %.3f / %.3f, d2 %.2f (band +-%.3f)\n",
              what, r.trials, r.ratio_common[0], r.ratio_common[1], r.ratio_common[2],
              r.d2_common, r.ratio_plain[0], r.ratio_plain[1], r.ratio_plain[2], r.d2_plain,
              band);
}

TEST(DrillCommonErrorsTest, MonteCarloTwoCamerasAcrossAlongTilt) {
  DrillCommonErrors model;
  model.across_px = 0.1;
  model.tilt_rad = 0.001;
  model.along_px = 0.1;
  ExpectWithinBand(RunMonteCarlo({0, 2}, model, 500, 5), "cameras 0, 2");
}

TEST(DrillCommonErrorsTest, MonteCarloThreeCamerasWithEdgeScale) {
  DrillCommonErrors model;
  model.across_px = 0.08;
  model.along_px = 0.12;
  model.scale = 0.002;
  ExpectWithinBand(RunMonteCarlo({0, 1, 2}, model, 500, 6), "cameras 0, 1, 2");
}

// Cameras 0 and 2's observations with the samples' independent noise alone.
std::vector<DrillImageObservation> CamerasZeroAndTwo(const Rig& rig, uint32_t seed) {
  std::mt19937 rng(seed);
  std::vector<DrillImageObservation> obs;
  for (int k : {0, 2}) {
    obs.push_back(SimulateDrill(rig.cameras[k], k, kCentre, Axis(), DrillGeometry(), kNoise,
                                &rng, true));
  }
  return obs;
}

// No common errors, independent_scale s: the sandwich is N^-1 (s^2 N_img + N_other) N^-1, which
// without priors, widths or centres is exactly s^2 N^-1.
TEST(DrillCommonErrorsTest, IndependentScaleAloneScalesTheCovariance) {
  const Rig rig = ReadRig(testing::ConfigPath("room_rig.yaml"));
  std::vector<DrillImageObservation> obs = CamerasZeroAndTwo(rig, 7);
  DrillAdjustmentOptions plain;
  DrillAdjustmentOptions scaled;
  scaled.common.across_px = 1e-12;  // enabled, negligible
  scaled.common.independent_scale = 1.3;
  const DrillAdjustmentResult rp = AdjustDrill(rig, obs, kCentre, Axis(), plain);
  const DrillAdjustmentResult rs = AdjustDrill(rig, obs, kCentre, Axis(), scaled);
  EXPECT_LT((rs.centre_covariance - 1.69 * rp.centre_covariance).norm(),
            1e-6 * rp.centre_covariance.norm());
  EXPECT_LT((rs.tip_covariance - 1.69 * rp.tip_covariance).norm(),
            1e-6 * rp.tip_covariance.norm());
  // One camera (below min_cameras 2): the scalar path, unchanged.
  DrillPrior prior;
  prior.axis = Axis();
  const DrillAdjustmentResult p1 = AdjustDrill(rig, {obs[1]}, kCentre, Axis(), plain, prior);
  const DrillAdjustmentResult s1 = AdjustDrill(rig, {obs[1]}, kCentre, Axis(), scaled, prior);
  EXPECT_FALSE(s1.common_errors);
  EXPECT_LT((s1.centre_covariance - p1.centre_covariance).norm(),
            1e-12 * p1.centre_covariance.norm());
}

TEST(DrillCommonErrorsTest, ChiSquareQuantileMatchesTables) {
  // chi-square (1 - p) quantiles from the tables.
  EXPECT_NEAR(ChiSquareQuantile(10, 1e-3), 29.588, 0.01 * 29.588);
  EXPECT_NEAR(ChiSquareQuantile(30, 1e-3), 59.703, 0.01 * 59.703);
  EXPECT_NEAR(ChiSquareQuantile(40, 0.05), 55.758, 0.005 * 55.758);
  EXPECT_NEAR(ChiSquareQuantile(100, 1e-3), 149.449, 0.005 * 149.449);
}

// Two cameras, one of them with its stripe edges 2.5 px (25 sigma) off: the two do not fit each
// other, neither can be left out, the gate refuses the fix; without it the fix is reported.
TEST(DrillCommonErrorsTest, TwoCameraGateRefusesCamerasThatDoNotFit) {
  const Rig rig = ReadRig(testing::ConfigPath("room_rig.yaml"));
  std::vector<DrillImageObservation> obs = CamerasZeroAndTwo(rig, 8);
  DrillAdjustmentOptions gated;
  gated.two_camera_gate_probability = 1e-5;
  // Good samples pass the gate.
  const DrillAdjustmentResult good = AdjustDrill(rig, obs, kCentre, Axis(), gated);
  EXPECT_EQ(good.num_cameras_used(), 2);
  // A camera whose stripe edges are 2.5 px off along the axis, its axis line tilted by 3 mrad.
  AddCommonErrors(0.0, 0.003, 2.5, 0.0, &obs[1]);
  DrillAdjustmentOptions open = gated;
  open.two_camera_gate_probability = 0.0;
  const DrillAdjustmentResult bad = AdjustDrill(rig, obs, kCentre, Axis(), open);
  EXPECT_EQ(bad.num_cameras_used(), 2);
  EXPECT_GT(bad.sigma0_hat * bad.sigma0_hat * bad.redundancy,
            ChiSquareQuantile(bad.redundancy, 1e-5));
  EXPECT_THROW(AdjustDrill(rig, obs, kCentre, Axis(), gated), GeometryError);
  // Bad options are named.
  std::string error;
  gated.two_camera_gate_probability = 0.7;
  EXPECT_FALSE(gated.Check(&error));
  EXPECT_NE(error.find("two_camera_gate_probability"), std::string::npos) << error;
  DrillAdjustmentOptions neg;
  neg.common.along_px = -1.0;
  EXPECT_FALSE(neg.Check(&error));
  EXPECT_NE(error.find("along_px"), std::string::npos) << error;
}

}  // namespace
}  // namespace collinear
