// The 3D drill adjustment (drill_adjustment.h) on the room rig (configs/room_rig.yaml):
// observations generated from the exact model (axis points projected, stripe-edge points built
// independently from the viewing angle) plus Gaussian noise; recovery, Monte Carlo sigma vs
// scatter, Jacobians against ceres::Jet and central differences, degeneracy, a wrong camera
// rejected, a gross sample down-weighted, the prior path, the axis' sign.
#include "estimation/drill_adjustment.h"

#include <ceres/jet.h>
#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <iostream>
#include <cmath>
#include <random>

#include "estimation/bwb_model.h"
#include "estimation/errors.h"
#include "estimation/rig_io.h"
#include "tests/drill_fixtures.h"
#include "tests/test_support.h"

namespace collinear {
namespace {

using testing::DrillNoise;
using testing::EdgeByAngles;
using testing::SimulateDrill;

const Eigen::Vector3d kCentre(149.8, 246.7, 351.3);
Eigen::Vector3d Axis() { return Eigen::Vector3d(0.66, 0.74, -0.15).normalized(); }

Rig RoomRig() { return ReadRig(testing::ConfigPath("room_rig.yaml")); }

std::vector<DrillImageObservation> SimulateAll(const Rig& rig, const std::vector<int>& cameras,
                                               const DrillNoise& sigma, std::mt19937* rng,
                                               bool noisy,
                                               const Eigen::Vector3d& c = kCentre,
                                               const Eigen::Vector3d& a = Axis()) {
  std::vector<DrillImageObservation> obs;
  for (int k : cameras) {
    obs.push_back(SimulateDrill(rig.cameras[k], k, c, a, DrillGeometry(), sigma, rng, noisy));
  }
  return obs;
}

// A perturbed start: 2 cm off, the axis 5 deg off.
Eigen::Vector3d GuessCentre() { return kCentre + Eigen::Vector3d(0.012, -0.01, 0.013); }
Eigen::Vector3d GuessAxis() {
  return (Axis() + 0.09 * TangentBasis(Axis()).col(0)).normalized();
}

const DrillNoise kNoise{0.2, 0.1, 1.0};

TEST(DrillAdjustmentTest, EdgePointMatchesTheConstructionByAngles) {
  const Rig rig = RoomRig();
  for (const Camera& cam : rig.cameras) {
    for (int j = 0; j < 4; ++j) {
      const double s = DrillGeometry().EdgeOffset(j);
      const Eigen::Vector3d e = DrillEdgePoint<double>(kCentre, Axis(), cam.center(), s, 0.025);
      EXPECT_LT((e - EdgeByAngles(kCentre, Axis(), cam.center(), s, 0.025)).norm(), 1e-12);
    }
  }
  EXPECT_DOUBLE_EQ(DrillGeometry().EdgeOffset(0), -0.03);
  EXPECT_DOUBLE_EQ(DrillGeometry().EdgeOffset(3), 0.03);
}

// h is the distance, in the ideal photo plane, from the line through the ideal projections of
// two axis points.
TEST(DrillAdjustmentTest, AxisDistanceIsTheDistanceFromTheProjectedAxis) {
  const Rig rig = RoomRig();
  for (const Camera& cam : rig.cameras) {
    Eigen::Vector2d x0, x1;
    const Eigen::Vector3d p0 = kCentre - 0.1 * Axis(), p1 = kCentre + 0.2 * Axis();
    ASSERT_TRUE(ProjectIdeal(cam.iop().data(), cam.eop().data(), p0.data(), x0.data()));
    ASSERT_TRUE(ProjectIdeal(cam.iop().data(), cam.eop().data(), p1.data(), x1.data()));
    const Eigen::Vector2d u = (x1 - x0).normalized();
    const Eigen::Vector2d nrm(-u.y(), u.x());
    for (double off_mm : {0.0, 0.0035, -0.01, 0.05}) {
      const Eigen::Vector2d q = x0 + 0.3 * (x1 - x0) + off_mm * nrm;
      double h;
      ASSERT_TRUE(DrillAxisDistance(cam, kCentre, Axis(), q, &h, nullptr, nullptr));
      EXPECT_NEAR(std::abs(h), std::abs(off_mm), 1e-12) << cam.name();
      double ht;
      ASSERT_TRUE(DrillAxisDistance<double>(cam.iop().data(), cam.eop().data(), kCentre, Axis(),
                                            q.data(), &ht));
      EXPECT_DOUBLE_EQ(h, ht);
    }
  }
}

TEST(DrillAdjustmentTest, AnalyticJacobiansMatchJetAndNumeric) {
  const Rig rig = RoomRig();
  using Jet6 = ceres::Jet<double, 6>;
  for (const Camera& cam : rig.cameras) {
    // Axis distance at a point 3 px off the axis.
    Eigen::Vector2d x0;
    ASSERT_TRUE(ProjectIdeal(cam.iop().data(), cam.eop().data(), kCentre.data(), x0.data()));
    const Eigen::Vector2d q = x0 + Eigen::Vector2d(0.007, -0.004);
    double h;
    Eigen::RowVector3d dc, da;
    ASSERT_TRUE(DrillAxisDistance(cam, kCentre, Axis(), q, &h, &dc, &da));
    Eigen::Matrix<Jet6, 3, 1> cj, aj;
    for (int i = 0; i < 3; ++i) {
      cj[i] = Jet6(kCentre[i], i);
      aj[i] = Jet6(Axis()[i], 3 + i);
    }
    std::array<Jet6, kNumIop> iop;
    std::array<Jet6, kNumEop> eop;
    for (int i = 0; i < kNumIop; ++i) iop[i] = Jet6(cam.iop()[i]);
    for (int i = 0; i < kNumEop; ++i) eop[i] = Jet6(cam.eop()[i]);
    const Jet6 qj[2] = {Jet6(q.x()), Jet6(q.y())};
    Jet6 hj;
    ASSERT_TRUE(DrillAxisDistance<Jet6>(iop.data(), eop.data(), cj, aj, qj, &hj));
    EXPECT_NEAR(hj.a, h, 1e-14);
    for (int i = 0; i < 3; ++i) {
      EXPECT_NEAR(dc[i], hj.v[i], 1e-9 * std::max(1.0, std::abs(hj.v[i]))) << cam.name();
      EXPECT_NEAR(da[i], hj.v[3 + i], 1e-9 * std::max(1.0, std::abs(hj.v[3 + i]))) << cam.name();
    }
    Eigen::VectorXd x(6);
    x << kCentre, Axis();
    const Eigen::MatrixXd num = testing::NumericJacobian(
        [&](const Eigen::VectorXd& p) {
          double hv;
          DrillAxisDistance(cam, Eigen::Vector3d(p.head<3>()), Eigen::Vector3d(p.tail<3>()), q,
                            &hv, nullptr, nullptr);
          return Eigen::VectorXd::Constant(1, hv);
        },
        x);
    for (int i = 0; i < 3; ++i) {
      EXPECT_NEAR(dc[i], num(0, i), 1e-5 * std::max(1.0, std::abs(dc[i])));
      EXPECT_NEAR(da[i], num(0, 3 + i), 1e-5 * std::max(1.0, std::abs(da[i])));
    }

    // Edge projection, for every edge.
    for (int j = 0; j < 4; ++j) {
      const double s = DrillGeometry().EdgeOffset(j);
      Eigen::Vector2d xy;
      Eigen::Matrix<double, 2, 3> ec, ea;
      ASSERT_TRUE(DrillEdgeIdealPhoto(cam, kCentre, Axis(), s, 0.025, &xy, &ec, &ea));
      const Eigen::Matrix<Jet6, 3, 1> ej = DrillEdgePoint<Jet6>(cj, aj, cam.center(), s, 0.025);
      Jet6 xyj[2];
      ASSERT_TRUE(ProjectIdeal(iop.data(), eop.data(), ej.data(), xyj));
      for (int r = 0; r < 2; ++r) {
        EXPECT_NEAR(xyj[r].a, xy[r], 1e-12);
        for (int i = 0; i < 3; ++i) {
          EXPECT_NEAR(ec(r, i), xyj[r].v[i], 1e-9 * std::max(1.0, std::abs(ec(r, i))));
          EXPECT_NEAR(ea(r, i), xyj[r].v[3 + i], 1e-9 * std::max(1.0, std::abs(ea(r, i))));
        }
      }
      const Eigen::MatrixXd en = testing::NumericJacobian(
          [&](const Eigen::VectorXd& p) {
            Eigen::Vector2d out;
            DrillEdgeIdealPhoto(cam, Eigen::Vector3d(p.head<3>()), Eigen::Vector3d(p.tail<3>()),
                                s, 0.025, &out, nullptr, nullptr);
            return Eigen::VectorXd(out);
          },
          x);
      EXPECT_LT((en.leftCols(3) - ec).norm(), 1e-5 * ec.norm()) << cam.name();
      EXPECT_LT((en.rightCols(3) - ea).norm(), 1e-5 * ea.norm()) << cam.name();
    }
  }
}

TEST(DrillAdjustmentTest, TangentBasisIsOrthonormal) {
  for (const Eigen::Vector3d& a : {Axis(), Eigen::Vector3d(Eigen::Vector3d::UnitZ()),
                                   Eigen::Vector3d(Eigen::Vector3d(1, 1e-9, 0).normalized())}) {
    const Eigen::Matrix<double, 3, 2> b = TangentBasis(a);
    EXPECT_NEAR((b.transpose() * b - Eigen::Matrix2d::Identity()).norm(), 0.0, 1e-14);
    EXPECT_NEAR((b.transpose() * a).norm(), 0.0, 1e-14);
  }
}

TEST(DrillAdjustmentTest, RecoversTheExactModel) {
  const Rig rig = RoomRig();
  std::mt19937 rng(1);
  for (const std::vector<int>& cams :
       {std::vector<int>{0, 1, 2, 3}, std::vector<int>{0, 2}, std::vector<int>{1, 3}}) {
    const auto obs = SimulateAll(rig, cams, kNoise, &rng, false);
    const DrillAdjustmentResult r = AdjustDrill(rig, obs, GuessCentre(), GuessAxis());
    EXPECT_LT((r.centre - kCentre).norm(), 1e-8);
    EXPECT_LT((r.axis - Axis()).norm(), 1e-8);
    EXPECT_LT((r.tip - (kCentre + 0.30 * Axis())).norm(), 1e-8);
    EXPECT_EQ(r.num_cameras_used(), static_cast<int>(cams.size()));
    EXPECT_EQ(r.num_observations, static_cast<int>(cams.size()) * (12 + 8));
    EXPECT_EQ(r.redundancy, r.num_observations - 5);
    EXPECT_LT(r.sigma0_hat, 1e-5);
    EXPECT_EQ(r.num_downweighted, 0);
  }
}

// The a priori covariance against the scatter of 400 noisy solves (within 10 %), and sigma0_hat
// around 1.
void MonteCarlo(const std::vector<int>& cams) {
  const Rig rig = RoomRig();
  std::mt19937 rng(7);
  const int trials = 400;
  std::vector<Eigen::Vector3d> dc, dt;
  Eigen::Vector3d var_c = Eigen::Vector3d::Zero(), var_t = Eigen::Vector3d::Zero();
  double s0 = 0.0;
  for (int t = 0; t < trials; ++t) {
    const auto obs = SimulateAll(rig, cams, kNoise, &rng, true);
    const DrillAdjustmentResult r = AdjustDrill(rig, obs, GuessCentre(), GuessAxis());
    dc.push_back(r.centre - kCentre);
    dt.push_back(r.tip - (kCentre + 0.30 * Axis()));
    var_c += r.centre_covariance.diagonal();
    var_t += r.tip_covariance.diagonal();
    s0 += r.sigma0_hat;
  }
  var_c /= trials;
  var_t /= trials;
  Eigen::Vector3d sc = Eigen::Vector3d::Zero(), st = Eigen::Vector3d::Zero();
  for (int t = 0; t < trials; ++t) {
    sc += dc[t].cwiseAbs2();
    st += dt[t].cwiseAbs2();
  }
  sc = (sc / trials).cwiseSqrt();
  st = (st / trials).cwiseSqrt();
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(sc[i] / std::sqrt(var_c[i]), 1.0, 0.10) << "centre axis " << i;
    EXPECT_NEAR(st[i] / std::sqrt(var_t[i]), 1.0, 0.10) << "tip axis " << i;
  }
  EXPECT_NEAR(s0 / trials, 1.0, 0.05);
  // The scale of the result: sub-millimetre for 0.2 / 0.1 px samples at 2-3 m.
  EXPECT_LT(sc.norm(), 1e-3);
}

TEST(DrillAdjustmentTest, TipJacobianMatchesCentralDifferences) {
  // tip(dC, u) = C + dC + L (a + B u) / |a + B u| differentiated numerically at 0.
  const Eigen::Vector3d a = Axis();
  const Eigen::Matrix<double, 3, 2> b = TangentBasis(a);
  const double l = 0.30;
  // (C itself cancels in the differences; left out so that they keep their digits.)
  auto tip = [&](const Eigen::Matrix<double, 5, 1>& x) {
    return Eigen::Vector3d(x.head<3>() + l * (a + b * x.tail<2>()).normalized());
  };
  const Eigen::Matrix<double, 3, 5> j = DrillTipJacobian(b, l);
  const double h = 1e-6;
  for (int i = 0; i < 5; ++i) {
    Eigen::Matrix<double, 5, 1> dx = Eigen::Matrix<double, 5, 1>::Zero();
    dx[i] = h;
    const Eigen::Vector3d col = (tip(dx) - tip(-dx)) / (2.0 * h);
    EXPECT_LT((col - j.col(i)).norm(), 1e-8) << i;
  }
  // And the reported tip covariance is J N^-1 J^T of the result.
  std::mt19937 rng(3);
  const Rig rig = RoomRig();
  const DrillAdjustmentResult r =
      AdjustDrill(rig, SimulateAll(rig, {0, 2}, kNoise, &rng, true), GuessCentre(), GuessAxis());
  const Eigen::Matrix<double, 3, 5> jr = DrillTipJacobian(r.tangent, 0.30);
  EXPECT_LT((r.tip_covariance - jr * r.cofactor * jr.transpose()).norm(),
            1e-9 * r.tip_covariance.norm());
}

// One camera with the tracker's priors (the previous fix's centre, 15 mm per axis, and its axis,
// 0.08 rad): the tip's sigma, centre and axis propagated together, against the scatter of 400
// solves whose priors are drawn from their own distributions (within 10 %).
TEST(DrillAdjustmentTest, MonteCarloTipSigmaOneCameraWithPriors) {
  const Rig rig = RoomRig();
  std::mt19937 rng(11);
  std::normal_distribution<double> gauss(0.0, 1.0);
  const int trials = 400;
  const Eigen::Vector3d tip_true = kCentre + 0.30 * Axis();
  Eigen::Vector3d var_t = Eigen::Vector3d::Zero(), sq_t = Eigen::Vector3d::Zero();
  const Eigen::Matrix<double, 3, 2> b = TangentBasis(Axis());
  for (int t = 0; t < trials; ++t) {
    const auto obs = SimulateAll(rig, {2}, kNoise, &rng, true);
    DrillPrior prior;
    prior.centre = kCentre + 0.015 * Eigen::Vector3d(gauss(rng), gauss(rng), gauss(rng));
    prior.centre_covariance = Eigen::Matrix3d::Identity() * (0.015 * 0.015);
    prior.axis = (Axis() + 0.08 * (b.col(0) * gauss(rng) + b.col(1) * gauss(rng))).normalized();
    prior.axis_sigma_rad = 0.08;
    const DrillAdjustmentResult r =
        AdjustDrill(rig, obs, *prior.centre, *prior.axis, DrillAdjustmentOptions(), prior);
    sq_t += (r.tip - tip_true).cwiseAbs2();
    var_t += r.tip_covariance.diagonal();
  }
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(std::sqrt(sq_t[i] / var_t[i]), 1.0, 0.10) << "tip axis " << i;
  }
}

