#include "estimation/bundle_less.h"

#include <cmath>
#include <cstdio>
#include <random>

#include <gtest/gtest.h>

#include "estimation/errors.h"
#include "tests/error_fixtures.h"
#include "tests/less_fixtures.h"
#include "tests/test_support.h"

namespace collinear {
namespace {

using testing::LessRigWithCameras;
using testing::RandomRoomPoint;

struct Scene {
  Network net;                            // initial values perturbed
  std::vector<Eop> true_eops;
  std::vector<Eigen::Vector3d> true_points;
  std::vector<Camera> true_photos;
};

// num_photos cameras around the room volume, num_points points of which the first num_control
// are control (fixed or weighted with sigma 1 mm), observations with noise sigma_mm (0: none).
Scene MakeScene(int num_photos,
                int num_points,
                int num_control,
                NetworkPoint::Kind control_kind,
                double sigma_mm,
                bool noise,
                std::mt19937* rng,
                bool perturb = true) {
  Scene s;
  const Rig rig = LessRigWithCameras(num_photos);
  std::normal_distribution<double> n01(0.0, 1.0);
  for (const Camera& cam : rig.cameras) {
    s.true_photos.push_back(cam);
    s.true_eops.push_back(cam.eop());
    Camera start = cam;
    Eop e = cam.eop();
    if (perturb) {
      for (int k = 0; k < 3; ++k) e[k] += 0.01 * n01(*rng);
      for (int k = 3; k < 6; ++k) e[k] += 0.03 * n01(*rng);
    }
    start.set_eop(e);
    s.net.photos.push_back(start);
  }
  for (int j = 0; j < num_points; ++j) {
    const Eigen::Vector3d x = RandomRoomPoint(rng, 0.1);
    s.true_points.push_back(x);
    NetworkPoint p;
    p.name = "P" + std::to_string(j);
    p.xyz = x;
    if (j < num_control) {
      p.kind = control_kind;
      p.sigma_m = Eigen::Vector3d::Constant(0.001);
      if (control_kind == NetworkPoint::Kind::kWeightedControl && noise) {
        for (int k = 0; k < 3; ++k) p.xyz[k] += 0.001 * n01(*rng);
      }
    } else if (perturb) {
      for (int k = 0; k < 3; ++k) p.xyz[k] += 0.03 * n01(*rng);
    }
    s.net.points.push_back(p);
    for (int i = 0; i < num_photos; ++i) {
      PhotoPoint m;
      if (rig.cameras[i].ProjectToPhoto(x, &m) != ProjectionStatus::kOk) continue;
      if (noise) {
        m.x += sigma_mm * n01(*rng);
        m.y += sigma_mm * n01(*rng);
      }
      NetworkObservation ob;
      ob.photo = i;
      ob.point = j;
      ob.measured = m;
      ob.sigma_mm = sigma_mm;
      s.net.observations.push_back(ob);
    }
  }
  return s;
}

Eigen::Matrix3d Rot(const Eop& e) { return RotationMatrix(e.omega(), e.phi(), e.kappa()); }

class BundleBothSolvers : public ::testing::TestWithParam<ReducedSolver> {
 protected:
  BundleLessOptions Options() const {
    BundleLessOptions o;
    o.reduced_solver = GetParam();
    return o;
  }
};

TEST_P(BundleBothSolvers, NoiseFreeRecoversTruth) {
  std::mt19937 rng(1);
  for (auto kind : {NetworkPoint::Kind::kFixedControl, NetworkPoint::Kind::kWeightedControl}) {
    const Scene s = MakeScene(8, 40, 6, kind, 0.002, false, &rng);
    const BundleLessResult r = BundleAdjustLess(s.net, Options());
    for (size_t i = 0; i < s.true_eops.size(); ++i) {
      EXPECT_LT((Rot(r.eops[i]) - Rot(s.true_eops[i])).norm(), 1e-9) << i;
      for (int k = 3; k < 6; ++k) {
        EXPECT_NEAR(r.eops[i][k], s.true_eops[i][k], 1e-9 * std::abs(s.true_eops[i][k])) << i;
      }
    }
    for (size_t j = 0; j < s.true_points.size(); ++j) {
      EXPECT_LT((r.points[j] - s.true_points[j]).norm() / s.true_points[j].norm(), 1e-9) << j;
    }
    for (const auto& e : r.residuals_mm) EXPECT_LT(e.norm(), 1e-9);
    EXPECT_LT(r.sigma0_hat, 1e-5);
    const int n_obs = static_cast<int>(s.net.observations.size());
    const int weighted = kind == NetworkPoint::Kind::kWeightedControl ? 6 : 0;
    const int unknowns = 6 * 8 + 3 * (40 - 6 + weighted);
    EXPECT_EQ(r.num_unknowns, unknowns);
    EXPECT_EQ(r.redundancy, 2 * n_obs + 3 * weighted - unknowns);
    EXPECT_LE(r.iterations, 10);
  }
}

// The whitened residual vector of the whole network as a function of all unknowns, for an
// independent dense normal matrix from numeric derivatives.
Eigen::VectorXd WhitenedResiduals(const Network& net, const Eigen::VectorXd& x) {
  const int np = static_cast<int>(net.photos.size());
  std::vector<Eop> eops(np);
  for (int i = 0; i < np; ++i) {
    for (int k = 0; k < 6; ++k) eops[i][k] = x[6 * i + k];
  }
  int col = 6 * np;
  std::vector<Eigen::Vector3d> pts(net.points.size());
  std::vector<double> weight;
  for (size_t j = 0; j < net.points.size(); ++j) {
    if (net.points[j].kind == NetworkPoint::Kind::kFixedControl) {
      pts[j] = net.points[j].xyz;
    } else {
      pts[j] = x.segment<3>(col);
      col += 3;
    }
  }
  std::vector<double> out;
  for (const auto& ob : net.observations) {
    const Camera& cam = net.photos[ob.photo];
    const Eigen::Matrix2d w = ObservationSqrtInformation(cam, ob.measured, ob.sigma_mm,
                                                         net.weight_model);
    const PhotoPoint ideal = cam.CorrectPhoto(ob.measured);
    double model[2] = {0.0, 0.0};
    EXPECT_TRUE(ProjectIdeal(cam.iop().data(), eops[ob.photo].data(), pts[ob.point].data(), model));
    const Eigen::Vector2d e = w * Eigen::Vector2d(ideal.x - model[0], ideal.y - model[1]);
    out.push_back(e[0]);
    out.push_back(e[1]);
  }
  for (size_t j = 0; j < net.points.size(); ++j) {
    if (net.points[j].kind != NetworkPoint::Kind::kWeightedControl) continue;
    for (int k = 0; k < 3; ++k) out.push_back((net.points[j].xyz[k] - pts[j][k]) / net.points[j].sigma_m[k]);
  }
  return Eigen::Map<Eigen::VectorXd>(out.data(), out.size());
}

TEST_P(BundleBothSolvers, CovarianceBlocksMatchDenseNumericInverse) {
  std::mt19937 rng(2);
  const Scene s = MakeScene(4, 14, 4, NetworkPoint::Kind::kWeightedControl, 0.002, true, &rng);
  const BundleLessResult r = BundleAdjustLess(s.net, Options());
  // Independent: N = J^T J from numeric differentiation at the estimate.
  Eigen::VectorXd x(6 * 4 + 3 * 14);
  for (int i = 0; i < 4; ++i) {
    for (int k = 0; k < 6; ++k) x[6 * i + k] = r.eops[i][k];
  }
  for (int j = 0; j < 14; ++j) x.segment<3>(24 + 3 * j) = r.points[j];
  const Eigen::MatrixXd jac = testing::NumericJacobian(
      [&](const Eigen::VectorXd& v) { return WhitenedResiduals(s.net, v); }, x, 1e-7);
  const Eigen::MatrixXd cov = (jac.transpose() * jac).inverse();
  for (int i = 0; i < 4; ++i) {
    const Eigen::MatrixXd expected = cov.block<6, 6>(6 * i, 6 * i);
    EXPECT_LT((r.photo_covariance[i] - expected).norm() / expected.norm(), 1e-4) << i;
  }
  for (int j = 0; j < 14; ++j) {
    const Eigen::MatrixXd expected = cov.block<3, 3>(24 + 3 * j, 24 + 3 * j);
    EXPECT_LT((r.point_covariance[j] - expected).norm() / expected.norm(), 1e-4) << j;
  }
  // The estimate is a stationary point of the independent cost: J^T e = 0.
  const Eigen::VectorXd e = WhitenedResiduals(s.net, x);
  EXPECT_LT((jac.transpose() * e).norm(), 1e-6 * (jac.transpose() * jac).norm());
  EXPECT_NEAR(r.weighted_ssr, e.squaredNorm(), 1e-9 * e.squaredNorm());
}

TEST_P(BundleBothSolvers, DatumDefectWithoutControl) {
  std::mt19937 rng(6);
  const Scene s = MakeScene(4, 20, 0, NetworkPoint::Kind::kFixedControl, 0.002, true, &rng);
  const std::string msg = [&] {
    try {
      BundleAdjustLess(s.net, Options());
    } catch (const GeometryError& e) {
      return std::string(e.what());
    }
    return std::string("no GeometryError");
  }();
  printf("%s\n", msg.c_str());
  EXPECT_NE(msg.find("rank deficient"), std::string::npos) << msg;
  EXPECT_NE(msg.find("defect 7"), std::string::npos) << msg;
  EXPECT_NE(msg.find("datum"), std::string::npos) << msg;
  EXPECT_NE(msg.find("photo CAM"), std::string::npos) << msg;
  // Holding two photos fixes the datum (7 of 12 parameters).
  BundleLessOptions options = Options();
  options.fixed_photos = {0, 1};
  EXPECT_NO_THROW(BundleAdjustLess(s.net, options));
}

INSTANTIATE_TEST_SUITE_P(Solvers, BundleBothSolvers,
                         ::testing::Values(ReducedSolver::kDense, ReducedSolver::kSparse),
                         [](const ::testing::TestParamInfo<ReducedSolver>& info) {
                           return std::string(ReducedSolverName(info.param));
                         });

TEST(BundleLessTest, ReducedSolverNames) {
  for (auto s : {ReducedSolver::kAuto, ReducedSolver::kDense, ReducedSolver::kSparse}) {
    EXPECT_EQ(ReducedSolverFromName(ReducedSolverName(s)), s);
  }
  EXPECT_THROW(ReducedSolverFromName("cholmod"), InputError);
}

class BundleMonteCarlo : public ::testing::TestWithParam<NetworkPoint::Kind> {};

TEST_P(BundleMonteCarlo, SigmasMatchScatter) {
  std::mt19937 rng(3);
  const NetworkPoint::Kind kind = GetParam();
  const bool weighted = kind == NetworkPoint::Kind::kWeightedControl;
  const Scene base = MakeScene(5, 24, 6, kind, 0.0035, false, &rng, /*perturb=*/false);
  const int kReps = 1200;
  const int np = 5, nq = 24;
  const int dim = 6 * np + 3 * nq;
  Eigen::VectorXd sum = Eigen::VectorXd::Zero(dim), sum2 = sum, var = sum;
  double sum_s02 = 0.0;
  std::normal_distribution<double> n01(0.0, 1.0);
  BundleLessOptions options;
  for (int rep = 0; rep < kReps; ++rep) {
    Network net = base.net;
    for (auto& ob : net.observations) {
      ob.measured.x += ob.sigma_mm * n01(rng);
      ob.measured.y += ob.sigma_mm * n01(rng);
    }
    if (weighted) {
      // The priors are observations too: draw them around the truth with their sigma (1 mm).
      for (auto& p : net.points) {
        if (p.kind != NetworkPoint::Kind::kWeightedControl) continue;
        for (int k = 0; k < 3; ++k) p.xyz[k] += p.sigma_m[k] * n01(rng);
      }
    }
    const BundleLessResult r = BundleAdjustLess(net, options);
    Eigen::VectorXd d(dim), v(dim);
    for (int i = 0; i < np; ++i) {
      for (int k = 0; k < 6; ++k) {
        d[6 * i + k] = r.eops[i][k] - base.true_eops[i][k];
        v[6 * i + k] = r.photo_covariance[i](k, k);
      }
    }
    for (int j = 0; j < nq; ++j) {
      d.segment<3>(6 * np + 3 * j) = r.points[j] - base.true_points[j];
      v.segment<3>(6 * np + 3 * j) = r.point_covariance[j].diagonal();
    }
    sum += d;
    sum2 += d.cwiseAbs2();
    var += v;
    sum_s02 += r.sigma0_hat * r.sigma0_hat;
  }
  const Eigen::VectorXd mean = sum / kReps;
  double lo = 10, hi = 0;
  for (int k = 0; k < dim; ++k) {
    if (var[k] == 0.0) continue;  // fixed control
    const double ratio = std::sqrt(sum2[k] / kReps - mean[k] * mean[k]) / std::sqrt(var[k] / kReps);
    lo = std::min(lo, ratio);
    hi = std::max(hi, ratio);
    EXPECT_GT(ratio, 0.9) << "parameter " << k;
    EXPECT_LT(ratio, 1.1) << "parameter " << k;
  }
  const double rms_s0 = std::sqrt(sum_s02 / kReps);
  printf("bundle MC (%d photos, %d points, 6 %s control, %d reps): empirical/reported std in "
         "[%.3f, %.3f] over all free parameters, RMS sigma0_hat %.3f\n",
         np, nq, weighted ? "weighted" : "fixed", kReps, lo, hi, rms_s0);
  EXPECT_NEAR(rms_s0, 1.0, 0.05);
}

INSTANTIATE_TEST_SUITE_P(Control, BundleMonteCarlo,
                         ::testing::Values(NetworkPoint::Kind::kFixedControl,
                                           NetworkPoint::Kind::kWeightedControl),
                         [](const ::testing::TestParamInfo<NetworkPoint::Kind>& info) {
                           return std::string(info.param == NetworkPoint::Kind::kFixedControl
                                                  ? "fixed"
                                                  : "weighted");
                         });

TEST(BundleLessTest, IopJacobianMatchesNumeric) {
  const Rig rig = LessRigWithCameras(4);
  std::mt19937 rng(4);
  for (const Camera& cam : rig.cameras) {
    const Eigen::Vector3d x = RandomRoomPoint(&rng);
    PhotoPoint m;
    ASSERT_EQ(cam.ProjectToPhoto(x, &m), ProjectionStatus::kOk);
    m.x += 0.3;  // away from the projection, so that the residual is not zero
    Eigen::VectorXd iop0(kNumIop);
    for (int k = 0; k < kNumIop; ++k) iop0[k] = cam.iop()[k];
    iop0[kIopP3] = 1e-3;  // exercise the p3 terms too
    auto model_minus_ideal = [&](const Eigen::VectorXd& v) {
      double ideal[2], model[2] = {0.0, 0.0};
      const double meas[2] = {m.x, m.y};
      CorrectPhoto(v.data(), meas, ideal);
      EXPECT_TRUE(ProjectIdeal(v.data(), cam.eop().data(), x.data(), model));
      return Eigen::Vector2d(model[0] - ideal[0], model[1] - ideal[1]).eval();
    };
    const Eigen::MatrixXd numeric = testing::NumericJacobian(
        [&](const Eigen::VectorXd& v) { return Eigen::VectorXd(model_minus_ideal(v)); }, iop0,
        1e-7);
    Eigen::Matrix<double, 2, kNumIop, Eigen::RowMajor> analytic;
    IopJacobian(iop0.data(), cam.eop().data(), cam.rotation(), x.data(), m, analytic.data());
    for (int k = 0; k < kNumIop; ++k) {
      EXPECT_NEAR(analytic(0, k), numeric(0, k), 1e-6 * std::max(1.0, std::abs(numeric(0, k))))
          << cam.name() << " d/d" << IopName(k) << "\n" << analytic << "\n" << numeric;
      EXPECT_NEAR(analytic(1, k), numeric(1, k), 1e-6 * std::max(1.0, std::abs(numeric(1, k))))
          << cam.name() << " d/d" << IopName(k);
    }
  }
}

TEST(BundleLessTest, SelfCalibrationRecoversIop) {
  // One physical camera (CAM0's IOP) taking all 8 photos, 3D control: f, xo, yo, k1, k2, p1, p2
  // free, started off by 1-20 %.
  std::mt19937 rng(5);
  Scene s = MakeScene(8, 80, 80, NetworkPoint::Kind::kFixedControl, 0.001, false, &rng);
  const Iop truth = s.true_photos[0].iop();
  // Re-observe with the common IOP.
  s.net.observations.clear();
  for (int i = 0; i < 8; ++i) {
    Camera cam = s.true_photos[i];
    cam.set_iop(truth);
    for (int j = 0; j < 80; ++j) {
      PhotoPoint m;
      if (cam.ProjectToPhoto(s.true_points[j], &m) != ProjectionStatus::kOk) continue;
      s.net.observations.push_back({i, j, m, 0.001});
    }
  }
  Iop start = truth;
  start.f() *= 1.01;
  start.xo() += 0.01;
  start.yo() -= 0.01;
  start[kIopK1] *= 0.8;
  start[kIopK2] *= 1.2;
  start[kIopP1] *= 0.5;
  start[kIopP2] *= 1.5;
  for (auto& p : s.net.photos) p.set_iop(start);
  s.net.photo_camera_group.assign(8, 0);
  BundleLessOptions options;
  options.estimate_iop = {kIopF, kIopXo, kIopYo, kIopK1, kIopK2, kIopP1, kIopP2};
  const BundleLessResult r = BundleAdjustLess(s.net, options);
  ASSERT_EQ(r.iops.size(), 1u);
  for (int k : options.estimate_iop) {
    EXPECT_NEAR(r.iops[0][k], truth[k], 1e-7 * std::max(std::abs(truth[k]), 1e-3)) << IopName(k);
  }
  ASSERT_EQ(r.iop_covariance[0].rows(), 7);
  EXPECT_GT(r.iop_covariance[0].determinant(), 0.0);
  // Each photo's own IOP group: 8 groups.
  s.net.photo_camera_group.clear();
  const BundleLessResult r8 = BundleAdjustLess(s.net, options);
  EXPECT_EQ(r8.iops.size(), 8u);
  EXPECT_EQ(r8.num_unknowns, 8 * 6 + 8 * 7);
  for (const Iop& iop : r8.iops) EXPECT_NEAR(iop.f(), truth.f(), 1e-7);
}

std::string ThrowMessage(const Network& net, const BundleLessOptions& options = {}) {
  return testing::ErrorMessage<GeometryError>([&] { BundleAdjustLess(net, options); },
                                              "GeometryError");
}

TEST(BundleLessDegenerate, PointInOnePhoto) {
  std::mt19937 rng(7);
  Scene s = MakeScene(4, 20, 6, NetworkPoint::Kind::kFixedControl, 0.002, true, &rng);
  // Drop all but one observation of point P10.
  std::vector<NetworkObservation> kept;
  bool first = true;
  for (const auto& ob : s.net.observations) {
    if (ob.point == 10 && !first) continue;
    if (ob.point == 10) first = false;
    kept.push_back(ob);
  }
  s.net.observations = kept;
  const std::string msg = ThrowMessage(s.net);
  EXPECT_NE(msg.find("point P10"), std::string::npos) << msg;
  EXPECT_NE(msg.find("1 photo"), std::string::npos) << msg;
}

TEST(BundleLessDegenerate, CoincidentPhotosLeaveAPointUndetermined) {
  std::mt19937 rng(8);
  Scene s = MakeScene(4, 20, 6, NetworkPoint::Kind::kFixedControl, 0.002, false, &rng, false);
  // Point P12 only in photos 0 and 1, and photo 1 moved onto photo 0's centre.
  std::vector<NetworkObservation> kept;
  for (const auto& ob : s.net.observations) {
    if (ob.point == 12 && ob.photo > 1) continue;
    kept.push_back(ob);
  }
  s.net.observations = kept;
  Eop e1 = s.net.photos[1].eop();
  for (int k = 3; k < 6; ++k) e1[k] = s.net.photos[0].eop()[k];
  s.net.photos[1].set_eop(e1);
  BundleLessOptions options;
  options.fixed_photos = {0, 1, 2, 3};
  const std::string msg = ThrowMessage(s.net, options);
  EXPECT_NE(msg.find("point P12"), std::string::npos) << msg;
  EXPECT_NE(msg.find("not determined"), std::string::npos) << msg;
}

TEST(BundleLessDegenerate, BadInput) {
  std::mt19937 rng(9);
  Scene s = MakeScene(3, 10, 6, NetworkPoint::Kind::kFixedControl, 0.002, true, &rng);
  Network bad = s.net;
  bad.observations[3].photo = 9;
  bad.observations[3].source_line = 17;
  try {
    BundleAdjustLess(bad);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("line 17"), std::string::npos) << e.what();
  }
  bad = s.net;
  bad.observations[0].sigma_mm = 0;
  EXPECT_THROW(BundleAdjustLess(bad), InputError);
  BundleLessOptions options;
  options.estimate_iop = {kIopF, 12};
  std::string error;
  EXPECT_FALSE(options.Check(&error));
  EXPECT_NE(error.find("estimate_iop[1]"), std::string::npos) << error;
  EXPECT_THROW(BundleAdjustLess(s.net, options), InputError);
}

}  // namespace
}  // namespace collinear
