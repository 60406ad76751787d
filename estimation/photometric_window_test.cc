// Jacobians of the photometric solvers: the projection with lens distortion against ceres::Jet and
// numeric differentiation, the per-pixel photometric residual (with and without robust loss)
// against Jet and numeric differentiation, and the option checks.
#include "estimation/photometric_window.h"

#include <ceres/jet.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <memory>

#include "estimation/errors.h"
#include "estimation/photometric_motion.h"
#include "estimation/rig_io.h"
#include "tests/test_support.h"

namespace collinear {
namespace {

Rig Stereo() { return ReadRig(testing::ConfigPath("stereo_rig.yaml")); }

// CAM4 with about 40 % radial distortion at the image corner.
Camera HeavyDistortion() { return testing::WithHeavyDistortion(Stereo().cameras[0]); }

// A smooth synthetic texture, grey levels, on a rows x cols image: sums of sinusoids, shifted.
PhotometricPyramid Texture(int rows, int cols, double shift_c, double shift_r) {
  PhotometricPyramid p;
  p.levels.resize(2);
  for (int l = 0; l < 2; ++l) {
    const double s = std::ldexp(1.0, l);
    PhotometricImage& im = p.levels[l];
    im.Resize(rows / static_cast<int>(s), cols / static_cast<int>(s));
    for (int r = 0; r < im.rows; ++r) {
      for (int c = 0; c < im.cols; ++c) {
        const double x = c * s - shift_c, y = r * s - shift_r;
        im.data[static_cast<size_t>(r) * im.cols + c] = static_cast<float>(
            120.0 + 50.0 * std::sin(0.21 * x + 0.05 * y) + 40.0 * std::cos(0.17 * y - 0.03 * x) +
            15.0 * std::sin(0.5 * x) * std::cos(0.43 * y));
      }
    }
  }
  return p;
}

// A point near the centre of CAM4's view: 2.3 m along its optical axis (photo -z).
Eigen::Vector3d PointInView(const Camera& c, double depth_m = 2.3) {
  return c.center() + depth_m * c.rotation().transpose() * Eigen::Vector3d(0.05, 0.03, -1.0);
}

TEST(PhotometricProjectionTest, JacobianMatchesJetAndNumericWithDistortion) {
  for (const Camera& camera : {Stereo().cameras[0], Stereo().cameras[1], HeavyDistortion()}) {
    const Eigen::Vector3d x = PointInView(camera);
    PixelPoint p;
    Eigen::Matrix<double, 2, 3> j;
    ASSERT_EQ(ProjectPixelWithJacobian(camera, x, &p, &j), ProjectionStatus::kOk);
    // The templated projection equals the camera's own.
    double cr[2];
    ASSERT_TRUE(ProjectPixelT(camera, x.data(), cr));
    EXPECT_NEAR(cr[0], p.c, 1e-9);
    EXPECT_NEAR(cr[1], p.r, 1e-9);
    // Jet derivatives.
    using Jet = ceres::Jet<double, 3>;
    Jet xj[3] = {Jet(x[0], 0), Jet(x[1], 1), Jet(x[2], 2)};
    Jet crj[2];
    ASSERT_TRUE(ProjectPixelT(camera, xj, crj));
    for (int r = 0; r < 2; ++r) {
      for (int k = 0; k < 3; ++k) {
        EXPECT_NEAR(j(r, k), crj[r].v[k], 1e-6 * j.cwiseAbs().maxCoeff()) << camera.name();
      }
    }
    // Numeric.
    const Eigen::MatrixXd num = testing::NumericJacobian(
        [&](const Eigen::VectorXd& v) {
          PixelPoint q;
          ProjectPixelWithJacobian(camera, Eigen::Vector3d(v), &q, nullptr);
          return Eigen::VectorXd(Eigen::Vector2d(q.c, q.r));
        },
        x, 1e-6);
    EXPECT_LT((num - j).cwiseAbs().maxCoeff(), 1e-4 * j.cwiseAbs().maxCoeff());
  }
}

TEST(PhotometricProjectionTest, HeavyDistortionMovesThePixelFar) {
  // The variant used in the tests is really heavy: 30 px from the nominal camera at a third of the half-diagonal, and
  // the Jacobian differs accordingly (the chain rule through the lens correction matters).
  const Camera nominal = Stereo().cameras[0];
  const Camera heavy = HeavyDistortion();
  const Eigen::Vector3d x =
      nominal.center() + 2.3 * nominal.rotation().transpose() * Eigen::Vector3d(0.3, 0.2, -1.0);
  PixelPoint a, b;
  Eigen::Matrix<double, 2, 3> ja, jb;
  ASSERT_EQ(ProjectPixelWithJacobian(nominal, x, &a, &ja), ProjectionStatus::kOk);
  ASSERT_EQ(ProjectPixelWithJacobian(heavy, x, &b, &jb), ProjectionStatus::kOk);
  EXPECT_GT(std::hypot(a.c - b.c, a.r - b.r), 20.0);
  EXPECT_GT((ja - jb).norm(), 0.05 * ja.norm());
}

class PairResidualTest : public ::testing::TestWithParam<PhotometricLoss> {};

TEST_P(PairResidualTest, AnalyticJacobianMatchesNumericAndJet) {
  const Rig stereo = Stereo();
  Rig rig;
  rig.cameras = {HeavyDistortion()};
  const Camera& camera = rig.cameras[0];
  const PhotometricPyramid prev = Texture(964, 1292, 0.0, 0.0);
  const PhotometricPyramid next = Texture(964, 1292, 1.3, -0.7);
  PhotometricWindowOptions o;
  o.patch_half_px = 4;
  o.loss = GetParam();
  o.loss_scale = 5.0;  // small, so that Huber and Cauchy act on many pixels
  const std::vector<Eigen::Vector3d> offsets = {Eigen::Vector3d::Zero(),
                                                Eigen::Vector3d(0.0, 0.02, -0.01)};
  const Eigen::Vector3d xp = PointInView(camera);
  const Eigen::Vector3d xn = xp + Eigen::Vector3d(0.001, -0.002, 0.0015);
  const Eigen::Vector2d ab(1.05, -3.0);
  for (int level = 0; level < 2; ++level) {
    Eigen::VectorXd r;
    Eigen::MatrixXd j;
    ASSERT_TRUE(PhotometricPairResiduals(rig, o, offsets, 0, level, prev, next, xp, xn, ab, &r, &j));
    ASSERT_EQ(r.size(), 2 * 81);
    Eigen::VectorXd v(8);
    v << xp, xn, ab;
    const Eigen::MatrixXd num = testing::NumericJacobian(
        [&](const Eigen::VectorXd& w) {
          Eigen::VectorXd rr;
          PhotometricPairResiduals(rig, o, offsets, 0, level, prev, next, w.head<3>(),
                                   w.segment<3>(3), w.tail<2>(), &rr, nullptr);
          return rr;
        },
        // Huber's sqrt(rho) has a curvature jump at |e| = loss_scale: smaller steps there.
        v, GetParam() == PhotometricLoss::kNone ? 1e-7 : 1e-9);
    // Relative to each column's scale (positions: grey levels per m, ~1e4; brightness ~1e2).
    // The robust residual sqrt(rho(e^2)) bends faster than the bicubic image, so the central
    // difference (steps of 0.02 px) is less exact there: 2e-3 instead of 2e-4 (the Jet check
    // below is the exact one, for the raw residual).
    const double tolerance = GetParam() == PhotometricLoss::kNone ? 2e-4 : 2e-3;
    for (int k = 0; k < 8; ++k) {
      const double scale = num.col(k).cwiseAbs().maxCoeff();
      ASSERT_GT(scale, 0.0);
      EXPECT_LT((num.col(k) - j.col(k)).cwiseAbs().maxCoeff(), tolerance * scale)
          << "level " << level << " column " << k;
    }
    if (GetParam() != PhotometricLoss::kNone) continue;
    // Jet: the residual through ProjectPixelT and the bicubic interpolator on Jets.
    using Jet = ceres::Jet<double, 8>;
    const double s = std::ldexp(1.0, -level);
    const PhotometricSampler sp(prev.levels[level]), sn(next.levels[level]);
    const std::vector<Eigen::Vector2d> pix = PatchOffsets(o.patch_half_px);
    int row = 0;
    for (const Eigen::Vector3d& d : offsets) {
      Jet jp[3], jn[3];
      for (int k = 0; k < 3; ++k) {
        jp[k] = Jet(xp[k] + d[k], k);
        jn[k] = Jet(xn[k] + d[k], 3 + k);
      }
      const Jet a(ab[0], 6), b(ab[1], 7);
      Jet pp[2], pn[2];
      ASSERT_TRUE(ProjectPixelT(camera, jp, pp));
      ASSERT_TRUE(ProjectPixelT(camera, jn, pn));
      for (const Eigen::Vector2d& q : pix) {
        const Jet e = sn.Value(pn[0] * s + q.x(), pn[1] * s + q.y()) -
                      (a * sp.Value(pp[0] * s + q.x(), pp[1] * s + q.y()) + b);
        EXPECT_NEAR(e.a, r[row], 1e-9);
        for (int k = 0; k < 8; ++k) {
          EXPECT_NEAR(e.v[k], j(row, k), 1e-6 * (1.0 + std::abs(e.v[k])));
        }
        ++row;
      }
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Losses,
                         PairResidualTest,
                         ::testing::Values(PhotometricLoss::kNone,
                                           PhotometricLoss::kHuber,
                                           PhotometricLoss::kCauchy));

TEST(PairResidualTest, RobustLossKeepsSmallResidualsAndShrinksLargeOnes) {
  Rig rig;
  rig.cameras = {Stereo().cameras[0]};
  const PhotometricPyramid prev = Texture(964, 1292, 0.0, 0.0);
  const PhotometricPyramid next = Texture(964, 1292, 6.0, 4.0);  // large residuals
  const Eigen::Vector3d x = PointInView(rig.cameras[0]);
  PhotometricWindowOptions o;
  o.patch_half_px = 4;
  Eigen::VectorXd raw, huber, cauchy;
  o.loss = PhotometricLoss::kNone;
  ASSERT_TRUE(PhotometricPairResiduals(rig, o, {}, 0, 0, prev, next, x, x, {1, 0}, &raw, nullptr));
  o.loss = PhotometricLoss::kHuber;
  ASSERT_TRUE(PhotometricPairResiduals(rig, o, {}, 0, 0, prev, next, x, x, {1, 0}, &huber, nullptr));
  o.loss = PhotometricLoss::kCauchy;
  ASSERT_TRUE(PhotometricPairResiduals(rig, o, {}, 0, 0, prev, next, x, x, {1, 0}, &cauchy, nullptr));
  const double a = o.loss_scale;
  int large = 0;
  for (int i = 0; i < raw.size(); ++i) {
    const double e = raw[i];
    // Huber: rho(e^2) = e^2 inside, 2 a |e| - a^2 outside; Cauchy: a^2 log(1 + e^2/a^2).
    const double h = std::abs(e) <= a ? e * e : 2 * a * std::abs(e) - a * a;
    EXPECT_NEAR(huber[i] * huber[i], h, 1e-9 * (1 + h));
    EXPECT_NEAR(cauchy[i] * cauchy[i], a * a * std::log1p(e * e / (a * a)), 1e-9 * (1 + e * e));
    EXPECT_GE(raw[i] * huber[i], 0.0);  // sign kept
    if (std::abs(e) > a) ++large;
  }
  EXPECT_GT(large, 10);
}

// Images related exactly by the patch model: per camera the next image is the previous one
// translated by the image motion of the point (its projection through the lens model), so both
// solvers must find the 3D motion to well below 0.01 px-equivalent; one camera is rank deficient.
TEST(PhotometricSolversTest, ExactWarpRecoversTheMotionBelow0_005Px) {
  const Rig rig = Stereo();
  const Eigen::Vector3d x(146.726187, 246.223044, 351.503914);
  const Eigen::Vector3d motion(0.0012, -0.0042, 0.0029);
  std::vector<std::shared_ptr<const PhotometricPyramid>> prev, next;
  std::vector<Eigen::Matrix<double, 2, 3>> jac;
  for (const Camera& c : rig.cameras) {
    PixelPoint p0, p1;
    Eigen::Matrix<double, 2, 3> j;
    ASSERT_EQ(ProjectPixelWithJacobian(c, x, &p0, &j), ProjectionStatus::kOk);
    ASSERT_EQ(ProjectPixelWithJacobian(c, x + motion, &p1, nullptr), ProjectionStatus::kOk);
    prev.push_back(std::make_shared<PhotometricPyramid>(Texture(964, 1292, 0.0, 0.0)));
    next.push_back(std::make_shared<PhotometricPyramid>(Texture(964, 1292, p1.c - p0.c, p1.r - p0.r)));
    jac.push_back(j);
  }
  auto px = [&](const Eigen::Vector3d& err) {
    double worst = 0.0;
    for (const auto& j : jac) worst = std::max(worst, (j * err).norm());
    return worst;
  };
  PhotometricLessOptions lo;
  lo.pyramid_levels = 2;
  const PhotometricLessResult less = SolvePhotometricMotionLess(
      rig, x, {{0, prev[0].get(), next[0].get()}, {1, prev[1].get(), next[1].get()}}, lo,
      Eigen::Vector3d::Zero());
  ASSERT_TRUE(less.ok) << less.why;
  std::printf("LESS: %.2e px-equivalent, %d iterations, motion %.2f px\n",
              px(less.motion_m - motion), less.iterations, px(motion));
  // The bicubic interpolation of the sinusoids (up to 0.5 rad/px) is not exactly
  // shift-invariant: 2e-3 px is that limit, not the solver's.
  EXPECT_LT(px(less.motion_m - motion), 5e-3);
  EXPECT_LT(less.sigma0_hat, 0.05);  // grey levels: the model is exact

  PhotometricWindowOptions wo;
  wo.window = 2;
  wo.pyramid_levels = 2;
  PhotometricWindow window(rig, wo);
  window.Start({prev[0], prev[1]}, x, 0);
  const PhotometricWindowStep step = window.Add({next[0], next[1]}, 100000000);
  ASSERT_TRUE(step.ok) << step.why;
  std::printf("Ceres window: %.2e px-equivalent, %d iterations\n", px(step.position - x - motion),
              step.iterations);
  EXPECT_LT(px(step.position - x - motion), 5e-3);

  // One camera: N has rank 2, detected and said; the minimum-norm motion is still right across
  // the ray.
  const PhotometricLessResult one = SolvePhotometricMotionLess(
      rig, x, {{0, prev[0].get(), next[0].get()}}, lo, Eigen::Vector3d::Zero());
  EXPECT_FALSE(one.ok);
  EXPECT_TRUE(one.rank_deficient);
  EXPECT_NE(one.why.find("one camera"), std::string::npos);
  EXPECT_LT((jac[0] * (one.motion_m - motion)).norm(), 5e-3);
}

TEST(PhotometricOptionsTest, CheckNamesTheField) {
  PhotometricWindowOptions o;
  std::string error;
  EXPECT_TRUE(o.Check(&error));
  o.window = 1;
  EXPECT_FALSE(o.Check(&error));
  EXPECT_NE(error.find("window"), std::string::npos);
  o = {};
  o.loss_scale = 0;
  EXPECT_FALSE(o.Check(&error));
  EXPECT_NE(error.find("loss_scale"), std::string::npos);
  EXPECT_THROW(PhotometricLossFromName("l1"), InputError);
  EXPECT_EQ(PhotometricLossFromName("cauchy"), PhotometricLoss::kCauchy);
  PhotometricLessOptions l;
  l.patch_half_px = 0;
  EXPECT_FALSE(l.Check(&error));
  EXPECT_NE(error.find("patch_half_px"), std::string::npos);
}

}  // namespace
}  // namespace collinear