TEST(DrillAdjustmentTest, MonteCarloSigmaMatchesScatterFourCameras) { MonteCarlo({0, 1, 2, 3}); }
TEST(DrillAdjustmentTest, MonteCarloSigmaMatchesScatterTwoCameras) { MonteCarlo({0, 2}); }

TEST(DrillAdjustmentTest, TakesTheAxisSignFromTheImageDirections) {
  const Rig rig = RoomRig();
  std::mt19937 rng(2);
  const auto obs = SimulateAll(rig, {0, 1, 2, 3}, kNoise, &rng, false);
  const DrillAdjustmentResult r =
      AdjustDrill(rig, obs, GuessCentre(), Eigen::Vector3d(-GuessAxis()));
  EXPECT_LT((r.axis - Axis()).norm(), 1e-8);
  EXPECT_LT((r.tip - (kCentre + 0.30 * Axis())).norm(), 1e-8);
}

TEST(DrillAdjustmentTest, RejectsAWrongCamera) {
  const Rig rig = RoomRig();
  std::mt19937 rng(3);
  auto obs = SimulateAll(rig, {0, 1, 2, 3}, kNoise, &rng, true);
  // CAM2 saw something 4 px off (a mismatch): every sample shifted across and along.
  for (DrillAxisSample& s : obs[2].axis) s.pixel.c += 4.0, s.pixel.r -= 2.0;
  for (DrillEdgeSample& e : obs[2].edges) e.pixel.c += 4.0, e.pixel.r -= 2.0;
  const DrillAdjustmentResult r = AdjustDrill(rig, obs, GuessCentre(), GuessAxis());
  ASSERT_EQ(r.cameras.size(), 4u);
  EXPECT_FALSE(r.cameras[2].used);
  EXPECT_NE(r.cameras[2].why.find("do not fit"), std::string::npos);
  EXPECT_GT(r.cameras[2].rms, 4.0);
  for (int k : {0, 1, 3}) {
    EXPECT_TRUE(r.cameras[k].used);
    EXPECT_LT(r.cameras[k].rms, 2.0);
  }
  EXPECT_LT((r.centre - kCentre).norm(), 4.0 * std::sqrt(r.centre_covariance.trace()));
  EXPECT_LT(r.sigma0_hat, 1.5);
}

