// CPU of MeasureDrill per camera image: the room's drill rendered once (Mono8, default sensor
// noise, the clean room without occluders), every camera that sees its stripes, from the true
// pose's guess moved by 8 px and turned by 10 deg. Argument: 1 = the guess knows sin(view)
// (a 3D prior, GuessFromPose), 0 = unknown (searched over three foreshortenings).
// Counters: ok = share of calls that measured, axis / edges = samples per call.
// BM_MeasureDrillBayer: the same pose rendered as RGB8 and mosaicked to BayerRG8 (as the virtual
// rig serves it), the bilinear demosaic's grey; argument 1 = the raw mosaic given (silhouettes on
// its sites, per colour, drill_measure.h), 0 = grey only (the path before).
// Run from the source folder, or set COLLINEAR_SOURCE_DIR.
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdlib>
#include <string>
#include <vector>

#include "benchmarks/bench_config.h"
#include "estimation/rig_io.h"
#include "frontend/drill_measure.h"
#include "frontend/renderer.h"
#include "frontend/scene.h"
#include "frontend/virtual_rig.h"

#include <opencv2/imgproc.hpp>

namespace collinear {
namespace {

struct View {
  const Camera* camera;
  int index;
  cv::Mat image;
  cv::Mat bayer_grey, mosaic;  // the RGB8 render's BayerRG8 mosaic and its demosaiced grey
  DrillImageGuess guess;
};

struct Fixture {
  Scene scene;
  Rig rig;
  std::vector<View> views;
};

const Fixture& TheFixture() {
  static const Fixture* fixture = [] {
    auto* f = new Fixture;
    f->scene = ReadScene(bench::ConfigPath("scenes/room.yaml"));
    f->scene.occluders.clear();
    f->rig = ReadRig(bench::ConfigPath("room_rig.yaml"));
    Renderer renderer(f->scene, f->rig, RenderOptions());
    SceneState state;
    state.target.position = Eigen::Vector3d(149.85, 246.75, 351.4);
    state.target.direction = Eigen::Vector3d(0.55, 0.6, -0.58).normalized();
    state.target_end = state.target;
    std::vector<cv::Mat> images, colour;
    renderer.Render(state, 0, &images);
    RenderOptions ro;
    ro.format = PixelFormat::kRgb8;
    Renderer(f->scene, f->rig, ro).Render(state, 0, &colour);
    for (int k = 0; k < static_cast<int>(f->rig.cameras.size()); ++k) {
      View v;
      v.camera = &f->rig.cameras[k];
      v.index = k;
      v.image = images[k];
      cv::Mat bgr, rgb;
      cv::cvtColor(colour[k], bgr, cv::COLOR_RGB2BGR);
      v.mosaic = ToSensorFormat(bgr, PixelFormat::kBayerRg8);
      cv::cvtColor(v.mosaic, rgb, cv::COLOR_BayerBG2RGB);
      cv::cvtColor(rgb, v.bayer_grey, cv::COLOR_RGB2GRAY);
      if (!GuessFromPose(*v.camera, state.target.position, state.target.direction, &v.guess)) {
        continue;
      }
      const double phi = 0.7 + k;
      v.guess.centre.c += 8.0 * std::cos(phi);
      v.guess.centre.r += 8.0 * std::sin(phi);
      const double turn = (k % 2 ? 10.0 : -10.0) * M_PI / 180.0;
      const double dc = v.guess.dir_c, dr = v.guess.dir_r;
      v.guess.dir_c = std::cos(turn) * dc - std::sin(turn) * dr;
      v.guess.dir_r = std::sin(turn) * dc + std::cos(turn) * dr;
      f->views.push_back(v);
    }
    return f;
  }();
  return *fixture;
}

void BM_MeasureDrill(benchmark::State& state) {
  const Fixture& f = TheFixture();
  const bool known_sin = state.range(0) != 0;
  const DrillMeasureOptions options;
  int64_t calls = 0, ok = 0, axis = 0, edges = 0;
  size_t i = 0;
  for (auto _ : state) {
    const View& v = f.views[i++ % f.views.size()];
    DrillImageGuess guess = v.guess;
    if (!known_sin) guess.sin_view = -1;
    DrillImageObservation obs;
    std::string why;
    const bool measured =
        MeasureDrill(v.image, *v.camera, v.index, f.scene.drill, guess, options, &obs, &why);
    benchmark::DoNotOptimize(measured);
    ++calls;
    ok += measured;
    axis += obs.axis.size();
    edges += obs.edges.size();
  }
  state.counters["ok"] = static_cast<double>(ok) / std::max<int64_t>(1, calls);
  state.counters["axis"] = static_cast<double>(axis) / std::max<int64_t>(1, calls);
  state.counters["edges"] = static_cast<double>(edges) / std::max<int64_t>(1, calls);
  state.counters["views"] = static_cast<double>(f.views.size());
}
BENCHMARK(BM_MeasureDrill)->Arg(1)->Arg(0)->Unit(benchmark::kMicrosecond);

void BM_MeasureDrillBayer(benchmark::State& state) {
  const Fixture& f = TheFixture();
  const bool raw = state.range(0) != 0;
  const DrillMeasureOptions options;
  int64_t calls = 0, ok = 0;
  size_t i = 0;
  for (auto _ : state) {
    const View& v = f.views[i++ % f.views.size()];
    DrillImageObservation obs;
    std::string why;
    const bool measured = MeasureDrill(v.bayer_grey, *v.camera, v.index, f.scene.drill, v.guess,
                                       options, &obs, &why, nullptr, raw ? &v.mosaic : nullptr);
    benchmark::DoNotOptimize(measured);
    ++calls;
    ok += measured;
  }
  state.counters["ok"] = static_cast<double>(ok) / std::max<int64_t>(1, calls);
}
BENCHMARK(BM_MeasureDrillBayer)->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace collinear

BENCHMARK_MAIN();
