// The residual functors against the camera model's analytic b-coefficients, numeric
// differentiation and a hand-written residual; templates instantiated for double and ceres::Jet.
#include "estimation/residuals.h"

#include <random>

#include <ceres/jet.h>
#include <gtest/gtest.h>

#include "estimation/network.h"
#include "estimation/rig_io.h"
#include "tests/builder_fixtures.h"
#include "tests/test_support.h"

namespace collinear {
namespace {

using RowMat = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>;

struct Case {
  Camera cam;
  Eigen::Vector3d point;
  PhotoPoint measured;
  Eigen::Matrix2d w;
};

// A room camera, a point of the room volume, a measurement 2 px off its projection, and the
// propagated weight.
Case MakeCase(int camera, unsigned seed) {
  std::mt19937 rng(seed);
  Case c{testing::RoomCameras()[camera], testing::RoomVolumePoints(1, &rng)[0], {}, {}};
  PixelPoint px;
  EXPECT_EQ(c.cam.ProjectToPixel(c.point, &px), ProjectionStatus::kOk);
  px.c += 2.0;
  px.r -= 1.5;
  c.measured = c.cam.PixelToPhoto(px);
  c.w = ObservationSqrtInformation(c.cam, c.measured, 0.5 * 0.0035, WeightModel::kPropagated);
  return c;
}

// Evaluates a cost function with Jacobians at the given blocks.
Eigen::VectorXd EvaluateCost(const ceres::CostFunction& cost,
                             const std::vector<const double*>& blocks,
                             std::vector<RowMat>* jacobians) {
  Eigen::VectorXd r(cost.num_residuals());
  std::vector<double*> ptr;
  if (jacobians != nullptr) {
    jacobians->clear();
    for (int32_t size : cost.parameter_block_sizes()) {
      jacobians->emplace_back(cost.num_residuals(), size);
    }
    for (auto& j : *jacobians) ptr.push_back(j.data());
  }
  EXPECT_TRUE(cost.Evaluate(blocks.data(), r.data(), jacobians ? ptr.data() : nullptr));
  return r;
}

// The fixtures' hard-coded room rig (shared with the benchmarks, which have no config path) is
// configs/room_rig.yaml.
TEST(BuilderFixtures, RoomCamerasAreTheRigFile) {
  const Rig rig = ReadRig(testing::ConfigPath("room_rig.yaml"));
  const std::vector<Camera> cams = testing::RoomCameras();
  ASSERT_EQ(rig.cameras.size(), cams.size());
  for (size_t c = 0; c < cams.size(); ++c) {
    EXPECT_EQ(rig.cameras[c].name(), cams[c].name());
    for (int i = 0; i < kNumIop; ++i) EXPECT_EQ(rig.cameras[c].iop()[i], cams[c].iop()[i]);
    for (int i = 0; i < kNumEop; ++i) EXPECT_EQ(rig.cameras[c].eop()[i], cams[c].eop()[i]);
    EXPECT_EQ(rig.cameras[c].pixel_size_mm(), cams[c].pixel_size_mm());
    EXPECT_EQ(rig.cameras[c].image_size().cols, cams[c].image_size().cols);
    EXPECT_EQ(rig.cameras[c].image_size().rows, cams[c].image_size().rows);
  }
}

TEST(CollinearityResidual, DoubleValueEqualsTheConventionOfNetworkH) {
  for (int cam = 0; cam < 4; ++cam) {
    const Case c = MakeCase(cam, 10 + cam);
    const CollinearityResidual functor(c.measured, c.w);
    Eigen::Vector2d r;
    ASSERT_TRUE(functor(c.cam.iop().data(), c.cam.eop().data(), c.point.data(), r.data()));
    // Independent: Camera's own lens correction and projection of the ideal point.
    const PhotoPoint ideal = c.cam.CorrectPhoto(c.measured);
    double proj[2];
    ASSERT_TRUE(ProjectIdeal(c.cam.iop().data(), c.cam.eop().data(), c.point.data(), proj));
    const Eigen::Vector2d e(ideal.x - proj[0], ideal.y - proj[1]);
    EXPECT_NEAR((r - c.w * e).norm(), 0.0, 1e-9 * r.norm());
    // 2 px off at 0.5 px sigma: about 5 sigma.
    EXPECT_GT(r.norm(), 3.0);
    EXPECT_LT(r.norm(), 8.0);
  }
}

TEST(CollinearityResidual, JetValueAndAutodiffMatchTheBCoefficients) {
  using Jet = ceres::Jet<double, 18>;
  for (int cam = 0; cam < 4; ++cam) {
    const Case c = MakeCase(cam, 20 + cam);
    const CollinearityResidual functor(c.measured, c.w);
    // Jet instantiation directly.
    Jet iop[kNumIop], eop[kNumEop], pt[3], r[2];
    for (int i = 0; i < kNumIop; ++i) iop[i] = Jet(c.cam.iop()[i], i);
    for (int i = 0; i < kNumEop; ++i) eop[i] = Jet(c.cam.eop()[i], kNumIop + i);
    for (int i = 0; i < 3; ++i) pt[i] = Jet(c.point[i], kNumIop + kNumEop + i);
    ASSERT_TRUE(functor(iop, eop, pt, r));
    Eigen::Vector2d rd;
    ASSERT_TRUE(functor(c.cam.iop().data(), c.cam.eop().data(), c.point.data(), rd.data()));
    EXPECT_NEAR(r[0].a, rd[0], 1e-12 * rd.norm());
    EXPECT_NEAR(r[1].a, rd[1], 1e-12 * rd.norm());

    // Through ceres::AutoDiffCostFunction, against -W b (Eq. 2.12).
    std::unique_ptr<ceres::CostFunction> cost(CollinearityResidual::Create(c.measured, c.w));
    std::vector<RowMat> jac;
    EvaluateCost(*cost, {c.cam.iop().data(), c.cam.eop().data(), c.point.data()}, &jac);
    Eigen::Matrix<double, 2, 6, Eigen::RowMajor> b_eop;
    Eigen::Matrix<double, 2, 3, Eigen::RowMajor> b_pt;
    ASSERT_TRUE(CollinearityJacobian(c.cam.iop().data(), c.cam.eop().data(), c.cam.rotation(),
                                     c.point.data(), b_eop.data(), b_pt.data()));
    const Eigen::MatrixXd expect_eop = -c.w * b_eop;
    const Eigen::MatrixXd expect_pt = -c.w * b_pt;
    EXPECT_LT((jac[1] - expect_eop).norm(), 1e-9 * expect_eop.norm()) << jac[1] << "\n" << expect_eop;
    EXPECT_LT((jac[2] - expect_pt).norm(), 1e-9 * expect_pt.norm()) << jac[2] << "\n" << expect_pt;
    for (int k = 0; k < 9; ++k) EXPECT_NEAR(jac[0](0, k), r[0].v[k], 1e-9 * jac[0].norm());

    // IOP block against central differences of the double residual.
    const Eigen::VectorXd x0 = Eigen::Map<const Eigen::VectorXd>(c.cam.iop().data(), kNumIop);
    auto f = [&](const Eigen::VectorXd& x) {
      Eigen::VectorXd out(2);
      functor(x.data(), c.cam.eop().data(), c.point.data(), out.data());
      return out;
    };
    const Eigen::MatrixXd num = testing::NumericJacobian(f, x0, 1e-7);
    EXPECT_LT((jac[0] - num).norm(), 1e-5 * num.norm()) << jac[0] << "\n" << num;
  }
}

TEST(CollinearityResidual, PointBehindTheCameraIsRejected) {
  const Case c = MakeCase(0, 3);
  const Eigen::Vector3d behind = 2.0 * c.cam.center() - c.point;
  Eigen::Vector2d r;
  EXPECT_FALSE(CollinearityResidual(c.measured, c.w)(c.cam.iop().data(), c.cam.eop().data(),
                                                      behind.data(), r.data()));
  CollinearityFixedIopCost fixed(c.cam.iop(), c.measured, c.w);
  const double* blocks[2] = {c.cam.eop().data(), behind.data()};
  EXPECT_FALSE(fixed.Evaluate(blocks, r.data(), nullptr));
}

TEST(CollinearityFixedIopCost, EqualsAutodiffEopAndPointBlocks) {
  for (int cam = 0; cam < 4; ++cam) {
    const Case c = MakeCase(cam, 30 + cam);
    std::unique_ptr<ceres::CostFunction> autodiff(CollinearityResidual::Create(c.measured, c.w));
    std::vector<RowMat> ja, jf;
    const Eigen::VectorXd ra =
        EvaluateCost(*autodiff, {c.cam.iop().data(), c.cam.eop().data(), c.point.data()}, &ja);
    const CollinearityFixedIopCost fixed(c.cam.iop(), c.measured, c.w);
    const Eigen::VectorXd rf = EvaluateCost(fixed, {c.cam.eop().data(), c.point.data()}, &jf);
    EXPECT_LT((ra - rf).norm(), 1e-12 * (1.0 + ra.norm()));
    EXPECT_LT((ja[1] - jf[0]).norm(), 1e-9 * ja[1].norm());
    EXPECT_LT((ja[2] - jf[1]).norm(), 1e-9 * ja[2].norm());
  }
}

TEST(CollinearityFixedCameraCost, StateWithVelocityHasZeroVelocityColumns) {
  const Case c = MakeCase(2, 40);
  std::unique_ptr<ceres::CostFunction> autodiff(CollinearityResidual::Create(c.measured, c.w));
  std::vector<RowMat> ja, j3, j6;
  const Eigen::VectorXd ra =
      EvaluateCost(*autodiff, {c.cam.iop().data(), c.cam.eop().data(), c.point.data()}, &ja);
  const CollinearityFixedCameraCost<3> cost3(c.cam.iop(), c.cam.eop(), c.measured, c.w);
  const Eigen::VectorXd r3 = EvaluateCost(cost3, {c.point.data()}, &j3);
  Eigen::Matrix<double, 6, 1> state;
  state << c.point, 0.3, -0.2, 0.1;
  const CollinearityFixedCameraCost<6> cost6(c.cam.iop(), c.cam.eop(), c.measured, c.w);
  const Eigen::VectorXd r6 = EvaluateCost(cost6, {state.data()}, &j6);
  EXPECT_LT((ra - r3).norm(), 1e-12 * (1.0 + ra.norm()));
  EXPECT_LT((ra - r6).norm(), 1e-12 * (1.0 + ra.norm()));
  EXPECT_LT((j3[0] - ja[2]).norm(), 1e-9 * ja[2].norm());
  EXPECT_LT((j6[0].leftCols(3) - ja[2]).norm(), 1e-9 * ja[2].norm());
  EXPECT_EQ(j6[0].rightCols(3).norm(), 0.0);
}

// Numeric Jacobian of a one- or two-block cost at the concatenated blocks.
void ExpectJacobiansMatchNumeric(const ceres::CostFunction& cost,
                                 const std::vector<Eigen::VectorXd>& blocks) {
  std::vector<const double*> ptr;
  for (const auto& b : blocks) ptr.push_back(b.data());
  std::vector<RowMat> jac;
  EvaluateCost(cost, ptr, &jac);
  for (size_t k = 0; k < blocks.size(); ++k) {
    auto f = [&](const Eigen::VectorXd& x) {
      std::vector<const double*> p = ptr;
      p[k] = x.data();
      Eigen::VectorXd r(cost.num_residuals());
      cost.Evaluate(p.data(), r.data(), nullptr);
      return r;
    };
    const Eigen::MatrixXd num = testing::NumericJacobian(f, blocks[k]);
    EXPECT_LT((jac[k] - num).norm(), 1e-6 * (1.0 + num.norm())) << "block " << k << "\n"
                                                                 << jac[k] << "\n" << num;
  }
}

TEST(Priors, JacobiansMatchNumericAndValuesAreWhitened) {
  // Control point: (X - X0) / sigma.
  std::unique_ptr<ceres::CostFunction> cp(
      ControlPointPrior::Create({150.0, 246.0, 351.0}, {0.002, 0.003, 0.004}));
  Eigen::VectorXd x(3);
  x << 150.004, 245.997, 351.0;
  const Eigen::VectorXd r = EvaluateCost(*cp, {x.data()}, nullptr);
  EXPECT_NEAR(r[0], 2.0, 1e-9);
  EXPECT_NEAR(r[1], -1.0, 1e-9);
  EXPECT_NEAR(r[2], 0.0, 1e-9);
  ExpectJacobiansMatchNumeric(*cp, {x});
  // Control point functor for Jet.
  using Jet = ceres::Jet<double, 3>;
  const ControlPointPrior functor({1.0, 2.0, 3.0}, {0.5, 0.5, 0.5});
  Jet xj[3] = {Jet(2.0, 0), Jet(2.0, 1), Jet(3.0, 2)}, rj[3];
  functor(xj, rj);
  EXPECT_DOUBLE_EQ(rj[0].a, 2.0);
  EXPECT_DOUBLE_EQ(rj[0].v[0], 2.0);

  // Generic prior on phi and ZL of an EOP.
  const ParameterPriorCost prior(kNumEop, {{kEopPhi, 0.5, 0.01}, {kEopZL, 352.0, 0.002}});
  Eigen::VectorXd eop(6);
  eop << 0.1, 0.52, 0.3, 1.0, 2.0, 352.001;
  const Eigen::VectorXd rp = EvaluateCost(prior, {eop.data()}, nullptr);
  ASSERT_EQ(rp.size(), 2);
  EXPECT_NEAR(rp[0], 2.0, 1e-9);
  EXPECT_NEAR(rp[1], 0.5, 1e-6);
  ExpectJacobiansMatchNumeric(prior, {eop});

  // Linear prior on two blocks.
  Eigen::MatrixXd j(3, 5);
  j << 1, 2, 0, 0, 1, 0, 1, 3, 0, 0, 2, 0, 0, 1, 1;
  Eigen::VectorXd x0(5), r0(3);
  x0 << 1, 2, 3, 4, 5;
  r0 << 0.1, -0.2, 0.3;
  const LinearPriorCost lin({2, 3}, j, x0, r0);
  Eigen::VectorXd a(2), b(3);
  a << 1.5, 2.0;
  b << 3.0, 4.5, 5.0;
  Eigen::VectorXd xab(5);
  xab << a, b;
  const Eigen::VectorXd rl = EvaluateCost(lin, {a.data(), b.data()}, nullptr);
  EXPECT_LT((rl - (j * (xab - x0) + r0)).norm(), 1e-12);
  ExpectJacobiansMatchNumeric(lin, {a, b});

  // Motion priors.
  Eigen::VectorXd s0(6), s1(6);
  s0 << 1, 2, 3, 0.5, -0.5, 0.2;
  s1 << 1.06, 1.94, 3.03, 0.6, -0.4, 0.1;
  std::unique_ptr<ceres::CostFunction> cv(ConstantVelocityPrior::Create(0.1, 0.01, 0.2));
  const Eigen::VectorXd rc = EvaluateCost(*cv, {s0.data(), s1.data()}, nullptr);
  EXPECT_NEAR(rc[0], (1.06 - 1.0 - 0.05) / 0.01, 1e-9);
  EXPECT_NEAR(rc[3], (0.6 - 0.5) / 0.2, 1e-9);
  ExpectJacobiansMatchNumeric(*cv, {s0, s1});
  std::unique_ptr<ceres::CostFunction> rw(
      RandomWalkPrior<3>::Create(Eigen::Vector3d(0.1, 0.2, 0.4)));
  Eigen::VectorXd p0 = s0.head(3), p1 = s1.head(3);
  const Eigen::VectorXd rr = EvaluateCost(*rw, {p0.data(), p1.data()}, nullptr);
  EXPECT_NEAR(rr[2], 0.03 / 0.4, 1e-12);
  ExpectJacobiansMatchNumeric(*rw, {p0, p1});
}

}  // namespace
}  // namespace collinear
