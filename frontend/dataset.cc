#include "frontend/dataset.h"

#include <unistd.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <sstream>
#include <thread>

#include <Eigen/Geometry>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <yaml-cpp/yaml.h>

#include "estimation/csv.h"
#include "estimation/errors.h"
#include "estimation/yaml_file.h"
#include "estimation/observations_io.h"
#include "estimation/resection.h"
#include "estimation/rig_io.h"

namespace collinear {
namespace fs = std::filesystem;

std::string FrameFileName(int64_t frame) {
  char buf[32];
  std::snprintf(buf, sizeof(buf), "%06lld.png", static_cast<long long>(frame));
  return buf;
}

namespace {

std::string Num(double v) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.12g", v);
  return buf;
}

// A folder that becomes `final` on Commit() and disappears otherwise.
class TempFolder {
 public:
  explicit TempFolder(const std::string& final_path) : final_(final_path) {
    if (final_.empty()) throw InputError("", 0, "--output", "no output folder given");
    const fs::path p = fs::path(final_).lexically_normal();
    std::error_code ec;
    if (fs::exists(p, ec)) {
      throw InputError(final_, 0, "", "the output folder exists already (remove it or choose "
                                      "another): datasets are never overwritten in place");
    }
    fs::path parent = p.parent_path();
    if (parent.empty()) parent = ".";
    if (!fs::is_directory(parent, ec)) {
      throw InputError(final_, 0, "", "the parent folder " + parent.string() + " does not exist");
    }
    tmp_ = (parent / ("." + p.filename().string() + ".tmp-" + std::to_string(getpid()))).string();
    fs::remove_all(tmp_, ec);
    if (!fs::create_directory(tmp_, ec) || ec) {
      throw InputError(final_, 0, "", "cannot create a folder in " + parent.string() + ": " +
                                          (ec ? ec.message() : std::string("not writable")));
    }
    if (access(tmp_.c_str(), W_OK) != 0) {
      fs::remove_all(tmp_, ec);
      throw InputError(final_, 0, "", "the folder " + parent.string() + " is not writable");
    }
  }
  ~TempFolder() {
    if (!committed_) {
      std::error_code ec;
      fs::remove_all(tmp_, ec);
    }
  }
  const std::string& path() const { return tmp_; }
  void Commit() {
    std::error_code ec;
    fs::rename(tmp_, final_, ec);
    if (ec) throw InputError(final_, 0, "", "cannot rename the finished dataset: " + ec.message());
    committed_ = true;
  }

 private:
  std::string final_;
  std::string tmp_;
  bool committed_ = false;
};

// Writes text into a file of the temporary folder, failing with the final name.
class TextFile {
 public:
  TextFile(const std::string& dir, const std::string& name) : path_(dir + "/" + name), name_(name) {
    out_.open(path_);
    if (!out_) throw InputError(path_, 0, "", "cannot write " + name);
  }
  std::ostream& out() { return out_; }
  void Close() {
    out_.close();
    if (!out_) throw InputError(path_, 0, "", "writing " + name_ + " failed (disk full?)");
  }

