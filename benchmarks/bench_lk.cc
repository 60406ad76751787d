// Our pyramidal Lucas-Kanade against cv::calcOpticalFlowPyrLK on the same 1292 x 964 image pair
// (a synthetic texture shifted by (3.4, -2.1) px, noise sigma 2 grey levels), the same points,
// window 21, max level 3, 30 iterations / 0.01 px. Arguments: number of points, OpenCV threads.
//   BM_OurLK / BM_OpenCvLK                  raw images in: both pyramids built inside the call
//   BM_OurLKTrackOnly / BM_OpenCvLKTrackOnly  prebuilt pyramids (OpenCV's prev one with its
//                                           derivatives, which it would otherwise compute per call)
//   BM_OurLKTrackOnlyCatmullRom / ...Lagrange6  the same as ours with Catmull-Rom / 6-point
//                                           Lagrange sampling
//   BM_OurPyramid / BM_OpenCvPyramid        one pyramid as the tracker needs it per frame (each
//                                           frame's pyramid is reused as the next "prev"; ours
//                                           needs no derivative images, OpenCV's prev does)
//   BM_CameraFrontendTracking / ...Detection  one 1292 x 964 RGB8 frame through the per-camera
//                                           state machine (drill at 3 m among distractors):
//                                           tracking = pyramid + LK + masked-NCC verification;
//                                           detection = colour mask + templates (one scale set
//                                           from the distance, or all) + top five.
// Counters rms_px / tracked: accuracy of the same call against the known shift.
#include <benchmark/benchmark.h>

#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/video/tracking.hpp>

#include "frontend/camera_state.h"
#include "frontend/lucas_kanade.h"
#include "tests/synthetic_images.h"