TEST(DrillAdjustmentTest, DownWeightsAGrossSample) {
  const Rig rig = RoomRig();
  std::mt19937 rng(4);
  auto obs = SimulateAll(rig, {0, 1, 2, 3}, kNoise, &rng, true);
  obs[1].axis[5].pixel.c += 15.0;
  obs[3].edges[2].pixel.r += 8.0;
  const DrillAdjustmentResult r = AdjustDrill(rig, obs, GuessCentre(), GuessAxis());
  EXPECT_EQ(r.num_cameras_used(), 4);
  EXPECT_GE(r.num_downweighted, 2);
  EXPECT_LT((r.centre - kCentre).norm(), 4.0 * std::sqrt(r.centre_covariance.trace()));
  // Without the robust weights the gross samples pull the centre much further.
  DrillAdjustmentOptions plain;
  plain.huber_k = 0.0;
  plain.max_camera_rms = 0.0;
  const DrillAdjustmentResult p = AdjustDrill(rig, obs, GuessCentre(), GuessAxis(), plain);
  EXPECT_GT((p.centre - kCentre).norm(), 2.0 * (r.centre - kCentre).norm());
}

TEST(DrillAdjustmentTest, SingleCameraNeedsAnAxisPrior) {
  const Rig rig = RoomRig();
  std::mt19937 rng(5);
  const auto obs = SimulateAll(rig, {1}, kNoise, &rng, true);
  try {
    AdjustDrill(rig, obs, GuessCentre(), GuessAxis());
    FAIL() << "a single camera without a prior must throw";
  } catch (const GeometryError& e) {
    EXPECT_NE(std::string(e.what()).find("single camera (CAM1)"), std::string::npos) << e.what();
  }
  // With the previous frame as a prior (2 mm, 0.01 rad), the fix is made and consistent.
  DrillPrior prior;
  prior.centre = kCentre + Eigen::Vector3d(0.001, -0.001, 0.0005);
  prior.centre_covariance = Eigen::Matrix3d::Identity() * 4e-6;
  prior.axis = (Axis() + 0.01 * TangentBasis(Axis()).col(1)).normalized();
  prior.axis_sigma_rad = 0.01;
  const DrillAdjustmentResult r = AdjustDrill(rig, obs, GuessCentre(), GuessAxis(), {}, prior);
  EXPECT_EQ(r.num_observations, 20 + 5);
  const Eigen::Vector3d e = r.centre - kCentre;
  EXPECT_LT(e.dot(r.centre_covariance.inverse() * e), 16.0);  // chi^2(3) far tail
  // The image sharpens the prior.
  EXPECT_LT(r.centre_covariance.trace(), prior.centre_covariance.trace());
  EXPECT_LT(r.axis_covariance.trace(), 2.0 * 1e-4);
}

