// Renderer speed (issue 4 §2): a 4-camera 1292 x 964 frame set of the room with the drill, both
// cores busy (2 threads). Target: under 0.5 s per frame set. Wall time (UseRealTime), since the
// work runs on worker threads.
#include <benchmark/benchmark.h>

#include <time.h>

#include <cstdlib>

#include "benchmarks/bench_config.h"
#include "estimation/rig_io.h"
#include "frontend/renderer.h"
#include "frontend/trajectory.h"

namespace collinear {
namespace {

// CPU time of the whole process (all threads), s: the cost independent of other load.
double ProcessCpuS() {
  timespec ts;
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

// Area integration of textures (texture_supersampling) and the lens blur (psf_sigma_px).
struct Sampling {
  int texture_supersampling = 1;
  double psf_sigma_px = 0.0;
  int psf_samples = 4;
  bool psf_exact_edges = true;  // false: the point-sampled PSF grid of session 4
};

void RenderFrames(benchmark::State& state, const std::string& scene_name, PixelFormat format,
                  int motion_blur, const Sampling& sampling = Sampling()) {
  const Scene scene = ReadScene(bench::ConfigPath("scenes/" + scene_name));
  const Rig rig = ReadRig(scene.rig_path);
  RenderOptions o;
  o.texture_supersampling = sampling.texture_supersampling;
  o.psf_sigma_px = sampling.psf_sigma_px;
  o.psf_samples = sampling.psf_samples;
  o.psf_exact_edges = sampling.psf_exact_edges;
  o.format = format;
  o.threads = static_cast<int>(state.range(0));
  o.motion_blur_samples = motion_blur;
  Renderer renderer(scene, rig, o);
  TrajectoryOptions t;
  t.frames = 200;
  const auto traj = MakeTrajectory(scene, rig, t);
  std::vector<cv::Mat> images;
  size_t i = 0;
  const double cpu0 = ProcessCpuS();
  for (auto _ : state) {
    const TrajectorySample& s = traj[i % traj.size()];
    SceneState st;
    st.t_s = s.t_ns * 1e-9 + 20.0 * (i / traj.size());
    st.target = s.pose;
    st.target_end = traj[(i + 1) % traj.size()].pose;
    renderer.Render(st, static_cast<int64_t>(i), &images);
    benchmark::DoNotOptimize(images[0].data);
    ++i;
  }
  state.counters["cpu_ms_all_threads"] =
      1e3 * (ProcessCpuS() - cpu0) / static_cast<double>(state.iterations());
  state.counters["frame_sets_per_s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}

void BM_RenderFrameSet(benchmark::State& state) {
  RenderFrames(state, "room.yaml", PixelFormat::kMono8, 1);
}
BENCHMARK(BM_RenderFrameSet)->Arg(1)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond);

void BM_RenderFrameSetRgb8(benchmark::State& state) {
  RenderFrames(state, "room.yaml", PixelFormat::kRgb8, 1);
}
BENCHMARK(BM_RenderFrameSetRgb8)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond);

void BM_RenderFrameSetCluttered(benchmark::State& state) {
  RenderFrames(state, "room_cluttered.yaml", PixelFormat::kMono8, 1);
}
BENCHMARK(BM_RenderFrameSetCluttered)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond);

void BM_RenderFrameSetMotionBlur4(benchmark::State& state) {
  RenderFrames(state, "room.yaml", PixelFormat::kMono8, 4);
}
BENCHMARK(BM_RenderFrameSetMotionBlur4)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond);

void BM_RenderFrameSetTextureArea4(benchmark::State& state) {
  RenderFrames(state, "room.yaml", PixelFormat::kMono8, 1, Sampling{4, 0.0, 4});
}
BENCHMARK(BM_RenderFrameSetTextureArea4)->Arg(2)->UseRealTime()->Unit(benchmark::kMillisecond);

// Arg 1: range(1) = PSF sigma in tenths of a pixel, 2 samples per pixel.
void BM_RenderFrameSetLensBlur(benchmark::State& state) {
  RenderFrames(state, "room.yaml", PixelFormat::kMono8, 1,
               Sampling{1, 0.1 * static_cast<double>(state.range(1)), 2});
}
BENCHMARK(BM_RenderFrameSetLensBlur)->Args({2, 10})->Args({2, 15})->UseRealTime()
    ->Unit(benchmark::kMillisecond);

// The same with the PSF grid point-sampled (psf_exact_edges false), for the exact edges' cost.
void BM_RenderFrameSetLensBlurPointSampled(benchmark::State& state) {
  Sampling s{1, 0.1 * static_cast<double>(state.range(1)), 2};
  s.psf_exact_edges = false;
  RenderFrames(state, "room.yaml", PixelFormat::kMono8, 1, s);
}
BENCHMARK(BM_RenderFrameSetLensBlurPointSampled)->Args({2, 15})->UseRealTime()
    ->Unit(benchmark::kMillisecond);

// The one-off cost: ray tables and the anti-aliased static background of four cameras.
// Arg 1: 0 default, 1 texture_supersampling 4, 2 lens blur sigma 1.5 px (2 samples per pixel).
void BM_BuildRenderer(benchmark::State& state) {
  const Scene scene = ReadScene(bench::ConfigPath("scenes/room.yaml"));
  const Rig rig = ReadRig(scene.rig_path);
  RenderOptions o;
  o.threads = static_cast<int>(state.range(0));
  if (state.range(1) == 1) o.texture_supersampling = 4;
  if (state.range(1) == 2) {
    o.psf_sigma_px = 1.5;
    o.psf_samples = 2;
  }
  const double cpu0 = ProcessCpuS();
  for (auto _ : state) {
    Renderer renderer(scene, rig, o);
    benchmark::DoNotOptimize(&renderer);
  }
  state.counters["cpu_ms_all_threads"] =
      1e3 * (ProcessCpuS() - cpu0) / static_cast<double>(state.iterations());
}
BENCHMARK(BM_BuildRenderer)->Args({2, 0})->Args({2, 1})->Args({2, 2})->UseRealTime()
    ->Unit(benchmark::kMillisecond)->Iterations(2);

}  // namespace
}  // namespace collinear

BENCHMARK_MAIN();