 private:
  std::string path_, name_;
  std::ofstream out_;
};

void WritePng(const std::string& path, const cv::Mat& image, PixelFormat format) {
  bool ok = false;
  try {
    const std::vector<int> params = {cv::IMWRITE_PNG_COMPRESSION, 1};
    if (format == PixelFormat::kRgb8) {
      cv::Mat bgr;
      cv::cvtColor(image, bgr, cv::COLOR_RGB2BGR);
      ok = cv::imwrite(path, bgr, params);
    } else {
      ok = cv::imwrite(path, image, params);
    }
  } catch (const cv::Exception&) {
    ok = false;
  }
  if (!ok) throw InputError(path, 0, "", "cannot write the image");
}

void Progress(std::ostream* out, int done, int total, double elapsed_s) {
  if (!out) return;
  const int width = 30;
  const int filled = total > 0 ? done * width / total : width;
  const double rate = elapsed_s > 0 ? done / elapsed_s : 0.0;
  const double eta = rate > 0 ? (total - done) / rate : 0.0;
  char buf[160];
  std::snprintf(buf, sizeof(buf), "\rrendering [%s%s] %d/%d frames  %.1f frames/s  ETA %.0f s ",
                std::string(filled, '#').c_str(), std::string(width - filled, ' ').c_str(), done,
                total, rate, eta);
  *out << buf << (done == total ? "\n" : "") << std::flush;
}

// a + f (b - a) for a pose (direction renormalised).
TargetPose Blend(const TargetPose& a, const TargetPose& b, double f) {
  TargetPose p;
  p.position = a.position + f * (b.position - a.position);
  p.direction = (a.direction + f * (b.direction - a.direction)).normalized();
  p.roll_rad = a.roll_rad + f * (b.roll_rad - a.roll_rad);
  return p;
}

const char* TargetPartName(TargetKind kind) { return kind == TargetKind::kBook ? "marker" : "bwb"; }

// Control targets each camera sees in the empty room: facing it by more than 15 degrees, the whole
// ring inside the image (2 px margin), the centre and eight ring points unoccluded.
std::vector<Observation> ControlObservations(const Scene& scene, const Rig& rig,
                                             const Renderer& renderer) {
  std::vector<Observation> out;
  SceneState empty;
  empty.moving_objects = false;
  for (size_t k = 0; k < rig.cameras.size(); ++k) {
    const Camera& cam = rig.cameras[k];
    for (const ControlTarget& t : scene.control_targets) {
      const Eigen::Vector3d to_cam = (cam.center() - t.center).normalized();
      if (to_cam.dot(t.normal) < std::sin(15.0 * M_PI / 180.0)) continue;
      PixelPoint c;
      if (cam.ProjectToPixel(t.center, &c) != ProjectionStatus::kOk) continue;
      const Eigen::Matrix3d f =
          Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), t.normal).toRotationMatrix();
      bool ok = true;
      std::vector<PixelPoint> probes = {c};
      for (int i = 0; i < 16 && ok; ++i) {
        const double a = 2 * M_PI * i / 16;
        const Eigen::Vector3d p =
            t.center + scene.target_ring_radius_m * (std::cos(a) * f.col(0) + std::sin(a) * f.col(1));
        PixelPoint px;
        ok = cam.ProjectToPixel(p, &px) == ProjectionStatus::kOk && px.c >= 1.5 && px.r >= 1.5 &&
             px.c <= cam.image_size().cols - 2.5 && px.r <= cam.image_size().rows - 2.5;
        if (ok && i % 2 == 0) {
          // Probe just inside the ring so the probe hits the target itself.
          const Eigen::Vector3d q =
              t.center + 0.9 * scene.target_ring_radius_m *
                             (std::cos(a) * f.col(0) + std::sin(a) * f.col(1));
          PixelPoint qx;
          if (cam.ProjectToPixel(q, &qx) == ProjectionStatus::kOk) probes.push_back(qx);
        }
      }
      if (!ok) continue;
      for (const PixelPoint& p : probes) {
        const RayHit h = renderer.CastPixel(static_cast<int>(k), p, empty);
        if (!h.hit || h.shape != t.name) {
          ok = false;
          break;
        }
      }
      if (!ok) continue;
      Observation o;
      o.camera = static_cast<int>(k);
      o.point = t.name;
      o.measured = cam.PixelToPhoto(c);
      out.push_back(o);
    }
  }
  return out;
}

}  // namespace

bool DatasetOptions::Check(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  if (scene_path.empty()) return fail("scene_path: no scene given");
  if (output.empty()) return fail("output: no output folder given");
  if (!(control_noise_px >= 0.0) || !std::isfinite(control_noise_px)) {
    return fail("control_noise_px must be a finite number >= 0");
  }
  std::string e;
  if (!trajectory.Check(&e)) return fail("trajectory: " + e);
  if (!render.Check(&e)) return fail("render: " + e);
  return true;
}

