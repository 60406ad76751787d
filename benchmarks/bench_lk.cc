// Our pyramidal Lucas-Kanade against cv::calcOpticalFlowPyrLK on the same 1292 x 964 image pair
// (a synthetic texture shifted by (3.4, -2.1) px, noise sigma 2 grey levels), the same points,
// window 21, max level 3, 30 iterations / 0.01 px. Arguments: number of points, OpenCV threads.
//   BM_OurLK / BM_OpenCvLK                  raw images in: both pyramids built inside the call
//   BM_OurLKTrackOnly / BM_OpenCvLKTrackOnly  prebuilt pyramids (OpenCV's prev one with its
//                                           derivatives, which it would otherwise compute per call)
//   BM_OurPyramid / BM_OpenCvPyramid        one pyramid as the tracker needs it per frame (each
//                                           frame's pyramid is reused as the next "prev"; ours
//                                           needs no derivative images, OpenCV's prev does)
#include <benchmark/benchmark.h>

#include <opencv2/core.hpp>
#include <opencv2/video/tracking.hpp>

#include "frontend/lucas_kanade.h"
#include "tests/synthetic_images.h"

namespace collinear {
namespace {

constexpr int kCols = 1292;
constexpr int kRows = 964;

struct Pair {
  cv::Mat a, b;
};

const Pair& ImagePair() {
  static const Pair pair = [] {
    const testing::SineTexture texture(42);
    Pair p;
    p.a = texture.Render(kCols, kRows, cv::Matx22d::eye(), {0, 0}, 2.0, 1);
    p.b = texture.Render(kCols, kRows, cv::Matx22d::eye(), {3.4, -2.1}, 2.0, 2);
    return p;
  }();
  return pair;
}

std::vector<PixelPoint> Points(int n) {
  if (n == 1) return {{640.3, 480.7}};
  const int side = static_cast<int>(std::lround(std::sqrt(n)));
  return testing::GridPoints(kCols, kRows, 40, side, (n + side - 1) / side);
}

std::vector<cv::Point2f> CvPoints(const std::vector<PixelPoint>& points) {
  std::vector<cv::Point2f> out;
  for (const PixelPoint& p : points) out.emplace_back(p.c, p.r);
  return out;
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
}

void BM_OpenCvLK(benchmark::State& state) {
  cv::setNumThreads(static_cast<int>(state.range(1)));
  const Pair& pair = ImagePair();
  const std::vector<cv::Point2f> points = CvPoints(Points(static_cast<int>(state.range(0))));
  std::vector<cv::Point2f> out;
  std::vector<uchar> status;
  std::vector<float> err;
  for (auto _ : state) {
    cv::calcOpticalFlowPyrLK(pair.a, pair.b, points, out, status, err, kWindow,
                             kOptions.max_level, kCriteria);
    benchmark::DoNotOptimize(out.data());
  }
}

void BM_OurLKTrackOnly(benchmark::State& state) {
  cv::setNumThreads(static_cast<int>(state.range(1)));
  const Pair& pair = ImagePair();
  const std::vector<PixelPoint> points = Points(static_cast<int>(state.range(0)));
  LkPyramid prev, next;
  prev.Build(pair.a, kOptions);
  next.Build(pair.b, kOptions);
  std::vector<LkTrack> tracks;
  for (auto _ : state) {
    TrackLucasKanade(prev, next, points, kOptions, &tracks);
    benchmark::DoNotOptimize(tracks.data());
  }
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

void PointArgs(benchmark::internal::Benchmark* b) {
  for (int threads : {1, 2}) {
    for (int n : {1, 16, 256}) b->Args({n, threads});
  }
  b->ArgNames({"points", "threads"})->Unit(benchmark::kMicrosecond);
}

BENCHMARK(BM_OurLK)->Apply(PointArgs);
BENCHMARK(BM_OpenCvLK)->Apply(PointArgs);
BENCHMARK(BM_OurLKTrackOnly)->Apply(PointArgs);
BENCHMARK(BM_OpenCvLKTrackOnly)->Apply(PointArgs);
BENCHMARK(BM_OurPyramid)->Arg(1)->Arg(2)->ArgName("threads")->Unit(benchmark::kMicrosecond);
BENCHMARK(BM_OpenCvPyramid)->Arg(1)->Arg(2)->ArgName("threads")->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace collinear

BENCHMARK_MAIN();
