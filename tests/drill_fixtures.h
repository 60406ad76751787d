// Drill observations (estimation/drill_observation.h) generated from the exact model, for the
// drill adjustment's and the tracker's tests: axis points projected, stripe-edge points built
// from the viewing angle (independently of DrillEdgePoint), plus Gaussian noise.
#ifndef COLLINEAR_TESTS_DRILL_FIXTURES_H_
#define COLLINEAR_TESTS_DRILL_FIXTURES_H_

#include <gtest/gtest.h>

#include <Eigen/Core>
#include <cmath>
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
};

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
