// collinear track: the real-time multi-camera tracker (issue 5) on a live GigE rig, a virtual
// GigE rig served in-process from a dataset, or a recorded dataset.
#include <gflags/gflags.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>

#include <yaml-cpp/yaml.h>

#include "apps/common_flags.h"
#include "apps/mains.h"
#include "estimation/atomic_file.h"
#include "estimation/errors.h"
#include "estimation/rig_io.h"
#include "estimation/track_smoother.h"
#include "frontend/bwb_processor.h"
#include "frontend/camera_health.h"
#include "frontend/dataset.h"
#include "frontend/geometry_stage.h"
#include "frontend/gige_source.h"
#include "frontend/mosaic.h"
#include "frontend/track_output.h"
#include "frontend/track_report.h"
#include "frontend/tracker.h"
#include "frontend/virtual_rig.h"

DEFINE_string(source, "",
              "gige:ADDR,ADDR,... (live cameras by address), virtual:DATASET (serve the dataset "
              "as GigE cameras on loopback in-process, then track them live), or dataset:DIR");
DEFINE_string(truth, "", "dataset folder or truth.csv to report accuracy against");
DEFINE_string(display, "none", "window, video:FILE, png:DIR or none");
DEFINE_bool(json, false, "JSON lines per frame set on stdout");
DEFINE_string(udp, "", "also send JSON lines to this host:port (e.g. 127.0.0.1:5005)");
DEFINE_string(tracker, "lk",
              "tracking stage: lk (per-camera Lucas-Kanade then intersection) or geometry "
              "(one joint 3D solve from all cameras' images, frontend/geometry_stage.h)");
DEFINE_string(geometry_solver, "ceres", "--tracker=geometry: solver of the joint solve, ceres or less");
DEFINE_int32(geometry_window, 5, "--tracker=geometry: frames in the sliding window (2..)");
DEFINE_double(bwb_stripe_mm, 20.0, "width of each BWB stripe, mm (from the dataset when given)");
DEFINE_double(bwb_radius_mm, 25.0, "radius of the striped chuck, mm (from the dataset)");
DEFINE_double(bit_length_m, 0.30, "BWB centre to bit tip, m (from the dataset when given)");
DEFINE_double(camera_timeout_ms, -1.0,
              "a camera result later than this is missing, ms (0: wait for every camera; "
              "default: 200 for live sources, 0 for a recorded dataset)");
DEFINE_double(max_sigma0_px, 5.0, "refinement threshold on sqrt(reference variance), px");
DEFINE_double(good_score, 0.6, "NCC at or above this is a good matching score (refinement)");
// 0.45 px: the rms per coordinate of NCC matches about the BWB model's prediction on the rendered
// room sequence (0.17 px along the axis, 0.63 px across it; estimation/bwb_model.h).
DEFINE_double(match_sigma_px, 0.45, "a priori sigma of a measured BWB centre, px");
DEFINE_bool(bwb_model, true,
            "intersect the BWB centre with the chuck model (matches are images of C + k r n_i, "
            "estimation/bwb_model.h); false: the plain intersection of the template centres");
DEFINE_bool(drill_model, true,
            "measure the drill's silhouettes and stripe edges in every camera around a fix and "
            "adjust the BWB centre, axis and tip from them (estimation/drill_adjustment.h); "
            "false: the BWB-model / intersection fix");
DEFINE_double(bwb_k, collinear::BwbModelOptions().k,
              "BWB model: offset of the matched centre towards the camera, in chuck radii");
// A live-rate measure: offline (dataset:) there is no rate to keep, and on room1022 the budget
// moved the track onto a 35 mm template fix in one frame (benchmarks/README.md, Session 7: rate7).
DEFINE_int32(failing_detection_every, -1,
             "a camera left out of the fix while two or more others make it detects only in "
             "every N-th frame set (re-searched around the fix in every set); 1: every set; "
             "-1: TrackerOptions' default (4) for gige/virtual sources, 1 for dataset:");
DEFINE_int32(failing_research_every, -1,
             "... and is re-searched and drill-measured only in every N-th frame set (the sets "
             "it detects in when N equals --failing_detection_every); 1: every set; -1: 4 for "
             "gige/virtual sources, 1 for dataset:");
