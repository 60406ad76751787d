// Tests of the templated camera model (camera_model.h) against independent computations: the
// rotation built from elementary rotations, the b-coefficients against ceres::Jet automatic
// differentiation and central differences, the lens correction written out again from Eq. 2.16-
// 2.17, and its Jacobian and inverse against Jet and numeric derivatives. Every template is
// instantiated for double and for ceres::Jet.
#include "estimation/camera_model.h"

#include <ceres/jet.h>
#include <gtest/gtest.h>

#include <Eigen/LU>
#include <cmath>
#include <random>
#include <vector>

#include "estimation/camera.h"
#include "tests/test_support.h"

namespace collinear {
namespace {

using testing::NumericJacobian;
using testing::RoomRig;
using testing::StereoRig;

// Elementary rotations of the photogrammetric convention (2.2.1), each rotating the frame by a
// positive angle about one axis.
Eigen::Matrix3d R1(double a) {
  Eigen::Matrix3d r;
  r << 1, 0, 0, 0, std::cos(a), std::sin(a), 0, -std::sin(a), std::cos(a);
  return r;
}
Eigen::Matrix3d R2(double a) {
  Eigen::Matrix3d r;
  r << std::cos(a), 0, -std::sin(a), 0, 1, 0, std::sin(a), 0, std::cos(a);
  return r;
}
Eigen::Matrix3d R3(double a) {
  Eigen::Matrix3d r;
  r << std::cos(a), std::sin(a), 0, -std::sin(a), std::cos(a), 0, 0, 0, 1;
  return r;
}

// Points in front of a camera, chosen without the code under test: the centre plus depth times
// M^T (u, v, -1), u and v spanning more than the field of view, depth 0.5..10 m.
std::vector<Eigen::Vector3d> PointsInFront(const Camera& camera, int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> uv(-0.8, 0.8), depth(0.5, 10.0);
  const Eigen::Matrix3d m =
      R3(camera.eop().kappa()) * R2(camera.eop().phi()) * R1(camera.eop().omega());
  std::vector<Eigen::Vector3d> points;
  for (int i = 0; i < n; ++i) {
    points.push_back(camera.center() +
                     depth(rng) * (m.transpose() * Eigen::Vector3d(uv(rng), uv(rng), -1.0)));
  }
  return points;
}

TEST(RotationMatrixTest, OrthonormalAndEqualToElementaryProduct) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> angle(-8.0, 8.0);  // tables use values such as 6.6 rad
  for (int i = 0; i < 200; ++i) {
    const double o = angle(rng), p = angle(rng), k = angle(rng);
    const Eigen::Matrix3d m = RotationMatrix(o, p, k);
    EXPECT_LT((m * m.transpose() - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff(), 1e-15);
    EXPECT_NEAR(m.determinant(), 1.0, 1e-15);
    const Eigen::Matrix3d expected = R3(k) * R2(p) * R1(o);
    EXPECT_LT((m - expected).cwiseAbs().maxCoeff(), 1e-15) << o << " " << p << " " << k;
  }
  for (const Camera& camera : testing::AllRigCameras()) {
    const Eop& e = camera.eop();
    EXPECT_LT(
        (camera.rotation() - R3(e.kappa()) * R2(e.phi()) * R1(e.omega())).cwiseAbs().maxCoeff(),
        1e-15)
        << camera.name();
  }
}

TEST(RotationMatrixTest, JetInstantiationMatchesDoubleAndItsDerivative) {
  using J = ceres::Jet<double, 3>;
  const double o = 4.31663518, p = -2.14026551, k = 5.95115813;
  const Eigen::Matrix<J, 3, 3> mj = RotationMatrix(J(o, 0), J(p, 1), J(k, 2));
  const Eigen::Matrix3d m = RotationMatrix(o, p, k);
  const double h = 1e-6;
  for (int a = 0; a < 3; ++a) {
    double plus[3] = {o, p, k}, minus[3] = {o, p, k};
    plus[a] += h;
    minus[a] -= h;
    const Eigen::Matrix3d d =
        (RotationMatrix(plus[0], plus[1], plus[2]) - RotationMatrix(minus[0], minus[1], minus[2])) /
        (2 * h);
    for (int i = 0; i < 3; ++i) {
      for (int j = 0; j < 3; ++j) {
        EXPECT_EQ(mj(i, j).a, m(i, j));
        EXPECT_NEAR(mj(i, j).v[a], d(i, j), 1e-9);
      }
    }
  }
}

// The b-coefficients (CollinearityJacobian) against Jet autodiff of ProjectIdeal and against
// central differences, for all six cameras of the dissertation at points all over the view.
TEST(CollinearityJacobianTest, MatchesJetAndCentralDifferences) {
  using J = ceres::Jet<double, 9>;
  int checked = 0;
  for (const Camera& camera : testing::AllRigCameras()) {
    const double* iop = camera.iop().data();
    const double* eop = camera.eop().data();
    for (const Eigen::Vector3d& point : PointsInFront(camera, 60, 11)) {
      double d_eop[12], d_point[6];
      ASSERT_TRUE(CollinearityJacobian(iop, eop, camera.rotation(), point.data(), d_eop, d_point));

      // Jet: eop in slots 0..5, point in 6..8.
      J iop_j[kNumIop], eop_j[kNumEop], point_j[3], xy_j[2];
      for (int i = 0; i < kNumIop; ++i) iop_j[i] = J(iop[i]);
      for (int i = 0; i < kNumEop; ++i) eop_j[i] = J(eop[i], i);
      for (int i = 0; i < 3; ++i) point_j[i] = J(point[i], 6 + i);
      ASSERT_TRUE(ProjectIdeal(iop_j, eop_j, point_j, xy_j));

      // Central differences of ProjectIdeal<double> in (eop, point).
      Eigen::VectorXd x0(9);
      for (int i = 0; i < 6; ++i) x0[i] = eop[i];
      for (int i = 0; i < 3; ++i) x0[6 + i] = point[i];
      const auto project = [&](const Eigen::VectorXd& x) {
        double xy[2] = {0.0, 0.0};
        EXPECT_TRUE(ProjectIdeal(iop, x.data(), x.data() + 6, xy));
        return Eigen::Vector2d(xy[0], xy[1]).eval();
      };
      const Eigen::MatrixXd numeric = NumericJacobian(
          [&](const Eigen::VectorXd& x) { return Eigen::VectorXd(project(x)); }, x0, 1e-7);

      for (int row = 0; row < 2; ++row) {
        for (int k = 0; k < 9; ++k) {
          const double analytic = k < 6 ? d_eop[row * 6 + k] : d_point[row * 3 + (k - 6)];
          const double scale = std::max(1.0, std::abs(analytic));
          EXPECT_NEAR(analytic, xy_j[row].v[k], 1e-12 * scale)
              << camera.name() << " row " << row << " col " << k;
          EXPECT_NEAR(analytic, numeric(row, k), 2e-6 * scale)
              << camera.name() << " row " << row << " col " << k;
        }
      }
      ++checked;
    }
  }
  EXPECT_EQ(checked, 6 * 60);
}

TEST(CollinearityJacobianTest, JetInstantiationMatchesDouble) {
  using J = ceres::Jet<double, 2>;
  for (const Camera& camera : testing::AllRigCameras()) {
    const Eigen::Vector3d point = PointsInFront(camera, 1, 3)[0];
    double d_eop[12], d_point[6];
    ASSERT_TRUE(CollinearityJacobian(camera.iop().data(), camera.eop().data(), camera.rotation(),
                                     point.data(), d_eop, d_point));
    J iop[kNumIop], eop[kNumEop], p[3], de[12], dp[6];
    for (int i = 0; i < kNumIop; ++i) iop[i] = J(camera.iop()[i]);
    for (int i = 0; i < kNumEop; ++i) eop[i] = J(camera.eop()[i]);
    for (int i = 0; i < 3; ++i) p[i] = J(point[i]);
    const Eigen::Matrix<J, 3, 3> m = RotationMatrix(eop[0], eop[1], eop[2]);
    ASSERT_TRUE(CollinearityJacobian(iop, eop, m, p, de, dp));
    for (int i = 0; i < 12; ++i)
      EXPECT_NEAR(de[i].a, d_eop[i], 1e-14 * std::max(1.0, std::abs(d_eop[i])));
    for (int i = 0; i < 6; ++i)
      EXPECT_NEAR(dp[i].a, d_point[i], 1e-14 * std::max(1.0, std::abs(d_point[i])));
    // Only one output requested.
    double only_point[6];
    ASSERT_TRUE(CollinearityJacobian(camera.iop().data(), camera.eop().data(), camera.rotation(),
                                     point.data(), static_cast<double*>(nullptr), only_point));
    for (int i = 0; i < 6; ++i) EXPECT_EQ(only_point[i], d_point[i]);
  }
}

TEST(CollinearityTest, BehindOrInThePlaneOfTheCameraIsRejected) {
  const Camera camera = RoomRig().cameras[0];
  const Eigen::Vector3d in_front = PointsInFront(camera, 1, 5)[0];
  const Eigen::Vector3d behind = 2.0 * camera.center() - in_front;  // mirrored through the centre
  double xy[2] = {123.0, 456.0};
  EXPECT_FALSE(ProjectIdeal(camera.iop().data(), camera.eop().data(), behind.data(), xy));
  EXPECT_EQ(xy[0], 123.0);  // unchanged
  EXPECT_FALSE(ProjectIdeal(camera.iop().data(), camera.eop().data(), camera.center().data(), xy));
  double d_point[6];
  EXPECT_FALSE(CollinearityJacobian(camera.iop().data(), camera.eop().data(), camera.rotation(),
                                    behind.data(), static_cast<double*>(nullptr), d_point));
  // And the collinearity itself: x = xo - f r/q from the plain formulas.
  ASSERT_TRUE(ProjectIdeal(camera.iop().data(), camera.eop().data(), in_front.data(), xy));
  const Eigen::Vector3d rsq = camera.rotation() * (in_front - camera.center());
  EXPECT_LT(rsq.z(), 0.0);
  EXPECT_NEAR(xy[0], camera.iop().xo() - camera.iop().f() * rsq.x() / rsq.z(), 1e-14);
  EXPECT_NEAR(xy[1], camera.iop().yo() - camera.iop().f() * rsq.y() / rsq.z(), 1e-14);
}

// Eq. 2.16-2.17 written out again, term by term.
void PlainCorrection(const Iop& iop, double x, double y, double* xi, double* yi) {
  const double xb = x - iop.xo(), yb = y - iop.yo();
  const double rr = xb * xb + yb * yb;
  const double k = iop[kIopK1] * rr + iop[kIopK2] * rr * rr + iop[kIopK3] * rr * rr * rr;
  const double xr = xb * k, yr = yb * k;
  const double xd =
      (1 + iop[kIopP3] * rr) * (iop[kIopP1] * (3 * xb * xb + yb * yb) + 2 * iop[kIopP2] * xb * yb);
  const double yd =
      (1 + iop[kIopP3] * rr) * (iop[kIopP2] * (xb * xb + 3 * yb * yb) + 2 * iop[kIopP1] * xb * yb);
  *xi = x + xr + xd;
  *yi = y + yr + yd;
}

// A grid of measured photo points over the frame, corners included.
std::vector<Eigen::Vector2d> FrameGrid(const Camera& camera, int n) {
  std::vector<Eigen::Vector2d> grid;
  const double hw = 0.5 * camera.image_size().cols * camera.pixel_size_mm();
  const double hh = 0.5 * camera.image_size().rows * camera.pixel_size_mm();
  for (int i = 0; i <= n; ++i) {
    for (int j = 0; j <= n; ++j) grid.emplace_back(-hw + 2 * hw * i / n, -hh + 2 * hh * j / n);
  }
  return grid;
}

Iop WithP3(Iop iop, double p3) {
  iop[kIopP3] = p3;
  return iop;
}

TEST(LensCorrectionTest, EqualsThePlainFormulas) {
  for (const Camera& camera : testing::AllRigCameras()) {
    // p3 is 0 in every table; check its factor too.
    for (const Iop& iop : {camera.iop(), WithP3(camera.iop(), 3e-3)}) {
      for (const Eigen::Vector2d& m : FrameGrid(camera, 12)) {
        double ideal[2], xi, yi;
        CorrectPhoto(iop.data(), m.data(), ideal);
        PlainCorrection(iop, m.x(), m.y(), &xi, &yi);
        EXPECT_NEAR(ideal[0], xi, 1e-15);
        EXPECT_NEAR(ideal[1], yi, 1e-15);
      }
    }
  }
}

TEST(CorrectPhotoJacobianTest, MatchesJetAndCentralDifferences) {
  using J = ceres::Jet<double, 2>;
  for (const Camera& camera : testing::AllRigCameras()) {
    for (const Iop& iop : {camera.iop(), WithP3(camera.iop(), 3e-3)}) {
      J iop_j[kNumIop];
      for (int i = 0; i < kNumIop; ++i) iop_j[i] = J(iop[i]);
      for (const Eigen::Vector2d& m : FrameGrid(camera, 8)) {
        double j[4];
        CorrectPhotoJacobian(iop.data(), m.x(), m.y(), j);
        const J mj[2] = {J(m.x(), 0), J(m.y(), 1)};
        J ideal[2];
        CorrectPhoto(iop_j, mj, ideal);
        const Eigen::MatrixXd numeric = NumericJacobian(
            [&](const Eigen::VectorXd& x) {
              double out[2];
              CorrectPhoto(iop.data(), x.data(), out);
              return Eigen::Vector2d(out[0], out[1]).eval();
            },
            Eigen::Vector2d(m), 1e-6);
        for (int r = 0; r < 2; ++r) {
          for (int c = 0; c < 2; ++c) {
            EXPECT_NEAR(j[2 * r + c], ideal[r].v[c], 1e-14) << camera.name();
            EXPECT_NEAR(j[2 * r + c], numeric(r, c), 1e-9) << camera.name();
          }
        }
        // The Jet instantiation of the Jacobian itself.
        J jj[4];
        CorrectPhotoJacobian(iop_j, J(m.x()), J(m.y()), jj);
        for (int k = 0; k < 4; ++k) EXPECT_EQ(jj[k].a, j[k]);
      }
    }
  }
}

TEST(DistortPhotoTest, InvertsCorrectPhotoForDoubleAndJet) {
  using J = ceres::Jet<double, 2>;
  for (const Camera& camera : testing::AllRigCameras()) {
    const Iop& iop = camera.iop();
    J iop_j[kNumIop];
    for (int i = 0; i < kNumIop; ++i) iop_j[i] = J(iop[i]);
    for (const Eigen::Vector2d& m : FrameGrid(camera, 10)) {
      double ideal[2], back[2];
      CorrectPhoto(iop.data(), m.data(), ideal);
      ASSERT_TRUE(DistortPhoto(iop.data(), ideal, back)) << camera.name();
      EXPECT_NEAR(back[0], m.x(), 1e-13);
      EXPECT_NEAR(back[1], m.y(), 1e-13);
      // Jet: the derivative of the inverse is the inverse of the Jacobian at the solution.
      const J ideal_j[2] = {J(ideal[0], 0), J(ideal[1], 1)};
      J back_j[2];
      ASSERT_TRUE(DistortPhoto(iop_j, ideal_j, back_j));
      EXPECT_NEAR(back_j[0].a, m.x(), 1e-12);
      EXPECT_NEAR(back_j[1].a, m.y(), 1e-12);
      double j[4];
      CorrectPhotoJacobian(iop.data(), m.x(), m.y(), j);
      Eigen::Matrix2d jm;
      jm << j[0], j[1], j[2], j[3];
      const Eigen::Matrix2d inv = jm.inverse();
      for (int r = 0; r < 2; ++r) {
        for (int c = 0; c < 2; ++c) EXPECT_NEAR(back_j[r].v[c], inv(r, c), 1e-12);
      }
    }
  }
}

// The derivative of the inverse with respect to the IOP (what a Ceres cost function that
// projects through DistortPhoto<Jet> differentiates), against central differences.
TEST(DistortPhotoTest, JetDerivativeWithRespectToIopMatchesCentralDifferences) {
  using J = ceres::Jet<double, kNumIop>;
  for (const Camera& camera : testing::AllRigCameras()) {
    const Iop& iop = camera.iop();
    for (const Eigen::Vector2d& ideal : FrameGrid(camera, 4)) {
      J iop_j[kNumIop];
      for (int i = 0; i < kNumIop; ++i) iop_j[i] = J(iop[i], i);
      const J ideal_j[2] = {J(ideal.x()), J(ideal.y())};
      J out[2];
      ASSERT_TRUE(DistortPhoto(iop_j, ideal_j, out));
      Eigen::VectorXd x0(kNumIop);
      for (int i = 0; i < kNumIop; ++i) x0[i] = iop[i];
      const Eigen::MatrixXd numeric = NumericJacobian(
          [&](const Eigen::VectorXd& x) {
            double o[2];
            EXPECT_TRUE(DistortPhoto(x.data(), ideal.data(), o));
            return Eigen::Vector2d(o[0], o[1]).eval();
          },
          x0, 1e-7);
      for (int r = 0; r < 2; ++r) {
        for (int c = 0; c < kNumIop; ++c) {
          const double scale = std::max(1.0, std::abs(numeric(r, c)));
          EXPECT_NEAR(out[r].v[c], numeric(r, c), 2e-6 * scale)
              << camera.name() << " d" << r << "/d" << IopName(c);
        }
      }
    }
  }
}

TEST(DistortPhotoTest, IdealStartConvergesToTheSameSolution) {
  DistortOptions ideal_start;
  ideal_start.fixed_point_start = false;
  for (const Camera& camera : testing::AllRigCameras()) {
    for (const Eigen::Vector2d& m : FrameGrid(camera, 10)) {
      double ideal[2], a[2], b[2];
      CorrectPhoto(camera.iop().data(), m.data(), ideal);
      ASSERT_TRUE(DistortPhoto(camera.iop().data(), ideal, a));
      ASSERT_TRUE(DistortPhoto(camera.iop().data(), ideal, b, ideal_start));
      EXPECT_NEAR(a[0], b[0], 1e-13);
      EXPECT_NEAR(a[1], b[1], 1e-13);
    }
  }
}

}  // namespace
}  // namespace collinear