// Cameras seen only as matched BWB centres: the apparent centre C + k r n (bwb_model.h) built by
// ApparentBwbCentre, projected.
TEST(DrillAdjustmentTest, BwbCentreObservationsJoinTheAdjustment) {
  const Rig rig = RoomRig();
  std::mt19937 rng(10);
  const auto obs = SimulateAll(rig, {1}, kNoise, &rng, false);
  std::vector<DrillCentreObservation> centres;
  for (int k : {0, 2, 3}) {
    DrillCentreObservation c;
    c.camera = k;
    c.offset_m = 0.022;
    const Eigen::Vector3d x = ApparentBwbCentre(kCentre, Axis(), rig.cameras[k].center(), 0.022,
                                                nullptr);
    ASSERT_EQ(rig.cameras[k].ProjectToPixel(x, &c.pixel), ProjectionStatus::kOk);
    centres.push_back(c);
  }
  DrillPrior prior;
  prior.axis = (Axis() + 0.02 * TangentBasis(Axis()).col(0)).normalized();
  prior.axis_sigma_rad = 0.05;
  const DrillAdjustmentResult r =
      AdjustDrill(rig, obs, GuessCentre(), GuessAxis(), {}, prior, centres);
  ASSERT_EQ(r.cameras.size(), 4u);
  EXPECT_EQ(r.num_cameras_used(), 4);
  EXPECT_TRUE(r.cameras[1].centre_only && r.cameras[3].centre_only);
  EXPECT_FALSE(r.cameras[0].centre_only);
  EXPECT_EQ(r.num_observations, 20 + 3 * 2 + 2);
  // The centres fix C (the prior's axis pull is a fraction of its 0.02 rad offset).
  EXPECT_LT((r.centre - kCentre).norm(), 2e-4);
  // Without the prior and with one drill camera: a single camera.
  EXPECT_THROW(AdjustDrill(rig, obs, GuessCentre(), GuessAxis(), {}, {}, centres), GeometryError);
  auto twice = centres;
  twice[0].camera = 1;
  EXPECT_THROW(AdjustDrill(rig, obs, GuessCentre(), GuessAxis(), {}, prior, twice), InputError);
}

