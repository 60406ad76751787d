// Jacobians of the photometric solvers: the projection with lens distortion against ceres::Jet and
// numeric differentiation, the per-pixel photometric residual (with and without robust loss)
// against Jet and numeric differentiation, and the option checks.
#include "estimation/photometric_window.h"

#include <ceres/jet.h>
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <random>

#include "estimation/errors.h"
#include "estimation/photometric_motion.h"
#include "estimation/photometric_sampling.h"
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

TEST(PhotometricSamplerTest, FastBicubicEqualsCeresInterpolatorInsideAndAtTheBorder) {
  const PhotometricPyramid p = Texture(120, 160, 0.3, -0.2);
  const PhotometricImage& im = p.levels[0];
  const PhotometricSampler sampler(im);
  const ceres::Grid2D<float, 1> grid(im.data.data(), 0, im.rows, 0, im.cols);
  const ceres::BiCubicInterpolator<ceres::Grid2D<float, 1>> reference(grid);
  int interior = 0;
  for (int k = 0; k < 4000; ++k) {
    // A deterministic scatter over the image and 3 px beyond its border.
    const double c = -3.0 + std::fmod(k * 0.61803398875 * 37.0, im.cols + 6.0);
    const double r = -3.0 + std::fmod(k * 0.41421356237 * 53.0, im.rows + 6.0);
    double f, fc, fr, g, gc, gr;
    sampler.ValueAndGradient(c, r, &f, &fc, &fr);
    reference.Evaluate(r, c, &g, &gr, &gc);
    EXPECT_NEAR(f, g, 1e-10 * (1.0 + std::abs(g)));
    EXPECT_NEAR(fc, gc, 1e-10 * (1.0 + std::abs(gc)));
    EXPECT_NEAR(fr, gr, 1e-10 * (1.0 + std::abs(gr)));
    EXPECT_NEAR(sampler.Value(c, r), g, 1e-10 * (1.0 + std::abs(g)));
    if (c >= 1 && r >= 1 && c < im.cols - 3 && r < im.rows - 3) ++interior;
  }
  EXPECT_GT(interior, 3000);  // the fast path was exercised
}