DEFINE_int32(failing_after_sets, collinear::TrackerOptions().failing_after_sets,
             "... once it was left out of that many consecutive fixes");
DEFINE_double(track_fps, 0.0,
              "frame-set rate for gige/virtual sources, Hz (0: the dataset's rate, or 10)");
DEFINE_string(first_address, "127.0.0.10", "virtual: loopback address of the first camera");
DEFINE_int32(source_queue_sets, -1,
             "gige/virtual: frame sets captured ahead of the tracker, absorbing its transient "
             "stalls (0: none, a set the tracker is late for is dropped; -1: half a second of "
             "sets at the set rate, at least 5)");
// Off by default: on the loaded 2-core machine the trigger (the source's capture thread, four
// workers and four GVCP round trips) often took longer than the lead, and a trigger that misses
// the check waits a whole period (transfer median 27 ms against 13 ms unlocked at 30 Hz, load 9),
// for 0.06 cores saved (benchmarks/README.md, Session 6: rate6).
DEFINE_bool(trigger_lock, false,
            "virtual: the virtual cameras look for a trigger once per frame set and the source "
            "triggers each set trigger_lead_ms before that look (false: they look at 100 Hz, "
            "each look ~0.5 ms of spinning, and a frame leaves up to 10 ms after its trigger)");
// The source's threads only: the virtual rig's camera threads (Aravis' fake cameras) spin in
// poll(0) for the last millisecond before each trigger check, and at SCHED_FIFO that spinning
// took the tracker's cores (demo 110 Hz: 140 sets "busy with an earlier frame set", 0.44 cores
// left to the process at load 13; benchmarks/README.md, Session 8: zc8).
DEFINE_int32(realtime_priority, 0,
             "gige/virtual: SCHED_FIFO priority (1-99) of the GigE source's pacing, trigger and "
             "stream threads (0: normal priority; needs root or CAP_SYS_NICE, else a warning "
             "and normal priority)");
DEFINE_double(trigger_lead_ms, 6.0,
              "virtual with --trigger_lock: trigger this long before the cameras' check, ms "
              "(at most 0.4 of a period)");
DEFINE_string(smoother, "none",
              "none, or window: the 3D track re-estimated over the last --window frame sets "
              "with a constant-velocity prior (CSV/JSON carry it, the report compares it)");
DEFINE_double(smoother_accel_sigma, 2.0,
              "smoother: sigma of the target's acceleration per axis, m/s^2");
// --window is DEFINEd by lk_main.cc (Lucas-Kanade window side, default 21); for track it is the
// smoother's window in frame sets, 5 when not given.
DECLARE_int32(window);
DEFINE_double(max_camera_skew_ms, -1.0,
              "leave out a frame whose camera timestamp is this far from the set's median, ms "
              "(0: no check; default: half a frame period for virtual and dataset sources, whose "
              "clocks are synchronized, off for gige)");
// virtual: faults injected into the served cameras (the flags of `collinear virtual-rig`).
DECLARE_double(lost_packet_ratio);
DECLARE_string(stall);
DECLARE_string(lag);