TEST(DrillAdjustmentTest, ParallelAxisPlanesAreDegenerateWithoutAPrior) {
  const Rig rig = RoomRig();
  std::mt19937 rng(6);
  // The axis along the baseline of CAM0 and CAM1: both planes contain both centres.
  const Eigen::Vector3d a = (rig.cameras[1].center() - rig.cameras[0].center()).normalized();
  const Eigen::Vector3d c(149.6, 246.2, 351.2);
  const auto obs = SimulateAll(rig, {0, 1}, kNoise, &rng, false, c, a);
  try {
    AdjustDrill(rig, obs, c + Eigen::Vector3d(0.01, 0, 0), a);
    FAIL() << "parallel axis planes must throw";
  } catch (const GeometryError& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find("nearly parallel"), std::string::npos) << what;
    EXPECT_NE(what.find("CAM0, CAM1"), std::string::npos) << what;
  }
  DrillPrior prior;
  prior.axis = a;
  prior.axis_sigma_rad = 0.01;
  const DrillAdjustmentResult r =
      AdjustDrill(rig, obs, c + Eigen::Vector3d(0.01, 0, 0), a, {}, prior);
  EXPECT_LT((r.centre - c).norm(), 1e-6);
}

TEST(DrillAdjustmentTest, BadInputIsReported) {
  const Rig rig = RoomRig();
  std::mt19937 rng(8);
  auto obs = SimulateAll(rig, {0, 3}, kNoise, &rng, true);
  {
    auto bad = obs;
    for (auto& o : bad) o.edges.clear();
    EXPECT_THROW(
        {
          try {
            AdjustDrill(rig, bad, GuessCentre(), GuessAxis());
          } catch (const GeometryError& e) {
            EXPECT_NE(std::string(e.what()).find("no stripe-edge samples"), std::string::npos);
            throw;
          }
        },
        GeometryError);
  }
  {
    auto bad = obs;
    bad[1].axis[3].pixel.r = std::nan("");
    try {
      AdjustDrill(rig, bad, GuessCentre(), GuessAxis());
      FAIL();
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("CAM3"), std::string::npos) << e.what();
    }
  }
  {
    auto bad = obs;
    bad[0].camera = 7;
    EXPECT_THROW(AdjustDrill(rig, bad, GuessCentre(), GuessAxis()), InputError);
  }
  {
    auto bad = obs;
    bad[0].edges[0].sigma_px = 0.0;
    EXPECT_THROW(AdjustDrill(rig, bad, GuessCentre(), GuessAxis()), InputError);
  }
  {
    auto bad = obs;
    bad[1].camera = 0;
    EXPECT_THROW(AdjustDrill(rig, bad, GuessCentre(), GuessAxis()), InputError);
  }
  EXPECT_THROW(AdjustDrill(rig, {}, GuessCentre(), GuessAxis()), GeometryError);
  DrillAdjustmentOptions o;
  o.geometry.radius_m = 0.0;
  EXPECT_THROW(AdjustDrill(rig, obs, GuessCentre(), GuessAxis(), o), InputError);
  EXPECT_EQ(DrillCovarianceFromName("larger"), DrillCovariance::kLarger);
  EXPECT_THROW(DrillCovarianceFromName("big"), InputError);
}

