// Detection of the drill's BWB pattern (frontend/detector.h) on rendered room images.
//   BM_DetectRoomColour/<camera>     one RGB8 1292 x 964 room image (configs/scenes/room.yaml,
//                                    random walk seed 1, frame 0, rendered in-process): what the
//                                    Detection branch of CameraFrontend does per image =
//                                    grey conversion + ColourMask + Detect (no distance known).
//   BM_DetectRoomColourKnownDistance the same with the BWB's true distance (one scale set).
//   BM_DetectRoomGreyKnownDistance   the grey path (Mono8 cameras: no mask), true distance.
//   BM_MaskedNcc/<impl>/<scale>/<hw>  one masked NCC map (the re-search's DetectAroundBlobs and
//                                    the tracking mode's Verify: templates of the room's bank at
//                                    scale set <scale>, angle 40 deg, over a window of (2 hw + 1)^2
//                                    template centres of the room's frame-0 CAM1 grey image):
//                                    impl opencv = cv::matchTemplate with the mask
//                                    (NccMapMaskedOpenCv), direct = NccMapDirect. Counter side =
//                                    the template's side, px.
//   BM_UnmaskedNcc/<impl>/<scale>/<hw> the same without a mask (opencv = cv::matchTemplate; NccMap
//                                    takes the direct map for at most 7 x 7 centres).
//   BM_DetectDataset                 one pass over a rendered dataset, when the environment
//                                    names one: COLLINEAR_DETECT_DATASET=DIR (RGB8, with
//                                    truth_2d.csv) and optionally COLLINEAR_DETECT_FRAMES=N (the
//                                    first N frame sets; default all). Counters per camera, over
//                                    the images where the BWB is `visible`: best3 / any3 = the
//                                    fraction whose best / any top-5 candidate lies within 3 px of
//                                    truth_2d, best8 / any8 within 8 px; false = the fraction of
//                                    the other images with at least one candidate; ms = mean
//                                    thread CPU time per image (grey + mask + Detect). A table is
//                                    printed on stderr.
#include <benchmark/benchmark.h>
#include <yaml-cpp/yaml.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <ctime>
#include <filesystem>
#include <iostream>
#include <map>
#include <memory>
#include <opencv2/imgproc.hpp>
#include <optional>
#include <string>
#include <vector>

#include "estimation/csv.h"
#include "estimation/rig_io.h"
#include "frontend/dataset.h"
#include "frontend/detector.h"
#include "frontend/rendered_sets.h"
#include "frontend/renderer.h"
#include "frontend/scene.h"
#include "frontend/trajectory.h"

