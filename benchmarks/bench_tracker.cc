// The real-time tracker's speed on four 1292 x 964 RGB8 cameras (issue 5 section 3): the real
// Tracker (frontend/tracker.h) with real camera stages (frontend/bwb_processor.h), on frame sets of
// the room scene's random walk rendered once at start-up (frontend/renderer.h) and kept in
// memory, so that no image decoding or I/O is timed.
//
//   BM_TrackerTracking          tracking mode: every camera seeded from the truth (the detected
//                               candidate nearest its BWB centre's projection, through the
//                               processor's own Feedback, as the refinement would), then
//                               the tracker runs on its own (LK + NCC verification per camera,
//                               refinement, tip). Seeding from truth keeps the number independent
//                               of detection, which is being rewritten (see benchmarks/README.md).
//   BM_TrackerTrackingWholeFrame the same with CameraFrontendOptions::track_roi = false (grey and
//                               pyramids of the whole frame): the reference for the ROI's gain.
//   BM_TrackerDetection         detection mode every frame set: the stages' feedback is replaced
//                               by "lost", so every camera detects, in the window around the
//                               projection of the tracker's previous fix when it has one.
//   BM_TrackerDetectionFullFrame detection of the whole frame every frame set (no prediction).
//   BM_Tracker{Tracking,Detection}WholeImages the same as BM_TrackerTracking / BM_TrackerDetection
//                               with BwbProcessorOptions::local_research and
//                               CameraFrontendOptions::local_detection off: the re-search and the
//                               detection around a prediction on the whole frame's grey and mask
//                               (the reference for frontend/window_images.h; same results).
//   BM_TrackerTrackingAllAngles BM_TrackerTracking with CameraFrontendOptions::refined_angle_climb
//                               off: a re-found camera's SetRefined verifies every template angle
//                               (the reference for the climb, as main before session 5).
//   BM_TrackerTrackingGeometry  BM_TrackerTracking with the joint tracking stage of
//                               `collinear track --tracker=geometry` (frontend/geometry_stage.h,
//                               its defaults: Ceres window of 5, images of a region around the
//                               target): its solve's projections start the cameras' LK.
//                               Counters geometry_predicted_share (sets whose cameras started
//                               from the joint solve) and geometry_lost (solves that said lost).
//   BM_TrackerTrackingGeometryWholeFrame the same with GeometryStageOptions::roi = false (grey
//                               and pyramids of the whole frames: the stage before session 6).
//   BM_DatasetSourceDecode      reading /work/scratch/room1022 (PNG decoding), for comparison.
//
// The frame sets are replayed forth and back (0..N-1, N-2..1, ...) so that the motion stays
// continuous (reversing at the ends), with the set's time 100 ms per set, always increasing (the
// geometry stage's constant-velocity prior needs a forward clock; the other modes do not use
// it). Counters: frame_sets_per_s; the tracker's own latency (frame set in -> record out)
// median and p99; output_ms, the median time to format the record's CSV and JSON lines; the
// per-stage medians from the tracker's StageTimer (camera stages per camera
// and frame, the rest per frame set); tracking_share (camera frames processed in tracking mode),
// fix_share and rmse_mm against the truth, so that a fast but wrong run shows (rmse_2cycles_mm
// and fixes_2cycles: over the first two periods of the replay only, the same frames whatever
// the rate, for comparing modes); and, over the
// frame sets in which all four cameras were in tracking mode (a camera whose verification fails
// detects in the next set), their share, latency median/p99 and sustained rate. Every stage has
// its median (<stage>_ms) and p99 (<stage>_p99_ms), wall clock, next to the CPU-time ones
// (camera_cpu: a camera worker's thread CPU per frame, tracker_cpu: the tracker thread's per set,
// set_cpu: both together) and camera_wake-up (hand-off to a worker until it starts), so that a
// loaded machine's waits can be told from the work. COLLINEAR_BENCH_TABLE=1 prints the stage
// table (n, median, p99, max) on stderr after each benchmark.
//
//   build/bin/bench_tracker [--benchmark_filter=...]   (run from the source folder, or set
//                                                       COLLINEAR_SOURCE_DIR)
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <iostream>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "benchmarks/bench_config.h"
#include "frontend/bwb_processor.h"
#include "frontend/dataset.h"
#include "frontend/geometry_stage.h"
#include "frontend/rendered_sets.h"
#include "frontend/renderer.h"
#include "frontend/scene.h"
#include "frontend/track_output.h"
#include "frontend/tracker.h"
#include "frontend/trajectory.h"

