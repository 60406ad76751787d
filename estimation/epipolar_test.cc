// Tests of the epipolar curve, the vertical line locus and the distortion-free matrices against
// ground truth: object points on the ray of A project onto the curve in B at their own range; a
// pixel moved off the curve along its normal is at that distance; with distortion removed the
// curve is the fundamental matrix's line.
#include "estimation/epipolar.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <Eigen/LU>
#include <cmath>
#include <random>

#include "estimation/errors.h"
#include "tests/test_support.h"

namespace collinear {
namespace {

using testing::RoomRig;
using testing::StereoRig;

Camera WithoutDistortion(Camera c) {
  Iop iop = c.iop();
  for (int k = kIopK1; k < kNumIop; ++k) iop[k] = 0.0;
  c.set_iop(iop);
  return c;
}

// Every ordered pair of distinct cameras of both rigs.
std::vector<std::pair<Camera, Camera>> CameraPairs(bool distortion) {
  std::vector<std::pair<Camera, Camera>> pairs;
  for (const Rig& rig : {RoomRig(), StereoRig()}) {
    for (const Camera& a : rig.cameras) {
      for (const Camera& b : rig.cameras) {
        if (a.name() == b.name()) continue;
        pairs.emplace_back(distortion ? a : WithoutDistortion(a),
                           distortion ? b : WithoutDistortion(b));
      }
    }
  }
  return pairs;
}

std::vector<PixelPoint> PixelsOfA() {
  std::vector<PixelPoint> pixels;
  for (double c : {3.0, 646.0, 1000.25, 1288.0}) {
    for (double r : {2.0, 482.0, 700.75, 961.0}) pixels.push_back({c, r});
  }
  return pixels;
}

TEST(EpipolarTest, PointsOnTheRayProjectOntoTheCurveAtTheirRange) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> range(0.3, 20.0);
  int checked = 0;
  for (const auto& [a, b] : CameraPairs(true)) {
    for (const PixelPoint& pa : PixelsOfA()) {
      EpipolarOptions options;
      options.near_m = 0.2;
      options.far_m = 50.0;
      const EpipolarCurve curve = ComputeEpipolarCurve(a, pa, b, options);
      for (int i = 0; i < 10; ++i) {
        const double r = range(rng);
        const Eigen::Vector3d x = a.center() + r * a.RayDirection(pa);
        PixelPoint pb;
        if (b.ProjectToPixel(x, &pb) != ProjectionStatus::kOk || !b.InImage(pb)) continue;
        const EpipolarDistance d = DistanceToCurve(curve, pb);
        ASSERT_TRUE(d.valid);
        EXPECT_LT(d.distance_px, 2e-3) << a.name() << "->" << b.name() << " range " << r;
        // The range is as good as the curve's position allows: 2e-3 px along the curve over
        // the rate at which the projection moves with range there.
        PixelPoint p1;
        ASSERT_EQ(b.ProjectToPixel(a.center() + (r + 1e-6) * a.RayDirection(pa), &p1),
                  ProjectionStatus::kOk);
        const double px_per_m = std::hypot(p1.c - pb.c, p1.r - pb.r) / 1e-6;
        EXPECT_NEAR(d.range_m, r, 2e-3 / px_per_m + 1e-9 * r) << a.name() << "->" << b.name();
        ++checked;
      }
    }
  }
  EXPECT_GT(checked, 500);
}

TEST(EpipolarTest, APixelOffTheCurveHasTheRightDistance) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> range(0.5, 10.0), offset(-25.0, 25.0);
  int checked = 0;
  for (const auto& [a, b] : CameraPairs(true)) {
    for (const PixelPoint& pa : PixelsOfA()) {
      const EpipolarCurve curve = ComputeEpipolarCurve(a, pa, b);
      for (int i = 0; i < 4; ++i) {
        const double r = range(rng);
        const Eigen::Vector3d d = a.RayDirection(pa);
        PixelPoint p0, p1, p2;
        if (b.ProjectToPixel(a.center() + r * d, &p0) != ProjectionStatus::kOk || !b.InImage(p0) ||
            b.ProjectToPixel(a.center() + (r - 1e-4) * d, &p1) != ProjectionStatus::kOk ||
            b.ProjectToPixel(a.center() + (r + 1e-4) * d, &p2) != ProjectionStatus::kOk) {
          continue;
        }
        // The local normal of the true curve, from two neighbouring projections.
        const Eigen::Vector2d tangent = Eigen::Vector2d(p2.c - p1.c, p2.r - p1.r).normalized();
        const Eigen::Vector2d normal(-tangent.y(), tangent.x());
        // Far enough from the curve's ends, small enough that curvature is negligible.
        const double off = offset(rng);
        const PixelPoint q{p0.c + off * normal.x(), p0.r + off * normal.y()};
        const EpipolarDistance dist = DistanceToCurve(curve, q);
        ASSERT_TRUE(dist.valid);
        EXPECT_NEAR(dist.distance_px, std::abs(off), 2e-3 + 2e-3 * std::abs(off))
            << a.name() << "->" << b.name();
        EXPECT_NEAR(dist.closest.c, p0.c, 0.05 * std::abs(off) + 2e-3);
        ++checked;
      }
    }
  }
  EXPECT_GT(checked, 100);
}

