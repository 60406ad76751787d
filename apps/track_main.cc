// collinear track: the real-time multi-camera tracker (issue 5) on a live GigE rig, a virtual
// GigE rig served in-process from a dataset, or a recorded dataset.
#include <gflags/gflags.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <filesystem>
#include <iostream>
#include <memory>
#include <sstream>

#include <yaml-cpp/yaml.h>

#include "apps/common_flags.h"
#include "apps/mains.h"
#include "estimation/atomic_file.h"
#include "estimation/errors.h"
#include "estimation/rig_io.h"
#include "frontend/bwb_processor.h"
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
DEFINE_double(match_sigma_px, 0.3, "a priori sigma of a measured BWB centre, px");
DEFINE_double(track_fps, 0.0,
              "frame-set rate for gige/virtual sources, Hz (0: the dataset's rate, or 10)");
DEFINE_string(first_address, "127.0.0.10", "virtual: loopback address of the first camera");

namespace collinear {
namespace apps {
namespace {

std::atomic<bool> g_stop{false};
void OnSignal(int) { g_stop = true; }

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

}  // namespace

int TrackMain() {
  const std::string source = RequiredFlag("source", FLAGS_source);
  if (FLAGS_tracker != "lk" && FLAGS_tracker != "geometry") {
    throw InputError("", 0, "tracker", "unknown tracker '" + FLAGS_tracker + "' (lk, geometry)");
  }
  if (FLAGS_frames < 0) throw InputError("", 0, "frames", "--frames must be >= 0");
  std::unique_ptr<FrameSource> frames;
  std::unique_ptr<VirtualRig> virtual_rig;
  GigeFrameSource* gige = nullptr;
  std::string dataset_dir;
  Rig rig;
  std::string rig_path = FLAGS_rig;
  double fps = FLAGS_track_fps;
  auto open_gige = [&](const std::vector<std::string>& addresses,
                       const std::vector<std::string>& names) {
    GigeSourceOptions g;
    g.cameras = addresses;
    g.names = names;
    g.fps = fps > 0 ? fps : 10.0;
    g.frame_timeout_ms = FLAGS_camera_timeout_ms > 0 ? static_cast<int>(FLAGS_camera_timeout_ms * 2.5)
                                                     : 500;
    g.max_sets = FLAGS_frames;
    auto s = std::make_unique<GigeFrameSource>(g);
    gige = s.get();
    frames = std::move(s);
  };
  if (source.rfind("dataset:", 0) == 0) {
    dataset_dir = source.substr(8);
    auto d = std::make_unique<RecordedDatasetSource>(dataset_dir);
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
    virtual_rig = std::make_unique<VirtualRig>(v);
    virtual_rig->Start();
    if (rig_path.empty()) {
      rig = probe.rig();
      rig_path = dataset_dir + "/rig.yaml";
    }
    open_gige(virtual_rig->Addresses(), virtual_rig->CameraNames());
  } else if (source.rfind("gige:", 0) == 0) {
    const std::vector<std::string> addresses = SplitComma(source.substr(5));
    if (addresses.empty()) throw InputError("", 0, "source", "gige: needs addresses");
    if (FLAGS_rig.empty()) throw InputError("", 0, "rig", "--rig is required for gige sources");
    open_gige(addresses, {});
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
  std::string error;
  if (!popt.Check(&error)) throw InputError("", 0, "tracker", error);
  const auto detector = std::make_shared<const Detector>(popt.frontend.detector);
  std::vector<std::unique_ptr<CameraProcessor>> stages;
  for (const Camera& cam : rig.cameras) stages.push_back(MakeBwbProcessor(cam, popt, detector));
  TrackerOptions topt;
  topt.tip.bit_length_m = target.bit_length_m;
  topt.camera_timeout_ms = FLAGS_camera_timeout_ms >= 0.0 ? FLAGS_camera_timeout_ms
                          : source.rfind("dataset:", 0) == 0 ? 0.0
                                                             : 200.0;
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
  TrackWriter::Options wopt;
  wopt.csv_path = FLAGS_output;
  wopt.json_stdout = FLAGS_json;
  wopt.udp_destination = FLAGS_udp;
  TrackWriter writer(wopt);
  MosaicSink mosaic(FLAGS_display, fps > 0 ? fps : 10.0);

  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
  std::vector<TrackRecord> records;
  const auto start = std::chrono::steady_clock::now();
  FrameSet set;
  int64_t n = 0;
  while (!g_stop && (FLAGS_frames == 0 || n < FLAGS_frames) && frames->Next(&set)) {
    TrackRecord rec = tracker.Process(set);
    // Dataset frames carry the dataset's frame index, GigE sets the virtual rig's scene index
    // when it is served from a dataset (frame_id), so truth can be matched.
    if (!set.frames.empty() && set.frames.front().frame_id >= 0 && !dataset_dir.empty()) {
      rec.frame = set.frames.front().frame_id;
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
  report << "collinear track: " << source << "\n"
         << FormatTrackReport(records, has_truth ? &truth : nullptr, tracker.timer(), wall_s);
  if (gige != nullptr) {
    report << "GigE cameras:\n";
    for (const GigeCameraStats& s : gige->Stats()) {
      report << "  " << s.name << " (" << s.id << "): " << s.ok << " complete, " << s.incomplete
             << " incomplete, " << s.missing << " missing, " << s.reconnects << " reconnects, "
             << s.resent_packets << " packets resent"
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