// SamplePatch (the solvers' patch sampler: separable for a square patch, per pixel for a warped
// one, SIMD clones) against the per-sample PhotometricSampler, inside and across the border.
TEST(PhotometricSamplerTest, PatchSamplerEqualsThePerSampleSplineSquareWarpedAndAtTheBorder) {
  const PhotometricPyramid p = Texture(120, 160, 0.3, -0.2);
  const PhotometricImage& im = p.levels[0];
  const PhotometricSampler sampler(im);
  Eigen::Matrix2d warped;
  warped << 1.031, -0.017, 0.022, 0.968;
  const int half = 7, n = 2 * half + 1;
  std::vector<double> f(n * n), fc(n * n), fr(n * n);
  double worst = 0.0;
  int checked = 0;
  // Centres inside (fractions 0, 0.5, just below 1), then where the support crosses the border.
  const double centres[][2] = {{80.0, 60.0},   {80.5, 60.25}, {80.9999999, 59.0000001},
                               {40.37, 90.81}, {3.2, 60.4},   {156.5, 2.5},
                               {-1.5, 118.7}};
  for (const auto& centre : centres) {
    for (const Eigen::Matrix2d& a : {Eigen::Matrix2d(Eigen::Matrix2d::Identity()), warped}) {
      SamplePatch(im, centre[0], centre[1], a, half, f.data(), fc.data(), fr.data());
      size_t k = 0;
      for (int dr = -half; dr <= half; ++dr) {
        for (int dc = -half; dc <= half; ++dc, ++k) {
          const Eigen::Vector2d q = a * Eigen::Vector2d(dc, dr);
          double g, gc, gr;
          sampler.ValueAndGradient(centre[0] + q.x(), centre[1] + q.y(), &g, &gc, &gr);
          const double scale = 1.0 + std::abs(g) + std::abs(gc) + std::abs(gr);
          worst = std::max({worst, std::abs(f[k] - g) / scale, std::abs(fc[k] - gc) / scale,
                            std::abs(fr[k] - gr) / scale});
          ++checked;
        }
      }
    }
  }
  std::printf(
      "patch sampler vs per-sample spline: worst relative difference %.2e over %d samples\n", worst,
      checked);
  EXPECT_EQ(checked, 7 * 2 * n * n);
  EXPECT_LT(worst, 1e-12);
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

// The exact image in the camera, at level-0 pixel q, of the plane point that images at
// reference pixel ref + o in the reference frame, after the plane moved by t (m): ray-plane
// intersection and projection, independent of WarpPatch.
Eigen::Vector2d ExactPlaneImage(const Camera& camera, const Eigen::Vector3d& centre,
                                const Eigen::Vector3d& normal, const Eigen::Vector2d& o,
                                const Eigen::Vector3d& t) {
  PixelPoint p;
  EXPECT_EQ(camera.ProjectToPixel(centre, &p), ProjectionStatus::kOk);
  const Eigen::Vector3d u = camera.RayDirection(PixelPoint{p.c + o.x(), p.r + o.y()});
  const Eigen::Vector3d x =
      camera.center() + normal.dot(centre - camera.center()) / normal.dot(u) * u;
  PixelPoint q;
  EXPECT_EQ(camera.ProjectToPixel(x + t, &q), ProjectionStatus::kOk);
  return {q.c, q.r};
}

TEST(PatchWarpTest, AffineMapMatchesJetAndTheExactPlaneImage) {
  for (const Camera& camera : {Stereo().cameras[0], HeavyDistortion()}) {
    SCOPED_TRACE(camera.name());
    const Eigen::Vector3d x = PointInView(camera);
    const Eigen::Vector3d normal(0.3, -0.5, 1.0);
    const double h = 7.0;
    PatchPlane plane;
    ASSERT_TRUE(MakePatchPlane(camera, x, normal, h, PhotometricWarp::kAffine, &plane));
    for (int i = 0; i < 4; ++i) EXPECT_NEAR(plane.offsets_m[i].dot(normal), 0.0, 1e-12);
    // At the reference position the map is the identity.
    PatchWarp w;
    ASSERT_EQ(WarpPatch(camera, x, plane, &w), ProjectionStatus::kOk);
    EXPECT_LT((w.a - Eigen::Matrix2d::Identity()).cwiseAbs().maxCoeff(), 1e-9);
    // 5 cm towards the camera plus a sideways shift.
    const Eigen::Vector3d t = Eigen::Vector3d(0.004, -0.003, 0.002) +
                              0.05 * (camera.center() - x).normalized();
    ASSERT_EQ(WarpPatch(camera, x + t, plane, &w), ProjectionStatus::kOk);
    // Jet: centre, A and their derivatives.
    using Jet = ceres::Jet<double, 3>;
    Jet xj[3] = {Jet(x[0] + t[0], 0), Jet(x[1] + t[1], 1), Jet(x[2] + t[2], 2)};
    Jet cr[2], a[4];
    ASSERT_TRUE(WarpPatchT(camera, plane, xj, cr, a));
    EXPECT_NEAR(cr[0].a, w.centre.c, 1e-9);
    EXPECT_NEAR(cr[1].a, w.centre.r, 1e-9);
    for (int r = 0; r < 2; ++r) {
      for (int k = 0; k < 3; ++k) {
        EXPECT_NEAR(cr[r].v[k], w.d_centre(r, k), 1e-7 * w.d_centre.cwiseAbs().maxCoeff());
        for (int col = 0; col < 2; ++col) {
          EXPECT_NEAR(a[r * 2 + col].a, w.a(r, col), 1e-12);
          EXPECT_NEAR(a[r * 2 + col].v[k], w.d_a[col](r, k), 1e-7 * w.d_a[col].cwiseAbs().maxCoeff());
        }
      }
    }
    ASSERT_GT(w.d_a[0].cwiseAbs().maxCoeff(), 0.0);
    // The affine form against the exact plane-induced image over the 15 x 15 patch, and the
    // translation model's error for comparison.
    double worst_affine = 0.0, worst_translation = 0.0;
    for (const Eigen::Vector2d& o : PatchOffsets(7)) {
      const Eigen::Vector2d exact = ExactPlaneImage(camera, x, normal, o, t);
      const Eigen::Vector2d centre(w.centre.c, w.centre.r);
      worst_affine = std::max(worst_affine, (centre + w.a * o - exact).norm());
      worst_translation = std::max(worst_translation, (centre + o - exact).norm());
    }
    std::printf("%s, 5 cm depth motion: affine warp %.2e px, translation %.3f px from the exact "
                "plane image\n", camera.name().c_str(), worst_affine, worst_translation);
    // The homography's non-affine part: ~5e-3 px at the patch corners for 2 % scale change.
    EXPECT_LT(worst_affine, 1e-2);
    EXPECT_GT(worst_translation, 0.1);
  }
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
  // A large depth motion (5 cm), so that the affine map is far from the identity.
  const Eigen::Vector3d xn = xp + Eigen::Vector3d(0.001, -0.002, 0.0015) +
                             0.05 * (xp - camera.center()).normalized();
  const Eigen::Vector2d ab(1.05, -3.0);
  for (const PhotometricWarp warp : {PhotometricWarp::kTranslation, PhotometricWarp::kAffine}) {
  o.warp = warp;
  // An oblique plane for the affine warp (not facing the camera).
  o.surface_normal = Eigen::Vector3d(0.3, -0.5, 1.0);
  SCOPED_TRACE(PhotometricWarpName(warp));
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
                                   w.segment<3>(3), w.tail<2>(), &rr, nullptr, &xp);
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
      PatchPlane plane;
      ASSERT_TRUE(MakePatchPlane(camera, xp + d, o.surface_normal, o.patch_half_px / s, warp, &plane));
      EXPECT_EQ(plane.affine, warp == PhotometricWarp::kAffine);
      Jet jp[3], jn[3];
      for (int k = 0; k < 3; ++k) {
        jp[k] = Jet(xp[k] + d[k], k);
        jn[k] = Jet(xn[k] + d[k], 3 + k);
      }
      const Jet a(ab[0], 6), b(ab[1], 7);
      Jet pp[2], pn[2], am[4];
      ASSERT_TRUE(ProjectPixelT(camera, jp, pp));
      ASSERT_TRUE(WarpPatchT(camera, plane, jn, pn, am));
      if (warp == PhotometricWarp::kAffine) {
        // 5 cm nearer at 2.3 m: the patch grows by ~2 %.
        EXPECT_GT(std::abs(am[0].a - 1.0) + std::abs(am[3].a - 1.0), 0.01);
      }
      for (const Eigen::Vector2d& q : pix) {
        const Jet e = sn.Value(pn[0] * s + am[0] * q.x() + am[1] * q.y(),
                               pn[1] * s + am[2] * q.x() + am[3] * q.y()) -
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
  lo.warp = PhotometricWarp::kTranslation;  // the images follow the translation model exactly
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
  wo.warp = PhotometricWarp::kTranslation;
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

// The smooth texture of Texture() (level-0 pixel coordinates of the reference image).
double TextureValue(double x, double y) {
  return 120.0 + 50.0 * std::sin(0.21 * x + 0.05 * y) + 40.0 * std::cos(0.17 * y - 0.03 * x) +
         15.0 * std::sin(0.5 * x) * std::cos(0.43 * y);
}

// A two-level pyramid of a textured plane (through `centre`, normal `normal`) seen by `camera`
// after the plane moved by t: each pixel back-projects onto the moved plane, moves back by t and
// projects into the reference image, whose texture value it takes (the exact plane-induced
// homography with the lens model). Filled within 40 level px of the centre's image, 120 elsewhere.
PhotometricPyramid PlaneImages(const Camera& camera, const Eigen::Vector3d& centre,
                               const Eigen::Vector3d& normal, const Eigen::Vector3d& t) {
  PixelPoint p;
  EXPECT_EQ(camera.ProjectToPixel(centre + t, &p), ProjectionStatus::kOk);
  PhotometricPyramid pyr;
  pyr.levels.resize(2);
  for (int l = 0; l < 2; ++l) {
    const double s = std::ldexp(1.0, l);
    PhotometricImage& im = pyr.levels[l];
    im.Resize(camera.image_size().rows / static_cast<int>(s), camera.image_size().cols / static_cast<int>(s));
    std::fill(im.data.begin(), im.data.end(), 120.0f);
    const int c0 = static_cast<int>(p.c / s), r0 = static_cast<int>(p.r / s);
    for (int r = r0 - 40; r <= r0 + 40; ++r) {
      for (int c = c0 - 40; c <= c0 + 40; ++c) {
        const Eigen::Vector3d u = camera.RayDirection(PixelPoint{c * s, r * s});
        const Eigen::Vector3d x = camera.center() +
                                  normal.dot(centre + t - camera.center()) / normal.dot(u) * u;
        PixelPoint q;
        EXPECT_EQ(camera.ProjectToPixel(x - t, &q), ProjectionStatus::kOk);
        im.data[static_cast<size_t>(r) * im.cols + c] = static_cast<float>(TextureValue(q.c, q.r));
      }
    }
  }
  return pyr;
}

// Images related exactly by the plane-induced homography of a 3 cm motion, mostly in depth (a
// ~1.3 % change of scale), of an oblique textured plane: the affine warp recovers the motion to
// well below 0.01 px-equivalent in both solvers; the translation warp is biased.
TEST(PhotometricSolversTest, AffineWarpRecoversADepthMotionOfAnObliquePlane) {
  const Rig rig = Stereo();
  const Eigen::Vector3d x(146.726187, 246.223044, 351.503914);
  const Eigen::Vector3d normal(1.0, 0.4, 0.3);
  const Eigen::Vector3d toward =
      (0.5 * (rig.cameras[0].center() + rig.cameras[1].center()) - x).normalized();
  const Eigen::Vector3d motion = 0.03 * toward + Eigen::Vector3d(0.0, 0.002, -0.001);
  std::vector<std::shared_ptr<const PhotometricPyramid>> prev, next;
  for (const Camera& c : rig.cameras) {
    prev.push_back(std::make_shared<PhotometricPyramid>(PlaneImages(c, x, normal, Eigen::Vector3d::Zero())));
    next.push_back(std::make_shared<PhotometricPyramid>(PlaneImages(c, x, normal, motion)));
  }
  // Start 1.5 px-equivalent off, as a constant-velocity prediction would.
  const Eigen::Vector3d start = motion + Eigen::Vector3d(0.002, -0.001, 0.001);
  std::printf("motion %.1f px-equivalent, start %.2f px-equivalent off\n", PxEquivalent(rig, x, motion),
              PxEquivalent(rig, x, start - motion));
  double error_px[2][2];  // [warp][solver]
  for (const PhotometricWarp warp : {PhotometricWarp::kTranslation, PhotometricWarp::kAffine}) {
    const int w = warp == PhotometricWarp::kAffine ? 1 : 0;
    PhotometricLessOptions lo;
    lo.pyramid_levels = 2;
    lo.warp = warp;
    lo.surface_normal = normal;
    const PhotometricLessResult less = SolvePhotometricMotionLess(
        rig, x, {{0, prev[0].get(), next[0].get()}, {1, prev[1].get(), next[1].get()}}, lo, start);
    ASSERT_TRUE(less.ok) << less.why;
    error_px[w][0] = PxEquivalent(rig, x, less.motion_m - motion);
    PhotometricWindowOptions wo;
    wo.window = 2;
    wo.pyramid_levels = 2;
    wo.warp = warp;
    wo.surface_normal = normal;
    wo.loss = PhotometricLoss::kNone;
    PhotometricWindow window(rig, wo);
    window.Start({prev[0], prev[1]}, x, 0);
    // With one earlier frame Add() predicts no motion: it starts 3.8 px-equivalent off.
    const PhotometricWindowStep step = window.Add({next[0], next[1]}, 100000000);
    ASSERT_TRUE(step.ok) << step.why;
    error_px[w][1] = PxEquivalent(rig, x, step.position - x - motion);
    std::printf("%s warp: LESS %.2e px-equivalent (rms %.2f %.2f), Ceres %.2e px-equivalent\n",
                PhotometricWarpName(warp), error_px[w][0], less.photometric_rms[0],
                less.photometric_rms[1], error_px[w][1]);
  }
  EXPECT_LT(error_px[1][0], 5e-3);
  EXPECT_LT(error_px[1][1], 5e-3);
  // The translation warp cannot match a 1.3 % scale change: several times worse.
  EXPECT_GT(error_px[0][0], 3.0 * error_px[1][0]);
  EXPECT_GT(error_px[0][1], 3.0 * error_px[1][1]);
}

// Frames of shifted textures for a point moving at constant velocity from x with a small wobble
// (so that the constant-velocity prior is not exact), plus Gaussian sensor noise; truth per frame.
std::vector<PhotometricFrame> WobbleSequence(const Rig& rig, const Eigen::Vector3d& x, int n,
                                             float noise_sigma, std::vector<Eigen::Vector3d>* truth) {
  const Eigen::Vector3d velocity(0.0012, -0.0042, 0.0029);  // m per frame
  std::mt19937 random(7);
  std::normal_distribution<float> noise(0.0f, noise_sigma > 0.0f ? noise_sigma : 1.0f);
  std::vector<PhotometricFrame> frames;
  for (int k = 0; k < n; ++k) {
    const Eigen::Vector3d xk = x + k * velocity + 0.0004 * std::sin(1.7 * k) * Eigen::Vector3d(1, 0, 1);
    truth->push_back(xk);
    PhotometricFrame f;
    for (const Camera& c : rig.cameras) {
      PixelPoint p0, p1;
      EXPECT_EQ(c.ProjectToPixel(x, &p0), ProjectionStatus::kOk);
      EXPECT_EQ(c.ProjectToPixel(xk, &p1), ProjectionStatus::kOk);
      auto pyramid = std::make_shared<PhotometricPyramid>(Texture(964, 1292, p1.c - p0.c, p1.r - p0.r));
      if (noise_sigma > 0.0f) {
        for (PhotometricImage& level : pyramid->levels) {
          for (float& v : level.data) v += noise(random);
        }
      }
      f.push_back(pyramid);
    }
    frames.push_back(f);
  }
  return frames;
}

// The window's newest position after each frame 1..n-1, started at x in frame 0.
std::vector<Eigen::Vector3d> RunWindow(const Rig& rig, const PhotometricWindowOptions& o,
                                       const std::vector<PhotometricFrame>& frames,
                                       const Eigen::Vector3d& x) {
  std::vector<Eigen::Vector3d> out;
  PhotometricWindow w(rig, o);
  w.Start(frames[0], x, 0);
  for (size_t k = 1; k < frames.size(); ++k) {
    const PhotometricWindowStep step = w.Add(frames[k], static_cast<int64_t>(k) * 100000000LL);
    EXPECT_TRUE(step.ok) << step.why;
    out.push_back(step.position);
  }
  return out;
}

// The reduced Levenberg-Marquardt solves the same problem as Ceres: five frames of exactly
// shifted textures (a constant-velocity motion), windows of 3 and 5 frames, marginalising.
TEST(PhotometricSolversTest, ReducedLmAgreesWithCeres) {
  const Rig rig = Stereo();
  const Eigen::Vector3d x(146.726187, 246.223044, 351.503914);
  std::vector<Eigen::Vector3d> truth;
  const std::vector<PhotometricFrame> frames = WobbleSequence(rig, x, 6, 0.0f, &truth);
  for (const int window : {3, 5}) {
    std::vector<Eigen::Vector3d> result[2];
    for (const PhotometricSolver solver : {PhotometricSolver::kCeres, PhotometricSolver::kReducedLm}) {
      PhotometricWindowOptions o;
      o.window = window;
      o.pyramid_levels = 2;
      o.solver = solver;
      result[solver == PhotometricSolver::kReducedLm ? 1 : 0] = RunWindow(rig, o, frames, x);
    }
    double worst = 0.0;
    for (size_t k = 0; k < result[0].size(); ++k) {
      worst = std::max(worst, PxEquivalent(rig, result[0][k], result[1][k] - result[0][k]));
    }
    std::printf("K=%d: reduced LM vs Ceres, worst frame %.2e px-equivalent\n", window, worst);
    EXPECT_LT(worst, 5e-4) << "K=" << window;  // the settle bound, 1 um
  }
  EXPECT_EQ(PhotometricSolverFromName("reduced-lm"), PhotometricSolver::kReducedLm);
  EXPECT_STREQ(PhotometricSolverName(PhotometricSolver::kCeres), "ceres");
  EXPECT_THROW(PhotometricSolverFromName("gauss"), InputError);
}

// The Ceres window with the older factors linearised (relinearize_px, the default) against the
// same window with every factor evaluated by Ceres at every iteration (relinearize_px = 0), on
// noisy images (sensor noise 1 grey level, so that the older positions do move when a frame
// arrives and the re-linearisation is exercised), windows 3, 5 and 10 over 12 frames.
TEST(PhotometricSolversTest, LinearizedOlderFactorsAgreeWithTheFullCeresSolve) {
  const Rig rig = Stereo();
  const Eigen::Vector3d x(146.726187, 246.223044, 351.503914);
  std::vector<Eigen::Vector3d> truth;
  const std::vector<PhotometricFrame> frames = WobbleSequence(rig, x, 12, 1.0f, &truth);
  for (const int window : {3, 5, 10}) {
    std::vector<Eigen::Vector3d> result[2];
    for (const double relinearize_px : {1e-3, 0.0}) {
      PhotometricWindowOptions o;
      o.window = window;
      o.pyramid_levels = 2;
      o.relinearize_px = relinearize_px;
      result[relinearize_px > 0.0 ? 0 : 1] = RunWindow(rig, o, frames, x);
    }
    double worst = 0.0, worst_truth[2] = {0.0, 0.0};
    for (size_t k = 0; k < result[0].size(); ++k) {
      worst = std::max(worst, PxEquivalent(rig, result[1][k], result[0][k] - result[1][k]));
      for (int i = 0; i < 2; ++i) {
        worst_truth[i] = std::max(worst_truth[i], PxEquivalent(rig, truth[k + 1], result[i][k] - truth[k + 1]));
      }
    }
    std::printf("K=%d: linearised older factors vs full Ceres, worst frame %.2e px-equivalent; "
                "from the truth %.4f / %.4f px\n", window, worst, worst_truth[0], worst_truth[1]);
    // Measured 2.3e-4 / 2.7e-4 / 3.3e-4 px for K = 3 / 5 / 10, each 0.038 px from the truth. (With
    // 3 grey levels of noise on this smooth texture the window cost has a long flat valley along
    // which both forms stop by Ceres' relative cost decrease of 1e-6 at different places, up to
    // 0.057 px apart, both 0.34 px from the truth.)
    EXPECT_LT(worst, 2e-3) << "K=" << window;
    EXPECT_LT(worst_truth[0], 1.1 * worst_truth[1] + 1e-3) << "K=" << window;
  }
  PhotometricWindowOptions bad;
  bad.relinearize_px = -1.0;
  std::string error;
  EXPECT_FALSE(bad.Check(&error));
  EXPECT_NE(error.find("relinearize_px"), std::string::npos);
}

// The older factors' models kept from one Add() to the next (keep_linearization, the default)
// against the same linearised window re-sampling every older factor at the start of each Add()
// (false, the form of session 4), and both against the full Ceres solve (relinearize_px = 0):
// the same 12 noisy frames as above, marginalising and fixing the oldest frame.
TEST(PhotometricSolversTest, KeptLinearizationAgreesWithReSamplingEveryAdd) {
  const Rig rig = Stereo();
  const Eigen::Vector3d x(146.726187, 246.223044, 351.503914);
  std::vector<Eigen::Vector3d> truth;
  const std::vector<PhotometricFrame> frames = WobbleSequence(rig, x, 12, 1.0f, &truth);
  for (const bool marginalize : {true, false}) {
    for (const int window : {3, 5, 10}) {
      std::vector<Eigen::Vector3d> result[3];  // kept, re-sampled, full Ceres
      int kept = 0, kept_other = 0;
      for (int form = 0; form < 3; ++form) {
        PhotometricWindowOptions o;
        o.window = window;
        o.pyramid_levels = 2;
        o.marginalize_oldest = marginalize;
        o.keep_linearization = form == 0;
        o.relinearize_px = form == 2 ? 0.0 : 1e-3;
        PhotometricWindow w(rig, o);
        w.Start(frames[0], x, 0);
        for (size_t k = 1; k < frames.size(); ++k) {
          const PhotometricWindowStep step = w.Add(frames[k], static_cast<int64_t>(k) * 100000000LL);
          EXPECT_TRUE(step.ok) << step.why;
          result[form].push_back(step.position);
          (form == 0 ? kept : kept_other) += step.kept_factors;
        }
      }
      double worst = 0.0, worst_full = 0.0, worst_truth[3] = {0.0, 0.0, 0.0};
      for (size_t k = 0; k < result[0].size(); ++k) {
        worst = std::max(worst, PxEquivalent(rig, result[1][k], result[0][k] - result[1][k]));
        worst_full = std::max(worst_full, PxEquivalent(rig, result[2][k], result[0][k] - result[2][k]));
        for (int i = 0; i < 3; ++i) {
          worst_truth[i] = std::max(worst_truth[i], PxEquivalent(rig, truth[k + 1], result[i][k] - truth[k + 1]));
        }
      }
      std::printf("K=%d %s: kept vs re-sampled worst frame %.2e px-equivalent, vs full Ceres %.2e; "
                  "%d factors from kept models over the 11 frames; from the truth "
                  "%.4f / %.4f / %.4f px\n",
                  window, marginalize ? "marginalised" : "fixed", worst, worst_full, kept,
                  worst_truth[0], worst_truth[1], worst_truth[2]);
      // The kept models are used, more than 3 per frame for K >= 5 (measured 124 / 190 factors
      // marginalised, 72 / 172 fixed, for K = 5 / 10; K = 3 re-linearises most of its two older
      // frames: 80 / 16), and never by the re-sampling form. Measured differences: kept vs
      // re-sampled 2.6e-5 / 1.2e-5 / 1.9e-5 px (K = 3 / 5 / 10 marginalised), vs full Ceres
      // 2.2e-4 / 2.6e-4 / 3.4e-4 px, all 0.038 px from the truth.
      EXPECT_EQ(kept_other, 0);
      if (window >= 5) {
        EXPECT_GT(kept, 3 * 11) << "K=" << window;
      }
      EXPECT_LT(worst, 2e-4) << "K=" << window;
      EXPECT_LT(worst_full, 2e-3) << "K=" << window;
      EXPECT_LT(worst_truth[0], 1.1 * worst_truth[2] + 1e-3) << "K=" << window;
    }
  }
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