DatasetSummary WriteDataset(const DatasetOptions& options, std::ostream* progress) {
  std::string error;
  if (!options.Check(&error)) throw InputError("", 0, "dataset options", error);
  const auto t0 = std::chrono::steady_clock::now();
  const Scene scene = ReadScene(options.scene_path);
  RigReadOptions ro;
  ro.require_image_geometry = true;
  const Rig rig = ReadRigFile(scene.rig_path, ro).rig;
  const std::vector<TrajectorySample> samples = MakeTrajectory(scene, rig, options.trajectory);
  TempFolder folder(options.output);
  const std::string dir = folder.path();
  for (const Camera& c : rig.cameras) {
    std::error_code ec;
    fs::create_directory(dir + "/" + c.name(), ec);
    if (ec) throw InputError(options.output, 0, "", "cannot create " + c.name() + "/: " + ec.message());
  }
  WriteRig(dir + "/rig.yaml", rig);
  Renderer renderer(scene, rig, options.render);

  DatasetSummary summary;
  summary.frames = static_cast<int>(samples.size());
  summary.cameras = static_cast<int>(rig.cameras.size());

  TextFile frames_csv(dir, "frames.csv"), truth_csv(dir, "truth.csv"),
      truth2d_csv(dir, "truth_2d.csv");
  frames_csv.out() << "frame,t_ns\n";
  truth_csv.out() << "frame,X,Y,Z,tip_X,tip_Y,tip_Z,dir_X,dir_Y,dir_Z\n";
  truth2d_csv.out() << "frame,camera,c,r,tip_c,tip_r,visible\n";
  const std::string part = TargetPartName(scene.target);
  std::vector<cv::Mat> images;
  Progress(options.progress ? progress : nullptr, 0, summary.frames, 0.0);
  for (size_t i = 0; i < samples.size(); ++i) {
    const TrajectorySample& s = samples[i];
    SceneState state;
    state.t_s = s.t_ns * 1e-9;
    state.target = s.pose;
    state.target_end = s.pose;
    if (options.render.motion_blur_samples > 1 && samples.size() > 1) {
      // The shutter (shutter_s) is centred on the frame time, so the truth is the pose at
      // mid-exposure: blur from half a shutter before to half a shutter after, along the
      // trajectory's neighbouring frames.
      const double half = 0.5 * std::min(1.0, options.render.shutter_s * scene.frame_rate_hz);
      const TargetPose& prev = samples[i > 0 ? i - 1 : i].pose;
      const TargetPose& next = samples[i + 1 < samples.size() ? i + 1 : i].pose;
      state.target = Blend(s.pose, prev, half);
      state.target_end = Blend(s.pose, next, half);
    }
    renderer.Render(state, s.frame, &images);
    std::vector<std::thread> writers;
    std::vector<std::string> failures(images.size());
    for (size_t k = 0; k < images.size(); ++k) {
      writers.emplace_back([&, k]() {
        try {
          WritePng(dir + "/" + rig.cameras[k].name() + "/" + FrameFileName(s.frame), images[k],
                   options.render.format);
        } catch (const InputError& e) {
          failures[k] = e.what();
        }
      });
    }
    for (std::thread& t : writers) t.join();
    for (const std::string& f : failures) {
      if (!f.empty()) throw InputError(options.output, 0, "", f);
    }
    const Eigen::Vector3d tip = TargetTip(scene, s.pose);
    const Eigen::Vector3d u = s.pose.direction.normalized();
    frames_csv.out() << s.frame << "," << s.t_ns << "\n";
    truth_csv.out() << s.frame << "," << Num(s.pose.position.x()) << "," << Num(s.pose.position.y())
                    << "," << Num(s.pose.position.z()) << "," << Num(tip.x()) << ","
                    << Num(tip.y()) << "," << Num(tip.z()) << "," << Num(u.x()) << ","
                    << Num(u.y()) << "," << Num(u.z()) << "\n";
    for (size_t k = 0; k < rig.cameras.size(); ++k) {
      const Camera& cam = rig.cameras[k];
      PixelPoint pc, pt;
      const bool c_ok = cam.ProjectToPixel(s.pose.position, &pc) == ProjectionStatus::kOk;
      const bool t_ok = cam.ProjectToPixel(tip, &pt) == ProjectionStatus::kOk;
      bool visible = false;
      if (c_ok && cam.InImage(pc)) {
        SceneState at_frame = state;  // visibility at the frame time, not the shutter's start
        at_frame.target = s.pose;
        const RayHit h = renderer.CastPixel(static_cast<int>(k), pc, at_frame);
        visible = h.hit && h.shape == part;
      }
      summary.visible_observations += visible;
      truth2d_csv.out() << s.frame << "," << cam.name() << ","
                        << (c_ok ? Num(pc.c) : "") << "," << (c_ok ? Num(pc.r) : "") << ","
                        << (t_ok ? Num(pt.c) : "") << "," << (t_ok ? Num(pt.r) : "") << ","
                        << (visible ? 1 : 0) << "\n";
    }
    const double elapsed =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    Progress(options.progress ? progress : nullptr, static_cast<int>(i + 1), summary.frames,
             elapsed);
  }
  frames_csv.Close();
  truth_csv.Close();
  truth2d_csv.Close();

  // Survey data: the control targets and their observations.
  std::vector<ControlPoint> control;
  for (const ControlTarget& t : scene.control_targets) {
    ControlPoint p;
    p.name = t.name;
    p.xyz = t.center;
    control.push_back(p);
  }
  if (!control.empty()) {
    WriteControlPoints(dir + "/control.csv", control);
    std::vector<Observation> obs = ControlObservations(scene, rig, renderer);
    const double sigma_px = options.control_noise_px > 0 ? options.control_noise_px : 0.1;
    for (Observation& o : obs) o.sigma_mm = sigma_px * rig.cameras[o.camera].pixel_size_mm();
    WriteObservations(dir + "/control_observations.csv", rig, obs);
    std::mt19937_64 rng(options.trajectory.seed ^ 0x5eedc0ffeeull);
    std::normal_distribution<double> noise(0.0, options.control_noise_px);
    for (Observation& o : obs) {
      const double ps = rig.cameras[o.camera].pixel_size_mm();
      o.measured.x += noise(rng) * ps;
      o.measured.y += noise(rng) * ps;
    }
    WriteObservations(dir + "/control_observations_noisy.csv", rig, obs);
    summary.control_observations = static_cast<int>(obs.size());
  }

  {
    YAML::Emitter y;
    y << YAML::BeginMap;
    y << YAML::Key << "scene" << YAML::Value << options.scene_path;
    y << YAML::Key << "trajectory" << YAML::Value << TrajectoryKindName(options.trajectory.kind);
    y << YAML::Key << "seed" << YAML::Value << options.trajectory.seed;
    y << YAML::Key << "frames" << YAML::Value << summary.frames;
    y << YAML::Key << "frame_rate_hz" << YAML::Value << scene.frame_rate_hz;
    y << YAML::Key << "pixel_format" << YAML::Value << PixelFormatName(options.render.format);
    y << YAML::Key << "target" << YAML::Value << TargetKindName(scene.target);
    if (scene.target == TargetKind::kDrill) {
      y << YAML::Key << "bit_length_m" << YAML::Value << scene.drill.bit_length_m;
      y << YAML::Key << "bwb_radius_m" << YAML::Value << scene.drill.bwb_radius_m;
      y << YAML::Key << "stripe_width_m" << YAML::Value << scene.drill.stripe_width_m;
    }
    y << YAML::Key << "read_noise_dn" << YAML::Value << options.render.read_noise_dn;
    y << YAML::Key << "texture_supersampling" << YAML::Value << options.render.texture_supersampling;
    y << YAML::Key << "psf_sigma_px" << YAML::Value << options.render.psf_sigma_px;
    // The PSF grid and its cell integral (they decide the render's sub-pixel consistency; the
    // reader does not read render options, so datasets without these keys stay readable).
    y << YAML::Key << "psf_samples" << YAML::Value << options.render.psf_samples;
    y << YAML::Key << "psf_exact_edges" << YAML::Value << options.render.psf_exact_edges;
    y << YAML::Key << "control_noise_px" << YAML::Value << options.control_noise_px;
    y << YAML::Key << "cameras" << YAML::Value << YAML::Flow << YAML::BeginSeq;
    for (const Camera& c : rig.cameras) y << c.name();
    y << YAML::EndSeq << YAML::EndMap;
    TextFile f(dir, "dataset.yaml");
    f.out() << "# collinear synthetic dataset (frontend/dataset.h describes the files)\n"
            << y.c_str() << "\n";
    f.Close();
  }
  folder.Commit();
  summary.render_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return summary;
}

