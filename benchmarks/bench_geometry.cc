// Tracking from geometry (issue 6 §2-3) next to the LK path, for four cameras looking at the
// textured book of configs/scenes/stereo.yaml (CAM4, CAM5 and the two raised/lowered by 0.3 m),
// rendered with sensor noise, the marker moving about 5 mm (3 px) per frame.
//   BM_GeometryWindowAdd/K   one new frame into a full window of K frames (coarse levels,
//                            level-0 window solve, covariance, marginalisation of the oldest),
//                            pyramids prebuilt; arg 2: 1 = fix the oldest instead; arg 3:
//                            1 = key frame (the default); arg 4: 0 = Ceres (the default),
//                            1 = the reduced Levenberg-Marquardt (PhotometricSolver); arg 5
//                            (Ceres only): 0 = the older factors linearised (relinearize_px =
//                            1e-3, the default since session 4), 1 = every factor evaluated by
//                            Ceres at every iteration (relinearize_px = 0, the form before),
//                            2 = the session-4 form: linearised, but without the models kept
//                            across Add() (keep_linearization = false) and the coarse levels
//                            solved by Ceres (coarse_solver = Ceres); 3 = the models kept, the
//                            coarse levels by Ceres
//   BM_GeometryLess          one LESS pair step (3 levels, 4 cameras), pyramids prebuilt
//   BM_GeometryPyramids      the float pyramids of one 4-camera frame set (3 levels), what the
//                            tracker adds per frame on top of the solve
//   BM_LkPath                the LK path per frame for 4 cameras: pyramid of the next image per
//                            camera, LK of one point per camera, intersection of the 4 rays
// Counters: err_px = px-equivalent error of the result against the truth; iterations.
#include <benchmark/benchmark.h>

#include <cstdlib>
#include <string>

#include <opencv2/core.hpp>

#include "benchmarks/bench_config.h"
#include "estimation/intersection.h"
#include "estimation/photometric_motion.h"
#include "estimation/photometric_window.h"
#include "estimation/rig_io.h"
#include "frontend/geometry_tracker.h"
#include "frontend/lucas_kanade.h"
#include "frontend/renderer.h"
#include "frontend/scene.h"
#include "tests/book_pair_fixtures.h"