namespace collinear {
namespace {

constexpr int kFrameSets = 32;  // rendered once; ~480 MB of RGB8

using World = RenderedWalk;

// The start of the longest stretch of the room's random walk (seed 1, as /work/scratch/room1022)
// with the BWB centre visible in every camera, rendered in RGB8 as `collinear render` does.
const World& TheWorld() {
  static const World* world = [] {
    RenderWalkOptions o;
    o.seed = 1;
    o.walk_frames = DefaultTrajectoryFrames(TrajectoryKind::kRandomWalk);
    o.threads = 2;
    o.choose = [](const std::vector<TrajectorySample>& all, const Renderer& renderer, int* first,
                  int* count) {
      const Rig& rig = renderer.rig();
      const int n_cams = static_cast<int>(rig.cameras.size());
      // Visible as the dataset writer decides it (frontend/dataset.cc): the first surface along
      // the ray through the BWB centre's projection is the striped chuck.
      auto all_see = [&](const TrajectorySample& s) {
        const SceneState st = StillSceneState(s);
        for (int k = 0; k < n_cams; ++k) {
          const Camera& cam = rig.cameras[k];
          PixelPoint p;
          if (cam.ProjectToPixel(s.pose.position, &p) != ProjectionStatus::kOk ||
              !cam.InImage(p)) {
            return false;
          }
          const RayHit h = renderer.CastPixel(k, p, st);
          if (!h.hit || h.shape != "bwb") return false;
        }
        return true;
      };
      size_t best = 0, best_len = 0, run = 0;
      for (size_t i = 0; i < all.size(); ++i) {
        run = all_see(all[i]) ? run + 1 : 0;
        if (run > best_len) {
          best_len = run;
          best = i + 1 - run;
        }
      }
      const size_t n = std::min<size_t>(kFrameSets, best_len);
      std::cerr << "bench_tracker: rendering " << n << " frame sets (random walk frames " << best
                << ".." << best + n - 1 << ", the BWB centre visible in all " << n_cams
                << " cameras)\n";
      *first = static_cast<int>(best);
      *count = static_cast<int>(n);
    };
    return new World(RenderWalk(bench::ConfigPath("scenes/room.yaml"), o));
  }();
  return *world;
}

// Forth and back through the sets: 0..N-1, N-2..1, 0..
size_t PingPong(int64_t i, size_t n) {
  if (n < 2) return 0;
  const int64_t period = 2 * static_cast<int64_t>(n) - 2;
  const int64_t j = i % period;
  return static_cast<size_t>(j < static_cast<int64_t>(n) ? j : period - j);
}

BwbProcessorOptions StageOptions(const World& w, bool roi) {
  BwbProcessorOptions p;
  p.frontend.detector.templates = SceneTemplateBankOptions(w.scene, w.rig);
  p.frontend.track_roi = roi;
  return p;
}

// Forwards to a real stage; in detection mode its feedback is always "lost" (and with
// no_prediction the hint is dropped), so that every frame is detected.
class DetectionOnly : public CameraProcessor {
 public:
  DetectionOnly(std::unique_ptr<CameraProcessor> inner, bool no_prediction)
      : inner_(std::move(inner)), no_prediction_(no_prediction) {}
  CameraOutput Process(const Frame& frame, const CameraHint& hint) override {
    return inner_->Process(frame, no_prediction_ ? CameraHint() : hint);
  }
  bool Research(const PixelPoint& predicted, CameraMatch* found) override {
    return inner_->Research(predicted, found);
  }
  void Feedback(const CameraRefinement&) override { inner_->Feedback(CameraRefinement()); }

