// The problem builder on synthetic networks with known truth: noise-free recovery, Monte Carlo
// normalised errors against the reported sigmas, self-calibration with partly free IOP, the datum
// check, the correlation warning, the redundancy bookkeeping, and the solver choice.
#include "estimation/problem_builder.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "estimation/errors.h"
#include "tests/builder_fixtures.h"

namespace collinear {
namespace {

using testing::CalibrationRing;
using testing::RoomCameras;
using testing::RoomSurvey;

// Perturbs every photo's EOP (angles by ~0.01 rad, centres by ~0.05 m) as an initial value.
void PerturbEop(Network* net, unsigned seed) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0.0, 1.0);
  for (Camera& cam : net->photos) {
    Eop e = cam.eop();
    for (int i = 0; i < 3; ++i) e[i] += 0.01 * n(rng);
    for (int i = 3; i < 6; ++i) e[i] += 0.05 * n(rng);
    cam.set_eop(e);
  }
}

TEST(Adjust, NoiseFreeSurveyRecoversTheTruth) {
  const Network truth = RoomSurvey(40, 0.0, 1);
  ASSERT_GE(truth.observations.size(), 4u * 30u);  // most points seen by all four
  Network net = truth;
  PerturbEop(&net, 2);
  const AdjustmentResult res = Adjust(net, AdjustmentConfig(), SolveOptions());
  EXPECT_TRUE(res.converged) << res.solver_report;
  EXPECT_EQ(res.num_parameters, 24);
  EXPECT_EQ(res.redundancy, 2 * static_cast<int>(truth.observations.size()) - 24);
  for (int p = 0; p < 4; ++p) {
    for (int i = 0; i < 6; ++i) {
      EXPECT_NEAR(res.network.photos[p].eop()[i], truth.photos[p].eop()[i],
                  1e-9 * std::max(1.0, std::abs(truth.photos[p].eop()[i])))
          << "photo " << p << " " << EopName(i);
    }
  }
  EXPECT_LT(res.sigma0_hat, 1e-6);
}

// Monte Carlo: normalised errors (estimate - truth) / sigma over repeated noisy surveys have unit
// RMS, and the a posteriori sigma0 has unit RMS.
TEST(Adjust, SurveySigmasMatchTheScatterOfRepeatedSolves) {
  const int runs = 40;
  double sum_z2 = 0.0, sum_s02 = 0.0;
  int n_z = 0;
  double max_z = 0.0;
  for (int run = 0; run < runs; ++run) {
    const Network truth = RoomSurvey(30, 0.0, 100);  // the same geometry every run
    std::mt19937 rng(1000 + run);
    Network net = truth;
    net.observations.clear();
    testing::Observe(&net, 0.5, &rng);
    PerturbEop(&net, 3000 + run);
    const AdjustmentResult res = Adjust(net, AdjustmentConfig(), SolveOptions());
    ASSERT_TRUE(res.converged);
    for (int p = 0; p < 4; ++p) {
      const Eop s = res.EopSigma(p, false);
      for (int i = 0; i < 6; ++i) {
        ASSERT_GT(s[i], 0.0);
        const double z = (res.network.photos[p].eop()[i] - truth.photos[p].eop()[i]) / s[i];
        sum_z2 += z * z;
        max_z = std::max(max_z, std::abs(z));
        ++n_z;
      }
    }
    sum_s02 += res.sigma0_hat * res.sigma0_hat;
  }
  const double rms_z = std::sqrt(sum_z2 / n_z);
  const double rms_s0 = std::sqrt(sum_s02 / runs);
  // 960 normalised errors: the RMS has a relative standard error of about 2.3%; runs share the
  // geometry, so allow 10%.
  EXPECT_GT(rms_z, 0.9);
  EXPECT_LT(rms_z, 1.1);
  EXPECT_LT(max_z, 4.5);
  EXPECT_NEAR(rms_s0, 1.0, 0.05);
  RecordProperty("rms_normalised_error", std::to_string(rms_z));
  RecordProperty("rms_sigma0_hat", std::to_string(rms_s0));
}