TEST(EpipolarTest, WithoutDistortionTheCurveIsTheFundamentalMatrixLine) {
  int checked = 0;
  for (const auto& [a, b] : CameraPairs(false)) {
    const Eigen::Matrix3d f = FundamentalMatrix(a, b);
    const Eigen::Matrix3d fp = FundamentalMatrixPhoto(a, b);
    const Eigen::Matrix3d e = EssentialMatrix(a, b);
    for (const PixelPoint& pa : PixelsOfA()) {
      const EpipolarCurve curve = ComputeEpipolarCurve(a, pa, b);
      if (curve.empty()) continue;  // the whole ray is outside b's view
      const Eigen::Vector2d va(pa.c, pa.r);
      for (const auto& piece : curve.pieces) {
        for (const EpipolarSample& s : piece) {
          if (!b.InImage(s.pixel)) continue;
          // Every sample of the curve lies on the line, in pixels.
          EXPECT_LT(EpipolarLineDistance(f, va, {s.pixel.c, s.pixel.r}), 1e-7)
              << a.name() << b.name();
          // The same in photo coordinates and for the photo-frame rays.
          const PhotoPoint xa = a.PixelToPhoto(pa), xb = b.PixelToPhoto(s.pixel);
          EXPECT_LT(EpipolarLineDistance(fp, {xa.x, xa.y}, {xb.x, xb.y}), 1e-9);
          const Eigen::Vector3d ra(xa.x - a.iop().xo(), xa.y - a.iop().yo(), -a.iop().f());
          const Eigen::Vector3d rb(xb.x - b.iop().xo(), xb.y - b.iop().yo(), -b.iop().f());
          EXPECT_LT(std::abs(rb.normalized().dot(e * ra.normalized())) / e.norm(), 1e-10);
          ++checked;
        }
      }
      // A pixel off the line: the line distance and the curve distance agree.
      for (const PixelPoint& q : {PixelPoint{100.0, 100.0}, PixelPoint{900.0, 800.0}}) {
        const EpipolarDistance d = DistanceToCurve(curve, q);
        const double line = EpipolarLineDistance(f, va, {q.c, q.r});
        // Only where the nearest point is inside a piece (not at its end).
        const Eigen::Vector3d l = f * Eigen::Vector3d(va.x(), va.y(), 1.0);
        const Eigen::Vector2d foot =
            Eigen::Vector2d(q.c, q.r) -
            (l.dot(Eigen::Vector3d(q.c, q.r, 1)) / l.head<2>().squaredNorm()) * l.head<2>();
        if (!b.InImage({foot.x(), foot.y()})) continue;
        const EpipolarDistance at_foot = DistanceToCurve(curve, {foot.x(), foot.y()});
        if (at_foot.distance_px > 1e-6) continue;  // the foot is beyond the curve's ends
        EXPECT_NEAR(d.distance_px, line, 1e-6) << a.name() << b.name();
      }
    }
  }
  EXPECT_GT(checked, 1000);
}