 private:
  std::unique_ptr<CameraProcessor> inner_;
  bool no_prediction_;
};

enum class Mode {
  kTracking,
  kTrackingWholeFrame,
  kDetection,
  kDetectionFullFrame,
  kTrackingWholeImages,   // kTracking with the re-search and detection on whole-frame images
  kDetectionWholeImages,  // kDetection likewise
  kTrackingAllAngles,     // kTracking with SetRefined verifying every angle (the reference)
  kTrackingGeometry,      // kTracking with the geometry stage (--tracker=geometry)
  kTrackingGeometryWholeFrame,  // ... its images of the whole frames (the reference)
};

void RunTracker(benchmark::State& state, Mode mode) {
  const World& w = TheWorld();
  const int n_cams = static_cast<int>(w.rig.cameras.size());
  const bool geometry =
      mode == Mode::kTrackingGeometry || mode == Mode::kTrackingGeometryWholeFrame;
  const bool tracking = mode == Mode::kTracking || mode == Mode::kTrackingWholeFrame ||
                        mode == Mode::kTrackingWholeImages || mode == Mode::kTrackingAllAngles ||
                        geometry;
  BwbProcessorOptions popt = StageOptions(w, mode != Mode::kTrackingWholeFrame);
  if (mode == Mode::kTrackingWholeImages || mode == Mode::kDetectionWholeImages) {
    // The reference: grey and colour mask of the whole frame for every window-restricted
    // detection (frontend/window_images.h), as before session 3.
    popt.local_research = false;
    popt.frontend.local_detection = false;
  }
  // The reference for CameraFrontendOptions::refined_angle_climb (the re-found cameras'
  // template search in Feedback).
  if (mode == Mode::kTrackingAllAngles) popt.frontend.refined_angle_climb = false;
  const auto detector = std::make_shared<const Detector>(popt.frontend.detector);
  std::vector<std::unique_ptr<CameraProcessor>> stages;
  for (int k = 0; k < n_cams; ++k) {
    std::unique_ptr<CameraProcessor> p = MakeBwbProcessor(w.rig.cameras[k], popt, detector);
    if (tracking) {
      // Seed from truth: the first frame is seen (detection), then the processor is told, as the
      // refinement would, that the target is at the BWB centre's projection.
      const Frame& f0 = w.sets[0].frames[k];
      PixelPoint truth;
      w.rig.cameras[k].ProjectToPixel(w.samples[0].pose.position, &truth);
      CameraHint hint;
      hint.predicted = truth;
      hint.distance_m = (w.samples[0].pose.position - w.rig.cameras[k].center()).norm();
      // The pattern's NCC centre lies a few pixels off the BWB centre's projection (the visible
      // band of an obliquely seen ring is not centred on its axis), so the camera is seeded with
      // the detected candidate nearest the truth (detection in the window around the truth's
      // projection), as the refinement would choose it; the truth itself if none is within 15 px.
      const CameraOutput out = p->Process(f0, hint);
      CameraRefinement seed;
      seed.used = true;
      seed.pixel = truth;
      double best = 15.0;
      for (const CameraMatch& m : out.candidates) {
        const double d = std::hypot(m.pixel.c - truth.c, m.pixel.r - truth.r);
        if (d < best) {
          best = d;
          seed.pixel = m.pixel;
        }
      }
      p->Feedback(seed);
    } else {
      p = std::make_unique<DetectionOnly>(std::move(p), mode == Mode::kDetectionFullFrame);
    }
    stages.push_back(std::move(p));
  }
  TrackerOptions topt;
  topt.tip.bit_length_m = w.scene.drill.bit_length_m;
  topt.camera_timeout_ms = 0.0;  // in-memory frames: wait for every camera, as for a dataset
  // As `collinear track` sets them from its flag defaults (apps/track_main.cc).
  topt.refinement.max_sigma0_px = 5.0;
  topt.refinement.good_score = 0.6;
  topt.refinement.min_research_score = std::min(topt.refinement.min_research_score, 0.6);
  std::shared_ptr<MotionStage> motion;
  if (geometry) {
    GeometryStageOptions g;  // `collinear track --tracker=geometry`'s defaults
    g.roi = mode == Mode::kTrackingGeometry;
    // The benchmark's argument, when given: the window solve's iterations per level.
    if (state.range(0) > 0) g.max_iterations = static_cast<int>(state.range(0));
    g.key_frame = state.range(1) != 0;
    motion = MakeGeometryStage(w.rig, g);
    topt.motion_stage = motion;
  }
  Tracker tracker(w.rig, std::move(stages), topt);

  int64_t i = tracking ? 1 : 0;  // tracking: frame 0 seeded the cameras
  // The first two periods of the replay (forth and back twice): the same frames in every mode,
  // whatever the rate, for comparing the modes' accuracy (rmse_2cycles_mm).
  const int64_t period = 2 * static_cast<int64_t>(w.sets.size()) - 2;
  int64_t fixes_2cycles = 0;
  double sum_err2_2cycles = 0.0;
  int64_t sets = 0, camera_frames = 0, tracking_frames = 0, fixes = 0;
  double sum_err2 = 0.0;
  std::vector<double> latency, all_tracking_latency, output_ms;
  // COLLINEAR_BENCH_VERBOSE=1: one line per frame set on stderr (modes, scores, errors).
  const bool verbose = std::getenv("COLLINEAR_BENCH_VERBOSE") != nullptr;
  // ... and with it the set's latency and each tracker stage's time in that set (the sum of the
  // samples the set added, ms; camera stages summed over the cameras), for the long sets' profile.
  std::map<std::string, size_t> seen;
  FrameSet set;
  for (auto _ : state) {
    const size_t j = PingPong(i++, w.sets.size());
    set = w.sets[j];  // shares the pixels
    set.index = sets;
    set.t_ns = w.sets[0].t_ns + sets * 100000000LL;
    const TrackRecord r = tracker.Process(set);
    latency.push_back(r.latency_ms);
    // The output stage: the record's CSV line and JSON line as `collinear track` streams them
    // (formatting only; the write itself is the file system's).
    const auto t_out = std::chrono::steady_clock::now();
    const std::string csv = TrackCsvLine(r), json = TrackJsonLine(r);
    benchmark::DoNotOptimize(csv.data());
    benchmark::DoNotOptimize(json.data());
    output_ms.push_back(
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t_out).count());
    if (verbose) {
      std::fprintf(stderr, "set %ld (frame %zu): fix %d err %.1f mm sigma0 %.2f |", (long)sets, j,
                   r.has_fix, 1e3 * (r.xyz - w.samples[j].pose.position).norm(), r.sigma0_px);
      for (int k = 0; k < n_cams; ++k) {
        const CameraTrackState& c = r.cameras[k];
        PixelPoint t;
        w.rig.cameras[k].ProjectToPixel(w.samples[j].pose.position, &t);
        std::fprintf(stderr, " %s %s %.2f d=(%.1f,%.1f) %s%s |", c.camera.c_str(), c.mode.c_str(),
                     c.score, c.c ? *c.c - t.c : 0.0, c.r ? *c.r - t.r : 0.0,
                     c.match_class.c_str(), c.used ? "" : " unused");
      }
      std::fprintf(stderr, " latency %.2f ms:", r.latency_ms);
      for (const auto& [stage, v] : tracker.timer().samples()) {
        double sum = 0.0;
        for (size_t q = seen[stage]; q < v.size(); ++q) sum += v[q];
        if (v.size() > seen[stage]) std::fprintf(stderr, " %s=%.2f", stage.c_str(), sum);
        seen[stage] = v.size();
      }
      std::fprintf(stderr, "\n");
    }
    ++sets;
    bool all_tracking = true;
    for (const CameraTrackState& c : r.cameras) {
      ++camera_frames;
      tracking_frames += c.mode == "tracking";
      all_tracking = all_tracking && c.mode == "tracking";
    }
    if (all_tracking) all_tracking_latency.push_back(r.latency_ms);
    if (r.has_fix) {
      ++fixes;
      sum_err2 += (r.xyz - w.samples[j].pose.position).squaredNorm();
      if (sets < 2 * period) {
        ++fixes_2cycles;
        sum_err2_2cycles += (r.xyz - w.samples[j].pose.position).squaredNorm();
      }
    }
  }
  state.SetItemsProcessed(sets);
  state.counters["frame_sets_per_s"] =
      benchmark::Counter(static_cast<double>(sets), benchmark::Counter::kIsRate);
  auto pct = [](std::vector<double> v, double p) {
    std::sort(v.begin(), v.end());
    return v.empty() ? 0.0 : v[std::min(v.size() - 1, static_cast<size_t>(p / 100.0 * v.size()))];
  };
  state.counters["output_ms"] = pct(output_ms, 50);
  state.counters["latency_median_ms"] = pct(latency, 50);
  state.counters["latency_p99_ms"] = pct(latency, 99);
  // The frame sets in which every camera was in tracking mode: their share, latency, and the rate
  // Process() sustains on them (it is synchronous: sets / sum of their latencies).
  double sum_ms = 0.0;
  for (double ms : all_tracking_latency) sum_ms += ms;
  state.counters["all_tracking_share"] =
      sets > 0 ? static_cast<double>(all_tracking_latency.size()) / sets : 0.0;
  state.counters["all_tracking_latency_median_ms"] = pct(all_tracking_latency, 50);
  state.counters["all_tracking_latency_p99_ms"] = pct(all_tracking_latency, 99);
  state.counters["all_tracking_sets_per_s"] =
      sum_ms > 0.0 ? 1e3 * all_tracking_latency.size() / sum_ms : 0.0;
  state.counters["tracking_share"] =
      camera_frames > 0 ? static_cast<double>(tracking_frames) / camera_frames : 0.0;
  state.counters["fix_share"] = sets > 0 ? static_cast<double>(fixes) / sets : 0.0;
  state.counters["rmse_mm"] = fixes > 0 ? 1e3 * std::sqrt(sum_err2 / fixes) : 0.0;
  state.counters["rmse_2cycles_mm"] =
      fixes_2cycles > 0 ? 1e3 * std::sqrt(sum_err2_2cycles / fixes_2cycles) : 0.0;
  state.counters["fixes_2cycles"] = static_cast<double>(fixes_2cycles);
  if (motion) {
    state.counters["geometry_predicted_share"] =
        sets > 0 ? static_cast<double>(motion->predicted()) / sets : 0.0;
    state.counters["geometry_lost"] = motion->lost();
  }
  // Per stage: median and p99, wall clock; "camera cpu", "tracker cpu" and "set cpu" are the
  // threads' CPU time (clock_gettime(CLOCK_THREAD_CPUTIME_ID)), "camera wake-up" the hand-off
  // to a camera's worker: on a shared machine a wall-clock p99 far above its CPU-time p99 is
  // load (waiting for a core), not cost.
  for (const auto& [stage, v] : tracker.timer().samples()) {
    std::string name = stage;
    std::replace(name.begin(), name.end(), ' ', '_');
    state.counters[name + "_ms"] = tracker.timer().Percentile(stage, 50);
    state.counters[name + "_p99_ms"] = tracker.timer().Percentile(stage, 99);
  }
  if (std::getenv("COLLINEAR_BENCH_TABLE") != nullptr) {
    static const char* const kModes[] = {"tracking",           "tracking whole frame",
                                         "detection",          "detection full frame",
                                         "tracking whole images", "detection whole images",
                                         "tracking all angles", "tracking geometry",
                                         "tracking geometry whole frame"};
    std::fprintf(stderr, "%s mode (%ld sets):\n%s", kModes[static_cast<int>(mode)], (long)sets,
                 tracker.timer().Table().c_str());
  }
}

void BM_TrackerTracking(benchmark::State& state) { RunTracker(state, Mode::kTracking); }
void BM_TrackerTrackingWholeFrame(benchmark::State& state) {
  RunTracker(state, Mode::kTrackingWholeFrame);
}
void BM_TrackerDetection(benchmark::State& state) { RunTracker(state, Mode::kDetection); }
void BM_TrackerTrackingWholeImages(benchmark::State& state) {
  RunTracker(state, Mode::kTrackingWholeImages);
}
void BM_TrackerDetectionWholeImages(benchmark::State& state) {
  RunTracker(state, Mode::kDetectionWholeImages);
}
void BM_TrackerTrackingAllAngles(benchmark::State& state) {
  RunTracker(state, Mode::kTrackingAllAngles);
}
void BM_TrackerTrackingGeometry(benchmark::State& state) {
  RunTracker(state, Mode::kTrackingGeometry);
}
void BM_TrackerTrackingGeometryWholeFrame(benchmark::State& state) {
  RunTracker(state, Mode::kTrackingGeometryWholeFrame);
}
void BM_TrackerDetectionFullFrame(benchmark::State& state) {
  RunTracker(state, Mode::kDetectionFullFrame);
}
// The recorded dataset source's own cost (PNG decoding of four 1292 x 964 frames per set), which
// `collinear track --source=dataset:` pays besides the tracker: COLLINEAR_ROOM_DATASET or
// /work/scratch/room1022 (skipped when absent).
void BM_DatasetSourceDecode(benchmark::State& state) {
  const char* env = std::getenv("COLLINEAR_ROOM_DATASET");
  const std::string dir = env ? env : "/work/scratch/room1022";
  if (!std::filesystem::exists(dir + "/dataset.yaml")) {
    state.SkipWithError(("no dataset at " + dir).c_str());
    return;
  }
  RecordedDatasetSource::Options o;
  o.loop = true;
  RecordedDatasetSource source(dir, o);
  FrameSet set;
  for (auto _ : state) {
    if (!source.Next(&set)) state.SkipWithError("dataset ended");
    benchmark::DoNotOptimize(set.frames.front().image.data);
  }
  state.counters["frame_sets_per_s"] =
      benchmark::Counter(static_cast<double>(state.iterations()), benchmark::Counter::kIsRate);
}
BENCHMARK(BM_DatasetSourceDecode)->Unit(benchmark::kMillisecond)->MinTime(3.0)->UseRealTime();

BENCHMARK(BM_TrackerTracking)->Unit(benchmark::kMillisecond)->MinTime(3.0)->UseRealTime();
BENCHMARK(BM_TrackerTrackingWholeFrame)->Unit(benchmark::kMillisecond)->MinTime(3.0)->UseRealTime();
BENCHMARK(BM_TrackerDetection)->Unit(benchmark::kMillisecond)->MinTime(3.0)->UseRealTime();
BENCHMARK(BM_TrackerDetectionFullFrame)->Unit(benchmark::kMillisecond)->MinTime(3.0)->UseRealTime();
BENCHMARK(BM_TrackerTrackingWholeImages)->Unit(benchmark::kMillisecond)->MinTime(3.0)->UseRealTime();
BENCHMARK(BM_TrackerTrackingAllAngles)->Unit(benchmark::kMillisecond)->MinTime(3.0)->UseRealTime();
BENCHMARK(BM_TrackerDetectionWholeImages)->Unit(benchmark::kMillisecond)->MinTime(3.0)->UseRealTime();
// Arguments: the window solve's iterations per level (GeometryStageOptions::max_iterations; 10
// is the default, 3 a cheaper prediction that the cameras' LK then refines) and key_frame (0,
// the stage's default: consecutive pairs only; 1: residuals against a key frame too, about
// twice the residuals).
// A fixed 250 frame sets (about four periods of the replay), so that rmse_2cycles_mm always
// covers the same frames as BM_TrackerTracking's at any rate.
BENCHMARK(BM_TrackerTrackingGeometry)
    ->Args({10, 0})
    ->Args({10, 1})
    ->Args({3, 0})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(250)
    ->UseRealTime();
BENCHMARK(BM_TrackerTrackingGeometryWholeFrame)
    ->Args({10, 0})
    ->Unit(benchmark::kMillisecond)
    ->Iterations(250)
    ->UseRealTime();

}  // namespace
}  // namespace collinear

BENCHMARK_MAIN();