TEST(Adjust, SelfCalibrationRecoversIopWithinSigmas) {
  const IopMask free = IopMaskFromNames("f,xo,yo,k1,k2,p1,p2");
  const int runs = 8;
  double sum_z2 = 0.0;
  int n_z = 0;
  for (int run = 0; run < runs; ++run) {
    const Network truth = CalibrationRing(10, 60, 0.0, 7);
    std::mt19937 rng(500 + run);
    Network net = truth;
    net.observations.clear();
    testing::Observe(&net, 0.3, &rng);
    PerturbEop(&net, 600 + run);
    // Initial IOP off: f by 0.05 mm, principal point by 0.02 mm, no distortion.
    for (Camera& cam : net.photos) {
      Iop iop = cam.iop();
      iop.f() += 0.05;
      iop.xo() -= 0.02;
      iop.yo() += 0.02;
      for (int i = kIopK1; i < kNumIop; ++i) iop[i] = 0.0;
      cam.set_iop(iop);
    }
    AdjustmentConfig config;
    config.free_iop = free;
    const AdjustmentResult res = Adjust(net, config, SolveOptions());
    ASSERT_TRUE(res.converged) << res.solver_report;
    ASSERT_EQ(res.iop_covariance.size(), 1u);  // one camera group: one IOP block
    const Iop s = res.IopSigma(0, false);
    for (int i = 0; i < kNumIop; ++i) {
      const double est = res.network.photos[0].iop()[i];
      // Every photo of the group carries the same adjusted IOP.
      EXPECT_EQ(res.network.photos[9].iop()[i], est);
      if (!free.test(i)) {
        EXPECT_EQ(s[i], 0.0) << IopName(i);
        EXPECT_EQ(est, net.photos[0].iop()[i]) << IopName(i) << " is held";
        continue;
      }
      const double z = (est - truth.photos[0].iop()[i]) / s[i];
      EXPECT_LT(std::abs(z), 4.5) << IopName(i);
      sum_z2 += z * z;
      ++n_z;
    }
    EXPECT_EQ(res.num_parameters, 7 + 60);
  }
  const double rms_z = std::sqrt(sum_z2 / n_z);
  EXPECT_GT(rms_z, 0.6);
  EXPECT_LT(rms_z, 1.4);
  RecordProperty("rms_normalised_iop_error", std::to_string(rms_z));
}