TEST(DrillAdjustmentTest, CovarianceScalingOptions) {
  const Rig rig = RoomRig();
  std::mt19937 rng(9);
  const auto obs = SimulateAll(rig, {0, 1, 2, 3}, DrillNoise{0.4, 0.2, 2.0}, &rng, true);
  // The samples claim half their real noise: sigma0_hat ~ 2.
  auto claimed = obs;
  for (auto& o : claimed) {
    for (auto& s : o.axis) s.sigma_px = 0.2;
    for (auto& e : o.edges) e.sigma_px = 0.1, e.across_sigma_px = 1.0;
  }
  DrillAdjustmentOptions a, est, larger;
  est.covariance = DrillCovariance::kEstimated;
  larger.covariance = DrillCovariance::kLarger;
  a.huber_k = est.huber_k = larger.huber_k = 0.0;
  a.max_camera_rms = est.max_camera_rms = larger.max_camera_rms = 0.0;
  const auto ra = AdjustDrill(rig, claimed, GuessCentre(), GuessAxis(), a);
  const auto re = AdjustDrill(rig, claimed, GuessCentre(), GuessAxis(), est);
  const auto rl = AdjustDrill(rig, claimed, GuessCentre(), GuessAxis(), larger);
  EXPECT_GT(ra.sigma0_hat, 1.6);
  EXPECT_LT(ra.sigma0_hat, 2.4);
  EXPECT_NEAR(re.centre_covariance(0, 0), ra.sigma0_hat * ra.sigma0_hat * ra.centre_covariance(0, 0),
              1e-15);
  EXPECT_NEAR(rl.centre_covariance(0, 0), re.centre_covariance(0, 0), 1e-15);
  EXPECT_DOUBLE_EQ(ra.covariance_scale, 1.0);
}

}  // namespace
}  // namespace collinear

