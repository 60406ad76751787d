// Drill observations (estimation/drill_observation.h) generated from the exact model, for the
// drill adjustment's and the tracker's tests: axis points projected, stripe-edge points built
// from the viewing angle (independently of DrillEdgePoint), plus Gaussian noise.
#ifndef COLLINEAR_TESTS_DRILL_FIXTURES_H_
#define COLLINEAR_TESTS_DRILL_FIXTURES_H_

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cmath>
#include <limits>
#include <random>

#include "estimation/camera.h"
#include "estimation/drill_adjustment.h"
#include "estimation/drill_observation.h"

namespace collinear {
namespace testing {

// E_j built from the angle theta between the axis and the viewing direction (independent of
// DrillEdgePoint): v = cos(theta) a + sin(theta) n.
inline Eigen::Vector3d EdgeByAngles(const Eigen::Vector3d& c, const Eigen::Vector3d& a,
                             const Eigen::Vector3d& o, double s, double r) {
  const Eigen::Vector3d v = (o - c).normalized();
  const double theta = std::acos(v.dot(a));
  const Eigen::Vector3d n = (v - std::cos(theta) * a) / std::sin(theta);
  return c + s * a + r * n;
}

struct DrillNoise {
  double axis_px = 0.0;    // across the imaged axis
  double along_px = 0.0;   // edges along the imaged axis
  double across_px = 0.0;  // edges across it
  // The chuck's silhouette half-width on the sample nearest the centre, px; 0: none given.
  double width_px = 0.0;
};

// The true silhouette half-width (px) of a cylinder of radius_m about the axis (c, a) on the
// profile through pixel p across the image direction (dc, dr), independently of DrillHalfWidth:
// the generators touched by the planes from the camera's centre, c + R (cos(al) n +- sin(al) t)
// + s a with cos(al) = R / d (d, n: distance and direction from the axis to the camera, t =
// a x n), projected point by point (s in [-0.08, 0.32] m, 1 mm steps), crossed with the profile.
// NaN when a generator does not cross it.
inline double TrueHalfWidth(const Camera& cam, const Eigen::Vector3d& c, const Eigen::Vector3d& a,
                            double radius_m, const PixelPoint& p, double dc, double dr) {
  const Eigen::Vector3d v = cam.center() - c;
  const Eigen::Vector3d pv = v - a.dot(v) * a;
  const double d = pv.norm();
  const Eigen::Vector3d n = pv / d, t = a.cross(n);
  const double ca = radius_m / d, sa = std::sqrt(1 - ca * ca);
  const Eigen::Vector2d u = Eigen::Vector2d(dc, dr).normalized(), across(-u.y(), u.x());
  const Eigen::Vector2d p0(p.c, p.r);
  double tt[2];
  for (int side = 0; side < 2; ++side) {
    const Eigen::Vector3d g = c + radius_m * (ca * n + (side ? sa : -sa) * t);
    tt[side] = std::numeric_limits<double>::quiet_NaN();
    Eigen::Vector2d prev = Eigen::Vector2d::Zero();  // read only once `have`
    bool have = false;
    for (int i = -80; i <= 320; ++i) {
      PixelPoint q;
      if (cam.ProjectToPixel(g + (i * 1e-3) * a, &q) != ProjectionStatus::kOk) {
        have = false;
        continue;
      }
      const Eigen::Vector2d cur(q.c, q.r);
      if (have && (u.dot(prev - p0) < 0) != (u.dot(cur - p0) < 0)) {
        const double w = u.dot(prev - p0) / (u.dot(prev - p0) - u.dot(cur - p0));
        tt[side] = across.dot(prev + w * (cur - prev) - p0);
      }
      prev = cur;
      have = true;
    }
  }
  return 0.5 * std::abs(tt[1] - tt[0]);
}

// One camera's observation of the drill (centre c, axis a): 12 axis samples over chuck, nose and
// bit, the four stripe edges; sigmas as given, noise drawn with those sigmas when noisy.
inline DrillImageObservation SimulateDrill(const Camera& cam, int k, const Eigen::Vector3d& c,
                                           const Eigen::Vector3d& a, const DrillGeometry& g,
                                           const DrillNoise& sigma, std::mt19937* rng,
                                           bool noisy) {
  std::normal_distribution<double> gauss(0.0, 1.0);
  auto n = [&] { return noisy ? gauss(*rng) : 0.0; };
  PixelPoint p0, p1;
  EXPECT_EQ(cam.ProjectToPixel(c, &p0), ProjectionStatus::kOk);
  EXPECT_EQ(cam.ProjectToPixel(c + 0.01 * a, &p1), ProjectionStatus::kOk);
  const Eigen::Vector2d u = Eigen::Vector2d(p1.c - p0.c, p1.r - p0.r).normalized();
  const Eigen::Vector2d v(-u.y(), u.x());
  DrillImageObservation o;
  o.camera = k;
  o.axis_dc = u.x();
  o.axis_dr = u.y();
  for (int i = 0; i < 12; ++i) {
    const double t = -0.025 + i * 0.022;
    PixelPoint p;
    EXPECT_EQ(cam.ProjectToPixel(c + t * a, &p), ProjectionStatus::kOk);
    // The local direction of the imaged axis (distortion bends it slightly).
    PixelPoint q;
    cam.ProjectToPixel(c + (t + 0.001) * a, &q);
    const Eigen::Vector2d ul = Eigen::Vector2d(q.c - p.c, q.r - p.r).normalized();
    const Eigen::Vector2d vl(-ul.y(), ul.x());
    // Noise along the axis too: it must not matter.
    const Eigen::Vector2d d = vl * (sigma.axis_px * n()) + ul * (0.5 * n());
    DrillAxisSample s;
    s.pixel = {p.c + d.x(), p.r + d.y()};
    s.sigma_px = sigma.axis_px > 0.0 ? sigma.axis_px : 0.2;
    if (i == 1 && sigma.width_px > 0.0) {
      s.half_width_px = TrueHalfWidth(cam, c, a, g.radius_m, p, u.x(), u.y()) +
                        sigma.width_px * n();
      s.half_width_sigma_px = sigma.width_px;
      s.radius_m = g.radius_m;
    }
    o.axis.push_back(s);
  }
  for (int j = 0; j < 4; ++j) {
    PixelPoint p;
    EXPECT_EQ(cam.ProjectToPixel(EdgeByAngles(c, a, cam.center(), g.EdgeOffset(j), g.radius_m),
                                 &p),
              ProjectionStatus::kOk);
    const Eigen::Vector2d d = u * (sigma.along_px * n()) + v * (sigma.across_px * n());
    DrillEdgeSample e;
    e.edge = j;
    e.pixel = {p.c + d.x(), p.r + d.y()};
    e.sigma_px = sigma.along_px > 0.0 ? sigma.along_px : 0.1;
    e.across_sigma_px = sigma.across_px > 0.0 ? sigma.across_px : 1.0;
    o.edges.push_back(e);
  }
  return o;
}

}  // namespace testing
}  // namespace collinear

#endif  // COLLINEAR_TESTS_DRILL_FIXTURES_H_