namespace collinear {
namespace apps {
namespace {

// SIGINT/SIGTERM: the first stops the run after the frame set in progress (the output stays
// complete up to it, the report is printed, exit status 0); a second one kills the process.
std::atomic<bool> g_stop{false};
std::atomic<int> g_signal{0};
static_assert(std::atomic<bool>::is_always_lock_free, "the signal handler needs a lock-free flag");
void OnSignal(int sig) {
  if (g_stop.exchange(true)) {
    std::signal(sig, SIG_DFL);
    std::raise(sig);
    return;
  }
  g_signal = sig;
}

// Every image must have the size of its rig camera (a rig for another camera or resolution).
void CheckFrameSizes(const Rig& rig, const FrameSet& set, const std::string& rig_path) {
  for (size_t k = 0; k < set.frames.size() && k < rig.cameras.size(); ++k) {
    const Frame& f = set.frames[k];
    const ImageSize& want = rig.cameras[k].image_size();
    if (f.status != FrameStatus::kOk || f.image.empty() || want.cols <= 0) continue;
    if (f.image.cols != want.cols || f.image.rows != want.rows) {
      throw InputError(rig_path, 0, "cameras[" + std::to_string(k) + "].image_size",
                       "rig camera '" + rig.cameras[k].name() + "' is " +
                           std::to_string(want.cols) + "x" + std::to_string(want.rows) +
                           " pixels but the source's images are " + std::to_string(f.image.cols) +
                           "x" + std::to_string(f.image.rows));
    }
  }
}

struct Target {
  double stripe_mm, radius_mm, bit_length_m;
};

// The dataset's target geometry, when the folder has a dataset.yaml.
Target TargetFromDataset(const std::string& dir) {
  Target t{FLAGS_bwb_stripe_mm, FLAGS_bwb_radius_mm, FLAGS_bit_length_m};
  const std::string path = dir + "/dataset.yaml";
  if (!std::filesystem::exists(path)) return t;
  try {
    const YAML::Node y = YAML::LoadFile(path);
    if (y["stripe_width_m"]) t.stripe_mm = 1e3 * y["stripe_width_m"].as<double>();
    if (y["bwb_radius_m"]) t.radius_mm = 1e3 * y["bwb_radius_m"].as<double>();
    if (y["bit_length_m"]) t.bit_length_m = y["bit_length_m"].as<double>();
  } catch (const YAML::Exception& e) {
    throw InputError(path, e.mark.line + 1, "", "malformed dataset.yaml: " + e.msg);
  }
  return t;
}

std::vector<std::string> SplitComma(const std::string& s) {
  std::vector<std::string> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) {
    if (!item.empty()) out.push_back(item);
  }
  return out;
}

// The rig must match the source camera for camera: same names, same order.
void CheckRigMatchesSource(const Rig& rig, const std::vector<std::string>& names,
                           const std::string& rig_path) {
  if (names.size() != rig.cameras.size()) {
    throw InputError(rig_path, 0, "cameras",
                     "the rig has " + std::to_string(rig.cameras.size()) +
                         " cameras but the source has " + std::to_string(names.size()));
  }
  for (size_t k = 0; k < names.size(); ++k) {
    if (rig.cameras[k].name() != names[k]) {
      throw InputError(rig_path, 0, "cameras[" + std::to_string(k) + "].name",
                       "rig camera '" + rig.cameras[k].name() + "' but the source's camera " +
                           std::to_string(k) + " is '" + names[k] + "'");
    }
  }
}

// --source_queue_sets, with -1 = half a second of sets (at least 5). A whole-frame detection
// stretch (a camera that lost the drill, tens of ms per set) slows the tracker for a second or
// so; a queue as long in time at every rate, as 5 sets were at 10 Hz, absorbs it instead of
// dropping sets (benchmarks/README.md, Session 6: rate6).
int QueueSets(double fps) {
  if (FLAGS_source_queue_sets >= 0) return FLAGS_source_queue_sets;
  return std::max(5, static_cast<int>(std::ceil(0.5 * fps)));
}

int64_t SteadyNowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}
int64_t RealNowNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::system_clock::now().time_since_epoch())
      .count();
}

}  // namespace

