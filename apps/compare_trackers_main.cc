// collinear compare-trackers: LK-then-triangulation (frontend/point_tracker.h) against tracking
// from geometry (frontend/geometry_tracker.h) at several window sizes, on the same frames of a
// rendered dataset (issue 6 §3: Table 4.4 and the room experiments).
//
// Every tracker starts from the truth at the first frame (the 3D point of truth.csv, or --target;
// the 2D starts are its projections): the job compares tracking, not detection. After that no
// tracker sees the truth again; a tracker that loses the point keeps trying from its own state.
// Tracking from geometry follows (--geometry_model) either one point with a patch per camera
// (frontend/geometry_tracker.h: the book's marker) or, on a drill dataset, the drill's chuck as a
// rigid 3D model (frontend/chuck_tracker.h, which also starts from the truth's bit direction; the
// tracked point is the BWB centre C either way).
// A frame counts as a success when the tracker has a 3D fix within --success_mm of the truth;
// the RMSE is over every frame with a fix (a fix far off counts with its full error).
//
// Output: a table on stdout (and --report), and with --output a per-frame CSV
//   frame,tracker,window,ok,X,Y,Z,dX,dY,dZ,true_X,true_Y,true_Z,true_dX,true_dY,true_dZ,error_mm,solve_ms
// with d* the motion since the previous frame (m; empty without fixes in both frames).
#include <gflags/gflags.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <functional>
#include <iomanip>
#include <iostream>
#include <map>
#include <memory>
#include <sstream>
#include <type_traits>

#include "apps/common_flags.h"
#include "apps/mains.h"
#include "estimation/atomic_file.h"
#include "estimation/errors.h"
#include "frontend/dataset.h"
#include "frontend/lk_motion.h"
#include "frontend/point_tracker.h"
#include "frontend/track_report.h"
#if __has_include("frontend/geometry_tracker.h")
#include "frontend/chuck_tracker.h"
#include "frontend/geometry_tracker.h"
#define COLLINEAR_HAVE_GEOMETRY_TRACKER 1
#endif
#include <yaml-cpp/yaml.h>

// --source and --truth are the track subcommand's flags (apps/track_main.cc).
DECLARE_string(source);
DECLARE_string(truth);
DEFINE_string(windows, "2,5,10", "compare-trackers: window sizes of the geometry tracker");
DEFINE_string(target, "",
              "compare-trackers: X,Y,Z start of the point, m (default: the truth at the first "
              "frame)");
DEFINE_bool(detect_marker, false,
            "compare-trackers: start from the book's quadrant marker detected by NCC in the first "
            "frame set (2D starts: the detections; 3D start: their intersection) instead of the "
            "truth");
DEFINE_bool(geometry_key_frame, true,
            "compare-trackers: geometry (ceres) residuals against a key frame too (false: "
            "consecutive pairs only, the drifting form)");
DEFINE_double(geometry_rekey_ratio, 3.0,
              "compare-trackers: geometry (ceres) re-keys when the key residual's rms exceeds "
              "this times the newest pair's");
DEFINE_string(geometry_normal, "camera",
              "compare-trackers: the target surface's normal for the geometry (point) tracker's "
              "affine patch warp: camera (the patch faces each camera), truth (the truth's "
              "direction at the first frame: the book's cover normal) or X,Y,Z");
DEFINE_double(success_mm, 10.0,
              "compare-trackers: a frame succeeds with a 3D fix within this of the truth, mm");
DEFINE_string(geometry_model, "auto",
              "compare-trackers: what tracking from geometry follows: point (one patch per camera "
              "at the point's image, frontend/geometry_tracker.h), chuck (the drill's striped "
              "chuck, nose and body front as a rigid 3D model, frontend/chuck_tracker.h; needs a "
              "drill dataset, starts from the truth's centre and axis), both, or auto (chuck for "
              "a drill dataset, else point)");
DEFINE_int32(geometry_sample_step, 1,
             "compare-trackers: chuck model: sample every n-th pixel of the model's image (speed "
             "against accuracy)");