namespace collinear {
namespace {

// DrillHalfWidth against the projected generators (testing::TrueHalfWidth, converted to ideal mm
// as the adjustment does), and its Jet derivatives against central differences.
TEST(DrillAdjustmentTest, HalfWidthMatchesTheProjectedSilhouettesAndItsDerivatives) {
  const Rig rig = RoomRig();
  for (int k = 0; k < 4; ++k) {
    const Camera& cam = rig.cameras[k];
    for (double radius : {0.025, 0.008}) {
      PixelPoint p, q;
      ASSERT_EQ(cam.ProjectToPixel(kCentre, &p), ProjectionStatus::kOk);
      ASSERT_EQ(cam.ProjectToPixel(kCentre + 0.01 * Axis(), &q), ProjectionStatus::kOk);
      const Eigen::Vector2d u = Eigen::Vector2d(q.c - p.c, q.r - p.r).normalized();
      const double truth_px = testing::TrueHalfWidth(cam, kCentre, Axis(), radius, p, u.x(), u.y());
      ASSERT_TRUE(std::isfinite(truth_px));
      // The true silhouette points, corrected: the half-width in the ideal photo plane.
      const PhotoPoint l = cam.CorrectPhoto(
          cam.PixelToPhoto({p.c + truth_px * u.y(), p.r - truth_px * u.x()}));
      const PhotoPoint r = cam.CorrectPhoto(
          cam.PixelToPhoto({p.c - truth_px * u.y(), p.r + truth_px * u.x()}));
      const double truth_mm = 0.5 * std::hypot(r.x - l.x, r.y - l.y);
      const PhotoPoint ideal = cam.CorrectPhoto(cam.PixelToPhoto(p));
      const double xy[2] = {ideal.x, ideal.y};
      double w = 0.0;
      ASSERT_TRUE(DrillHalfWidth(cam.iop().data(), cam.eop().data(), Eigen::Vector3d(kCentre),
                                 Axis(), radius, xy, &w));
      // The construction crosses 1 mm polyline segments: good to ~1e-4 of the width.
      EXPECT_NEAR(w, truth_mm, 2e-4 * truth_mm) << cam.name() << " radius " << radius;
      EXPECT_GT(truth_px, 1.0);

      using Jet = ceres::Jet<double, 6>;
      Eigen::Matrix<Jet, 3, 1> cj, aj;
      for (int i = 0; i < 3; ++i) {
        cj[i] = Jet(kCentre[i], i);
        aj[i] = Jet(Axis()[i], 3 + i);
      }
      Jet iop[kNumIop], eop[kNumEop], xyj[2] = {Jet(xy[0]), Jet(xy[1])};
      for (int i = 0; i < kNumIop; ++i) iop[i] = Jet(cam.iop().data()[i]);
      for (int i = 0; i < kNumEop; ++i) eop[i] = Jet(cam.eop().data()[i]);
      Jet wj;
      ASSERT_TRUE(DrillHalfWidth(iop, eop, cj, aj, radius, xyj, &wj));
      EXPECT_NEAR(wj.a, w, 1e-12);
      for (int i = 0; i < 6; ++i) {
        const double h = 1e-5;
        Eigen::Vector3d c1 = kCentre, c2 = kCentre, a1 = Axis(), a2 = Axis();
        (i < 3 ? c1[i] : a1[i - 3]) += h;
        (i < 3 ? c2[i] : a2[i - 3]) -= h;
        double w1, w2;
        ASSERT_TRUE(DrillHalfWidth(cam.iop().data(), cam.eop().data(), c1, a1, radius, xy, &w1));
        ASSERT_TRUE(DrillHalfWidth(cam.iop().data(), cam.eop().data(), c2, a2, radius, xy, &w2));
        const double numeric = (w1 - w2) / (2 * h);
        EXPECT_NEAR(wj.v[i], numeric, 1e-5 * std::abs(numeric) + 1e-9) << "parameter " << i;
      }
    }
  }
}

// One camera, no prior, the chuck's half-width 0.15 px (drill_measure's calibrated sigma on
// renders): the monocular fix. The a priori covariance against the scatter of 400 solves,
// in the covariance's own frame (the depth direction, the weak one, first), within 15 %.
TEST(DrillAdjustmentTest, MonocularMonteCarloSigmaMatchesScatterIncludingDepth) {
  const Rig rig = RoomRig();
  std::mt19937 rng(3);
  const DrillNoise noise{0.2, 0.1, 1.0, 0.15};
  const int k = 1;
  const int trials = 400;
  // The frame of the mean covariance: eigenvectors, weakest (depth-like) last.
  std::vector<Eigen::Vector3d> errors;
  Eigen::Matrix3d mean_cov = Eigen::Matrix3d::Zero();
  int failures = 0;
  for (int t = 0; t < trials; ++t) {
    const auto obs = SimulateAll(rig, {k}, noise, &rng, true);
    try {
      const DrillAdjustmentResult r = AdjustDrill(rig, obs, GuessCentre(), GuessAxis());
      EXPECT_TRUE(r.monocular);
      EXPECT_EQ(r.num_widths, 1);
      errors.push_back(r.centre - kCentre);
      mean_cov += r.centre_covariance;
    } catch (const GeometryError& e) {
      if (++failures < 4) std::cout << e.what() << "\n";
    }
  }
  // A few solves do not converge (Gauss-Newton oscillating along the weak depth): no fix.
  ASSERT_GE(static_cast<int>(errors.size()), 0.95 * trials) << failures << " solves failed";
  mean_cov /= errors.size();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(mean_cov);
  const Eigen::Vector3d depth = eig.eigenvectors().col(2);
  const Eigen::Vector3d ray = (kCentre - rig.cameras[k].center()).normalized();
  // The weak direction is (nearly) the viewing ray.
  EXPECT_GT(std::abs(depth.dot(ray)), 0.9);
  for (int i = 0; i < 3; ++i) {
    const Eigen::Vector3d dir = eig.eigenvectors().col(i);
    double ss = 0.0;
    for (const Eigen::Vector3d& e : errors) ss += std::pow(e.dot(dir), 2);
    const double scatter = std::sqrt(ss / errors.size());
    const double sigma = std::sqrt(eig.eigenvalues()(i));
    std::cout << "direction " << i << ": sigma " << sigma * 1e3 << " mm, scatter "
              << scatter * 1e3 << " mm\n";
    EXPECT_NEAR(scatter / sigma, 1.0, 0.15) << "direction " << i;
  }
  // The depth is weak but bounded: a few cm at 2-3 m from a 0.15 px width.
  EXPECT_LT(std::sqrt(eig.eigenvalues()(2)), 0.08);
  EXPECT_GT(std::sqrt(eig.eigenvalues()(2)), 0.005);
}

// Without the width a single camera still needs the prior (SingleCameraNeedsAnAxisPrior); with
// it the exact model is recovered from one image alone.
TEST(DrillAdjustmentTest, MonocularRecoversTheExactModel) {
  const Rig rig = RoomRig();
  std::mt19937 rng(1);
  for (int k = 0; k < 4; ++k) {
    const auto obs = SimulateAll(rig, {k}, DrillNoise{0.2, 0.1, 1.0, 0.15}, &rng, false);
    const DrillAdjustmentResult r = AdjustDrill(rig, obs, GuessCentre(), GuessAxis());
    EXPECT_TRUE(r.monocular);
    // The fixture's width is a polyline construction, good to ~1e-5 of it: microns in depth.
    EXPECT_LT((r.centre - kCentre).norm(), 2e-5) << rig.cameras[k].name();
    EXPECT_LT((r.axis - Axis()).norm(), 2e-4) << rig.cameras[k].name();
    EXPECT_EQ(r.num_observations, 12 + 8 + 1);
  }
}

}  // namespace
}  // namespace collinear