namespace collinear {
namespace {

constexpr int kCols = 1292;
constexpr int kRows = 964;

constexpr double kShiftC = 3.4, kShiftR = -2.1;

struct Pair {
  cv::Mat a, b;
};

const Pair& ImagePair() {
  static const Pair pair = [] {
    const testing::SineTexture texture(42);
    Pair p;
    p.a = texture.Render(kCols, kRows, cv::Matx22d::eye(), {0, 0}, 2.0, 1);
    p.b = texture.Render(kCols, kRows, cv::Matx22d::eye(), {kShiftC, kShiftR}, 2.0, 2);
    return p;
  }();
  return pair;
}

std::vector<PixelPoint> Points(int n) {
  if (n == 1) return {{640.3, 480.7}};
  const int side = static_cast<int>(std::lround(std::sqrt(n)));
  return testing::GridPoints(kCols, kRows, 40, side, (n + side - 1) / side);
}

double RmsPx(const std::vector<PixelPoint>& from,
             const std::vector<PixelPoint>& to,
             const std::vector<bool>& ok,
             int* tracked) {
  double sum = 0.0;
  *tracked = 0;
  for (size_t i = 0; i < from.size(); ++i) {
    if (!ok[i]) continue;
    const double dc = to[i].c - from[i].c - kShiftC, dr = to[i].r - from[i].r - kShiftR;
    sum += dc * dc + dr * dr;
    ++*tracked;
  }
  return *tracked > 0 ? std::sqrt(sum / *tracked) : 0.0;
}

std::vector<cv::Point2f> CvPoints(const std::vector<PixelPoint>& points) {
  std::vector<cv::Point2f> out;
  for (const PixelPoint& p : points) out.emplace_back(p.c, p.r);
  return out;
}

// Counters rms_px and tracked of the last call.
void OurCounters(const std::vector<PixelPoint>& points,
                 const std::vector<LkTrack>& tracks,
                 benchmark::State* state) {
  std::vector<PixelPoint> to;
  std::vector<bool> ok;
  for (const LkTrack& t : tracks) {
    to.push_back(t.point);
    ok.push_back(t.tracked);
  }
  int tracked = 0;
  state->counters["rms_px"] = RmsPx(points, to, ok, &tracked);
  state->counters["tracked"] = tracked;
}
void CvCounters(const std::vector<cv::Point2f>& points,
                const std::vector<cv::Point2f>& out,
                const std::vector<uchar>& status,
                benchmark::State* state) {
  std::vector<PixelPoint> from, to;
  std::vector<bool> ok;
  for (size_t i = 0; i < out.size(); ++i) {
    from.push_back({points[i].x, points[i].y});
    to.push_back({out[i].x, out[i].y});
    ok.push_back(status[i] != 0);
  }
  int tracked = 0;
  state->counters["rms_px"] = RmsPx(from, to, ok, &tracked);
  state->counters["tracked"] = tracked;
}

const LucasKanadeOptions kOptions;
const cv::Size kWindow(kOptions.window_size, kOptions.window_size);
const cv::TermCriteria kCriteria(cv::TermCriteria::COUNT | cv::TermCriteria::EPS,
                                 kOptions.max_iterations,
                                 kOptions.epsilon_px);

void BM_OurLK(benchmark::State& state) {
  cv::setNumThreads(static_cast<int>(state.range(1)));
  const Pair& pair = ImagePair();
  const std::vector<PixelPoint> points = Points(static_cast<int>(state.range(0)));
  LkPyramid prev, next;
  std::vector<LkTrack> tracks;
  for (auto _ : state) {
    prev.Build(pair.a, kOptions);
    next.Build(pair.b, kOptions);
    TrackLucasKanade(prev, next, points, kOptions, &tracks);
    benchmark::DoNotOptimize(tracks.data());
  }
  OurCounters(points, tracks, &state);
}

void BM_OpenCvLK(benchmark::State& state) {
  cv::setNumThreads(static_cast<int>(state.range(1)));
  const Pair& pair = ImagePair();
  const std::vector<cv::Point2f> points = CvPoints(Points(static_cast<int>(state.range(0))));
  std::vector<cv::Point2f> out;
  std::vector<uchar> status;
  std::vector<float> err;
  for (auto _ : state) {
    cv::calcOpticalFlowPyrLK(pair.a, pair.b, points, out, status, err, kWindow, kOptions.max_level,
                             kCriteria);
    benchmark::DoNotOptimize(out.data());
  }
  CvCounters(points, out, status, &state);
}

// Prebuilt pyramids, kOptions with the given interpolation (bilinear = kOptions).
void OurTrackOnly(benchmark::State& state, LkInterpolation interpolation) {
  cv::setNumThreads(static_cast<int>(state.range(1)));
  const Pair& pair = ImagePair();
  const std::vector<PixelPoint> points = Points(static_cast<int>(state.range(0)));
  LucasKanadeOptions options = kOptions;
  options.interpolation = interpolation;
  LkPyramid prev, next;
  prev.Build(pair.a, options);
  next.Build(pair.b, options);
  std::vector<LkTrack> tracks;
  for (auto _ : state) {
    TrackLucasKanade(prev, next, points, options, &tracks);
    benchmark::DoNotOptimize(tracks.data());
  }
  OurCounters(points, tracks, &state);
}

void BM_OurLKTrackOnly(benchmark::State& state) { OurTrackOnly(state, LkInterpolation::kBilinear); }

// The same with Catmull-Rom sampling (LucasKanadeOptions::interpolation; scalar, not SIMD).
void BM_OurLKTrackOnlyCatmullRom(benchmark::State& state) {
  OurTrackOnly(state, LkInterpolation::kCatmullRom);
}

// The same with the 6-point Lagrange sampler (scalar).
void BM_OurLKTrackOnlyLagrange6(benchmark::State& state) {
  OurTrackOnly(state, LkInterpolation::kLagrange6);
}

void BM_OpenCvLKTrackOnly(benchmark::State& state) {
  cv::setNumThreads(static_cast<int>(state.range(1)));
  const Pair& pair = ImagePair();
  const std::vector<cv::Point2f> points = CvPoints(Points(static_cast<int>(state.range(0))));
  std::vector<cv::Mat> prev, next;
  cv::buildOpticalFlowPyramid(pair.a, prev, kWindow, kOptions.max_level, true);
  cv::buildOpticalFlowPyramid(pair.b, next, kWindow, kOptions.max_level, false);
  std::vector<cv::Point2f> out;
  std::vector<uchar> status;
  std::vector<float> err;
  for (auto _ : state) {
    cv::calcOpticalFlowPyrLK(prev, next, points, out, status, err, kWindow, kOptions.max_level,
                             kCriteria);
    benchmark::DoNotOptimize(out.data());
  }
  CvCounters(points, out, status, &state);
}

void BM_OurPyramid(benchmark::State& state) {
  cv::setNumThreads(static_cast<int>(state.range(0)));
  const Pair& pair = ImagePair();
  LkPyramid pyramid;
  for (auto _ : state) {
    pyramid.Build(pair.a, kOptions);
    benchmark::DoNotOptimize(pyramid.level(0).image.data);
  }
}

void BM_OpenCvPyramid(benchmark::State& state) {
  cv::setNumThreads(static_cast<int>(state.range(0)));
  const Pair& pair = ImagePair();
  std::vector<cv::Mat> pyramid;
  for (auto _ : state) {
    cv::buildOpticalFlowPyramid(pair.a, pyramid, kWindow, kOptions.max_level, true);
    benchmark::DoNotOptimize(pyramid[0].data);
  }
}

// A 1292 x 964 RGB8 frame: room background, distractors, the drill at 3 m at `at`.
Frame DrillFrame(int64_t id, const PixelPoint& at) {
  static const cv::Mat background = [] {
    cv::Mat bg = testing::Background(kCols, kRows, 5);
    cv::rectangle(bg, cv::Rect(100, 700, 140, 80), cv::Scalar(235, 195, 25), cv::FILLED);
    cv::rectangle(bg, cv::Rect(160, 710, 8, 60), cv::Scalar(15, 15, 15), cv::FILLED);
    cv::rectangle(bg, cv::Rect(900, 200, 200, 60), cv::Scalar(235, 195, 25), cv::FILLED);
    testing::DrawDrill(&bg, {1000.3, 600.6}, 20.0, 5.0 / 3000.0 / 0.0035, 10.0, 20.0,
                       cv::Scalar(30, 60, 200));
    return bg;
  }();
  Frame f;
  f.camera = "CAM0";
  f.frame_id = id;
  f.format = PixelFormat::kRgb8;
  f.image = background.clone();
  testing::DrawDrill(&f.image, at, 40.0, 5.0 / 3000.0 / 0.0035, 10.0, 20.0);
  return f;
}

void BM_CameraFrontendTracking(benchmark::State& state) {
  cv::setNumThreads(1);
  // Two frames, the drill moving 2 px between them; every iteration tracks a -> b or b -> a.
  const Frame a = DrillFrame(0, {640.4, 480.2}), b = DrillFrame(1, {642.4, 479.2});
  CameraFrontend frontend("CAM0", CameraFrontendOptions());
  const CameraResult first = frontend.Process(a, std::nullopt, 3.0);
  if (first.candidates.empty()) {
    state.SkipWithError("detection found nothing");
    return;
  }
  frontend.SetRefined(first.candidates[0].point);
  int64_t k = 0, lost = 0;
  for (auto _ : state) {
    const CameraResult r = frontend.Process(++k % 2 ? b : a);
    if (r.status != CameraStatus::kTracked) {
      ++lost;
      frontend.SetRefined({640.4, 480.2});
    }
  }
  state.counters["lost"] = static_cast<double>(lost);
}

void BM_CameraFrontendDetection(benchmark::State& state) {
  cv::setNumThreads(1);
  const Frame a = DrillFrame(0, {640.4, 480.2});
  CameraFrontend frontend("CAM0", CameraFrontendOptions());
  const std::optional<double> distance = state.range(0) ? std::optional<double>(3.0) : std::nullopt;
  double err = 0.0;
  for (auto _ : state) {
    const CameraResult r = frontend.Process(a, std::nullopt, distance);
    err = r.candidates.empty()
              ? 1e9
              : std::hypot(r.candidates[0].point.c - 640.4, r.candidates[0].point.r - 480.2);
  }
  state.counters["top1_error_px"] = err;
}

void PointArgs(benchmark::internal::Benchmark* b) {
  for (int threads : {1, 2}) {
    for (int n : {1, 16, 256}) b->Args({n, threads});
  }
  b->ArgNames({"points", "threads"})->Unit(benchmark::kMicrosecond)->MeasureProcessCPUTime();
}

BENCHMARK(BM_OurLK)->Apply(PointArgs);
BENCHMARK(BM_OpenCvLK)->Apply(PointArgs);
BENCHMARK(BM_OurLKTrackOnly)->Apply(PointArgs);
BENCHMARK(BM_OurLKTrackOnlyCatmullRom)->Apply(PointArgs);
BENCHMARK(BM_OurLKTrackOnlyLagrange6)->Apply(PointArgs);
BENCHMARK(BM_OpenCvLKTrackOnly)->Apply(PointArgs);
BENCHMARK(BM_OurPyramid)
    ->Arg(1)
    ->Arg(2)
    ->ArgName("threads")
    ->Unit(benchmark::kMicrosecond)
    ->MeasureProcessCPUTime();
BENCHMARK(BM_OpenCvPyramid)
    ->Arg(1)
    ->Arg(2)
    ->ArgName("threads")
    ->Unit(benchmark::kMicrosecond)
    ->MeasureProcessCPUTime();
BENCHMARK(BM_CameraFrontendTracking)->Unit(benchmark::kMicrosecond)->MeasureProcessCPUTime();
BENCHMARK(BM_CameraFrontendDetection)
    ->Arg(1)
    ->Arg(0)
    ->ArgName("known_distance")
    ->Unit(benchmark::kMillisecond)
    ->MeasureProcessCPUTime();

}  // namespace
}  // namespace collinear

BENCHMARK_MAIN();
