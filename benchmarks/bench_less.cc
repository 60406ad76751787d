// Benchmarks of the LESS solvers: space intersection (2 and 4 cameras, single and batch),
// resection (20 control points, closed-form start + LESS), bundle adjustment by LESS on networks
// of a few sizes. Results in benchmarks/README.md, section "LESS solvers".
#include <benchmark/benchmark.h>

#include <random>
#include <vector>

#include "estimation/bundle_less.h"
#include "estimation/intersection.h"
#include "estimation/resection.h"
#include "tests/less_fixtures.h"

namespace collinear {
namespace {

constexpr int kNumPoints = 1024;

// Noisy observations (0.5 px) of kNumPoints room points by the first num_cameras cameras.
struct IntersectionData {
  Rig rig;
  std::vector<IntersectionObservation> obs;
  std::vector<int> offsets;
};

IntersectionData MakeIntersectionData(int num_cameras) {
  IntersectionData d;
  d.rig = testing::LessRigWithCameras(num_cameras);
  std::mt19937 rng(1);
  std::normal_distribution<double> noise(0.0, 0.5 * 0.0035);
  d.offsets.push_back(0);
  while (static_cast<int>(d.offsets.size()) <= kNumPoints) {
    const Eigen::Vector3d x = testing::RandomRoomPoint(&rng);
    std::vector<IntersectionObservation> one;
    for (int c = 0; c < num_cameras; ++c) {
      PhotoPoint m;
      if (d.rig.cameras[c].ProjectToPhoto(x, &m) != ProjectionStatus::kOk) break;
      m.x += noise(rng);
      m.y += noise(rng);
      one.push_back({c, m, 0.5 * 0.0035});
    }
    if (static_cast<int>(one.size()) != num_cameras) continue;
    d.obs.insert(d.obs.end(), one.begin(), one.end());
    d.offsets.push_back(static_cast<int>(d.obs.size()));
  }
  return d;
}

void BM_Intersect(benchmark::State& state, int num_cameras) {
  const IntersectionData d = MakeIntersectionData(num_cameras);
  IntersectionResult result;
  result.residuals_mm.reserve(16);
  const IntersectionOptions options;
  int i = 0;
  int64_t less_iterations = 0;
  for (auto _ : state) {
    IntersectPoint(d.rig, d.obs.data() + d.offsets[i], num_cameras, options, &result);
    benchmark::DoNotOptimize(result.point);
    less_iterations += result.iterations;
    i = (i + 1) % kNumPoints;
  }
  state.SetItemsProcessed(state.iterations());
  state.counters["less_iterations"] =
      static_cast<double>(less_iterations) / static_cast<double>(state.iterations());
}
void BM_Intersect2(benchmark::State& state) { BM_Intersect(state, 2); }
void BM_Intersect4(benchmark::State& state) { BM_Intersect(state, 4); }
void BM_Intersect8(benchmark::State& state) { BM_Intersect(state, 8); }
BENCHMARK(BM_Intersect2);
BENCHMARK(BM_Intersect4);
BENCHMARK(BM_Intersect8);

// The batch API: kNumPoints 4-camera points per call; items = points.
void BM_IntersectBatch4(benchmark::State& state) {
  const IntersectionData d = MakeIntersectionData(4);
  std::vector<IntersectionResult> results;
  IntersectPoints(d.rig, d.obs, d.offsets, {}, &results);  // warm the capacity
  for (auto _ : state) {
    IntersectPoints(d.rig, d.obs, d.offsets, {}, &results);
    benchmark::DoNotOptimize(results.data());
  }
  state.SetItemsProcessed(state.iterations() * kNumPoints);
}
BENCHMARK(BM_IntersectBatch4);

// Resection of CAM1 from n noisy control points (DLT start for n >= 6, P3P below).
void BM_Resect(benchmark::State& state) {
  const int n = static_cast<int>(state.range(0));
  const Rig rig = testing::LessRigWithCameras(4);
  const Camera& cam = rig.cameras[1];
  std::mt19937 rng(2);
  std::normal_distribution<double> noise(0.0, 0.5 * 0.0035);
  std::vector<ResectionObservation> obs;
  while (static_cast<int>(obs.size()) < n) {
    const Eigen::Vector3d x = testing::RandomRoomPoint(&rng, 0.0);
    PhotoPoint m;
    if (cam.ProjectToPhoto(x, &m) != ProjectionStatus::kOk) continue;
    m.x += noise(rng);
    m.y += noise(rng);
    obs.push_back({x, m, 0.5 * 0.0035, "P" + std::to_string(obs.size())});
  }
  for (auto _ : state) {
    const ResectionResult r = ResectCamera(cam, obs);
    benchmark::DoNotOptimize(r.eop);
  }
  state.SetItemsProcessed(state.iterations());
}
BENCHMARK(BM_Resect)->Arg(20)->Arg(6)->Arg(4)->Unit(benchmark::kMicrosecond);

// A survey-style network: num_photos cameras on a ring of radius 8 m around a 6 x 6 x 3 m
// volume, 3 m above it, looking at its centre; each point observed by 5 of the photos that see it in their
// image; 10 % of the points fixed control; initial values off by 1 cm / 1 mrad.
Network MakeNetwork(int num_photos, int num_points) {
  const Rig room = testing::LessRoomRig();
  const Eigen::Vector3d centre(150.0, 246.5, 351.5);
  std::mt19937 rng(3);
  std::normal_distribution<double> n01(0.0, 1.0);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  Network net;
  std::vector<Camera> truth;
  for (int i = 0; i < num_photos; ++i) {
    const double a = 2.0 * M_PI * i / num_photos;
    // 3 m above the volume centre, so that they look 20 degrees down: no photo looks
    // horizontally along X, where phi = +-90 degrees is the gimbal lock of omega-phi-kappa.
    const Eigen::Vector3d c = centre + Eigen::Vector3d(8.0 * std::cos(a), 8.0 * std::sin(a),
                                                       3.0 + 0.5 * std::sin(3.0 * a));
    const Camera& like = room.cameras[i % 4];
    truth.emplace_back("IMG" + std::to_string(i), like.iop(),
                       testing::EopFromRotation(testing::LookAtRotation(c, centre), c),
                       like.image_size(), like.pixel_size_mm());
    Camera start = truth.back();
    Eop e = start.eop();
    for (int k = 0; k < 3; ++k) e[k] += 1e-3 * n01(rng);
    for (int k = 3; k < 6; ++k) e[k] += 1e-2 * n01(rng);
    start.set_eop(e);
    net.photos.push_back(start);
  }
  const double sigma = 0.5 * 0.0035;
  while (static_cast<int>(net.points.size()) < num_points) {
    const Eigen::Vector3d x = centre + Eigen::Vector3d(3.0 * u(rng), 3.0 * u(rng), 1.5 * u(rng));
    std::vector<int> seen;
    std::vector<PhotoPoint> where;
    for (int i = 0; i < num_photos; ++i) {
      PixelPoint px;
      if (truth[i].ProjectToPixel(x, &px) != ProjectionStatus::kOk || !truth[i].InImage(px)) {
        continue;
      }
      seen.push_back(i);
      where.push_back(truth[i].PixelToPhoto(px));
    }
    if (seen.size() < 5) continue;
    const int j = static_cast<int>(net.points.size());
    NetworkPoint p;
    p.name = "T" + std::to_string(j);
    p.xyz = x;
    if (j % 10 == 0) {
      p.kind = NetworkPoint::Kind::kFixedControl;
    } else {
      for (int k = 0; k < 3; ++k) p.xyz[k] += 0.01 * n01(rng);
    }
    net.points.push_back(p);
    std::shuffle(seen.begin(), seen.end(), rng);  // pick 5 of the photos, keep their measures
    for (int k = 0; k < 5; ++k) {
      PhotoPoint m;
      truth[seen[k]].ProjectToPhoto(x, &m);
      m.x += sigma * n01(rng);
      m.y += sigma * n01(rng);
      net.observations.push_back({seen[k], j, m, sigma});
    }
  }
  return net;
}

void BM_BundleLess(benchmark::State& state) {
  const Network net = MakeNetwork(static_cast<int>(state.range(0)),
                                  static_cast<int>(state.range(1)));
  BundleLessOptions options;
  options.compute_covariance = state.range(2) != 0;
  int iterations = 0;
  for (auto _ : state) {
    const BundleLessResult r = BundleAdjustLess(net, options);
    iterations = r.iterations;
    benchmark::DoNotOptimize(r.sigma0_hat);
  }
  state.counters["observations"] = static_cast<double>(net.observations.size());
  state.counters["less_iterations"] = iterations;
}
BENCHMARK(BM_BundleLess)
    ->ArgNames({"photos", "points", "cov"})
    ->Args({10, 500, 1})
    ->Args({50, 5000, 1})
    ->Args({200, 20000, 0})
    ->Args({200, 20000, 1})
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace collinear

BENCHMARK_MAIN();
