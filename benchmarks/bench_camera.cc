// Benchmarks of the camera model's hot kernels: projection of an object point to a pixel (with
// and without Jacobians), the lens correction and its inverse, back-projection to a ray, and
// the epipolar curve and space intersection of motion built on them.
//
// Each benchmark cycles through a fixed set of points spread over the frame of the camera
// (Arg 0: CAM0 of the room rig, the mildest distortion; Arg 1: CAM4 of the stereo rig, the
// strongest), so that the Newton iteration counts are those of real use.
#include <benchmark/benchmark.h>

#include <Eigen/LU>
#include <vector>

#include "estimation/camera.h"
#include "estimation/epipolar.h"
#include "estimation/motion.h"

namespace collinear {
namespace {

// The cameras from Tables 3.1/3.2 (CAM0) and 4.1/4.2 (CAM4), as in configs/*.yaml.
Camera BenchCamera(int which) {
  Iop iop;
  Eop eop;
  if (which == 0) {
    iop.v = {4.9793,    3.1983e-2, -3.8755e-3, 2.7250e-3, -2.1683e-4,
             4.0233e-6, 1.7749e-4, -8.3384e-5, 0.0};
    eop.v = {4.31663518, -2.14026551, 5.95115813, 146.87357, 244.74934, 352.28108};
    return Camera("CAM0", iop, eop, ImageSize{1292, 964}, 0.0035);
  }
  iop.v = {4.5495,     3.5011e-2,  4.4867e-2, 1.4883e-2, 3.6041e-4,
           -1.0829e-6, -1.4092e-4, 3.1624e-6, 0.0};
  eop.v = {-1.54878322, 1.83223519, -3.14326051, 148.93574, 245.67864, 351.23461};
  return Camera("CAM4", iop, eop, ImageSize{1292, 964}, 0.0035);
}

// Pixels on a 16 x 12 grid over the frame, and object points 2.5 m along their rays.
std::vector<PixelPoint> GridPixels() {
  std::vector<PixelPoint> pixels;
  for (int i = 0; i < 16; ++i) {
    for (int j = 0; j < 12; ++j) pixels.push_back({40.0 + 1212.0 * i / 15, 30.0 + 904.0 * j / 11});
  }
  return pixels;
}
std::vector<Eigen::Vector3d> GridPoints(const Camera& cam) {
  std::vector<Eigen::Vector3d> points;
  for (const PixelPoint& p : GridPixels())
    points.push_back(cam.center() + 2.5 * cam.RayDirection(p));
  return points;
}

void BM_ProjectToPixel(benchmark::State& state) {
  const Camera cam = BenchCamera(static_cast<int>(state.range(0)));
  const std::vector<Eigen::Vector3d> points = GridPoints(cam);
  size_t i = 0;
  for (auto _ : state) {
    PixelPoint p;
    benchmark::DoNotOptimize(cam.ProjectToPixel(points[i], &p));
    benchmark::DoNotOptimize(p);
    if (++i == points.size()) i = 0;
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_ProjectToPixel)->Arg(0)->Arg(1);

// Projection plus the b-coefficients of the ideal photo coordinates (Eq. 2.12), what a LESS
// intersection or resection row needs when distortion is corrected on the observation side.
void BM_ProjectToPixelWithCollinearityJacobian(benchmark::State& state) {
  const Camera cam = BenchCamera(static_cast<int>(state.range(0)));
  const std::vector<Eigen::Vector3d> points = GridPoints(cam);
  size_t i = 0;
  for (auto _ : state) {
    PixelPoint p;
    double d_eop[12] = {}, d_point[6] = {};
    benchmark::DoNotOptimize(cam.ProjectToPixel(points[i], &p));
    benchmark::DoNotOptimize(CollinearityJacobian(
        cam.iop().data(), cam.eop().data(), cam.rotation(), points[i].data(), d_eop, d_point));
    benchmark::DoNotOptimize(p);
    benchmark::DoNotOptimize(d_eop);
    benchmark::DoNotOptimize(d_point);
    if (++i == points.size()) i = 0;
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_ProjectToPixelWithCollinearityJacobian)->Arg(0)->Arg(1);

// Projection plus the full pixel Jacobian d(c, r)/d(eop, point): the b-coefficients through the
// inverse of the lens correction's Jacobian at the measured point and the pixel scale (Eq. 2.15).
void BM_ProjectToPixelFullJacobian(benchmark::State& state) {
  const Camera cam = BenchCamera(static_cast<int>(state.range(0)));
  const std::vector<Eigen::Vector3d> points = GridPoints(cam);
  const double inv_ps = 1.0 / cam.pixel_size_mm();
  size_t i = 0;
  for (auto _ : state) {
    PhotoPoint m;
    benchmark::DoNotOptimize(cam.ProjectToPhoto(points[i], &m));
    const PixelPoint p = cam.PhotoToPixel(m);
    Eigen::Matrix<double, 2, 9, Eigen::RowMajor> b;
    double d_eop[12] = {}, d_point[6] = {};
    benchmark::DoNotOptimize(CollinearityJacobian(
        cam.iop().data(), cam.eop().data(), cam.rotation(), points[i].data(), d_eop, d_point));
    b.leftCols<6>() = Eigen::Map<Eigen::Matrix<double, 2, 6, Eigen::RowMajor>>(d_eop);
    b.rightCols<3>() = Eigen::Map<Eigen::Matrix<double, 2, 3, Eigen::RowMajor>>(d_point);
    const Eigen::Matrix2d j_inv = cam.CorrectPhotoJacobian(m).inverse();
    Eigen::Matrix2d scale;
    scale << inv_ps, 0.0, 0.0, -inv_ps;
    const Eigen::Matrix<double, 2, 9> d_pixel = (scale * j_inv) * b;
    benchmark::DoNotOptimize(p);
    benchmark::DoNotOptimize(d_pixel.data());
    if (++i == points.size()) i = 0;
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_ProjectToPixelFullJacobian)->Arg(0)->Arg(1);

void BM_CorrectPhoto(benchmark::State& state) {
  const Camera cam = BenchCamera(static_cast<int>(state.range(0)));
  std::vector<PhotoPoint> photos;
  for (const PixelPoint& p : GridPixels()) photos.push_back(cam.PixelToPhoto(p));
  size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(cam.CorrectPhoto(photos[i]));
    if (++i == photos.size()) i = 0;
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_CorrectPhoto)->Arg(0)->Arg(1);

// Arg 1 of the pair: 1 = one fixed-point step as the start (the default), 0 = the ideal point.
void BM_DistortPhoto(benchmark::State& state) {
  const Camera cam = BenchCamera(static_cast<int>(state.range(0)));
  DistortOptions options = cam.distort_options();
  options.fixed_point_start = state.range(1) != 0;
  std::vector<PhotoPoint> ideals;
  for (const PixelPoint& p : GridPixels()) ideals.push_back(cam.CorrectPhoto(cam.PixelToPhoto(p)));
  size_t i = 0;
  long newton = 0;
  for (auto _ : state) {
    const double in[2] = {ideals[i].x, ideals[i].y};
    double out[2];
    int iterations = 0;
    benchmark::DoNotOptimize(DistortPhoto(cam.iop().data(), in, out, options, &iterations));
    benchmark::DoNotOptimize(out);
    newton += iterations;
    if (++i == ideals.size()) i = 0;
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["newton_per_call"] = static_cast<double>(newton) / state.iterations();
}
BENCHMARK(BM_DistortPhoto)->Args({0, 1})->Args({0, 0})->Args({1, 1})->Args({1, 0});

void BM_RayDirection(benchmark::State& state) {
  const Camera cam = BenchCamera(static_cast<int>(state.range(0)));
  const std::vector<PixelPoint> pixels = GridPixels();
  size_t i = 0;
  for (auto _ : state) {
    benchmark::DoNotOptimize(cam.RayDirection(pixels[i]));
    if (++i == pixels.size()) i = 0;
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_RayDirection)->Arg(0)->Arg(1);

// The vertical line locus of the centre pixel of CAM4 in CAM5 between 1 and 10 m.
void BM_VerticalLineLocus(benchmark::State& state) {
  const Camera a = BenchCamera(1);
  Iop iop;
  Eop eop;
  iop.v = {4.6224,    8.9037e-3,  2.1558e-2,  1.5694e-2, 2.0851e-4,
           9.9868e-6, -2.4110e-4, -9.7042e-5, 0.0};
  eop.v = {-1.43827898, 1.65302810, -3.24801353, 149.08220, 246.37230, 351.24961};
  const Camera b("CAM5", iop, eop, ImageSize{1292, 964}, 0.0035);
  int samples = 0;
  for (auto _ : state) {
    const EpipolarCurve curve = VerticalLineLocus(a, {646.0, 482.0}, b, 1.0, 10.0);
    samples = curve.num_samples();
    benchmark::DoNotOptimize(curve.pieces.data());
  }
  state.counters["samples"] = samples;
}
BENCHMARK(BM_VerticalLineLocus);

// Space intersection of motion with the four room cameras (exact observations).
void BM_IntersectMotion4(benchmark::State& state) {
  Rig rig;
  rig.cameras.push_back(BenchCamera(0));
  const double eops[3][6] = {
      {5.07830736, -1.09497969, 6.60946182, 146.88154, 248.34611, 352.28016},
      {5.17328518, 1.11721326, -6.7088436, 152.77997, 248.35717, 352.27812},
      {4.53375784, 2.23444908, -6.07571915, 152.83557, 244.11397, 352.29473}};
  for (const auto& e : eops) {
    Eop eop;
    for (int k = 0; k < 6; ++k) eop[k] = e[k];
    Camera c = rig.cameras[0];
    c.set_eop(eop);
    rig.cameras.push_back(c);
  }
  const Eigen::Vector3d point(149.85, 246.75, 351.4), motion(0.01, -0.02, 0.005);
  std::vector<MotionObservation> obs;
  for (size_t c = 0; c < rig.cameras.size(); ++c) {
    PixelPoint p0, p1;
    rig.cameras[c].ProjectToPixel(point, &p0);
    rig.cameras[c].ProjectToPixel(point + motion, &p1);
    obs.push_back({static_cast<int>(c), IdealPhotoMotion(rig.cameras[c], p0, p1), 0.0035});
  }
  for (auto _ : state) {
    benchmark::DoNotOptimize(IntersectMotion(rig, point, obs).motion_m);
  }
}
BENCHMARK(BM_IntersectMotion4);

}  // namespace
}  // namespace collinear

BENCHMARK_MAIN();