// ---------------------------------------------------------------- calibration imagery

bool CalibrationOptions::Check(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  if (rig_path.empty()) return fail("rig_path: no rig given");
  if (output.empty()) return fail("output: no output folder given");
  if (stations < 1 || stations > 1000) return fail("stations must lie in 1..1000");
  if (board_cols < 2 || board_rows < 2 || board_cols > 40 || board_rows > 40) {
    return fail("board must be between 2x2 and 40x40");
  }
  if (!(square_m > 0.0) || !std::isfinite(square_m)) return fail("square_m must be positive");
  if (pattern != SurfacePattern::kChessboard && pattern != SurfacePattern::kCircles) {
    return fail("pattern must be chessboard or circles");
  }
  std::string e;
  if (!render.Check(&e)) return fail("render: " + e);
  return true;
}

void WriteCalibrationDataset(const CalibrationOptions& options, std::ostream* progress) {
  std::string error;
  if (!options.Check(&error)) throw InputError("", 0, "calibration options", error);
  RigReadOptions ro;
  ro.require_eop = false;
  ro.require_image_geometry = true;
  const Rig source = ReadRigFile(options.rig_path, ro).rig;
  const int index = source.FindCamera(options.camera);
  if (index < 0) {
    throw InputError(options.rig_path, 0, "--camera", "no camera '" + options.camera + "'");
  }
  const Camera& base = source.cameras[index];

  // The board in its own frame: plane Z = 0, normal +Z, centred at the origin.
  Scene scene;
  scene.path = "calib";
  scene.room.kind = ShapeKind::kBox;
  scene.room.name = "room";
  scene.room.inside = true;
  scene.room.origin = {0.0, 0.0, 1.0};
  scene.room.size = {3.0, 3.0, 1.5};
  Material wall;
  wall.albedo = {0.45, 0.42, 0.38};
  wall.texture = TextureKind::kNoise;
  wall.texture_scale_m = 0.1;
  wall.texture_contrast = 0.4;
  scene.room.material = wall;
  const int cells_x = options.pattern == SurfacePattern::kChessboard ? options.board_cols + 1
                                                                     : options.board_cols;
  const int cells_y = options.pattern == SurfacePattern::kChessboard ? options.board_rows + 1
                                                                     : options.board_rows;
  Shape board;
  board.kind = ShapeKind::kRect;
  board.name = "board";
  board.origin = {0.0, 0.0, 0.0};
  board.size = {0.5 * cells_x * options.square_m + options.square_m,
                0.5 * cells_y * options.square_m + options.square_m, 0.0};
  board.pattern = options.pattern;
  board.board_cols = cells_x;
  board.board_rows = cells_y;
  board.square_m = options.square_m;
  board.material.albedo = {0.9, 0.9, 0.9};
  scene.objects.push_back(board);

  std::vector<ControlPoint> points;
  for (int j = 0; j < options.board_rows; ++j) {
    for (int i = 0; i < options.board_cols; ++i) {
      ControlPoint p;
      p.name = "B" + std::to_string(j * options.board_cols + i);
      p.xyz = {(i - 0.5 * (options.board_cols - 1)) * options.square_m,
               (j - 0.5 * (options.board_rows - 1)) * options.square_m, 0.0};
      points.push_back(p);
    }
  }
  std::vector<Eigen::Vector3d> outline = {{-board.size.x(), -board.size.y(), 0},
                                          {board.size.x(), -board.size.y(), 0},
                                          {-board.size.x(), board.size.y(), 0},
                                          {board.size.x(), board.size.y(), 0}};

  // Stations: distance chosen so the board spans 40-90% of the image width, looking at a random
  // point of the board, tilted up to 40 degrees, rolled up to 30 degrees.
  std::mt19937_64 rng(options.seed);
  std::uniform_real_distribution<double> u01(0.0, 1.0);
  const double fov_half = std::atan(0.5 * base.image_size().cols * base.pixel_size_mm() /
                                    base.iop().f());
  const double width = 2.0 * board.size.x();
  Rig stations;
  int tries = 0;
  while (static_cast<int>(stations.cameras.size()) < options.stations) {
    if (++tries > 200000) {
      throw GeometryError("cannot place " + std::to_string(options.stations) +
                          " stations that see the whole board with camera " + base.name());
    }
    const double fill = 0.45 + 0.45 * u01(rng);
    const double dist = width / (2.0 * std::tan(fov_half) * fill);
    const double el = 40.0 * M_PI / 180.0 * std::sqrt(u01(rng));
    const double az = 2 * M_PI * u01(rng);
    const Eigen::Vector3d look(0.6 * board.size.x() * (2 * u01(rng) - 1),
                               0.6 * board.size.y() * (2 * u01(rng) - 1), 0.0);
    const Eigen::Vector3d c =
        look + dist * Eigen::Vector3d(std::sin(el) * std::cos(az), std::sin(el) * std::sin(az),
                                      std::cos(el));
    const Eigen::Vector3d z = (c - look).normalized();  // photo z: backwards
    Eigen::Vector3d x = Eigen::Vector3d::UnitY().cross(z).normalized();
    Eigen::Vector3d y = z.cross(x);
    const double roll = (60.0 * u01(rng) - 30.0) * M_PI / 180.0;
    const Eigen::Vector3d xr = std::cos(roll) * x + std::sin(roll) * y;
    const Eigen::Vector3d yr = z.cross(xr);
    Eigen::Matrix3d m;
    m.row(0) = xr.transpose();
    m.row(1) = yr.transpose();
    m.row(2) = z.transpose();
    const Eigen::Vector3d angles = OpkFromRotation(m);
    Eop eop;
    eop.omega() = angles[0];
    eop.phi() = angles[1];
    eop.kappa() = angles[2];
    eop[kEopXL] = c.x();
    eop[kEopYL] = c.y();
    eop[kEopZL] = c.z();
    Camera cam(base.name(), base.iop(), eop, base.image_size(), base.pixel_size_mm());
    bool ok = (cam.rotation() - m).norm() < 1e-9;
    for (size_t i = 0; i < points.size() + outline.size() && ok; ++i) {
      const Eigen::Vector3d& p = i < points.size() ? points[i].xyz : outline[i - points.size()];
      PixelPoint px;
      ok = cam.ProjectToPixel(p, &px) == ProjectionStatus::kOk && px.c > 20 && px.r > 20 &&
           px.c < cam.image_size().cols - 21 && px.r < cam.image_size().rows - 21;
    }
    if (!ok) continue;
    char name[32];
    std::snprintf(name, sizeof(name), "%06d", static_cast<int>(stations.cameras.size()));
    cam.set_name(name);
    stations.cameras.push_back(cam);
  }

  TempFolder folder(options.output);
  const std::string dir = folder.path();
  fs::create_directory(dir + "/images");
  std::vector<Observation> obs;
  const auto t0 = std::chrono::steady_clock::now();
  for (size_t s = 0; s < stations.cameras.size(); ++s) {
    Rig one;
    one.cameras = {stations.cameras[s]};
    Renderer renderer(scene, one, options.render);
    SceneState state;
    state.moving_objects = false;
    std::vector<cv::Mat> images;
    renderer.Render(state, static_cast<int64_t>(s), &images);
    WritePng(dir + "/images/" + FrameFileName(static_cast<int64_t>(s)), images[0],
             options.render.format);
    for (const ControlPoint& p : points) {
      PixelPoint px;
      stations.cameras[s].ProjectToPixel(p.xyz, &px);
      Observation o;
      o.camera = static_cast<int>(s);
      o.point = p.name;
      o.measured = stations.cameras[s].PixelToPhoto(px);
      o.sigma_mm = 0.1 * base.pixel_size_mm();
      obs.push_back(o);
    }
    Progress(options.progress ? progress : nullptr, static_cast<int>(s + 1),
             static_cast<int>(stations.cameras.size()),
             std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
  }
  WriteRig(dir + "/rig.yaml", stations);
  WriteControlPoints(dir + "/board_control.csv", points);
  WriteObservations(dir + "/board_observations.csv", stations, obs);
  {
    YAML::Emitter y;
    y << YAML::BeginMap;
    y << YAML::Key << "camera" << YAML::Value;
    Camera truth = base;
    y << YAML::BeginMap << YAML::Key << "name" << YAML::Value << base.name();
    y << YAML::Key << "image_size" << YAML::Value << YAML::Flow << YAML::BeginSeq
      << base.image_size().cols << base.image_size().rows << YAML::EndSeq;
    y << YAML::Key << "pixel_size_mm" << YAML::Value << base.pixel_size_mm();
    y << YAML::Key << "iop" << YAML::Value << YAML::Flow << YAML::BeginMap;
    for (int i = 0; i < kNumIop; ++i) {
      y << YAML::Key << IopName(i) << YAML::Value << YAML::Precision(15) << base.iop()[i];
    }
    y << YAML::EndMap << YAML::EndMap;
    y << YAML::Key << "board" << YAML::Value << YAML::BeginMap;
    y << YAML::Key << "pattern" << YAML::Value
      << (options.pattern == SurfacePattern::kChessboard ? "chessboard" : "circles");
    y << YAML::Key << "board" << YAML::Value
      << (std::to_string(options.board_cols) + "x" + std::to_string(options.board_rows));
    y << YAML::Key << "square_m" << YAML::Value << options.square_m << YAML::EndMap;
    y << YAML::Key << "stations" << YAML::Value << YAML::BeginSeq;
    for (const Camera& c : stations.cameras) {
      y << YAML::BeginMap << YAML::Key << "image" << YAML::Value
        << ("images/" + c.name() + ".png");
      y << YAML::Key << "eop" << YAML::Value << YAML::Flow << YAML::BeginMap;
      for (int i = 0; i < kNumEop; ++i) {
        y << YAML::Key << EopName(i) << YAML::Value << YAML::Precision(15) << c.eop()[i];
      }
      y << YAML::EndMap << YAML::EndMap;
    }
    y << YAML::EndSeq << YAML::EndMap;
    TextFile f(dir, "calib_truth.yaml");
    f.out() << "# True values of the synthetic calibration imagery (frontend/dataset.h)\n"
            << y.c_str() << "\n";
    f.Close();
  }
  folder.Commit();
}

// ---------------------------------------------------------------- recorded datasets

RecordedDatasetSource::RecordedDatasetSource(const std::string& dir)
    : RecordedDatasetSource(dir, Options()) {}

RecordedDatasetSource::RecordedDatasetSource(const std::string& dir, const Options& options)
    : dir_(dir), options_(options) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw InputError(dir, 0, "", "not a dataset folder");
  const std::string meta = dir + "/dataset.yaml";
  YAML::Node root = LoadYamlFile(meta, "cannot open the dataset description");
  if (!root.IsMap() || !root["pixel_format"] || !root["frame_rate_hz"]) {
    throw InputError(meta, 1, "pixel_format", "missing pixel_format or frame_rate_hz");
  }
  try {
    format_ = PixelFormatFromName(root["pixel_format"].as<std::string>());
    frame_rate_hz_ = root["frame_rate_hz"].as<double>();
  } catch (const InputError& e) {
    throw InputError(meta, root["pixel_format"].Mark().line + 1, "pixel_format", e.what());
  } catch (const YAML::Exception& e) {
    throw InputError(meta, e.mark.line + 1, "frame_rate_hz", "not a number");
  }
  RigReadOptions ro;
  ro.require_image_geometry = true;
  rig_ = ReadRigFile(dir + "/rig.yaml", ro).rig;
  CsvReader csv(dir + "/frames.csv");
  csv.RequireColumns({"frame", "t_ns"});
  while (csv.NextRow()) {
    const int64_t f = csv.GetInt("frame");
    if (f < 0) csv.Fail("frame", "must not be negative");
    if (!frame_ids_.empty() && f <= frame_ids_.back()) csv.Fail("frame", "frames must increase");
    frame_ids_.push_back(f);
    t_ns_.push_back(csv.GetInt("t_ns"));
  }
  if (frame_ids_.empty()) throw InputError(dir + "/frames.csv", 0, "", "no frames");
}