namespace collinear {
namespace {

// The detector as `collinear track` configures it for a rig and a drill.
DetectorOptions RoomDetectorOptions(const Camera& camera, double stripe_mm, double radius_mm) {
  DetectorOptions o;
  o.templates.bwb.stripe_width_mm = stripe_mm;
  o.templates.bwb.chuck_radius_mm = radius_mm;
  o.templates.focal_length_mm = camera.iop().f();
  o.templates.pixel_size_mm = camera.pixel_size_mm();
  return o;
}

struct RoomFrame {
  std::vector<cv::Mat> rgb;
  std::vector<double> distance_m;  // BWB centre to camera
  std::unique_ptr<Detector> detector;
};

const RoomFrame& Room() {
  static const RoomFrame* frame = [] {
    const std::string root = std::filesystem::path(__FILE__).parent_path().parent_path().string();
    const Scene scene = ReadScene(root + "/configs/scenes/room.yaml");
    const Rig rig = ReadRig(scene.rig_path);
    TrajectoryOptions t;
    t.frames = 1;
    t.seed = 1;
    const std::vector<TrajectorySample> traj = MakeTrajectory(scene, rig, t);
    RenderOptions r;
    r.format = PixelFormat::kRgb8;
    Renderer renderer(scene, rig, r);
    auto* f = new RoomFrame;
    renderer.Render(StillSceneState(traj[0]), 0, &f->rgb);  // frame 0: t = 0
    for (const Camera& cam : rig.cameras) {
      f->distance_m.push_back((cam.center() - traj[0].pose.position).norm());
    }
    f->detector = std::make_unique<Detector>(RoomDetectorOptions(
        rig.cameras.front(), 1e3 * scene.drill.stripe_width_m, 1e3 * scene.drill.bwb_radius_m));
    return f;
  }();
  return *frame;
}

void BM_DetectRoomColour(benchmark::State& state, bool known_distance) {
  const RoomFrame& room = Room();
  const int k = static_cast<int>(state.range(0));
  const cv::Mat& rgb = room.rgb[k];
  const std::optional<double> d =
      known_distance ? std::optional<double>(room.distance_m[k]) : std::nullopt;
  size_t found = 0;
  for (auto _ : state) {
    cv::Mat grey;
    cv::cvtColor(rgb, grey, cv::COLOR_RGB2GRAY);
    const cv::Mat mask = room.detector->ColourMask(rgb);
    const std::vector<Candidate> c = room.detector->Detect(grey, mask, d);
    found = c.size();
    benchmark::DoNotOptimize(c.data());
  }
  state.counters["candidates"] = static_cast<double>(found);
}
BENCHMARK_CAPTURE(BM_DetectRoomColour, unknown_distance, false)
    ->DenseRange(0, 3)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_DetectRoomColour, known_distance, true)
    ->DenseRange(0, 3)
    ->Unit(benchmark::kMillisecond);

void BM_DetectRoomGreyKnownDistance(benchmark::State& state) {
  const RoomFrame& room = Room();
  const int k = static_cast<int>(state.range(0));
  cv::Mat grey;
  cv::cvtColor(room.rgb[k], grey, cv::COLOR_RGB2GRAY);
  for (auto _ : state) {
    const std::vector<Candidate> c = room.detector->Detect(grey, cv::Mat(), room.distance_m[k]);
    benchmark::DoNotOptimize(c.data());
  }
}
BENCHMARK(BM_DetectRoomGreyKnownDistance)->Arg(1)->Unit(benchmark::kMillisecond);

// A masked (or unmasked) NCC map over a window of (2 hw + 1)^2 centres: OpenCV against direct.
void NccMapCase(benchmark::State& state, bool masked) {
  const RoomFrame& room = Room();
  const bool direct = state.range(0) == 1;
  const int s = static_cast<int>(state.range(1)), hw = static_cast<int>(state.range(2));
  const TemplateBank& bank = room.detector->bank();
  if (s >= bank.num_scales()) {
    state.SkipWithError("no such scale set");
    return;
  }
  const BwbTemplate& t = bank.at(s, 4);
  const int side = t.image.cols;
  cv::Mat grey;
  cv::cvtColor(room.rgb[1], grey, cv::COLOR_RGB2GRAY);
  const cv::Mat window =
      grey(cv::Rect(grey.cols / 2 - side / 2 - hw, grey.rows / 2 - side / 2 - hw, side + 2 * hw,
                    side + 2 * hw));
  const cv::Mat no_mask;
  cv::Mat scores;
  for (auto _ : state) {
    if (direct) {
      NccMapDirect(window, t.image, masked ? t.mask : no_mask, &scores);
    } else if (masked) {
      NccMapMaskedOpenCv(window, t.image, t.mask, cv::Mat(), &scores);
    } else {
      cv::matchTemplate(window, t.image, scores, cv::TM_CCOEFF_NORMED);  // NccMap's other branch
    }
    benchmark::DoNotOptimize(scores.data);
  }
  state.counters["side"] = side;
}
void BM_MaskedNcc(benchmark::State& state) { NccMapCase(state, true); }
void BM_UnmaskedNcc(benchmark::State& state) { NccMapCase(state, false); }
// Scale sets 0 (nearest, the largest template) .. 6; hw 1 (Verify), 6 and 12 (the blob search's
// windows), 24 (the re-search's grey fallback window, research_half_px).
void NccArgs(benchmark::internal::Benchmark* b) {
  for (int impl : {0, 1}) {
    for (int s : {0, 2, 4, 6}) {
      for (int hw : {1, 6, 12, 24}) b->Args({impl, s, hw});
    }
  }
  b->ArgNames({"direct", "scale", "hw"})->Unit(benchmark::kMicrosecond);
}
BENCHMARK(BM_MaskedNcc)->Apply(NccArgs);
BENCHMARK(BM_UnmaskedNcc)->Apply(NccArgs);

// CPU time of the calling thread, s: the detection's own cost, whatever the machine's load.
double ThreadCpuSeconds() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

struct Truth2d {
  double c = 0.0, r = 0.0;
  bool has_point = false;
  bool visible = false;
};

struct CameraTally {
  int visible = 0, best3 = 0, any3 = 0, best8 = 0, any8 = 0;
  int hidden = 0, hidden_with_candidates = 0;
  double seconds = 0.0;
  int images = 0;
};

void BM_DetectDataset(benchmark::State& state) {
  const char* dir_env = std::getenv("COLLINEAR_DETECT_DATASET");
  if (dir_env == nullptr) {
    state.SkipWithError("set COLLINEAR_DETECT_DATASET=DIR (an RGB8 dataset with truth_2d.csv)");
    return;
  }
  const std::string dir = dir_env;
  const char* frames_env = std::getenv("COLLINEAR_DETECT_FRAMES");
  const int64_t max_frames = frames_env != nullptr ? std::atoll(frames_env) : 0;
  const YAML::Node y = YAML::LoadFile(dir + "/dataset.yaml");
  RecordedDatasetSource source(dir);
  const Rig& rig = source.rig();
  const Detector detector(RoomDetectorOptions(rig.cameras.front(),
                                              1e3 * y["stripe_width_m"].as<double>(),
                                              1e3 * y["bwb_radius_m"].as<double>()));
  std::map<std::pair<int64_t, std::string>, Truth2d> truth;
  CsvReader csv(dir + "/truth_2d.csv");
  while (csv.NextRow()) {
    Truth2d t;
    t.has_point = !csv.IsEmpty("c") && !csv.IsEmpty("r");
    if (t.has_point) {
      t.c = csv.GetDouble("c");
      t.r = csv.GetDouble("r");
    }
    t.visible = csv.GetInt("visible") == 1;
    truth[{csv.GetInt("frame"), csv.GetString("camera")}] = t;
  }
  std::vector<CameraTally> tally(rig.cameras.size());
  const bool verbose = std::getenv("COLLINEAR_DETECT_VERBOSE") != nullptr;
  for (auto _ : state) {
    source.Seek(0);
    FrameSet set;
    int64_t n = 0;
    while ((max_frames <= 0 || n < max_frames) && source.Next(&set)) {
      ++n;
      for (size_t k = 0; k < set.frames.size(); ++k) {
        const Frame& f = set.frames[k];
        if (f.status != FrameStatus::kOk || f.image.type() != CV_8UC3) continue;
        const double t0 = ThreadCpuSeconds();
        cv::Mat grey;
        cv::cvtColor(f.image, grey, cv::COLOR_RGB2GRAY);
        const cv::Mat mask = detector.ColourMask(f.image);
        const std::vector<Candidate> c = detector.Detect(grey, mask);
        tally[k].seconds += ThreadCpuSeconds() - t0;
        ++tally[k].images;
        const auto it = truth.find({f.frame_id, f.camera});
        if (it == truth.end()) continue;
        const Truth2d& t = it->second;
        if (!t.visible) {
          ++tally[k].hidden;
          tally[k].hidden_with_candidates += !c.empty();
          continue;
        }
        ++tally[k].visible;
        double best = 1e300, any = 1e300;
        for (size_t i = 0; i < c.size(); ++i) {
          const double d = std::hypot(c[i].point.c - t.c, c[i].point.r - t.r);
          if (i == 0) best = d;
          any = std::min(any, d);
        }
        if (verbose && !c.empty()) {
          const double th = c[0].angle_deg * CV_PI / 180.0;
          const double ec = c[0].point.c - t.c, er = c[0].point.r - t.r;
          std::fprintf(
              stderr, "%lld %s d %.2f along %.2f across %.2f score %.3f ppm %.3f ang %.0f n %zu\n",
              static_cast<long long>(f.frame_id), f.camera.c_str(), best,
              ec * std::cos(th) + er * std::sin(th), -ec * std::sin(th) + er * std::cos(th),
              c[0].score, c[0].px_per_mm, c[0].angle_deg, c.size());
        }
        tally[k].best3 += best <= 3.0;
        tally[k].any3 += any <= 3.0;
        tally[k].best8 += best <= 8.0;
        tally[k].any8 += any <= 8.0;
      }
    }
  }
  CameraTally all;
  std::cerr << "camera visible best3 any3 best8 any8 | hidden false | ms/image\n";
  for (size_t k = 0; k < tally.size(); ++k) {
    const CameraTally& t = tally[k];
    const double v = std::max(1, t.visible), h = std::max(1, t.hidden);
    const std::string name = rig.cameras[k].name();
    state.counters[name + "_best3"] = t.best3 / v;
    state.counters[name + "_any3"] = t.any3 / v;
    state.counters[name + "_best8"] = t.best8 / v;
    state.counters[name + "_false"] = t.hidden_with_candidates / h;
    std::fprintf(stderr, "%s %d %.3f %.3f %.3f %.3f | %d %.3f | %.2f\n", name.c_str(), t.visible,
                 t.best3 / v, t.any3 / v, t.best8 / v, t.any8 / v, t.hidden,
                 t.hidden_with_candidates / h, 1e3 * t.seconds / std::max(1, t.images));
    all.visible += t.visible;
    all.best3 += t.best3;
    all.any3 += t.any3;
    all.best8 += t.best8;
    all.any8 += t.any8;
    all.hidden += t.hidden;
    all.hidden_with_candidates += t.hidden_with_candidates;
    all.seconds += t.seconds;
    all.images += t.images;
  }
  const double v = std::max(1, all.visible), h = std::max(1, all.hidden);
  std::fprintf(stderr, "all %d %.3f %.3f %.3f %.3f | %d %.3f | %.2f\n", all.visible, all.best3 / v,
               all.any3 / v, all.best8 / v, all.any8 / v, all.hidden,
               all.hidden_with_candidates / h, 1e3 * all.seconds / std::max(1, all.images));
  state.counters["best3"] = all.best3 / v;
  state.counters["any3"] = all.any3 / v;
  state.counters["best8"] = all.best8 / v;
  state.counters["any8"] = all.any8 / v;
  state.counters["false"] = all.hidden_with_candidates / h;
  state.counters["ms_per_image"] = 1e3 * all.seconds / std::max(1, all.images);
}
BENCHMARK(BM_DetectDataset)->Iterations(1)->Unit(benchmark::kSecond);

}  // namespace
}  // namespace collinear

BENCHMARK_MAIN();