DEFINE_string(lk_interpolation, "bilinear",
              "compare-trackers: the LK path's sub-pixel interpolation, bilinear (as OpenCV), "
              "catmull_rom (bicubic, as the geometry tracker's; the same phase response as "
              "bilinear) or lagrange6 (6-point quintic: far smaller sub-pixel phase bias)");
DEFINE_string(lk_motion, "",
              "compare-trackers: like-for-like contenders on LK's own windows "
              "(frontend/lk_motion.h), comma-separated: joint (tracking from geometry, the LESS "
              "form Eq. 4.27 built from LK's windows, gradients and pyramid: 'geometry-lk'), "
              "reseeded_equal (per-camera LK from the projections of the last 3D fix, equal-weight "
              "intersection: 'lk-reseeded'), reseeded_gradient (the same points weighted by LK's "
              "gradient matrices: 'lk-reseeded-gw'); all with the LK path's options");
DEFINE_int32(geometry_patch_half, 7,
             "compare-trackers: the geometry (point) tracker's patch half side, px (LK's 21 x 21 "
             "window: 10)");
DEFINE_int32(geometry_levels, 3,
             "compare-trackers: the geometry (point) tracker's pyramid levels (LK's max_level 3: 4)");
// The geometry tracker's solver is the track subcommand's flag (apps/track_main.cc).
DECLARE_string(geometry_solver);
// The LK path's convergence: the lk subcommand's flags (apps/lk_main.cc; defaults = the
// LucasKanadeOptions defaults, 0.01 px and 30).
DECLARE_double(epsilon_px);
DECLARE_int32(iterations);