std::vector<std::string> RecordedDatasetSource::CameraNames() const {
  std::vector<std::string> names;
  for (const Camera& c : rig_.cameras) names.push_back(c.name());
  return names;
}

std::string RecordedDatasetSource::FramePath(int k, int64_t i) const {
  return dir_ + "/" + rig_.cameras.at(k).name() + "/" + FrameFileName(frame_ids_.at(i));
}

void RecordedDatasetSource::Read(int64_t i, FrameSet* set) const {
  set->index = i;
  set->t_ns = t_ns_.at(i);
  set->frames.resize(rig_.cameras.size());
  for (size_t k = 0; k < rig_.cameras.size(); ++k) {
    const Camera& cam = rig_.cameras[k];
    Frame& f = set->frames[k];
    f.camera = cam.name();
    f.frame_id = frame_ids_[i];
    f.t_ns = t_ns_[i];
    f.format = format_;
    f.image.release();
    const std::string path = FramePath(static_cast<int>(k), i);
    std::error_code ec;
    if (!fs::is_regular_file(path, ec)) {
      if (options_.missing_frame_is_error) {
        throw InputError(path, 0, "", "missing frame file (frame " +
                                          std::to_string(frame_ids_[i]) + " of camera " +
                                          cam.name() + ")");
      }
      f.status = FrameStatus::kMissing;
      continue;
    }
    cv::Mat image = cv::imread(path, cv::IMREAD_UNCHANGED);
    const int channels = format_ == PixelFormat::kRgb8 ? 3 : 1;
    if (image.empty() || image.depth() != CV_8U || image.channels() != channels ||
        image.cols != cam.image_size().cols || image.rows != cam.image_size().rows) {
      if (options_.missing_frame_is_error) {
        throw InputError(path, 0, "",
                         image.empty() ? "cannot read the frame image"
                                       : "the image does not match the rig's image size and "
                                         "the dataset's pixel format " +
                                             std::string(PixelFormatName(format_)));
      }
      f.status = FrameStatus::kError;
      continue;
    }
    if (format_ == PixelFormat::kRgb8) cv::cvtColor(image, image, cv::COLOR_BGR2RGB);
    f.image = image;
    f.status = FrameStatus::kOk;
    f.received_t_ns = std::chrono::duration_cast<std::chrono::nanoseconds>(
                          std::chrono::steady_clock::now().time_since_epoch())
                          .count();
  }
}

bool RecordedDatasetSource::Next(FrameSet* set) {
  if (cursor_ >= num_frames()) {
    if (!options_.loop) return false;
    cursor_ = 0;
  }
  Read(cursor_, set);
  set->index = served_++;
  ++cursor_;
  return true;
}

void RecordedDatasetSource::Seek(int64_t i) {
  if (i < 0 || i >= num_frames()) {
    throw InputError(dir_, 0, "", "frame row " + std::to_string(i) + " is outside the dataset");
  }
  cursor_ = i;
}

}  // namespace collinear