TEST(Adjust, MissingDatumIsDetectedBeforeSolving) {
  Network net = RoomSurvey(20, 0.3, 4);
  for (auto& p : net.points) p.kind = NetworkPoint::Kind::kUnknown;
  try {
    Adjust(net, AdjustmentConfig(), SolveOptions());
    FAIL() << "no GeometryError";
  } catch (const GeometryError& e) {
    EXPECT_NE(std::string(e.what()).find("no datum"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("7 of the 7"), std::string::npos) << e.what();
  }
  // Two control points: the rotation about the line through them stays free.
  net.points[0].kind = NetworkPoint::Kind::kFixedControl;
  net.points[1].kind = NetworkPoint::Kind::kFixedControl;
  try {
    CheckDatum(net, AdjustmentConfig());
    FAIL() << "no GeometryError";
  } catch (const GeometryError& e) {
    EXPECT_NE(std::string(e.what()).find("1 of the 7"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("rotation"), std::string::npos) << e.what();
  }
  // A third, not on that line: a datum.
  net.points[2].kind = NetworkPoint::Kind::kWeightedControl;
  net.points[2].sigma_m = Eigen::Vector3d::Constant(0.001);
  EXPECT_NO_THROW(CheckDatum(net, AdjustmentConfig()));
  // One held photo fixes 6 (translation, rotation) but not the scale.
  for (auto& p : net.points) p.kind = NetworkPoint::Kind::kUnknown;
  AdjustmentConfig one_photo;
  one_photo.free_eop_by_photo[0] = EopMask();
  try {
    CheckDatum(net, one_photo);
    FAIL() << "no GeometryError";
  } catch (const GeometryError& e) {
    EXPECT_NE(std::string(e.what()).find("scale"), std::string::npos) << e.what();
  }
}

TEST(Adjust, MinimalConstraintDatumSolvesAFreeNetwork) {
  const Network truth = RoomSurvey(40, 0.0, 5);
  std::mt19937 rng(6);
  Network net = truth;
  net.observations.clear();
  testing::Observe(&net, 0.3, &rng);
  for (auto& p : net.points) {
    p.kind = NetworkPoint::Kind::kUnknown;
    p.xyz += Eigen::Vector3d(0.02, -0.01, 0.015);
  }
  for (int p = 1; p < 4; ++p) {
    Eop e = net.photos[p].eop();
    e[kEopYL] += 0.01;  // not XL: photo 2's XL is the held scale coordinate
    e[kEopZL] -= 0.01;
    net.photos[p].set_eop(e);
  }
  AdjustmentConfig config;
  config.datum = DatumKind::kMinimalConstraint;
  config.minimal_datum_photo = 0;
  config.minimal_scale_photo = 2;
  SolveOptions options;
  options.compute_redundancy = true;
  const AdjustmentResult res = Adjust(net, config, options);
  ASSERT_TRUE(res.converged);
  // 3 free photos x 6 - 1 (scale) + 3 per point.
  EXPECT_EQ(res.num_parameters, 18 - 1 + 3 * 40);
  // The held photo is unchanged and the redundancy numbers add up to the redundancy.
  for (int i = 0; i < 6; ++i) EXPECT_EQ(res.network.photos[0].eop()[i], net.photos[0].eop()[i]);
  double sum_r = 0.0;
  for (const auto& r : res.residuals) sum_r += r.qvv.trace();
  EXPECT_NEAR(sum_r, res.redundancy, 1e-6 * res.redundancy);
  // The datum photo and the scale coordinate are the truth: the solution is the truth up to noise.
  for (int p = 1; p < 4; ++p) {
    const Eop s = res.EopSigma(p, false);
    for (int i = 0; i < 6; ++i) {
      if (s[i] == 0.0) continue;
      EXPECT_LT(std::abs(res.network.photos[p].eop()[i] - truth.photos[p].eop()[i]), 5.0 * s[i])
          << p << " " << EopName(i);
    }
  }
  EXPECT_GT(res.sigma0_hat, 0.8);
  EXPECT_LT(res.sigma0_hat, 1.2);
}

TEST(Adjust, RedundancyNumbersAddUpWithWeightedControl) {
  Network net = RoomSurvey(25, 0.3, 8);
  for (int j = 0; j < 25; ++j) {
    if (j % 3 == 0) continue;
    net.points[j].kind = NetworkPoint::Kind::kWeightedControl;
    net.points[j].sigma_m = Eigen::Vector3d(0.001, 0.001, 0.002);
  }
  SolveOptions options;
  options.compute_redundancy = true;
  const AdjustmentResult res = Adjust(net, AdjustmentConfig(), options);
  const int weighted = 25 - 9;
  EXPECT_EQ(res.num_prior_rows, 3 * weighted);
  EXPECT_EQ(res.num_parameters, 24 + 3 * weighted);
  EXPECT_EQ(res.redundancy,
            2 * static_cast<int>(net.observations.size()) + 3 * weighted - 24 - 3 * weighted);
  double sum_r = 0.0;
  for (const auto& r : res.residuals) {
    EXPECT_GT(r.qvv(0, 0), 0.0);
    EXPECT_LT(r.qvv(0, 0), 1.0);
    sum_r += r.qvv.trace();
  }
  // The prior rows carry the rest of the redundancy: 0 < sum over observations < redundancy.
  EXPECT_GT(sum_r, 0.5 * res.redundancy);
  EXPECT_LT(sum_r, res.redundancy);
  // sigma0_hat^2 = e^T P e / redundancy = 2 F / redundancy.
  EXPECT_NEAR(res.sigma0_hat * res.sigma0_hat, 2.0 * res.final_cost / res.redundancy, 1e-9);
}

TEST(Adjust, WarnsAboutCorrelationsAboveThreshold) {
  // Parallel nadir photos of a nearly flat field: f and the flying height are nearly
  // indistinguishable (the dissertation's concern with self-calibration).
  Network net;
  const Camera cam0 = RoomCameras()[0];
  for (int i = 0; i < 3; ++i) {
    const Eigen::Vector3d c(1.0 * i, 0.0, 8.0);
    net.photos.emplace_back("N" + std::to_string(i), cam0.iop(),
                            testing::LookAt(c, c - Eigen::Vector3d(0, 0, 1), 0.0),
                            cam0.image_size(), cam0.pixel_size_mm());
    net.photo_camera_group.push_back(0);
  }
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> u(-3.0, 3.0), uz(0.0, 0.05);
  std::vector<Eigen::Vector3d> xyz;
  for (int j = 0; j < 50; ++j) xyz.emplace_back(1.0 + u(rng), u(rng), uz(rng));
  net.points = testing::MakePoints(xyz, NetworkPoint::Kind::kFixedControl);
  testing::Observe(&net, 0.3, &rng);
  AdjustmentConfig config;
  config.free_iop = IopMaskFromNames("f");
  const AdjustmentResult res = Adjust(net, config, SolveOptions());
  bool found = false;
  for (const auto& w : res.warnings) {
    if (w.find("correlation of f and ZL") != std::string::npos) found = true;
  }
  EXPECT_TRUE(found) << "warnings: " << ::testing::PrintToString(res.warnings);
  const auto rho = res.PhotoCorrelation(1);
  EXPECT_GT(std::abs(rho(kIopF, kNumIop + kEopZL)), 0.95);
  EXPECT_NEAR(rho(kIopF, kIopF), 1.0, 1e-12);
  // Held IOP: no IOP correlation is reported (the room's EOP correlations, such as CAM3's
  // omega-ZL of about -0.975 with 30 points, may be).
  const AdjustmentResult survey = Adjust(RoomSurvey(30, 0.3, 10), AdjustmentConfig(), SolveOptions());
  for (const auto& w : survey.warnings) {
    EXPECT_EQ(w.find("correlation of f"), std::string::npos) << w;
  }
}

TEST(Adjust, PartlyFixedEopAndAPosterioriSigmas) {
  const Network truth = RoomSurvey(30, 0.0, 11);
  std::mt19937 rng(12);
  Network net = truth;
  net.observations.clear();
  testing::Observe(&net, 0.5, &rng);
  // Wrong a priori sigma (twice the true noise): sigma0_hat ~ 0.5 and the a posteriori sigmas
  // half the a priori ones.
  for (auto& o : net.observations) o.sigma_mm *= 2.0;
  AdjustmentConfig config;
  config.free_eop_by_photo[1] = EopMaskFromNames("omega,phi,kappa");
  const AdjustmentResult res = Adjust(net, config, SolveOptions());
  EXPECT_EQ(res.num_parameters, 3 * 6 + 3);
  EXPECT_NEAR(res.sigma0_hat, 0.5, 0.05);
  const Eop prior = res.EopSigma(0, false), post = res.EopSigma(0, true);
  for (int i = 0; i < 6; ++i) EXPECT_NEAR(post[i], res.sigma0_hat * prior[i], 1e-15);
  const Eop s1 = res.EopSigma(1, false);
  for (int i = 3; i < 6; ++i) {
    EXPECT_EQ(s1[i], 0.0);
    EXPECT_EQ(res.network.photos[1].eop()[i], truth.photos[1].eop()[i]);
  }
  EXPECT_GT(s1[0], 0.0);
}

TEST(Adjust, LinearSolversAgreeAndProgressIsReported) {
  const Network truth = RoomSurvey(40, 0.0, 13);
  std::mt19937 rng(14);
  Network net = truth;
  net.observations.clear();
  testing::Observe(&net, 0.3, &rng);
  for (int j = 0; j < 40; ++j) {
    if (j >= 6) net.points[j].kind = NetworkPoint::Kind::kUnknown;
    net.points[j].xyz += Eigen::Vector3d(0.01, 0.01, -0.01);
  }
  std::vector<AdjustmentResult> results;
  for (LinearSolverChoice choice : {LinearSolverChoice::kAuto, LinearSolverChoice::kSparseSchur,
                                    LinearSolverChoice::kDenseQr}) {
    SolveOptions options;
    options.linear_solver = choice;
    int calls = 0;
    options.progress = [&calls](const IterationProgress& p) {
      ++calls;
      EXPECT_GE(p.cost, 0.0);
    };
    results.push_back(Adjust(net, AdjustmentConfig(), options));
    EXPECT_GT(calls, 1);
  }
  // The sparse covariance path gives the same sigmas as the dense one.
  SolveOptions sparse_cov;
  sparse_cov.covariance = CovarianceChoice::kSparseQr;
  results.push_back(Adjust(net, AdjustmentConfig(), sparse_cov));
  EXPECT_EQ(results[0].linear_solver, "DENSE_SCHUR");
  EXPECT_EQ(results[1].linear_solver, "SPARSE_SCHUR");
  EXPECT_EQ(results[2].linear_solver, "DENSE_QR");
  for (int k = 1; k < 4; ++k) {
    for (int p = 0; p < 4; ++p) {
      const Eop a = results[k].EopSigma(p, false), b = results[0].EopSigma(p, false);
      for (int i = 0; i < 6; ++i) EXPECT_NEAR(a[i], b[i], 1e-8 * b[i]) << k;
    }
    for (int j = 0; j < 40; ++j) {
      EXPECT_LT((results[k].network.points[j].xyz - results[0].network.points[j].xyz).norm(),
                1e-8);
      EXPECT_LT((results[k].PointSigma(j, false) - results[0].PointSigma(j, false)).norm(),
                1e-8 * results[0].PointSigma(j, false).norm() + 1e-15);
    }
  }
}

TEST(Adjust, IopSharingFollowsCameraGroups) {
  Network net = CalibrationRing(6, 40, 0.3, 15);
  net.photo_camera_group = {0, 0, 0, 1, 1, 1};
  AdjustmentConfig config;
  config.free_iop = IopMaskFromNames("f,xo,yo");
  AdjustmentResult res = Adjust(net, config, SolveOptions());
  EXPECT_EQ(res.iop_covariance.size(), 2u);
  EXPECT_EQ(res.num_parameters, 2 * 3 + 6 * 6);
  config.share_iop = false;
  res = Adjust(net, config, SolveOptions());
  EXPECT_EQ(res.iop_covariance.size(), 6u);
  EXPECT_EQ(res.num_parameters, 6 * 3 + 6 * 6);
  // Only group 1 calibrated.
  config.share_iop = true;
  config.free_iop = IopMask();
  config.free_iop_by_group[1] = IopMaskFromNames("f");
  res = Adjust(net, config, SolveOptions());
  EXPECT_EQ(res.num_parameters, 1 + 6 * 6);
  EXPECT_EQ(res.iop_block_of_photo[0], -1);
  EXPECT_EQ(res.IopSigma(0, false)[kIopF], 0.0);
  EXPECT_GT(res.IopSigma(4, false)[kIopF], 0.0);
}

TEST(Adjust, RobustLossesLimitTheInfluenceOfBlunders) {
  const Network truth = RoomSurvey(40, 0.0, 17);
  std::mt19937 rng(18);
  Network net = truth;
  net.observations.clear();
  testing::Observe(&net, 0.3, &rng);
  // 30 px blunders on every tenth observation.
  for (size_t o = 0; o < net.observations.size(); o += 10) {
    net.observations[o].measured.x += 30 * 0.0035;
  }
  auto eop_error = [&](const AdjustmentResult& r) {
    double worst = 0.0;
    for (int p = 0; p < 4; ++p) {
      const Eop s = r.EopSigma(p, false);
      for (int i = 0; i < 6; ++i) {
        worst = std::max(worst,
                         std::abs(r.network.photos[p].eop()[i] - truth.photos[p].eop()[i]) / s[i]);
      }
    }
    return worst;
  };
  const double ls = eop_error(Adjust(net, AdjustmentConfig(), SolveOptions()));
  EXPECT_GT(ls, 5.0);  // least squares is dragged away
  for (LossKind kind : {LossKind::kHuber, LossKind::kCauchy, LossKind::kTukey}) {
    SolveOptions options;
    options.loss = kind;
    options.loss_scale_sigma = 3.0;
    const double robust = eop_error(Adjust(net, AdjustmentConfig(), options));
    EXPECT_LT(robust, 0.5 * ls) << LossKindName(kind);
    if (kind != LossKind::kHuber) {
      EXPECT_LT(robust, 4.0) << LossKindName(kind);  // redescending: blunders ignored
    }
  }
}

TEST(Options, CheckNamesTheBadFieldAndNamesRoundTrip) {
  std::string error;
  SolveOptions options;
  EXPECT_TRUE(options.Check(&error));
  options.num_threads = 0;
  EXPECT_FALSE(options.Check(&error));
  EXPECT_NE(error.find("num_threads"), std::string::npos);
  options = SolveOptions();
  options.loss = LossKind::kHuber;
  options.loss_scale_sigma = -1.0;
  EXPECT_FALSE(options.Check(&error));
  EXPECT_NE(error.find("loss_scale_sigma"), std::string::npos);
  AdjustmentConfig config;
  config.priors.push_back({ParameterPrior::Block::kEop, 0, {{7, 0.0, 1.0}}});
  EXPECT_FALSE(config.Check(&error));
  EXPECT_NE(error.find("priors[0]"), std::string::npos);
  EXPECT_THROW(Adjust(RoomSurvey(10, 0.3, 1), config, SolveOptions()), InputError);
  for (LossKind k : {LossKind::kNone, LossKind::kHuber, LossKind::kCauchy, LossKind::kTukey}) {
    EXPECT_EQ(LossKindFromName(LossKindName(k)), k);
  }
  EXPECT_THROW(LossKindFromName("l1"), InputError);
  EXPECT_EQ(LinearSolverChoiceFromName("sparse_schur"), LinearSolverChoice::kSparseSchur);
  EXPECT_EQ(CovarianceChoiceFromName("dense_svd"), CovarianceChoice::kDenseSvd);
  EXPECT_EQ(DatumKindFromName("minimal"), DatumKind::kMinimalConstraint);
  EXPECT_EQ(IopMaskNames(IopMaskFromNames("f,k1,p2")), "f,k1,p2");
  EXPECT_EQ(IopMaskFromNames("all").count(), 9u);
  EXPECT_THROW(IopMaskFromNames("f,k4"), InputError);
}

TEST(Adjust, RigSigmasAndParameterPriorsActAsObservations) {
  // A prior on ZL of photo 0 tighter than the network: the estimate is pulled to it and its sigma
  // is below the prior's.
  Network net = RoomSurvey(20, 0.5, 16);
  const double zl = net.photos[0].eop()[kEopZL];
  AdjustmentConfig config;
  config.priors.push_back({ParameterPrior::Block::kEop, 0, {{kEopZL, zl + 0.001, 1e-5}}});
  const AdjustmentResult res = Adjust(net, config, SolveOptions());
  EXPECT_EQ(res.num_prior_rows, 1);
  EXPECT_NEAR(res.network.photos[0].eop()[kEopZL], zl + 0.001, 2e-5);
  EXPECT_LT(res.EopSigma(0, false)[kEopZL], 1e-5);
  // The rig's sigmas as priors: one row per given sigma.
  Eop s;
  s.v = {0.001, 0.001, 0.001, 0.002, 0.002, 0.002};
  net.photos[2].set_eop_sigma(s);
  AdjustmentConfig rig;
  rig.rig_sigmas_as_priors = true;
  EXPECT_EQ(Adjust(net, rig, SolveOptions()).num_prior_rows, 6);
}

}  // namespace
}  // namespace collinear