namespace collinear {
namespace apps {
namespace {

struct Fix {
  bool ok = false;
  Eigen::Vector3d X = Eigen::Vector3d::Zero();
  double solve_ms = 0.0;
};

// One tracker under test: start and track in the Start/Track shape both trackers share.
struct Contender {
  std::string name;
  int window = 0;  // 0: not a windowed tracker
  // grey, 3D start, 2D starts (empty: the projections of the 3D start), t_ns.
  std::function<void(const std::vector<cv::Mat>&, const Eigen::Vector3d&,
                     const std::vector<std::optional<PixelPoint>>&, int64_t)>
      start;
  std::function<Fix(const std::vector<cv::Mat>&, int64_t)> track;
  std::vector<Fix> fixes;  // per frame, frame 0 = the start
};

// Both trackers have the Start(grey, X, t_ns) / Track(grey, t_ns) -> step {ok, X, solve_ms} shape.
template <typename T>
Contender MakeContender(const std::string& name, int window, std::shared_ptr<T> tracker) {
  Contender c;
  c.name = name;
  c.window = window;
  c.start = [tracker](const std::vector<cv::Mat>& g, const Eigen::Vector3d& X,
                       const std::vector<std::optional<PixelPoint>>& pixels, int64_t t) {
    if constexpr (std::is_same_v<T, LkPointTracker>) {
      if (!pixels.empty()) {
        tracker->Start(g, pixels, X, t);
        return;
      }
    }
    tracker->Start(g, X, t);
  };
  c.track = [tracker](const std::vector<cv::Mat>& g, int64_t t) {
    const auto s = tracker->Track(g, t);
    return Fix{s.ok, s.X, s.solve_ms};
  };
  return c;
}

std::vector<int> ParseWindows(const std::string& s) {
  std::vector<int> out;
  std::stringstream ss(s);
  std::string item;
  while (std::getline(ss, item, ',')) {
    if (item.empty()) continue;
    char* end = nullptr;
    const long w = std::strtol(item.c_str(), &end, 10);
    if (*end != '\0' || w < 2 || w > 50) {
      throw InputError("", 0, "windows", "window sizes are integers from 2 to 50, got '" + item + "'");
    }
    out.push_back(static_cast<int>(w));
  }
  if (out.empty()) throw InputError("", 0, "windows", "--windows needs at least one size");
  return out;
}

Eigen::Vector3d ParseXyz(const std::string& s) {
  std::stringstream ss(s);
  std::string item;
  std::vector<double> v;
  while (std::getline(ss, item, ',')) {
    char* end = nullptr;
    const double x = std::strtod(item.c_str(), &end);
    if (item.empty() || *end != '\0' || !std::isfinite(x)) {
      throw InputError("", 0, "target", "expected X,Y,Z in m, got '" + s + "'");
    }
    v.push_back(x);
  }
  if (v.size() != 3) throw InputError("", 0, "target", "expected X,Y,Z in m, got '" + s + "'");
  return {v[0], v[1], v[2]};
}

std::string Mm(double m, int precision = 3) {
  std::ostringstream s;
  s << std::fixed << std::setprecision(precision) << 1e3 * m;
  return s.str();
}

// The marker in every camera of the first frame set, and the intersection of the detections.
Eigen::Vector3d DetectStart(const Rig& rig, const std::vector<cv::Mat>& grey,
                            std::vector<std::optional<PixelPoint>>* pixels, std::string* note) {
  pixels->assign(rig.cameras.size(), std::nullopt);
  std::vector<IntersectionObservation> obs;
  std::ostringstream s;
  for (size_t k = 0; k < rig.cameras.size(); ++k) {
    if (grey[k].empty()) continue;
    const std::optional<MarkerDetection> d = DetectQuadrantMarker(grey[k]);
    if (!d) continue;
    (*pixels)[k] = d->centre;
    IntersectionObservation o;
    o.camera = static_cast<int>(k);
    o.measured = rig.cameras[k].PixelToPhoto(d->centre);
    o.sigma_mm = 0.5 * rig.cameras[k].pixel_size_mm();
    obs.push_back(o);
    s << "marker in " << rig.cameras[k].name() << " at (" << std::fixed << std::setprecision(2)
      << d->centre.c << ", " << d->centre.r << "), rho " << std::setprecision(3) << d->score
      << "\n";
  }
  if (obs.size() < 2) {
    throw GeometryError("compare-trackers: the marker was found in fewer than two cameras of the "
                        "first frame set");
  }
  const IntersectionResult r = IntersectPoint(rig, obs);
  s << std::setprecision(6) << "3D start from the detections: " << r.point.x() << ", "
    << r.point.y() << ", " << r.point.z() << "\n";
  *note = s.str();
  return r.point;
}

}  // namespace

int CompareTrackersMain() {
  const std::string source = RequiredFlag("source", FLAGS_source);
  if (source.rfind("dataset:", 0) != 0) {
    throw InputError("", 0, "source", "compare-trackers reads a dataset: --source=dataset:DIR");
  }
  const std::string dir = source.substr(8);
  const std::string truth_arg = FLAGS_truth.empty() ? dir : FLAGS_truth;
  const std::string truth_path = std::filesystem::is_directory(truth_arg)
                                     ? truth_arg + "/truth.csv"
                                     : truth_arg;
  const std::vector<int> windows = ParseWindows(FLAGS_windows);
  if (!(FLAGS_success_mm > 0.0)) throw InputError("", 0, "success_mm", "must be > 0");
  if (FLAGS_frames < 0) throw InputError("", 0, "frames", "--frames must be >= 0");
  RecordedDatasetSource data(dir);
  const Rig& rig = data.rig();
  const std::map<int64_t, TruthRecord> truth = ReadTruth(truth_path);

  std::vector<Contender> contenders;
  Eigen::Vector3d truth_axis = Eigen::Vector3d::UnitZ();  // the truth's bit direction at frame 0
  PointTrackerOptions lk_options;
  lk_options.lk.epsilon_px = FLAGS_epsilon_px;
  lk_options.lk.max_iterations = FLAGS_iterations;
  try {
    lk_options.lk.interpolation = LkInterpolationFromName(FLAGS_lk_interpolation);
  } catch (const InputError&) {
    throw InputError("", 0, "lk_interpolation",
                     "bilinear, catmull_rom or lagrange6, got '" + FLAGS_lk_interpolation + "'");
  }
  contenders.push_back(MakeContender(
      "lk+intersection", 0, std::make_shared<LkPointTracker>(rig, lk_options)));
  {
    std::stringstream ss(FLAGS_lk_motion);
    std::string item;
    while (std::getline(ss, item, ',')) {
      if (item.empty()) continue;
      LkMotionOptions o;
      o.lk = lk_options.lk;
      try {
        o.mode = LkMotionModeFromName(item);
      } catch (const InputError&) {
        throw InputError("", 0, "lk_motion",
                         "joint, reseeded_equal or reseeded_gradient, got '" + item + "'");
      }
      const char* name = o.mode == LkMotionMode::kJoint           ? "geometry-lk"
                         : o.mode == LkMotionMode::kReseededEqual ? "lk-reseeded"
                                                                  : "lk-reseeded-gw";
      contenders.push_back(MakeContender(name, 0, std::make_shared<LkMotionTracker>(rig, o)));
    }
  }
#ifdef COLLINEAR_HAVE_GEOMETRY_TRACKER
  if (FLAGS_geometry_solver != "ceres" && FLAGS_geometry_solver != "less") {
    throw InputError("", 0, "geometry_solver", "ceres or less, got '" + FLAGS_geometry_solver + "'");
  }
  // The dataset's target (dataset.yaml: target, bwb_radius_m, stripe_width_m).
  bool drill = false;
  ChuckTrackerOptions chuck;
  {
    const std::string yaml_path = dir + "/dataset.yaml";
    if (std::filesystem::exists(yaml_path)) {
      const YAML::Node y = YAML::LoadFile(yaml_path);
      drill = y["target"] && y["target"].as<std::string>() == "drill";
      if (y["bwb_radius_m"]) chuck.radius_m = y["bwb_radius_m"].as<double>();
      if (y["stripe_width_m"]) chuck.stripe_width_m = y["stripe_width_m"].as<double>();
    }
  }
  const std::string model = FLAGS_geometry_model;
  if (model != "auto" && model != "point" && model != "chuck" && model != "both") {
    throw InputError("", 0, "geometry_model", "auto, point, chuck or both, got '" + model + "'");
  }
  if ((model == "chuck" || model == "both") && !drill) {
    throw InputError(dir + "/dataset.yaml", 0, "target",
                     "--geometry_model=" + model + " needs a drill dataset");
  }
  const bool use_chuck = model == "chuck" || model == "both" || (model == "auto" && drill);
  const bool use_point = model == "point" || model == "both" || (model == "auto" && !drill);
  for (int w : use_chuck ? windows : std::vector<int>{}) {
    ChuckTrackerOptions o = chuck;
    o.window = w;
    o.sample_step_px = FLAGS_geometry_sample_step;
    o.key_frame = FLAGS_geometry_key_frame;
    o.rekey_rms_ratio = FLAGS_geometry_rekey_ratio;
    std::string error;
    if (!o.Check(&error)) throw InputError("", 0, "geometry (chuck) options", error);
    auto tracker = std::make_shared<ChuckTracker>(rig, o);
    Contender c;
    c.name = "geometry-chuck";
    c.window = w;
    // The chuck model starts from the truth's pose: centre and bit direction.
    c.start = [tracker, &truth_axis](const std::vector<cv::Mat>& g, const Eigen::Vector3d& X,
                                     const std::vector<std::optional<PixelPoint>>&, int64_t t) {
      tracker->Start(g, X, truth_axis, t);
    };
    c.track = [tracker](const std::vector<cv::Mat>& g, int64_t t) {
      const GeometryStep s = tracker->Track(g, t);
      return Fix{s.ok, s.X, s.solve_ms};
    };
    contenders.push_back(std::move(c));
  }
  Eigen::Vector3d normal = Eigen::Vector3d::Zero();
  if (FLAGS_geometry_normal == "truth") {
    if (truth.empty()) throw InputError(truth_path, 0, "frame", "no truth for --geometry_normal");
    normal = truth.begin()->second.direction;
  } else if (FLAGS_geometry_normal != "camera") {
    normal = ParseXyz(FLAGS_geometry_normal);
  }
  for (int w : use_point ? windows : std::vector<int>{}) {
    GeometryTrackerOptions o;
    o.surface_normal = normal;
    o.patch_half_px = FLAGS_geometry_patch_half;
    o.pyramid_levels = FLAGS_geometry_levels;
    o.window = w;
    o.key_frame = FLAGS_geometry_key_frame;
    o.rekey_rms_ratio = FLAGS_geometry_rekey_ratio;
    o.solver = FLAGS_geometry_solver == "less" ? GeometryTrackerOptions::Solver::kLess
                                               : GeometryTrackerOptions::Solver::kCeres;
    std::string error;
    if (!o.Check(&error)) throw InputError("", 0, "geometry (point) options", error);
    contenders.push_back(MakeContender("geometry-" + FLAGS_geometry_solver, w,
                                       std::make_shared<GeometryTracker>(rig, o)));
  }
#else
  std::cerr << "compare-trackers: built without frontend/geometry_tracker.h: LK only\n";
#endif

  const int64_t n = FLAGS_frames > 0 ? std::min<int64_t>(FLAGS_frames, data.num_frames())
                                     : data.num_frames();
  if (n < 2) throw InputError(dir, 0, "frames", "compare-trackers needs at least two frames");
  std::vector<int64_t> ids(n);
  std::vector<Eigen::Vector3d> truths(n);
  FrameSet set;
  Eigen::Vector3d start_X = Eigen::Vector3d::Zero();
  std::vector<std::optional<PixelPoint>> start_pixels;
  std::string start_note;
  for (int64_t i = 0; i < n; ++i) {
    data.Read(i, &set);
    ids[i] = set.frames.empty() ? i : set.frames.front().frame_id;
    const auto it = truth.find(ids[i]);
    if (it == truth.end()) {
      throw InputError(truth_path, 0, "frame", "no truth for frame " + std::to_string(ids[i]));
    }
    truths[i] = it->second.bwb;
    const std::vector<cv::Mat> grey = GreyImages(set);
    if (i == 0) {
      start_X = FLAGS_target.empty() ? truths[0] : ParseXyz(FLAGS_target);
      if (FLAGS_detect_marker) start_X = DetectStart(rig, grey, &start_pixels, &start_note);
      truth_axis = it->second.direction;
    }
    for (Contender& c : contenders) {
      if (i == 0) {
        c.start(grey, start_X, start_pixels, set.t_ns);
        c.fixes.push_back(Fix{true, start_X, 0.0});
      } else {
        c.fixes.push_back(c.track(grey, set.t_ns));
      }
    }
    if (!FLAGS_quiet && i % 10 == 0) {
      std::cerr << "compare-trackers: " << i + 1 << "/" << n << " frame sets\r" << std::flush;
    }
  }
  if (!FLAGS_quiet) std::cerr << "\n";

  // Summary per contender over frames 1..n-1 (frame 0 is the start).
  std::ostringstream out;
  out << "collinear compare-trackers: " << dir << ", frames 1.." << n - 1 << " tracked from the "
      << (FLAGS_detect_marker ? "detected marker" : FLAGS_target.empty() ? "truth" : "--target")
      << " at frame " << ids[0]
      << ", success = 3D fix within " << FLAGS_success_mm << " mm\n";
  if (!start_note.empty()) out << start_note;
  const Eigen::Vector3d true_motion = truths[n - 1] - truths[0];
  out << "true total motion: " << Mm(true_motion.norm(), 4) << " mm (dX " << Mm(true_motion.x(), 4)
      << ", dY " << Mm(true_motion.y(), 4) << ", dZ " << Mm(true_motion.z(), 4) << " mm)\n";
  out << std::left << std::setw(22) << "tracker" << std::right << std::setw(7) << "window"
      << std::setw(10) << "success" << std::setw(8) << "fixes" << std::setw(12) << "rmse_mm"
      << std::setw(12) << "max_mm" << std::setw(14) << "total_err_mm" << std::setw(11)
      << "ms/frame" << "\n";
  for (const Contender& c : contenders) {
    int ok = 0, good = 0;
    double sse = 0.0, max_e = 0.0, ms = 0.0;
    for (int64_t i = 1; i < n; ++i) {
      const Fix& f = c.fixes[i];
      ms += f.solve_ms;
      if (!f.ok) continue;
      const double e = (f.X - truths[i]).norm();
      ++ok;
      good += e <= 1e-3 * FLAGS_success_mm;
      sse += e * e;
      max_e = std::max(max_e, e);
    }
    const Fix& last = c.fixes[n - 1];
    std::ostringstream total;
    if (last.ok) {
      total << Mm(((last.X - c.fixes[0].X) - true_motion).norm(), 4);
    } else {
      total << "-";
    }
    std::ostringstream success;
    success << std::fixed << std::setprecision(1) << 100.0 * good / (n - 1) << "%";
    out << std::left << std::setw(22) << c.name << std::right << std::setw(7)
        << (c.window > 0 ? std::to_string(c.window) : "-") << std::setw(10) << success.str()
        << std::setw(8) << ok << std::setw(12) << (ok ? Mm(std::sqrt(sse / ok)) : "-")
        << std::setw(12) << (ok ? Mm(max_e) : "-") << std::setw(14) << total.str()
        << std::setw(11) << std::fixed << std::setprecision(2) << ms / (n - 1) << "\n";
  }
  // Table 4.4's agreement: per axis, the largest difference of each geometry tracker's 3D
  // position (equivalently of its accumulated motion: both start from the same point) from LK's.
  const Contender& ref = contenders.front();
  for (size_t j = 1; j < contenders.size(); ++j) {
    const Contender& c = contenders[j];
    Eigen::Vector3d max_d = Eigen::Vector3d::Zero();
    int both = 0;
    for (int64_t i = 1; i < n; ++i) {
      if (!c.fixes[i].ok || !ref.fixes[i].ok) continue;
      ++both;
      max_d = max_d.cwiseMax((c.fixes[i].X - ref.fixes[i].X).cwiseAbs());
    }
    out << c.name << " window " << c.window << " vs " << ref.name << ": " << both
        << " frames with both fixes, max |difference| X " << Mm(max_d.x(), 4) << " Y "
        << Mm(max_d.y(), 4) << " Z " << Mm(max_d.z(), 4) << " mm\n";
  }
  if (!FLAGS_output.empty()) {
    std::ostringstream csv;
    csv << std::setprecision(13)
        << "frame,tracker,window,ok,X,Y,Z,dX,dY,dZ,true_X,true_Y,true_Z,true_dX,true_dY,true_dZ,"
           "error_mm,solve_ms\n";
    for (const Contender& c : contenders) {
      for (int64_t i = 0; i < n; ++i) {
        const Fix& f = c.fixes[i];
        csv << ids[i] << "," << c.name << "," << c.window << "," << f.ok << ",";
        if (f.ok) {
          csv << f.X.x() << "," << f.X.y() << "," << f.X.z() << ",";
        } else {
          csv << ",,,";
        }
        if (i > 0 && f.ok && c.fixes[i - 1].ok) {
          const Eigen::Vector3d d = f.X - c.fixes[i - 1].X;
          csv << d.x() << "," << d.y() << "," << d.z() << ",";
        } else {
          csv << ",,,";
        }
        const Eigen::Vector3d td = i > 0 ? Eigen::Vector3d(truths[i] - truths[i - 1])
                                         : Eigen::Vector3d::Zero();
        csv << truths[i].x() << "," << truths[i].y() << "," << truths[i].z() << "," << td.x()
            << "," << td.y() << "," << td.z() << ",";
        if (f.ok) csv << 1e3 * (f.X - truths[i]).norm();
        csv << "," << f.solve_ms << "\n";
      }
    }
    WriteFileAtomic(FLAGS_output, csv.str());
  }
  if (!FLAGS_quiet) std::cout << out.str();
  if (!FLAGS_report.empty()) WriteFileAtomic(FLAGS_report, out.str());
  return 0;
}

}  // namespace apps
}  // namespace collinear
