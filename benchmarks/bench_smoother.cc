// The sliding-window track smoother's per-frame cost (estimation/track_smoother.h): one AddFrame
// (intersection for the initial value, marginalisation or fixing of the oldest frame, the Ceres
// solve of the window, the newest covariance) in steady state, window full, four room cameras,
// 30 Hz, 0.3 px noise, against the per-frame intersection it replaces. Results in
// benchmarks/README.md, section "Sliding-window smoother".
#include <cmath>
#include <random>

#include <benchmark/benchmark.h>

#include "estimation/intersection.h"
#include "estimation/track_smoother.h"
#include "tests/builder_fixtures.h"

namespace collinear {
namespace {

constexpr int64_t kDtNs = 33333333;  // 30 Hz

struct Scene {
  Rig rig{testing::RoomCameras()};
  std::mt19937 rng{7};
  std::normal_distribution<double> noise{0.0, 0.3};

  static Eigen::Vector3d Truth(int64_t t_ns) {
    const double t = t_ns * 1e-9;
    return Eigen::Vector3d(149.8 + 0.30 * std::sin(1.3 * t), 246.7 + 0.25 * std::sin(1.7 * t + 0.5),
                           351.4 + 0.15 * std::sin(2.1 * t + 1.0));
  }
  // The four cameras' observations of frame t (about 0.5 us of the measured time).
  std::vector<SmootherObservation> Observe(int64_t t_ns) {
    const Eigen::Vector3d x = Truth(t_ns);
    std::vector<SmootherObservation> obs;
    for (int c = 0; c < 4; ++c) {
      PixelPoint px;
      if (rig.cameras[c].ProjectToPixel(x, &px) != ProjectionStatus::kOk) continue;
      SmootherObservation o;
      o.camera = c;
      o.pixel = {px.c + noise(rng), px.r + noise(rng)};
      o.sigma_px = 0.3;
      obs.push_back(o);
    }
    return obs;
  }
};

// Arg 0: K; Arg 1: 0 marginalise the oldest, 1 fix it.
void BM_SmootherAddFrame(benchmark::State& state) {
  Scene scene;
  TrackSmootherOptions options;
  options.window = static_cast<int>(state.range(0));
  options.oldest = state.range(1) == 0 ? SlidingWindowOptions::Oldest::kMarginalize
                                       : SlidingWindowOptions::Oldest::kFix;
  TrackSmoother smoother(scene.rig, options);
  int64_t t = 0;
  for (int k = 0; k < 2 * options.window + 5; ++k, t += kDtNs) {
    smoother.AddFrame(t, scene.Observe(t));
  }
  int64_t iterations = 0, frames = 0;
  for (auto _ : state) {
    const SmootherEstimate est = smoother.AddFrame(t, scene.Observe(t));
    benchmark::DoNotOptimize(est.xyz);
    iterations += est.iterations;
    ++frames;
    t += kDtNs;
  }
  state.counters["lm_iterations"] = static_cast<double>(iterations) / std::max<int64_t>(1, frames);
}
BENCHMARK(BM_SmootherAddFrame)
    ->ArgNames({"K", "fix"})
    ->Args({2, 0})
    ->Args({5, 0})
    ->Args({10, 0})
    ->Args({5, 1})
    ->Unit(benchmark::kMicrosecond);

// The per-frame intersection of the same observations (the tracker without a smoother).
void BM_PerFrameIntersection(benchmark::State& state) {
  Scene scene;
  int64_t t = 0;
  for (auto _ : state) {
    const std::vector<SmootherObservation> obs = scene.Observe(t);
    std::vector<IntersectionObservation> io;
    for (const SmootherObservation& o : obs) {
      const Camera& cam = scene.rig.cameras[o.camera];
      io.push_back({o.camera, cam.PixelToPhoto(o.pixel), o.sigma_px * cam.pixel_size_mm()});
    }
    benchmark::DoNotOptimize(IntersectPoint(scene.rig, io).point);
    t += kDtNs;
  }
}
BENCHMARK(BM_PerFrameIntersection)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace collinear

BENCHMARK_MAIN();