TEST(EpipolarTest, FundamentalMatrixOfTrueCorrespondences) {
  // Independent of the curve: the ideal pixels of one object point in two cameras.
  for (const auto& [a, b] : CameraPairs(false)) {
    const Eigen::Matrix3d f = FundamentalMatrix(a, b);
    EXPECT_NEAR(f.determinant() / std::pow(f.norm(), 3), 0.0, 1e-12);  // rank 2
    for (const Eigen::Vector3d& x :
         {Eigen::Vector3d(149.8, 246.7, 351.4), Eigen::Vector3d(146.7, 246.2, 351.5),
          Eigen::Vector3d(150.5, 247.4, 350.9)}) {
      PixelPoint pa, pb;
      if (a.ProjectToPixel(x, &pa) != ProjectionStatus::kOk ||
          b.ProjectToPixel(x, &pb) != ProjectionStatus::kOk) {
        continue;
      }
      EXPECT_LT(EpipolarLineDistance(f, {pa.c, pa.r}, {pb.c, pb.r}), 1e-7) << a.name() << b.name();
      EXPECT_LT(EpipolarLineDistance(f.transpose(), {pb.c, pb.r}, {pa.c, pa.r}), 1e-7);
    }
  }
}

TEST(EpipolarTest, VerticalLineLocusIsClippedToTheWorkingVolume) {
  const Rig rig = RoomRig();
  const WorkingVolume volume{{148.4, 245.2, 350.5}, {151.3, 248.3, 352.3}};
  int checked = 0;
  for (const Camera& a : rig.cameras) {
    for (const Camera& b : rig.cameras) {
      if (a.name() == b.name()) continue;
      // A pixel of A that sees the volume's centre.
      const Eigen::Vector3d inside(149.85, 246.75, 351.4);
      PixelPoint pa;
      ASSERT_EQ(a.ProjectToPixel(inside, &pa), ProjectionStatus::kOk);
      double near_m = 0, far_m = 0;
      ASSERT_TRUE(RayRangeInVolume(a, pa, volume, &near_m, &far_m));
      const double r_inside = (inside - a.center()).norm();
      EXPECT_LT(near_m, r_inside);
      EXPECT_GT(far_m, r_inside);
      // The ray enters and leaves through faces of the box.
      for (double r : {near_m, far_m}) {
        const Eigen::Vector3d x = PointOnRay(a, pa, r);
        const double to_face = std::min((x - volume.min).cwiseAbs().minCoeff(),
                                        (x - volume.max).cwiseAbs().minCoeff());
        EXPECT_LT(to_face, 1e-9) << a.name();
        EXPECT_TRUE(((x - volume.min).array() > -1e-9).all() &&
                    ((volume.max - x).array() > -1e-9).all());
      }
      const EpipolarCurve locus = VerticalLineLocus(a, pa, b, volume);
      ASSERT_EQ(locus.pieces.size(), 1u) << a.name() << "->" << b.name();
      const auto& piece = locus.pieces[0];
      EXPECT_NEAR(piece.front().range_m, near_m, 1e-9 * far_m);
      EXPECT_NEAR(piece.back().range_m, far_m, 1e-9 * far_m);
      // Its ends are the projections of the entry and exit points.
      PixelPoint p_near, p_far;
      ASSERT_EQ(b.ProjectToPixel(PointOnRay(a, pa, near_m), &p_near), ProjectionStatus::kOk);
      ASSERT_EQ(b.ProjectToPixel(PointOnRay(a, pa, far_m), &p_far), ProjectionStatus::kOk);
      EXPECT_NEAR(piece.front().pixel.c, p_near.c, 1e-9);
      EXPECT_NEAR(piece.back().pixel.r, p_far.r, 1e-9);
      // Samples no farther apart than the option says.
      for (size_t i = 0; i + 1 < piece.size(); ++i) {
        if (!b.InImage(piece[i].pixel) || !b.InImage(piece[i + 1].pixel)) continue;
        EXPECT_LE(std::hypot(piece[i + 1].pixel.c - piece[i].pixel.c,
                             piece[i + 1].pixel.r - piece[i].pixel.r),
                  1.0 + 1e-12);
        EXPECT_LT(piece[i].range_m, piece[i + 1].range_m);
      }
      // The centre's projection is on it; a point outside the box on the same ray is not.
      PixelPoint pb;
      ASSERT_EQ(b.ProjectToPixel(inside, &pb), ProjectionStatus::kOk);
      const EpipolarDistance on = DistanceToCurve(locus, pb);
      EXPECT_LT(on.distance_px, 2e-3);
      EXPECT_NEAR(on.range_m, r_inside, 1e-3 * r_inside);
      PixelPoint beyond;
      if (b.ProjectToPixel(PointOnRay(a, pa, far_m + 2.0), &beyond) == ProjectionStatus::kOk) {
        const EpipolarDistance off = DistanceToCurve(locus, beyond);
        EXPECT_NEAR(off.range_m, far_m, 1e-9 * far_m);  // clamped to the locus' end
      }
      ++checked;
    }
  }
  EXPECT_EQ(checked, 12);
}