int TrackMain() {
  // Before the sources start their threads, so that a signal during start-up also stops cleanly.
  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
  const std::string source = RequiredFlag("source", FLAGS_source);
  if (FLAGS_tracker != "lk" && FLAGS_tracker != "geometry") {
    throw InputError("", 0, "tracker", "unknown tracker '" + FLAGS_tracker + "' (lk, geometry)");
  }
  if (FLAGS_frames < 0) throw InputError("", 0, "frames", "--frames must be >= 0");
  // The smoother's flags before any source is opened.
  std::optional<TrackSmootherOptions> smoother_options;
  if (SmootherKindFromName(FLAGS_smoother) == SmootherKind::kWindow) {
    TrackSmootherOptions sopt;
    sopt.window = gflags::GetCommandLineFlagInfoOrDie("window").is_default ? 5 : FLAGS_window;
    sopt.accel_sigma_mps2 = FLAGS_smoother_accel_sigma;
    std::string smoother_error;
    if (!sopt.Check(&smoother_error)) {
      const bool window = smoother_error.rfind("window", 0) == 0;
      throw InputError("", 0, window ? "--window" : "--smoother_accel_sigma",
                       smoother_error + " (got " +
                           (window ? std::to_string(sopt.window)
                                   : std::to_string(sopt.accel_sigma_mps2)) +
                           ")");
    }
    smoother_options = sopt;
  }
  std::unique_ptr<FrameSource> frames;
  std::unique_ptr<VirtualRig> virtual_rig;
  GigeFrameSource* gige = nullptr;
  std::string dataset_dir;
  Rig rig;
  std::string rig_path = FLAGS_rig;
  double fps = FLAGS_track_fps;
  auto open_gige = [&](const std::vector<std::string>& addresses,
                       const std::vector<std::string>& names, bool loopback) {
    GigeSourceOptions g;
    // On loopback a whole frame arrives within milliseconds: give up on one with lost packets
    // (the virtual rig cannot resend) well before the set's deadline.
    if (loopback) g.frame_retention_ms = 60;
    g.cameras = addresses;
    g.names = names;
    g.fps = fps > 0 ? fps : 10.0;
    g.frame_timeout_ms = FLAGS_camera_timeout_ms > 0 ? static_cast<int>(FLAGS_camera_timeout_ms * 2.5)
                                                     : 500;
    g.max_sets = FLAGS_frames;
    g.queue_sets = QueueSets(g.fps);
    g.realtime_priority = FLAGS_realtime_priority;
    if (loopback && FLAGS_trigger_lock) {
      // The virtual rig's cameras check for a trigger at g.fps on the wall-clock grid
      // (VirtualRigOptions::trigger_poll_hz): the schedule is phase-locked to it.
      g.trigger_grid_hz = g.fps;
      g.trigger_grid_lead_ms = std::min(FLAGS_trigger_lead_ms, 0.4e3 / g.fps);
    }
    auto s = std::make_unique<GigeFrameSource>(g);
    gige = s.get();
    frames = std::move(s);
  };
  if (source.rfind("dataset:", 0) == 0) {
    dataset_dir = source.substr(8);
    auto d = std::make_unique<RecordedDatasetSource>(dataset_dir);
    // Every frame file before the first frame set, so that a hole fails the run up front
    // rather than after part of the output.
    const int64_t rows = FLAGS_frames > 0 ? std::min<int64_t>(FLAGS_frames, d->num_frames())
                                          : d->num_frames();
    for (int64_t i = 0; i < rows; ++i) {
      for (int k = 0; k < static_cast<int>(d->rig().cameras.size()); ++k) {
        const std::string path = d->FramePath(k, i);
        std::error_code ec;
        if (!std::filesystem::is_regular_file(path, ec)) {
          throw InputError(path, 0, "", "missing frame file (camera " +
                                            d->rig().cameras[k].name() + ", row " +
                                            std::to_string(i + 1) + " of frames.csv)");
        }
      }
    }
    if (rig_path.empty()) {
      rig = d->rig();
      rig_path = dataset_dir + "/rig.yaml";
    }
    frames = std::move(d);
  } else if (source.rfind("virtual:", 0) == 0) {
    dataset_dir = source.substr(8);
    VirtualRigOptions v;
    v.dataset_dir = dataset_dir;
    RecordedDatasetSource probe(dataset_dir);
    if (fps <= 0) fps = probe.frame_rate_hz() > 0 ? probe.frame_rate_hz() : 10.0;
    v.fps = fps;
    v.first_address = FLAGS_first_address;
    v.pixel_format = probe.format() == PixelFormat::kMono8 ? PixelFormat::kMono8
                                                           : PixelFormat::kBayerRg8;
    // Large GVSP packets: the fake cameras cannot resend lost ones (virtual_rig.h).
    v.packet_size_bytes = 65000;
    v.lost_packet_ratio = FLAGS_lost_packet_ratio;
    // One trigger check per set, the source's schedule locked to it (--trigger_lock): a check
    // costs a fake camera ~1 ms of spinning (virtual_rig.h), 100 per second unlocked.
    if (FLAGS_trigger_lock) v.trigger_poll_hz = fps;
    for (const std::string& s : SplitComma(FLAGS_stall)) v.stalls.push_back(ParseStallFault(s));
    for (const std::string& s : SplitComma(FLAGS_lag)) v.lags.push_back(ParseLagFault(s));
    virtual_rig = std::make_unique<VirtualRig>(v);
    virtual_rig->Start();
    if (rig_path.empty()) {
      rig = probe.rig();
      rig_path = dataset_dir + "/rig.yaml";
    }
    open_gige(virtual_rig->Addresses(), virtual_rig->CameraNames(), /*loopback=*/true);
  } else if (source.rfind("gige:", 0) == 0) {
    const std::vector<std::string> addresses = SplitComma(source.substr(5));
    if (addresses.empty()) throw InputError("", 0, "source", "gige: needs addresses");
    if (FLAGS_rig.empty()) throw InputError("", 0, "rig", "--rig is required for gige sources");
    open_gige(addresses, {}, /*loopback=*/false);
  } else {
    throw InputError("", 0, "source",
                     "expected gige:ADDR,..., virtual:DATASET or dataset:DIR, got '" + source + "'");
  }
  if (!FLAGS_rig.empty()) rig = ReadRigFile(FLAGS_rig, {true, true}).rig;
  CheckRigMatchesSource(rig, frames->CameraNames(), rig_path);

  const Target target = TargetFromDataset(dataset_dir.empty() ? "." : dataset_dir);
  BwbProcessorOptions popt;
  TemplateBankOptions& bank = popt.frontend.detector.templates;
  bank.bwb.stripe_width_mm = target.stripe_mm;
  bank.bwb.chuck_radius_mm = target.radius_mm;
  bank.focal_length_mm = rig.cameras.front().iop().f();
  bank.pixel_size_mm = rig.cameras.front().pixel_size_mm();
  popt.sigma_px = FLAGS_match_sigma_px;
  popt.drill.stripe_width_m = target.stripe_mm * 1e-3;
  popt.drill.bwb_radius_m = target.radius_mm * 1e-3;
  popt.drill.bit_length_m = target.bit_length_m;
  std::string error;
  if (!popt.Check(&error)) throw InputError("", 0, "tracker", error);
  const auto detector = std::make_shared<const Detector>(popt.frontend.detector);
  std::vector<std::unique_ptr<CameraProcessor>> stages;
  for (const Camera& cam : rig.cameras) stages.push_back(MakeBwbProcessor(cam, popt, detector));
  TrackerOptions topt;
  topt.tip.bit_length_m = target.bit_length_m;
  topt.bwb_model = FLAGS_bwb_model;
  topt.bwb.radius_m = target.radius_mm * 1e-3;
  topt.bwb.k = FLAGS_bwb_k;
  topt.drill_model = FLAGS_drill_model;
  topt.failing_detection_every = FLAGS_failing_detection_every >= 0 ? FLAGS_failing_detection_every
                                 : source.rfind("dataset:", 0) == 0
                                     ? 1
                                     : TrackerOptions().failing_detection_every;
  topt.failing_research_every = FLAGS_failing_research_every >= 0 ? FLAGS_failing_research_every
                                : source.rfind("dataset:", 0) == 0                  ? 1
                                                                                    : 4;
  topt.failing_after_sets = FLAGS_failing_after_sets;
  topt.drill.geometry.radius_m = popt.drill.bwb_radius_m;
  topt.drill.geometry.stripe_width_m = popt.drill.stripe_width_m;
  topt.drill.geometry.bit_length_m = popt.drill.bit_length_m;
  topt.camera_timeout_ms = FLAGS_camera_timeout_ms >= 0.0 ? FLAGS_camera_timeout_ms
                          : source.rfind("dataset:", 0) == 0 ? 0.0
                                                             : 200.0;
  topt.max_camera_skew_ms = FLAGS_max_camera_skew_ms >= 0.0 ? FLAGS_max_camera_skew_ms
                           : source.rfind("gige:", 0) == 0 ? 0.0
                                                           : 500.0 / (fps > 0 ? fps : 10.0);
  topt.refinement.max_sigma0_px = FLAGS_max_sigma0_px;
  topt.refinement.good_score = FLAGS_good_score;
  topt.refinement.min_research_score = std::min(topt.refinement.min_research_score, FLAGS_good_score);
  if (FLAGS_tracker == "geometry") {
    GeometryStageOptions g;
    g.window = FLAGS_geometry_window;
    g.solver = FLAGS_geometry_solver;
    topt.motion_stage = MakeGeometryStage(rig, g);
  }
  // The refinement's sigma0 test is in pixels with unit weights (refinement.h); the matches
  // carry their a priori sigma for the covariance.
  Tracker tracker(rig, std::move(stages), topt);

  std::map<int64_t, TruthRecord> truth;
  bool has_truth = false;
  if (!FLAGS_truth.empty()) {
    const std::string path = std::filesystem::is_directory(FLAGS_truth)
                                 ? FLAGS_truth + "/truth.csv"
                                 : FLAGS_truth;
    truth = ReadTruth(path);
    has_truth = true;
  }
  std::unique_ptr<TrackSmoother> smoother;
  if (smoother_options) smoother = std::make_unique<TrackSmoother>(rig, *smoother_options);
  TrackWriter::Options wopt;
  wopt.smoother_columns = smoother != nullptr;
  wopt.csv_path = FLAGS_output;
  wopt.json_stdout = FLAGS_json;
  wopt.udp_destination = FLAGS_udp;
  TrackWriter writer(wopt);
  MosaicSink mosaic(FLAGS_display, fps > 0 ? fps : 10.0);

  std::vector<TrackRecord> records;
  // A live set's wait between its last frame's arrival and the tracker taking it (the source's
  // queue of sets), and its transfer (trigger -> last frame in), ms: the end-to-end latency's
  // parts besides the tracker's own.
  std::vector<double> queue_wait_ms, transfer_ms;
  const auto start = std::chrono::steady_clock::now();
  FrameSet set;
  int64_t n = 0;
  while (!g_stop && (FLAGS_frames == 0 || n < FLAGS_frames) && frames->Next(&set)) {
    CheckFrameSizes(rig, set, rig_path);
    const int64_t taken_steady_ns = SteadyNowNs();
    TrackRecord rec = tracker.Process(set);
    // The dataset frame shown, so that truth can be matched: a recorded dataset's frames carry
    // its frame index; the virtual rig's carry the scene time (virtual_rig.h), here the median
    // over the cameras that delivered (a lagging camera's is older).
    const std::optional<int64_t> median_t_ns = MedianFrameTimeNs(set);
    if (virtual_rig && median_t_ns) {
      rec.frame = virtual_rig->SceneFrame(virtual_rig->SceneIndexAtTime(*median_t_ns));
    } else if (gige == nullptr && !set.frames.empty() && set.frames.front().frame_id >= 0) {
      rec.frame = set.frames.front().frame_id;
    }
    if (smoother) {
      // The refinement's observations re-estimated with the last frames'; a source whose clock
      // does not advance starts the smoother again.
      std::vector<SmootherObservation> obs;
      for (const UsedObservation& u : rec.observations) {
        SmootherObservation o;
        o.camera = u.camera;
        o.pixel = {u.c, u.r};
        o.sigma_px = u.sigma_px;
        obs.push_back(o);
      }
      if (!records.empty() && rec.t_ns <= records.back().t_ns) smoother->Reset();
      const SmootherEstimate est = smoother->AddFrame(rec.t_ns, obs);
      rec.smoother_on = true;
      rec.has_smoothed = est.has_estimate;
      rec.smoothed_xyz = est.xyz;
      rec.smoothed_covariance = est.covariance;
      rec.smoother_ms = est.solve_ms;
    }
    if (gige != nullptr) {
      // FrameSet::t_ns of a GigE set is the host (system clock) time of its trigger.
      rec.e2e_latency_ms = (RealNowNs() - set.t_ns) * 1e-6;
      int64_t last_in_ns = 0;
      for (const Frame& f : set.frames) last_in_ns = std::max(last_in_ns, f.received_t_ns);
      if (last_in_ns > 0) {
        queue_wait_ms.push_back((taken_steady_ns - last_in_ns) * 1e-6);
        // Both clocks advance together: the trigger's steady time is the taking time less its age.
        transfer_ms.push_back(((RealNowNs() - set.t_ns) - (SteadyNowNs() - last_in_ns)) * 1e-6);
      }
    }
    writer.Write(rec);
    mosaic.Show(set, rec);
    records.push_back(std::move(rec));
    ++n;
    if (!FLAGS_quiet && !FLAGS_json && n % 50 == 0) {
      int fixes = 0;
      for (const TrackRecord& r : records) fixes += r.has_fix;
      std::cerr << "track: " << n << " frame sets, " << fixes << " fixes\r" << std::flush;
    }
  }
  if (gige != nullptr) gige->RequestStop();
  writer.Close();
  const double wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::ostringstream report;
  report << "collinear track: " << source << "\n";
  if (g_signal != 0) {
    report << "stopped by " << (g_signal == SIGINT ? "SIGINT" : "SIGTERM") << " after "
           << records.size() << " frame sets (the output is complete up to the last)\n";
  }
  report << FormatTrackReport(records, has_truth ? &truth : nullptr, tracker.timer(), wall_s)
         << FormatCameraHealth(SummarizeCameraHealth(records));
  if (topt.motion_stage) {
    const MotionStage& m = *topt.motion_stage;
    report << "geometry stage: asked in " << m.attempted() << " frame sets, started the cameras in "
           << m.predicted() << ", said lost in " << m.lost() << "\n";
  }
  if (gige != nullptr) {
    // Issue 5 "zero frame sets dropped by processing": a set of the served schedule the
    // tracker was not ready for (the source's queue of sets full, or without a queue, the set
    // asked for late) is lost; a source that itself triggers late limits the rate, not the
    // tracker.
    report << "served at " << (fps > 0 ? fps : 10.0) << " sets/s: " << gige->DroppedSets()
           << " frame sets dropped by processing ("
           << (QueueSets(fps > 0 ? fps : 10.0) > 0
                   ? "queue of " + std::to_string(QueueSets(fps > 0 ? fps : 10.0)) + " sets full"
                   : std::string("no queue: asked for more than half a period late"))
           << ")";
    if (QueueSets(fps > 0 ? fps : 10.0) > 0) {
      report << ", " << gige->LateSets() << " triggered late by the source itself";
    }
    report << "\n";
    if (!transfer_ms.empty()) {
      std::sort(transfer_ms.begin(), transfer_ms.end());
      std::sort(queue_wait_ms.begin(), queue_wait_ms.end());
      auto pct = [](const std::vector<double>& v, double p) {
        return v[std::min(v.size() - 1, static_cast<size_t>(p / 100.0 * v.size()))];
      };
      char line[200];
      std::snprintf(line, sizeof(line),
                    "end to end = transfer (trigger -> last frame in) median %.2f / p99 %.2f ms "
                    "+ queue wait median %.2f / p99 %.2f ms + the tracker's latency\n",
                    pct(transfer_ms, 50), pct(transfer_ms, 99), pct(queue_wait_ms, 50),
                    pct(queue_wait_ms, 99));
      report << line;
    }
    const GigeSourceTiming timing = gige->Timing();
    if (timing.sets > 0) {
      char line[240];
      std::snprintf(line, sizeof(line),
                    "source timing (%lld sets): pacing woke late median %.2f / p99 %.2f ms, "
                    "TriggerSoftware median %.2f / p99 %.2f ms, trigger -> set complete median "
                    "%.2f / p99 %.2f ms\n",
                    static_cast<long long>(timing.sets), timing.wake_late_p50_ms,
                    timing.wake_late_p99_ms, timing.trigger_p50_ms, timing.trigger_p99_ms,
                    timing.capture_p50_ms, timing.capture_p99_ms);
      report << line;
    }
    report << "GigE cameras:\n";
    for (const GigeCameraStats& s : gige->Stats()) {
      report << "  " << s.name << " (" << s.id << "): " << s.ok << " complete, " << s.incomplete
             << " incomplete, " << s.missing << " missing, " << s.reconnects << " reconnects, "
             << s.disconnects << " losses, " << s.resent_packets << " packets resent"
             << (s.no_buffer > 0 ? ", " + std::to_string(s.no_buffer) +
                                       " sets not triggered: no free frame buffer"
                                 : std::string())
             << (s.last_error.empty() ? "" : "; last loss: " + s.last_error) << "\n";
    }
  }
  if (!FLAGS_quiet) std::cout << (FLAGS_json ? "" : "\n") << report.str();
  if (!FLAGS_report.empty()) WriteFileAtomic(FLAGS_report, report.str());
  if (!FLAGS_plot.empty()) PlotTrajectory(FLAGS_plot, records, has_truth ? &truth : nullptr);
  if (virtual_rig) virtual_rig->Stop();
  return 0;
}

}  // namespace apps
}  // namespace collinear
