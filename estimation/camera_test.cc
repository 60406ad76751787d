// Tests of Camera (camera.h): the pixel convention, projection of known points through both of
// the dissertation's rigs against a projection written from scratch here, pixel -> ray -> pixel
// round trips over the whole frame, the inverse lens correction, the projection policy (behind
// the camera, outside the distortion domain, a folding polynomial), and what the rigs see.
#include "estimation/camera.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <limits>
#include <optional>
#include <vector>

#include "estimation/rig_io.h"
#include "tests/test_support.h"

namespace collinear {
namespace {

using testing::RoomRig;
using testing::StereoRig;

// ---- An independent projection, from the plain formulas of equations.md ----

// M = R3(kappa) R2(phi) R1(omega) as a product of elementary rotations.
Eigen::Matrix3d PlainRotation(double omega, double phi, double kappa) {
  Eigen::Matrix3d r1, r2, r3;
  r1 << 1, 0, 0, 0, std::cos(omega), std::sin(omega), 0, -std::sin(omega), std::cos(omega);
  r2 << std::cos(phi), 0, -std::sin(phi), 0, 1, 0, std::sin(phi), 0, std::cos(phi);
  r3 << std::cos(kappa), std::sin(kappa), 0, -std::sin(kappa), std::cos(kappa), 0, 0, 0, 1;
  return r3 * r2 * r1;
}

// (xr + xd, yr + yd) of Eq. 2.16-2.17.
Eigen::Vector2d PlainCorrection(const Iop& iop, const Eigen::Vector2d& measured) {
  const double xb = measured.x() - iop.xo(), yb = measured.y() - iop.yo();
  const double rr = xb * xb + yb * yb;
  const double k = iop[kIopK1] * rr + iop[kIopK2] * rr * rr + iop[kIopK3] * rr * rr * rr;
  const double t = 1 + iop[kIopP3] * rr;
  return {xb * k + t * (iop[kIopP1] * (3 * xb * xb + yb * yb) + 2 * iop[kIopP2] * xb * yb),
          yb * k + t * (iop[kIopP2] * (xb * xb + 3 * yb * yb) + 2 * iop[kIopP1] * xb * yb)};
}

// Object point -> pixel: collinearity, then the inverse of Eq. 2.18 by plain fixed-point
// iteration measured = ideal - correction(measured) (a different solver from the Newton of the
// code; it contracts over these cameras' frames), then Eq. 2.15. Empty when behind the camera
// or not converged.
std::optional<PixelPoint> PlainProject(const Camera& camera, const Eigen::Vector3d& point) {
  const Eop& e = camera.eop();
  const Iop& iop = camera.iop();
  const Eigen::Vector3d rsq = PlainRotation(e.omega(), e.phi(), e.kappa()) *
                              (point - Eigen::Vector3d(e[kEopXL], e[kEopYL], e[kEopZL]));
  if (rsq.z() >= 0) return std::nullopt;
  const Eigen::Vector2d ideal(iop.xo() - iop.f() * rsq.x() / rsq.z(),
                              iop.yo() - iop.f() * rsq.y() / rsq.z());
  Eigen::Vector2d m = ideal;
  for (int i = 0; i < 500; ++i) {
    const Eigen::Vector2d next = ideal - PlainCorrection(iop, m);
    const double change = (next - m).norm();
    m = next;
    if (change < 1e-15) break;
  }
  if ((m + PlainCorrection(iop, m) - ideal).norm() > 1e-13) return std::nullopt;
  const double ps = camera.pixel_size_mm();
  return PixelPoint{m.x() / ps + 0.5 * camera.image_size().cols,
                    0.5 * camera.image_size().rows - m.y() / ps};
}

// ---- Pixel convention ----

TEST(CameraTest, PixelCentresAreIntegerAndThePhotoOriginIsAtHalfTheImageSize) {
  const Camera cam = RoomRig().cameras[0];
  const double ps = 0.0035;
  // The photo origin: (nCols/2, nRows/2) = (646, 482), the centre of pixel (646, 482).
  PhotoPoint o = cam.PixelToPhoto({646.0, 482.0});
  EXPECT_EQ(o.x, 0.0);
  EXPECT_EQ(o.y, 0.0);
  // Pixel (0, 0) is the top-left pixel, its centre at x = -646 PS, y = +482 PS (y up, r down).
  PhotoPoint tl = cam.PixelToPhoto({0.0, 0.0});
  EXPECT_DOUBLE_EQ(tl.x, -646 * ps);
  EXPECT_DOUBLE_EQ(tl.y, 482 * ps);
  PhotoPoint br = cam.PixelToPhoto({1291.0, 963.0});
  EXPECT_DOUBLE_EQ(br.x, 645 * ps);
  EXPECT_DOUBLE_EQ(br.y, -481 * ps);
  // One column right is +PS in x, one row down is -PS in y.
  PhotoPoint p = cam.PixelToPhoto({647.0, 483.0});
  EXPECT_DOUBLE_EQ(p.x, ps);
  EXPECT_DOUBLE_EQ(p.y, -ps);
  PixelPoint back = cam.PhotoToPixel({ps, -ps});
  EXPECT_DOUBLE_EQ(back.c, 647.0);
  EXPECT_DOUBLE_EQ(back.r, 483.0);
  // The sensor spans the pixel areas [-0.5, cols - 0.5] x [-0.5, rows - 0.5].
  EXPECT_TRUE(cam.InImage({-0.5, -0.5}));
  EXPECT_TRUE(cam.InImage({1291.5, 963.5}));
  EXPECT_FALSE(cam.InImage({-0.51, 10.0}));
  EXPECT_FALSE(cam.InImage({10.0, -0.51}));
  EXPECT_FALSE(cam.InImage({1291.51, 10.0}));
  EXPECT_FALSE(cam.InImage({10.0, 963.51}));
  // A point on the optical axis through the photo origin projects to the pixel whose correction
  // maps it there: CorrectPhoto(PixelToPhoto(pixel)) = (xo, yo) is the principal point.
  const Eigen::Vector3d axis = cam.rotation().transpose() * Eigen::Vector3d(0, 0, -1);
  PixelPoint pp;
  ASSERT_EQ(cam.ProjectToPixel(cam.center() + 3.0 * axis, &pp), ProjectionStatus::kOk);
  const PhotoPoint ideal = cam.CorrectPhoto(cam.PixelToPhoto(pp));
  EXPECT_NEAR(ideal.x, cam.iop().xo(), 1e-12);
  EXPECT_NEAR(ideal.y, cam.iop().yo(), 1e-12);
  EXPECT_NEAR(pp.c, 646 + cam.iop().xo() / ps, 0.01);  // no distortion at the principal point
  EXPECT_NEAR(pp.r, 482 - cam.iop().yo() / ps, 0.01);
}

TEST(CameraTest, PixelPhotoRoundTripIsExact) {
  const Camera cam = StereoRig().cameras[1];
  for (double c = -0.5; c <= 1291.5; c += 37.25) {
    for (double r = -0.5; r <= 963.5; r += 29.5) {
      const PixelPoint back = cam.PhotoToPixel(cam.PixelToPhoto({c, r}));
      EXPECT_NEAR(back.c, c, 1e-10);
      EXPECT_NEAR(back.r, r, 1e-10);
    }
  }
}

// ---- Projection of known points ----

// The working volume of equations.md, a 5 x 5 x 5 grid including its corners.
std::vector<Eigen::Vector3d> RoomVolume() {
  std::vector<Eigen::Vector3d> v;
  for (int i = 0; i <= 4; ++i) {
    for (int j = 0; j <= 4; ++j) {
      for (int k = 0; k <= 4; ++k) {
        v.emplace_back(148.4 + (151.3 - 148.4) * i / 4, 245.2 + (248.3 - 245.2) * j / 4,
                       350.5 + (352.3 - 350.5) * k / 4);
      }
    }
  }
  return v;
}

// equations.md says all four room cameras see "roughly" X 148.4-151.3, Y 245.2-248.3,
// Z 350.5-352.3. Through the model that holds for the central 45% of that box (all four
// cameras: X 149.2-150.5, Y 246.05-247.45, Z 351.0-351.8); the full box is covered by at least two
// cameras everywhere but near one bottom edge (the cameras look 6-12 degrees down from 352.28 m, so
// the bottom layer near each camera is below its field of view).
TEST(CameraTest, AllFourRoomCamerasSeeTheWorkingVolume) {
  const Rig rig = RoomRig();
  const Eigen::Vector3d centre(149.85, 246.75, 351.4), half(1.45, 1.55, 0.9);
  int n_points = 0, seen_by_two = 0, seen_by_one = 0;
  for (int i = 0; i <= 10; ++i) {
    for (int j = 0; j <= 10; ++j) {
      for (int k = 0; k <= 10; ++k) {
        const Eigen::Vector3d u(2 * i / 10.0 - 1, 2 * j / 10.0 - 1, 2 * k / 10.0 - 1);
        const Eigen::Vector3d full = centre + half.cwiseProduct(u);
        const Eigen::Vector3d central = centre + 0.45 * half.cwiseProduct(u);
        int seen = 0;
        for (const Camera& cam : rig.cameras) {
          PixelPoint p;
          ASSERT_EQ(cam.ProjectToPixel(central, &p), ProjectionStatus::kOk) << cam.name();
          EXPECT_TRUE(cam.InImage(p))
              << cam.name() << " " << central.transpose() << " -> " << p.c << ", " << p.r;
          if (cam.ProjectToPixel(full, &p) == ProjectionStatus::kOk && cam.InImage(p)) ++seen;
        }
        ++n_points;
        if (seen >= 1) ++seen_by_one;
        if (seen >= 2) ++seen_by_two;
      }
    }
  }
  EXPECT_EQ(seen_by_one, n_points);
  EXPECT_GE(seen_by_two, n_points - 1);
}

TEST(CameraTest, RoomCamerasAreMountedUpsideDownAndLookDown) {
  // equations.md: image up is world down; the optical axis 6-12 degrees below horizontal.
  for (const Camera& cam : RoomRig().cameras) {
    const Eigen::Matrix3d mt = cam.rotation().transpose();
    const Eigen::Vector3d axis = mt * Eigen::Vector3d(0, 0, -1);
    const Eigen::Vector3d image_up = mt * Eigen::Vector3d(0, 1, 0);
    const double below_deg = -std::asin(axis.z()) * 180 / M_PI;
    EXPECT_GT(below_deg, 5.0) << cam.name();
    EXPECT_LT(below_deg, 13.0) << cam.name();
    EXPECT_LT(image_up.z(), -0.9) << cam.name();
  }
}

TEST(CameraTest, StereoCamerasSeeTheTable44TargetAndTheTable43Line) {
  const Rig rig = StereoRig();
  const Eigen::Vector3d target(146.7, 246.2, 351.5);
  for (const Camera& cam : rig.cameras) {
    PixelPoint p;
    ASSERT_EQ(cam.ProjectToPixel(target, &p), ProjectionStatus::kOk) << cam.name();
    EXPECT_TRUE(cam.InImage(p)) << cam.name() << " " << p.c << ", " << p.r;
    // About 2.3 m in front, upright (image up is world up), looking along -X.
    EXPECT_NEAR((target - cam.center()).norm(), 2.3, 0.15) << cam.name();
    const Eigen::Matrix3d mt = cam.rotation().transpose();
    EXPECT_LT((mt * Eigen::Vector3d(0, 0, -1)).x(), -0.9) << cam.name();
    EXPECT_GT((mt * Eigen::Vector3d(0, 1, 0)).z(), 0.9) << cam.name();
    // The 553-frame line of Table 4.3 is in front of both cameras all along.
    for (int f = 0; f <= 552; f += 23) {
      const Eigen::Vector3d x =
          Eigen::Vector3d(140.0, 249.0, 352.0) + (f / 552.0) * Eigen::Vector3d(4.0, -3.5, -1.5);
      ASSERT_EQ(cam.ProjectToPixel(x, &p), ProjectionStatus::kOk) << cam.name() << " frame " << f;
      EXPECT_TRUE(cam.InImage(p)) << cam.name() << " frame " << f;
    }
  }
  EXPECT_NEAR((rig.cameras[0].center() - rig.cameras[1].center()).norm(), 0.7091, 5e-5);
}

TEST(CameraTest, ProjectionAgreesWithAnIndependentImplementation) {
  int checked = 0;
  for (const Rig& rig : {RoomRig(), StereoRig()}) {
    std::vector<Eigen::Vector3d> points = RoomVolume();
    points.emplace_back(146.7, 246.2, 351.5);
    points.emplace_back(146.726, 246.223, 351.504);
    points.emplace_back(140.0, 249.0, 352.0);
    points.emplace_back(144.0, 245.5, 350.5);
    for (const Camera& cam : rig.cameras) {
      for (const Eigen::Vector3d& x : points) {
        PixelPoint p;
        const ProjectionStatus status = cam.ProjectToPixel(x, &p);
        const std::optional<PixelPoint> expected = PlainProject(cam, x);
        // No comparison where the fixed-point iteration does not converge (far off the frame
        // of the stereo cameras, whose k1 is large).
        if (!expected.has_value()) continue;
        // Compared where the fixed-point iteration is trusted: on the sensor.
        if (!cam.InImage(*expected)) continue;
        ASSERT_EQ(status, ProjectionStatus::kOk) << cam.name() << " " << x.transpose();
        EXPECT_NEAR(p.c, expected->c, 1e-7) << cam.name() << " " << x.transpose();
        EXPECT_NEAR(p.r, expected->r, 1e-7) << cam.name() << " " << x.transpose();
        ++checked;
      }
    }
  }
  // Most of the 129 points in the four room cameras, and the stereo target points.
  EXPECT_GE(checked, 4 * 60 + 2 * 4);
}

// ---- Round trips ----

// A dense grid over the whole frame: every 8th pixel, plus the first and last rows and
// columns, the sensor's outer edges (-0.5 and n - 0.5) and the four corners.
std::vector<PixelPoint> DenseFrameGrid(const Camera& cam) {
  std::vector<double> cs, rs;
  const int nc = cam.image_size().cols, nr = cam.image_size().rows;
  for (int c = 0; c < nc; c += 8) cs.push_back(c);
  for (int r = 0; r < nr; r += 8) rs.push_back(r);
  for (double v : {-0.5, 0.0, nc - 1.0, nc - 0.5}) cs.push_back(v);
  for (double v : {-0.5, 0.0, nr - 1.0, nr - 0.5}) rs.push_back(v);
  std::vector<PixelPoint> grid;
  for (double c : cs) {
    for (double r : rs) grid.push_back({c, r});
  }
  return grid;
}

TEST(CameraTest, PixelRayPixelRoundTripWithinOneMicropixelOverTheWholeFrame) {
  for (const Camera& cam : testing::AllRigCameras()) {
    double worst_px = 0.0;
    int n = 0;
    for (const PixelPoint& p : DenseFrameGrid(cam)) {
      const Eigen::Vector3d d = cam.RayDirection(p);
      EXPECT_NEAR(d.norm(), 1.0, 1e-15);
      for (double depth_m : {0.3, 2.5, 40.0}) {
        PixelPoint back;
        ASSERT_EQ(cam.ProjectToPixel(cam.center() + depth_m * d, &back), ProjectionStatus::kOk)
            << cam.name() << " " << p.c << ", " << p.r;
        worst_px = std::max(worst_px, std::hypot(back.c - p.c, back.r - p.r));
        ++n;
      }
    }
    EXPECT_LT(worst_px, 1e-6) << cam.name();
    EXPECT_GT(n, 3 * 160 * 120);
    std::printf("%s pixel -> ray -> pixel: %d round trips, worst %.2e px\n", cam.name().c_str(), n,
                worst_px);
  }
}

TEST(CameraTest, RayDirectionPointsAtTheProjectedPoint) {
  for (const Camera& cam : RoomRig().cameras) {
    for (const Eigen::Vector3d& x : RoomVolume()) {
      PixelPoint p;
      ASSERT_EQ(cam.ProjectToPixel(x, &p), ProjectionStatus::kOk);
      const Eigen::Vector3d expected = (x - cam.center()).normalized();
      EXPECT_LT((cam.RayDirection(p) - expected).norm(), 1e-12) << cam.name();
    }
  }
}

TEST(CameraTest, DistortPhotoInvertsCorrectPhotoWithinOneNanometre) {
  for (const Camera& cam : testing::AllRigCameras()) {
    for (const PixelPoint& p : DenseFrameGrid(cam)) {
      const PhotoPoint m = cam.PixelToPhoto(p);
      PhotoPoint back;
      ASSERT_TRUE(cam.DistortPhoto(cam.CorrectPhoto(m), &back)) << cam.name();
      EXPECT_NEAR(back.x, m.x, 1e-9);
      EXPECT_NEAR(back.y, m.y, 1e-9);
    }
    // The same out to the edge of the distortion domain (twice the half-diagonal here).
    const double radius = std::sqrt(cam.distortion_domain_rr_mm2());
    for (int i = 0; i < 64; ++i) {
      const double a = 2 * M_PI * i / 64;
      for (double frac : {0.5, 0.9, 0.999}) {
        const PhotoPoint m{cam.iop().xo() + frac * radius * std::cos(a),
                           cam.iop().yo() + frac * radius * std::sin(a)};
        PhotoPoint back;
        ASSERT_TRUE(cam.DistortPhoto(cam.CorrectPhoto(m), &back)) << cam.name() << " " << frac;
        EXPECT_NEAR(back.x, m.x, 1e-9);
        EXPECT_NEAR(back.y, m.y, 1e-9);
      }
    }
  }
}

// The Newton iteration count of DistortPhoto over the frame, from the fixed-point start (the
// default) and from the ideal point. Printed for benchmarks/README.md.
TEST(CameraTest, NewtonIterationsOfDistortPhoto) {
  DistortOptions ideal_start;
  ideal_start.fixed_point_start = false;
  for (const Camera& cam : testing::AllRigCameras()) {
    ideal_start.max_rr_mm2 = cam.distortion_domain_rr_mm2();
    long total_fp = 0, total_ideal = 0;
    int max_fp = 0, max_ideal = 0, n = 0;
    for (const PixelPoint& p : DenseFrameGrid(cam)) {
      const PhotoPoint ideal = cam.CorrectPhoto(cam.PixelToPhoto(p));
      PhotoPoint out;
      int it_fp = 0, it_ideal = 0;
      ASSERT_TRUE(cam.DistortPhoto(ideal, &out, &it_fp));
      const double in[2] = {ideal.x, ideal.y};
      double o[2];
      ASSERT_TRUE(collinear::DistortPhoto(cam.iop().data(), in, o, ideal_start, &it_ideal));
      total_fp += it_fp;
      total_ideal += it_ideal;
      max_fp = std::max(max_fp, it_fp);
      max_ideal = std::max(max_ideal, it_ideal);
      ++n;
    }
    const double mean_fp = static_cast<double>(total_fp) / n;
    const double mean_ideal = static_cast<double>(total_ideal) / n;
    std::printf(
        "%s Newton iterations over the frame: fixed-point start mean %.2f max %d; "
        "ideal start mean %.2f max %d\n",
        cam.name().c_str(), mean_fp, max_fp, mean_ideal, max_ideal);
    EXPECT_LE(mean_fp, mean_ideal) << cam.name();
    EXPECT_LE(max_fp, 5) << cam.name();
  }
}

// ---- Projection policy ----

TEST(CameraTest, PointsBehindTheCameraAreReportedAsSuch) {
  for (const Camera& cam : testing::AllRigCameras()) {
    const Eigen::Vector3d axis = cam.rotation().transpose() * Eigen::Vector3d(0, 0, -1);
    PixelPoint p{-7.0, -7.0};
    EXPECT_EQ(cam.ProjectToPixel(cam.center() - 2.0 * axis, &p), ProjectionStatus::kBehindCamera);
    EXPECT_EQ(cam.ProjectToPixel(cam.center(), &p), ProjectionStatus::kBehindCamera);
    // Just behind the plane through the centre parallel to the image (q slightly > 0).
    const Eigen::Vector3d side = cam.rotation().transpose() * Eigen::Vector3d(1, 0, 1e-9);
    EXPECT_EQ(cam.ProjectToPixel(cam.center() + side, &p), ProjectionStatus::kBehindCamera);
    EXPECT_EQ(p.c, -7.0);  // untouched
    // Non-finite points.
    const double inf = std::numeric_limits<double>::infinity();
    for (const Eigen::Vector3d& x :
         {Eigen::Vector3d(std::nan(""), 246.0, 351.0), Eigen::Vector3d(inf, 0.0, 0.0),
          Eigen::Vector3d(cam.center() + inf * axis)}) {
      EXPECT_EQ(cam.ProjectToPixel(x, &p), ProjectionStatus::kBehindCamera) << x.transpose();
    }
    EXPECT_STREQ(ProjectionStatusName(ProjectionStatus::kBehindCamera), "behind camera");
  }
}

TEST(CameraTest, PointsFarOutsideTheFieldAreOutsideTheDistortionDomain) {
  for (const Camera& cam : testing::AllRigCameras()) {
    // Nearly in the image plane: an ideal point hundreds of millimetres from the centre.
    const Eigen::Vector3d x =
        cam.center() + cam.rotation().transpose() * Eigen::Vector3d(1.0, 0.3, -0.01);
    PixelPoint p;
    EXPECT_EQ(cam.ProjectToPixel(x, &p), ProjectionStatus::kOutsideDistortionDomain) << cam.name();
  }
}

// The radial map rho -> rho (1 + k1 rho^2 + k2 rho^4) for a camera without decentering, and its
// inverse on the increasing branch [0, fold] by bisection.
double RadialIdeal(const Iop& iop, double rho) {
  const double u = rho * rho;
  return rho * (1 + iop[kIopK1] * u + iop[kIopK2] * u * u + iop[kIopK3] * u * u * u);
}
double BisectRadial(const Iop& iop, double ideal, double fold) {
  double lo = 0, hi = fold;
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    (RadialIdeal(iop, mid) < ideal ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}

// A camera whose distortion folds over inside twice the half-diagonal (2 x 2.82 mm here).
Camera FoldingCamera(double k1, double k2) {
  Iop iop;
  iop.f() = 5.0;
  iop[kIopK1] = k1;
  iop[kIopK2] = k2;
  Eop eop;
  eop[kEopXL] = 150.0;
  eop[kEopYL] = 246.0;
  eop[kEopZL] = 351.0;
  return Camera("FOLD", iop, eop, ImageSize{1292, 964}, 0.0035);
}

TEST(CameraTest, AFoldingPolynomialNeverYieldsAFoldedBackPixel) {
  // (k1, k2): folds at 3.98 mm (k2 alone), at 3.41 mm (k1 > 0 first, so ideal > measured near
  // the centre), and at 2.11 mm, inside the frame's half-diagonal.
  const std::vector<std::pair<double, double>> cases = {{0.0, -8e-4}, {1e-2, -2e-3}, {0.0, -1e-2}};
  for (const auto& [k1, k2] : cases) {
    const Camera cam = FoldingCamera(k1, k2);
    const Iop& iop = cam.iop();
    // The fold: the first zero of d/drho of the radial map, found here by bisection.
    const auto slope = [&](double rho) {
      const double u = rho * rho;
      return 1 + 3 * k1 * u + 5 * k2 * u * u;
    };
    double lo = 0, hi = 10;
    for (int i = 0; i < 200; ++i) {
      const double mid = 0.5 * (lo + hi);
      (slope(mid) > 0 ? lo : hi) = mid;
    }
    const double fold = lo;
    const double domain = std::sqrt(cam.distortion_domain_rr_mm2());
    EXPECT_LT(domain, fold) << k2;
    EXPECT_GT(domain, 0.9 * fold) << k2;
    const double max_ideal = RadialIdeal(iop, fold);
    int ok = 0, rejected = 0;
    for (int i = 0; i <= 600; ++i) {
      const double ideal_rho = 6.0 * i / 600;  // up to 6 mm, past the fold's maximum
      for (double a : {0.3, 1.9, 4.0}) {
        // The object point whose ideal photo point is at ideal_rho in direction a.
        const Eigen::Vector3d in_photo(ideal_rho * std::cos(a), ideal_rho * std::sin(a), -iop.f());
        const Eigen::Vector3d x = cam.center() + 2.0 * (cam.rotation().transpose() * in_photo);
        PhotoPoint m;
        const ProjectionStatus status = cam.ProjectToPhoto(x, &m);
        const bool has_preimage_in_domain =
            ideal_rho < max_ideal && BisectRadial(iop, ideal_rho, fold) <= domain;
        if (status == ProjectionStatus::kOk) {
          ++ok;
          const double rho = std::hypot(m.x, m.y);
          // Never a folded-back pixel: the returned point is on the increasing branch, and it is
          // the bisection's preimage.
          EXPECT_LE(rho, domain + 1e-12) << k2 << " " << ideal_rho;
          EXPECT_NEAR(rho, BisectRadial(iop, ideal_rho, fold), 1e-9) << k2 << " " << ideal_rho;
          EXPECT_TRUE(has_preimage_in_domain) << k2 << " " << ideal_rho;
        } else {
          ++rejected;
          EXPECT_EQ(status, ProjectionStatus::kOutsideDistortionDomain) << k2 << " " << ideal_rho;
          // Rejected only where there is no preimage in the domain (up to the last 1e-9 mm).
          if (has_preimage_in_domain) {
            EXPECT_GT(BisectRadial(iop, ideal_rho, fold), domain - 1e-6) << k2 << " " << ideal_rho;
          }
        }
      }
    }
    EXPECT_GT(ok, 100) << k2;
    EXPECT_GT(rejected, 100) << k2;
    // An ideal point with a second, folded preimage beyond the fold: only the first one counts.
    const double ideal_rho = 0.99 * RadialIdeal(iop, domain);
    PhotoPoint m;
    ASSERT_TRUE(cam.DistortPhoto({ideal_rho, 0.0}, &m)) << k2;
    EXPECT_NEAR(m.x, BisectRadial(iop, ideal_rho, fold), 1e-9) << k2;
  }
}

// The fixtures are typed in from the tables; the files are read by rig_io. They must agree.
TEST(RigTest, FixturesEqualTheConfigFiles) {
  const std::vector<std::pair<std::string, Rig>> rigs = {{"room_rig.yaml", RoomRig()},
                                                         {"stereo_rig.yaml", StereoRig()}};
  for (const auto& [file, fixture] : rigs) {
    const Rig read = ReadRig(testing::ConfigPath(file));
    ASSERT_EQ(read.cameras.size(), fixture.cameras.size()) << file;
    for (size_t i = 0; i < read.cameras.size(); ++i) {
      const Camera& a = read.cameras[i];
      const Camera& b = fixture.cameras[i];
      EXPECT_EQ(a.name(), b.name());
      EXPECT_EQ(a.image_size().cols, b.image_size().cols);
      EXPECT_EQ(a.image_size().rows, b.image_size().rows);
      EXPECT_EQ(a.pixel_size_mm(), b.pixel_size_mm());
      for (int k = 0; k < kNumIop; ++k)
        EXPECT_EQ(a.iop()[k], b.iop()[k]) << a.name() << " " << IopName(k);
      for (int k = 0; k < kNumEop; ++k)
        EXPECT_EQ(a.eop()[k], b.eop()[k]) << a.name() << " " << EopName(k);
      ASSERT_TRUE(a.eop_sigma().has_value());
      ASSERT_TRUE(b.eop_sigma().has_value());
      for (int k = 0; k < kNumEop; ++k)
        EXPECT_EQ((*a.eop_sigma())[k], (*b.eop_sigma())[k]) << a.name();
      EXPECT_EQ(a.iop_sigma().has_value(), b.iop_sigma().has_value());
    }
  }
}

TEST(RigTest, FindCameraByName) {
  const Rig rig = RoomRig();
  EXPECT_EQ(rig.FindCamera("CAM0"), 0);
  EXPECT_EQ(rig.FindCamera("CAM3"), 3);
  EXPECT_EQ(rig.FindCamera("CAM4"), -1);
  EXPECT_EQ(StereoRig().FindCamera("CAM5"), 1);
}

}  // namespace
}  // namespace collinear
