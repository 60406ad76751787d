// The 3D drill adjustment (estimation/drill_adjustment.h) on the room rig: one solve of 2, 3 or
// 4 cameras with 12 axis and 4 edge samples each (the tracker's typical load), from a guess 2 cm
// and 5 deg off, with noise, robust weights and the camera test as in the tracker.
//   build/bin/bench_drill_adjustment   (from the source folder: reads configs/room_rig.yaml)
#include <benchmark/benchmark.h>

#include <random>
#include <vector>

#include "estimation/drill_adjustment.h"
#include "estimation/rig_io.h"

namespace collinear {
namespace {

const Eigen::Vector3d kCentre(149.8, 246.7, 351.3);

std::vector<DrillImageObservation> Observations(const Rig& rig, int cameras, std::mt19937* rng) {
  const Eigen::Vector3d a = Eigen::Vector3d(0.66, 0.74, -0.15).normalized();
  std::normal_distribution<double> noise(0.0, 1.0);
  const DrillGeometry g;
  std::vector<DrillImageObservation> obs;
  for (int k = 0; k < cameras; ++k) {
    const Camera& cam = rig.cameras[k];
    DrillImageObservation o;
    o.camera = k;
    PixelPoint p0, p1;
    cam.ProjectToPixel(kCentre, &p0);
    cam.ProjectToPixel(kCentre + 0.01 * a, &p1);
    const Eigen::Vector2d u = Eigen::Vector2d(p1.c - p0.c, p1.r - p0.r).normalized();
    o.axis_dc = u.x();
    o.axis_dr = u.y();
    for (int i = 0; i < 12; ++i) {
      PixelPoint p;
      cam.ProjectToPixel(kCentre + (-0.025 + 0.022 * i) * a, &p);
      DrillAxisSample s;
      s.pixel = {p.c - 0.2 * u.y() * noise(*rng), p.r + 0.2 * u.x() * noise(*rng)};
      o.axis.push_back(s);
    }
    for (int j = 0; j < 4; ++j) {
      PixelPoint p;
      cam.ProjectToPixel(
          DrillEdgePoint<double>(kCentre, a, cam.center(), g.EdgeOffset(j), g.radius_m), &p);
      DrillEdgeSample e;
      e.edge = j;
      e.pixel = {p.c + 0.1 * u.x() * noise(*rng), p.r + 0.1 * u.y() * noise(*rng)};
      o.edges.push_back(e);
    }
    obs.push_back(o);
  }
  return obs;
}

void BM_AdjustDrill(benchmark::State& state) {
  const Rig rig = ReadRig("configs/room_rig.yaml");
  std::mt19937 rng(1);
  const auto obs = Observations(rig, static_cast<int>(state.range(0)), &rng);
  const Eigen::Vector3d a = Eigen::Vector3d(0.66, 0.74, -0.15).normalized();
  const Eigen::Vector3d guess = kCentre + Eigen::Vector3d(0.012, -0.01, 0.013);
  const Eigen::Vector3d axis = (a + 0.09 * TangentBasis(a).col(0)).normalized();
  for (auto _ : state) {
    DrillAdjustmentResult r = AdjustDrill(rig, obs, guess, axis);
    benchmark::DoNotOptimize(r.centre);
  }
  state.counters["observations"] = static_cast<double>(obs.size() * 20);
}
BENCHMARK(BM_AdjustDrill)->Arg(2)->Arg(3)->Arg(4)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace collinear

BENCHMARK_MAIN();