namespace collinear {
namespace {

// Frames of the book pair of the tests (tests/book_pair_fixtures.h, header only: RenderBook), the
// marker from kBookStart by kBookMotion (about 5 mm) per frame.
constexpr int kFrames = 11;
constexpr int64_t kDtNs = 100000000;

struct Data {
  Rig rig;
  std::vector<Eigen::Vector3d> truth;
  std::vector<std::vector<cv::Mat>> images;
  std::vector<PhotometricFrame> frames;
};

const Data& Get() {
  static const Data* data = [] {
    auto* d = new Data;
    d->rig = ReadRig(bench::ConfigPath("stereo_rig.yaml"));
    for (int c = 0; c < 2; ++c) {
      Camera extra = d->rig.cameras[c];
      Eop eop = extra.eop();
      eop[kEopZL] += c == 0 ? 0.3 : -0.3;
      extra.set_eop(eop);
      extra.set_name(extra.name() + (c == 0 ? "_UP" : "_DOWN"));
      d->rig.cameras.push_back(extra);
    }
    const Scene scene = ReadScene(bench::ConfigPath("scenes/stereo.yaml"));
    Renderer renderer(scene, d->rig, RenderOptions());
    for (int k = 0; k < kFrames; ++k) {
      const Eigen::Vector3d x = testing::kBookStart + k * testing::kBookMotion;
      const std::vector<cv::Mat> im = testing::RenderBook(renderer, x, k);
      PhotometricFrame f;
      for (const cv::Mat& m : im) f.push_back(BuildPhotometricPyramid(m, 3));
      d->truth.push_back(x);
      d->images.push_back(im);
      d->frames.push_back(f);
    }
    return d;
  }();
  return *data;
}

double PxError(const Rig& rig, const Eigen::Vector3d& truth, const Eigen::Vector3d& est) {
  return PxEquivalent(rig, truth, est - truth);
}

void BM_GeometryWindowAdd(benchmark::State& state) {
  const Data& d = Get();
  const int k = static_cast<int>(state.range(0));
  PhotometricWindowOptions o;
  o.window = k;
  o.marginalize_oldest = state.range(1) == 0;
  o.key_frame = state.range(2) != 0;  // 0: consecutive pairs only (the form before the key frame)
  o.solver = state.range(3) != 0 ? PhotometricSolver::kReducedLm : PhotometricSolver::kCeres;
  if (state.range(4) == 1) o.relinearize_px = 0.0;
  if (state.range(4) == 2) o.keep_linearization = false;
  if (state.range(4) >= 1) o.coarse_solver = o.solver;
  // Fill the window with K - 1 frames ending at frame kFrames - 2.
  PhotometricWindow base(d.rig, o);
  const int first = kFrames - 1 - k;
  base.Start(d.frames[first], d.truth[first], first * kDtNs);
  for (int f = first + 1; f < kFrames - 1; ++f) base.Add(d.frames[f], f * kDtNs);
  PhotometricWindowStep step;
  for (auto _ : state) {
    state.PauseTiming();
    PhotometricWindow w = base;
    state.ResumeTiming();
    step = w.Add(d.frames[kFrames - 1], (kFrames - 1) * kDtNs);
    benchmark::DoNotOptimize(step.position.data());
  }
  state.counters["err_px"] = PxError(d.rig, d.truth[kFrames - 1], step.position);
  state.counters["iterations"] = step.iterations;
  state.counters["ok"] = step.ok;
  state.counters["kept"] = step.kept_factors;
}
BENCHMARK(BM_GeometryWindowAdd)
    ->ArgsProduct({{2, 5, 10}, {0, 1}, {1, 0}, {0, 1}, {0}})
    ->ArgsProduct({{2, 5, 10}, {0, 1}, {1, 0}, {0}, {1, 2, 3}})
    ->Unit(benchmark::kMillisecond);

void BM_GeometryLess(benchmark::State& state) {
  const Data& d = Get();
  std::vector<PhotometricView> views;
  for (int c = 0; c < 4; ++c) {
    views.push_back({c, d.frames[kFrames - 2][c].get(), d.frames[kFrames - 1][c].get()});
  }
  PhotometricLessOptions o;
  PhotometricLessResult r;
  for (auto _ : state) {
    r = SolvePhotometricMotionLess(d.rig, d.truth[kFrames - 2], views, o,
                                   testing::kBookMotion * 0.0);
    benchmark::DoNotOptimize(r.motion_m.data());
  }
  state.counters["err_px"] = PxError(d.rig, d.truth[kFrames - 1], d.truth[kFrames - 2] + r.motion_m);
  state.counters["iterations"] = r.iterations;
}
BENCHMARK(BM_GeometryLess)->Unit(benchmark::kMillisecond);

void BM_GeometryPyramids(benchmark::State& state) {
  const Data& d = Get();
  for (auto _ : state) {
    for (int c = 0; c < 4; ++c) {
      auto p = BuildPhotometricPyramid(d.images[kFrames - 1][c], 3);
      benchmark::DoNotOptimize(p.get());
    }
  }
}
BENCHMARK(BM_GeometryPyramids)->Unit(benchmark::kMillisecond);

void BM_LkPath(benchmark::State& state) {
  cv::setNumThreads(1);
  const Data& d = Get();
  LucasKanadeOptions lk;
  std::vector<LkPyramid> prev(4), next(4);
  std::vector<std::vector<PixelPoint>> points(4);
  for (int c = 0; c < 4; ++c) {
    prev[c].Build(d.images[kFrames - 2][c], lk);
    PixelPoint p;
    d.rig.cameras[c].ProjectToPixel(d.truth[kFrames - 2], &p);
    points[c] = {p};
  }
  IntersectionResult result;
  std::vector<LkTrack> tracks;
  for (auto _ : state) {
    std::vector<IntersectionObservation> obs;
    for (int c = 0; c < 4; ++c) {
      next[c].Build(d.images[kFrames - 1][c], lk);
      TrackLucasKanade(prev[c], next[c], points[c], lk, &tracks);
      if (!tracks[0].tracked) continue;
      obs.push_back({c, d.rig.cameras[c].PixelToPhoto(tracks[0].point), 0.0035});
    }
    result = IntersectPoint(d.rig, obs);
    benchmark::DoNotOptimize(result.point.data());
  }
  state.counters["err_px"] = PxError(d.rig, d.truth[kFrames - 1], result.point);
}
BENCHMARK(BM_LkPath)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace collinear

BENCHMARK_MAIN();