TEST(EpipolarTest, RayMissingTheVolumeGivesAnEmptyLocus) {
  const Rig rig = RoomRig();
  const Camera& a = rig.cameras[0];
  // A 1 m box 10 m behind the camera, on its optical axis: the central ray never meets it.
  const Eigen::Vector3d behind =
      a.center() - 10.0 * (a.rotation().transpose() * Eigen::Vector3d(0, 0, -1));
  const WorkingVolume volume{behind - Eigen::Vector3d::Constant(0.5),
                             behind + Eigen::Vector3d::Constant(0.5)};
  double near_m, far_m;
  EXPECT_FALSE(RayRangeInVolume(a, {646, 482}, volume, &near_m, &far_m));
  EXPECT_TRUE(VerticalLineLocus(a, {646, 482}, rig.cameras[1], volume).empty());
  EXPECT_FALSE(DistanceToCurve(EpipolarCurve(), {1, 1}).valid);
}

TEST(EpipolarTest, StereoPairCurveBetweenNearAndFarAndAtInfinity) {
  const Rig rig = StereoRig();
  const Camera& a = rig.cameras[0];
  const Camera& b = rig.cameras[1];
  const Eigen::Vector3d target(146.7, 246.2, 351.5);
  PixelPoint pa, pb;
  ASSERT_EQ(a.ProjectToPixel(target, &pa), ProjectionStatus::kOk);
  ASSERT_EQ(b.ProjectToPixel(target, &pb), ProjectionStatus::kOk);
  EpipolarOptions options;
  options.far_m = std::numeric_limits<double>::infinity();
  const EpipolarCurve curve = ComputeEpipolarCurve(a, pa, b, options);
  ASSERT_EQ(curve.pieces.size(), 1u);
  EXPECT_TRUE(std::isinf(curve.pieces[0].back().range_m));
  // The far end is the vanishing point of the ray's direction in B.
  PhotoPoint vp;
  ASSERT_EQ(b.ProjectPhotoFrameToPhoto(b.rotation() * a.RayDirection(pa), &vp),
            ProjectionStatus::kOk);
  const PixelPoint vpx = b.PhotoToPixel(vp);
  EXPECT_NEAR(curve.pieces[0].back().pixel.c, vpx.c, 1e-9);
  // ... and it is also what a very distant point projects to.
  PixelPoint far_px;
  ASSERT_EQ(b.ProjectToPixel(PointOnRay(a, pa, 1e7), &far_px), ProjectionStatus::kOk);
  EXPECT_NEAR(far_px.c, vpx.c, 1e-3);
  EXPECT_NEAR(far_px.r, vpx.r, 1e-3);
  const EpipolarDistance d = DistanceToCurve(curve, pb);
  EXPECT_LT(d.distance_px, 2e-3);
  EXPECT_NEAR(d.range_m, (target - a.center()).norm(), 2e-3);
}

TEST(EpipolarTest, BadOptionsAndMissingImageGeometryAreReported) {
  const Rig rig = StereoRig();
  EpipolarOptions options;
  std::string error;
  EXPECT_TRUE(options.Check(&error));
  options.near_m = 0.0;
  EXPECT_FALSE(options.Check(&error));
  EXPECT_NE(error.find("near_m"), std::string::npos);
  EXPECT_THROW(ComputeEpipolarCurve(rig.cameras[0], {1, 1}, rig.cameras[1], options), InputError);
  options = EpipolarOptions();
  options.far_m = 0.05;
  EXPECT_FALSE(options.Check(&error));
  EXPECT_NE(error.find("far_m"), std::string::npos);
  options = EpipolarOptions();
  options.max_segment_px = -1;
  EXPECT_FALSE(options.Check(&error));
  EXPECT_NE(error.find("max_segment_px"), std::string::npos);
  Camera no_pixels("MM", rig.cameras[1].iop(), rig.cameras[1].eop(), ImageSize{}, 0.0);
  EXPECT_THROW(ComputeEpipolarCurve(rig.cameras[0], {1, 1}, no_pixels), GeometryError);
  EXPECT_THROW(FundamentalMatrix(rig.cameras[0], no_pixels), GeometryError);
}

}  // namespace
}  // namespace collinear