namespace collinear {
namespace {

// DrillAdjustmentOptions::image_covariance_scale: the reported covariance is that of the
// measured cameras' axis and edge samples with their sigmas times the scale, the silhouette
// half-widths, BWB centres and priors with their own (independently: the same adjustment of
// samples whose sigmas were scaled by hand, on exact samples so that both solve to the truth and
// N is taken at the same point); the estimate itself does not change.
TEST(DrillAdjustmentTest, ImageCovarianceScaleLeavesWidthsCentresAndPriorsTheirOwn) {
  const Rig rig = RoomRig();
  const double s = 1.4;
  DrillAdjustmentOptions plain, scaled;
  plain.huber_k = scaled.huber_k = 0.0;
  plain.max_camera_rms = scaled.max_camera_rms = 0.0;
  scaled.image_covariance_scale = s;
  std::string error;
  EXPECT_TRUE(scaled.Check(&error)) << error;
  DrillAdjustmentOptions bad = scaled;
  bad.image_covariance_scale = 0.0;
  EXPECT_FALSE(bad.Check(&error));
  EXPECT_NE(error.find("image_covariance_scale"), std::string::npos) << error;

  // One camera with its width, another camera's BWB centre, a centre and an axis prior.
  std::mt19937 rng(5);
  const DrillNoise noise{0.2, 0.1, 1.0, 0.15};
  const auto exact = SimulateAll(rig, {1}, noise, &rng, false);
  DrillCentreObservation centre;
  centre.camera = 3;
  ASSERT_EQ(rig.cameras[3].ProjectToPixel(kCentre + centre.offset_m *
                                                        ((rig.cameras[3].center() - kCentre) -
                                                         Axis() * Axis().dot(rig.cameras[3].center() - kCentre))
                                                            .normalized(),
                                          &centre.pixel),
            ProjectionStatus::kOk);
  centre.along_sigma_px = 2.0;
  centre.across_sigma_px = 3.0;
  DrillPrior prior;
  prior.centre = kCentre;
  prior.centre_covariance = Eigen::Matrix3d::Identity() * 0.03 * 0.03;
  prior.axis = Axis();
  prior.axis_sigma_rad = 0.08;
  auto by_hand = exact;
  for (DrillImageObservation& o : by_hand) {
    for (DrillAxisSample& a : o.axis) a.sigma_px *= s;  // not half_width_sigma_px
    for (DrillEdgeSample& e : o.edges) e.sigma_px *= s, e.across_sigma_px *= s;
  }
  const DrillAdjustmentResult r =
      AdjustDrill(rig, exact, GuessCentre(), GuessAxis(), scaled, prior, {centre});
  const DrillAdjustmentResult h =
      AdjustDrill(rig, by_hand, GuessCentre(), GuessAxis(), plain, prior, {centre});
  const DrillAdjustmentResult u =
      AdjustDrill(rig, exact, GuessCentre(), GuessAxis(), plain, prior, {centre});
  ASSERT_LT((r.centre - kCentre).norm(), 1e-7);
  ASSERT_LT((h.centre - kCentre).norm(), 1e-7);
  const double tol = 1e-6 * h.centre_covariance.norm();
  EXPECT_LT((r.centre_covariance - h.centre_covariance).norm(), tol);
  EXPECT_LT((r.tip_covariance - h.tip_covariance).norm(), 1e-6 * h.tip_covariance.norm());
  EXPECT_LT((r.axis_covariance - h.axis_covariance).norm(), 1e-6 * h.axis_covariance.norm());
  // Not the whole covariance scaled: the width, the BWB centre and the priors keep theirs.
  EXPECT_LT(r.centre_covariance.trace(), 0.9 * s * s * u.centre_covariance.trace());
  EXPECT_GT(r.centre_covariance.trace(), u.centre_covariance.trace());

  // Noisy samples: the estimate is the same with or without the scale; with only measured
  // cameras' axis and edge samples (no widths, no priors, no centres) the covariance is s^2 times.
  const auto noisy = SimulateAll(rig, {0, 2}, kNoise, &rng, true);
  const DrillAdjustmentResult n1 = AdjustDrill(rig, noisy, GuessCentre(), GuessAxis(), plain);
  const DrillAdjustmentResult ns = AdjustDrill(rig, noisy, GuessCentre(), GuessAxis(), scaled);
  EXPECT_LT((n1.centre - ns.centre).norm(), 1e-12);
  EXPECT_LT((ns.centre_covariance - s * s * n1.centre_covariance).norm(),
            1e-9 * n1.centre_covariance.norm());
}

}  // namespace
}  // namespace collinear
