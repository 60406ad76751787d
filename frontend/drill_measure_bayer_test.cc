// The drill measurement on BayerRG8 frames (issue 5 §3: each reported sigma within 20 % of the
// scatter; the demo serves BayerRG8). The room's drill rendered in-process as RGB8 and mosaicked
// into BayerRG8 the way the virtual rig serves an RGB8 dataset (virtual_rig.h ToSensorFormat:
// one channel per site, the same sensor noise), so that RGB8 and Bayer see the same scene and
// noise and differ only by the mosaic. Per grey conversion: the axis samples' distance from the
// imaged true axis, the edge samples along it, the per-view tilt of the axis samples against the
// true line (what sends the tip, 0.3 m out, off) and the tips of two-camera drill adjustments.
// "rgb": the RGB8 frame's RGB2GRAY; "bilinear": the tracker's grey of a BayerRG8 frame
// (cv::COLOR_BayerBG2RGB, RGB2GRAY); "edge_aware": cv::COLOR_BayerBG2RGB_EA; "raw": the bilinear
// grey with the raw mosaic given to MeasureDrill (its silhouettes on the raw sites, per colour).
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <iostream>
#include <fstream>
#include <map>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "estimation/bwb_model.h"
#include "estimation/drill_adjustment.h"
#include "estimation/errors.h"
#include "estimation/rig_io.h"
#include "frontend/drill_measure.h"
#include "frontend/renderer.h"
#include "frontend/scene.h"
#include "frontend/virtual_rig.h"
#include "tests/drill_fixtures.h"
#include "tests/drill_poses.h"
#include "tests/test_support.h"

namespace collinear {
namespace {

using Vec2 = Eigen::Vector2d;

using testing::ToIdeal;

// Errors of one grey conversion over all views.
struct Stats {
  int views = 0, measured = 0;
  double ss_axis = 0, ss_axis_z = 0;
  int n_axis = 0;
  double ss_edge = 0, ss_edge_z = 0;
  int n_edge = 0;
  // The chuck's silhouette half-widths (DrillAxisSample::half_width_px) against the truth
  // (testing::TrueHalfWidth): sum of errors, squared errors (px) and squared error / sigma.
  double sum_width = 0, ss_width = 0, ss_width_z = 0, ss_width_rel = 0;
  int n_width = 0;
  double ss_tilt_mrad = 0;  // per view: the axis samples' slope against the true line, mrad
  double ss_tilt_z = 0;     // the slope / its sigma from the samples' sigmas
  int n_tilt = 0;
  // Two-camera adjustments' tips: squared error per axis, squared error / variance per axis.
  double tip_ss[3] = {0, 0, 0}, tip_z[3] = {0, 0, 0};
  int n_tip = 0;
  double AxisRms() const { return std::sqrt(ss_axis / std::max(1, n_axis)); }
  double AxisZ() const { return std::sqrt(ss_axis_z / std::max(1, n_axis)); }
  double EdgeRms() const { return std::sqrt(ss_edge / std::max(1, n_edge)); }
  double EdgeZ() const { return std::sqrt(ss_edge_z / std::max(1, n_edge)); }
  double WidthRms() const { return std::sqrt(ss_width / std::max(1, n_width)); }
  double WidthBias() const { return sum_width / std::max(1, n_width); }
  double WidthZ() const { return std::sqrt(ss_width_z / std::max(1, n_width)); }
  double WidthRelRms() const { return std::sqrt(ss_width_rel / std::max(1, n_width)); }
  double TiltRms() const { return std::sqrt(ss_tilt_mrad / std::max(1, n_tilt)); }
  double TiltZ() const { return std::sqrt(ss_tilt_z / std::max(1, n_tilt)); }
  double TipRmseMm() const {
    return 1e3 * std::sqrt((tip_ss[0] + tip_ss[1] + tip_ss[2]) / std::max(1, n_tip));
  }
  double TipZ(int i) const { return std::sqrt(tip_z[i] / std::max(1, n_tip)); }
  // The edge samples' errors along the imaged axis split by (a) edge kind 0..3, (b) the imaged
  // axis's angle to the pixel grid (0-15, 15-30, 30-45 deg off a row or column: the edge's
  // orientation against the Bayer grid), (c) the sample's sigma (< 0.05, 0.05-0.1, 0.1-0.2,
  // 0.2-0.4, >= 0.4 px), (d) the axis's angle to the image rows (0-30, 30-60, 60-90 deg):
  // sum of errors (px), squared errors, squared error / sigma^2, count.
  struct Bin {
    double sum = 0, ss = 0, ssz = 0;
    int n = 0;
    void Add(double e, double sigma) {
      sum += e, ss += e * e, ssz += (e / sigma) * (e / sigma), ++n;
    }
    std::string Str() const {
      std::ostringstream o;
      const int m = std::max(1, n);
      o << n << ": rms " << std::sqrt(ss / m) << " bias " << sum / m << " z "
        << std::sqrt(ssz / m);
      return o.str();
    }
  };
  Bin edge_kind[4], edge_grid[3], edge_sigma[5], edge_rows[3];
};

// The grey image of a BGR frame by method (see the top), and the mosaic MeasureDrill is to read
// (empty unless "raw").
void GreyOf(const cv::Mat& bgr, const std::string& method, cv::Mat* grey, cv::Mat* mosaic) {
  mosaic->release();
  if (method == "rgb") {
    cv::cvtColor(bgr, *grey, cv::COLOR_BGR2GRAY);
    return;
  }
  const cv::Mat bayer = ToSensorFormat(bgr, PixelFormat::kBayerRg8);
  cv::Mat rgb;
  if (method == "edge_aware") {
    cv::cvtColor(bayer, rgb, cv::COLOR_BayerBG2RGB_EA);
  } else if (method == "bilinear" || method == "raw") {
    cv::cvtColor(bayer, rgb, cv::COLOR_BayerBG2RGB);
  } else {
    FAIL() << "unknown method " << method;
  }
  cv::cvtColor(rgb, *grey, cv::COLOR_RGB2GRAY);
  if (method == "raw") *mosaic = bayer;
}

std::vector<std::string> MethodsFromEnv(std::vector<std::string> methods) {
  const char* m = std::getenv("BAYER_METHODS");
  if (m == nullptr) return methods;
  methods.clear();
  std::stringstream s(m);
  for (std::string x; std::getline(s, x, ',');) methods.push_back(x);
  return methods;
}

class DrillMeasureBayerTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    scene_ = new Scene(ReadScene(testing::ConfigPath("scenes/room.yaml")));
    scene_->occluders.clear();
    rig_ = new Rig(ReadRig(testing::ConfigPath("room_rig.yaml")));
    RenderOptions ropt;
    ropt.format = PixelFormat::kRgb8;  // with the default sensor noise, per channel
    renderer_ = new Renderer(*scene_, *rig_, ropt);
    ropt.read_noise_dn = 0.0;
    ropt.shot_noise_gain = 0.0;
    clean_renderer_ = new Renderer(*scene_, *rig_, ropt);
  }
  static void TearDownTestSuite() {
    delete clean_renderer_;
    delete renderer_;
    delete rig_;
    delete scene_;
  }

  static SceneState RandomPose(std::mt19937* rng) {
    return testing::RandomDrillPose(*scene_, rng);
  }

  // The chuck's stripes unoccluded and not end-on in camera k.
  static bool Measurable(int k, const SceneState& state) {
    const Camera& cam = rig_->cameras[k];
    PixelPoint c;
    if (cam.ProjectToPixel(state.target.position, &c) != ProjectionStatus::kOk) return false;
    if (c.c < 60 || c.r < 60 || c.c > cam.image_size().cols - 60 ||
        c.r > cam.image_size().rows - 60) {
      return false;
    }
    const Eigen::Vector3d v = (cam.center() - state.target.position).normalized();
    const double cos_view = v.dot(state.target.direction);
    if (std::sqrt(1 - cos_view * cos_view) < 0.4) return false;
    const Eigen::Vector3d nn = (v - cos_view * state.target.direction).normalized();
    for (double s : {0.0, -0.5, 0.5}) {
      PixelPoint p;
      const Eigen::Vector3d E = state.target.position +
                                s * scene_->drill.stripe_width_m * state.target.direction +
                                0.9 * scene_->drill.bwb_radius_m * nn;
      if (cam.ProjectToPixel(E, &p) != ProjectionStatus::kOk) return false;
      const RayHit hit = renderer_->CastPixel(k, p, state);
      if (!hit.hit || hit.shape != "bwb") return false;
    }
    return true;
  }

  // The guess: the true projection moved by 4 px and turned by 5 deg (the tracker's guesses come
  // from the previous fix).
  static DrillImageGuess Perturbed(const Camera& cam, const SceneState& state, std::mt19937* rng) {
    return testing::PerturbedGuess(cam, state, rng, 4.0, 5.0, true);
  }

  // One view's samples against the truth.
  static void AddView(const Camera& cam, const SceneState& state, const DrillImageObservation& obs,
                      Stats* st) {
    const Eigen::Vector3d C = state.target.position, a = state.target.direction;
    PixelPoint p0, p1;
    cam.ProjectToPixel(C, &p0);
    cam.ProjectToPixel(C + 0.1 * a, &p1);
    const Vec2 lp = ToIdeal(cam, p0), ld = (ToIdeal(cam, p1) - lp).normalized();
    const Vec2 normal(-ld.y(), ld.x());
    // Slope of the axis samples' errors along the line (weighted least squares).
    double sw = 0, ss = 0, se = 0, sss = 0, sse = 0;
    for (const DrillAxisSample& s : obs.axis) {
      const Vec2 q = ToIdeal(cam, s.pixel);
      const double e = normal.dot(q - lp), along = ld.dot(q - lp);
      st->ss_axis += e * e;
      st->ss_axis_z += (e / s.sigma_px) * (e / s.sigma_px);
      ++st->n_axis;
      if (s.half_width_px > 0.0) {
        const double truth = testing::TrueHalfWidth(cam, C, a, s.radius_m, s.pixel, obs.axis_dc,
                                                    obs.axis_dr);
        if (std::isfinite(truth)) {
          const double ew = s.half_width_px - truth;
          st->sum_width += ew;
          st->ss_width += ew * ew;
          st->ss_width_z += (ew / s.half_width_sigma_px) * (ew / s.half_width_sigma_px);
          st->ss_width_rel += (ew / truth) * (ew / truth);
          ++st->n_width;
        }
      }
      const double w = 1.0 / (s.sigma_px * s.sigma_px);
      sw += w, ss += w * along, se += w * e, sss += w * along * along, sse += w * along * e;
    }
    const double det = sw * sss - ss * ss;
    if (obs.axis.size() >= 3 && det > 0) {
      const double slope = (sw * sse - ss * se) / det;
      st->ss_tilt_mrad += 1e6 * slope * slope;
      st->ss_tilt_z += slope * slope / (sw / det);
      ++st->n_tilt;
    }
    const Eigen::Vector3d v = cam.center() - C;
    const Eigen::Vector3d nn = (v - v.dot(a) * a).normalized();
    for (const DrillEdgeSample& s : obs.edges) {
      const Eigen::Vector3d E =
          C + (s.edge - 1.5) * scene_->drill.stripe_width_m * a + scene_->drill.bwb_radius_m * nn;
      PixelPoint e, e2;
      cam.ProjectToPixel(E, &e);
      cam.ProjectToPixel(E + 0.001 * a, &e2);
      const Vec2 dir = Vec2(e2.c - e.c, e2.r - e.r).normalized();
      const double along = Vec2(s.pixel.c - e.c, s.pixel.r - e.r).dot(dir);
      st->ss_edge += along * along;
      st->ss_edge_z += (along / s.sigma_px) * (along / s.sigma_px);
      ++st->n_edge;
      const double deg = std::atan2(std::abs(ld.y()), std::abs(ld.x())) * 180.0 / M_PI;  // 0-90
      const double off_grid = std::min(deg, 90.0 - deg);                                 // 0-45
      st->edge_kind[std::clamp(s.edge, 0, 3)].Add(along, s.sigma_px);
      st->edge_grid[std::min(2, static_cast<int>(off_grid / 15.0))].Add(along, s.sigma_px);
      st->edge_rows[std::min(2, static_cast<int>(deg / 30.0))].Add(along, s.sigma_px);
      const int sb = s.sigma_px < 0.05 ? 0 : s.sigma_px < 0.1 ? 1 : s.sigma_px < 0.2 ? 2
                     : s.sigma_px < 0.4 ? 3 : 4;
      st->edge_sigma[sb].Add(along, s.sigma_px);
    }
  }

  // Renders poses, measures every measurable view with each conversion and adjusts every pair
  // of measured cameras. "rgb" is the RGB8 frame's RGB2GRAY.
  static std::map<std::string, Stats> Run(int poses, uint32_t seed,
                                          const std::vector<std::string>& methods, bool clean) {
    std::mt19937 rng(seed);
    std::map<std::string, Stats> out;
    DrillAdjustmentOptions aopt;
    aopt.geometry.radius_m = scene_->drill.bwb_radius_m;
    aopt.geometry.stripe_width_m = scene_->drill.stripe_width_m;
    aopt.geometry.bit_length_m = scene_->drill.bit_length_m;
    const int nc = static_cast<int>(rig_->cameras.size());
    for (int pose = 0; pose < poses; ++pose) {
      const SceneState state = RandomPose(&rng);
      std::vector<int> cams;
      for (int k = 0; k < nc; ++k) {
        if (Measurable(k, state)) cams.push_back(k);
      }
      if (cams.size() < 2) {
        --pose;  // a pose with fewer than two measurable cameras is drawn again
        continue;
      }
      std::vector<cv::Mat> images;
      (clean ? clean_renderer_ : renderer_)->Render(state, 1000 + pose, &images);
      std::vector<DrillImageGuess> guesses;
      for (int k : cams) guesses.push_back(Perturbed(rig_->cameras[k], state, &rng));
      for (const std::string& method : methods) {
        Stats& st = out[method];
        std::vector<DrillImageObservation> obs;
        for (size_t i = 0; i < cams.size(); ++i) {
          const int k = cams[i];
          cv::Mat bgr, grey, mosaic;
          cv::cvtColor(images[k], bgr, cv::COLOR_RGB2BGR);
          GreyOf(bgr, method, &grey, &mosaic);
          ++st.views;
          DrillImageObservation o;
          std::string why;
          if (!MeasureDrill(grey, rig_->cameras[k], k, scene_->drill, guesses[i],
                            DrillMeasureOptions(), &o, &why, nullptr,
                            mosaic.empty() ? nullptr : &mosaic)) {
            if (std::getenv("BAYER_DEBUG")) {
              std::cout << method << " pose " << pose << " cam " << k << ": " << why << "\n";
            }
            continue;
          }
          ++st.measured;
          AddView(rig_->cameras[k], state, o, &st);
          obs.push_back(o);
        }
        const Eigen::Vector3d C = state.target.position, a = state.target.direction;
        const Eigen::Vector3d tip = C + scene_->drill.bit_length_m * a;
        for (size_t i = 0; i < obs.size(); ++i) {
          for (size_t j = i + 1; j < obs.size(); ++j) {
            DrillAdjustmentResult r;
            try {
              r = AdjustDrill(*rig_, {obs[i], obs[j]}, C + Eigen::Vector3d(0.02, -0.02, 0.02),
                              (a + 0.1 * a.cross(Eigen::Vector3d::UnitZ()).normalized())
                                  .normalized(),
                              aopt);
            } catch (const GeometryError&) {
              continue;
            }
            if (r.num_cameras_used() != 2) continue;
            const Eigen::Vector3d e = r.tip - tip;
            for (int c = 0; c < 3; ++c) {
              st.tip_ss[c] += e[c] * e[c];
              st.tip_z[c] += e[c] * e[c] / r.tip_covariance(c, c);
            }
            ++st.n_tip;
          }
        }
      }
    }
    for (const auto& [m, st] : out) {
      std::cout << m << ": views " << st.views << " measured " << st.measured << "; axis "
                << st.AxisRms() << " px (z " << st.AxisZ() << "), edges " << st.EdgeRms()
                << " px (z " << st.EdgeZ() << "), line tilt " << st.TiltRms() << " mrad rms (z "
                << st.TiltZ() << "); 2-camera tips " << st.n_tip << ": " << st.TipRmseMm()
                << " mm, rms(err/sigma) " << st.TipZ(0) << " / " << st.TipZ(1) << " / "
                << st.TipZ(2) << "\n";
    }
    return out;
  }

  static Scene* scene_;
  static Rig* rig_;
  static Renderer* renderer_;
  static Renderer* clean_renderer_;
};

Scene* DrillMeasureBayerTest::scene_ = nullptr;
Rig* DrillMeasureBayerTest::rig_ = nullptr;
Renderer* DrillMeasureBayerTest::renderer_ = nullptr;
Renderer* DrillMeasureBayerTest::clean_renderer_ = nullptr;

// A recorded dataset's truth.csv: per frame the BWB centre (X, Y, Z) and the unit axis (dir_*).
std::map<int, std::pair<Eigen::Vector3d, Eigen::Vector3d>> ReadTruth(const std::string& dir) {
  std::map<int, std::pair<Eigen::Vector3d, Eigen::Vector3d>> truth;
  std::ifstream f(dir + "/truth.csv");
  std::string line;
  std::getline(f, line);
  std::vector<std::string> head;
  {
    std::stringstream s(line);
    for (std::string x; std::getline(s, x, ',');) head.push_back(x);
  }
  while (std::getline(f, line)) {
    std::stringstream s(line);
    std::map<std::string, double> v;
    int i = 0;
    for (std::string x; std::getline(s, x, ','); ++i) v[head[i]] = x.empty() ? NAN : std::stod(x);
    truth[static_cast<int>(v["frame"])] = {Eigen::Vector3d(v["X"], v["Y"], v["Z"]),
                                           Eigen::Vector3d(v["dir_X"], v["dir_Y"], v["dir_Z"])};
  }
  return truth;
}

// A recorded RGB8 dataset (truth.csv, truth_2d.csv): every visible view measured from its true
// pose's guess, RGB8 and mosaicked, per camera.
// A diagnostic, not run by ctest (--gtest_also_run_disabled_tests BAYER_DATASET=DIR).
TEST_F(DrillMeasureBayerTest, DISABLED_DatasetExperiment) {
  const char* dir = std::getenv("BAYER_DATASET");
  ASSERT_NE(dir, nullptr) << "set BAYER_DATASET=DIR (an RGB8 room dataset)";
  const Rig rig = ReadRig(std::string(dir) + "/rig.yaml");
  const std::map<int, std::pair<Eigen::Vector3d, Eigen::Vector3d>> truth = ReadTruth(dir);
  const std::vector<std::string> methods = MethodsFromEnv({"rgb", "bilinear", "raw"});
  std::mt19937 rng(1);
  std::map<std::string, Stats> st;  // method/camera
  for (const auto& [frame, pose] : truth) {
    SceneState state;
    state.target.position = pose.first;
    state.target.direction = pose.second;
    for (int k = 0; k < static_cast<int>(rig.cameras.size()); ++k) {
      const Camera& cam = rig.cameras[k];
      char name[64];
      std::snprintf(name, sizeof(name), "/%s/%06d.png", cam.name().c_str(), frame);
      const cv::Mat bgr = cv::imread(std::string(dir) + name, cv::IMREAD_COLOR);
      if (bgr.empty()) continue;
      const DrillImageGuess guess = Perturbed(cam, state, &rng);
      for (const std::string& method : methods) {
        cv::Mat grey, mosaic;
        GreyOf(bgr, method, &grey, &mosaic);
        for (const std::string& key : {method + "/" + cam.name(), method + "/all"}) ++st[key].views;
        DrillImageObservation o;
        std::string why;
        if (!MeasureDrill(grey, cam, k, scene_->drill, guess, DrillMeasureOptions(), &o, &why,
                          nullptr, mosaic.empty() ? nullptr : &mosaic)) {
          continue;
        }
        for (const std::string& key : {method + "/" + cam.name(), method + "/all"}) {
          ++st[key].measured;
          AddView(cam, state, o, &st[key]);
        }
        if (const char* from = std::getenv("BAYER_PRINT_FROM"); from && frame >= std::atoi(from)) {
          Stats one;
          AddView(cam, state, o, &one);
          std::cout << "frame " << frame << " " << cam.name() << " " << method << " tilt "
                    << one.TiltRms() << " mrad z " << one.TiltZ() << " axis " << one.AxisRms()
                    << " edges " << one.EdgeRms() << " px width " << one.WidthBias() << " z "
                    << one.WidthZ() << " rel " << one.WidthRelRms() << " dir " << o.axis_dc << " "
                    << o.axis_dr << " n " << o.axis.size() << "\n";
        }
      }
    }
  }
  for (const auto& [key, s] : st) {
    std::cout << key << ": views " << s.views << " measured " << s.measured << "; axis "
              << s.AxisRms() << " px (z " << s.AxisZ() << "), edges " << s.EdgeRms() << " px (z "
              << s.EdgeZ() << "), line tilt " << s.TiltRms() << " mrad rms (z " << s.TiltZ()
              << "), widths " << s.n_width << ": " << s.WidthRms() << " px rms (bias "
              << s.WidthBias() << ", rel " << s.WidthRelRms() << ", z " << s.WidthZ() << ")\n";
    if (key.size() < 4 || key.substr(key.size() - 4) != "/all") continue;
    for (int i = 0; i < 4; ++i) std::cout << "  edge kind " << i << " " << s.edge_kind[i].Str() << "\n";
    for (int i = 0; i < 3; ++i) {
      std::cout << "  axis " << 15 * i << "-" << 15 * (i + 1) << " deg off the grid "
                << s.edge_grid[i].Str() << "\n";
    }
    for (int i = 0; i < 3; ++i) {
      std::cout << "  axis " << 30 * i << "-" << 30 * (i + 1) << " deg to the rows "
                << s.edge_rows[i].Str() << "\n";
    }
    for (int i = 0; i < 5; ++i) std::cout << "  sigma bin " << i << " " << s.edge_sigma[i].Str() << "\n";
  }
}

// The tracker's matched BWB centres against the truth (a diagnostic, not run by ctest):
// BAYER_CENTRES=CSV (frame,camera,c,r,group from a track's output) and BAYER_DATASET=DIR
// (truth.csv, rig.yaml). The error of each match from the projected apparent centre
// (ApparentBwbCentre, BwbModelOptions' default k r), along and across the imaged axis, px.
TEST_F(DrillMeasureBayerTest, DISABLED_CentreExperiment) {
  const char* dir = std::getenv("BAYER_DATASET");
  const char* csv = std::getenv("BAYER_CENTRES");
  ASSERT_TRUE(dir != nullptr && csv != nullptr) << "set BAYER_DATASET and BAYER_CENTRES";
  const Rig rig = ReadRig(std::string(dir) + "/rig.yaml");
  const std::map<int, std::pair<Eigen::Vector3d, Eigen::Vector3d>> truth = ReadTruth(dir);
  const double offset_m = BwbModelOptions().offset_m();
  struct Acc {
    double ss_along = 0, ss_across = 0, sum_along = 0;
    std::vector<double> abs_along, abs_across;
  };
  std::map<std::string, Acc> acc;
  std::ifstream f(csv);
  std::string line;
  while (std::getline(f, line)) {
    std::stringstream s(line);
    std::string fs, cam_name, cs, rs, group;
    std::getline(s, fs, ',');
    std::getline(s, cam_name, ',');
    std::getline(s, cs, ',');
    std::getline(s, rs, ',');
    std::getline(s, group, ',');
    const auto t = truth.find(std::stoi(fs));
    const int k = rig.FindCamera(cam_name);
    if (t == truth.end() || k < 0) continue;
    const Camera* cam = &rig.cameras[k];
    const Eigen::Vector3d C = t->second.first, a = t->second.second;
    const Eigen::Vector3d X = ApparentBwbCentre(C, a, cam->center(), offset_m);
    PixelPoint px, p0, p1;
    if (cam->ProjectToPixel(X, &px) != ProjectionStatus::kOk ||
        cam->ProjectToPixel(C, &p0) != ProjectionStatus::kOk ||
        cam->ProjectToPixel(C + 0.1 * a, &p1) != ProjectionStatus::kOk) {
      continue;
    }
    const Vec2 u = Vec2(p1.c - p0.c, p1.r - p0.r).normalized();
    const Vec2 e(std::stod(cs) - px.c, std::stod(rs) - px.r);
    const double along = u.dot(e), across = u.x() * e.y() - u.y() * e.x();
    for (const std::string& g : {group, group.substr(0, group.find('/')), std::string("all")}) {
      Acc& A = acc[g];
      A.ss_along += along * along, A.ss_across += across * across, A.sum_along += along;
      A.abs_along.push_back(std::abs(along)), A.abs_across.push_back(std::abs(across));
    }
  }
  for (auto& [g, A] : acc) {
    const int n = static_cast<int>(A.abs_along.size());
    std::sort(A.abs_along.begin(), A.abs_along.end());
    std::sort(A.abs_across.begin(), A.abs_across.end());
    std::cout << g << " n " << n << ": along rms " << std::sqrt(A.ss_along / n) << " mean "
              << A.sum_along / n << " median|.| " << A.abs_along[n / 2] << "; across rms "
              << std::sqrt(A.ss_across / n) << " median|.| " << A.abs_across[n / 2] << "\n";
  }
}

// A diagnostic, not run by ctest (--gtest_also_run_disabled_tests, BAYER_POSES, BAYER_CLEAN,
// BAYER_METHODS).
TEST_F(DrillMeasureBayerTest, DISABLED_Experiment) {
  const char* n = std::getenv("BAYER_POSES");
  Run(n ? std::atoi(n) : 30, 21, MethodsFromEnv({"rgb", "bilinear", "edge_aware", "raw"}),
      std::getenv("BAYER_CLEAN") != nullptr);
}

TEST_F(DrillMeasureBayerTest, RawSilhouettesRemoveTheDemosaicError) {
  // Noise-free renders: what is left is the measurement's own (model) error and the
  // demosaicing's.
  const std::map<std::string, Stats> r = Run(10, 21, {"rgb", "bilinear", "raw"}, true);
  const Stats &rgb = r.at("rgb"), &bilinear = r.at("bilinear"), &raw = r.at("raw");
  ASSERT_GE(rgb.views, 20);
  EXPECT_GE(raw.measured, 0.8 * raw.views);
  // The demosaiced grey's error is real (MEASURED), and the raw sites' is the RGB8 frame's.
  EXPECT_GT(bilinear.AxisRms(), 1.4 * rgb.AxisRms());
  EXPECT_LT(raw.AxisRms(), 1.2 * rgb.AxisRms());
  EXPECT_LT(raw.AxisRms(), 0.065);
  EXPECT_LT(raw.TiltRms(), 1.25 * rgb.TiltRms());
  EXPECT_LT(raw.TipRmseMm(), 1.25 * rgb.TipRmseMm());
}

TEST_F(DrillMeasureBayerTest, MosaicOfAnotherSizeIsRefused) {
  const Camera& cam = rig_->cameras[1];
  DrillImageGuess guess;
  ASSERT_TRUE(GuessFromPose(cam, Eigen::Vector3d(149.85, 246.75, 351.4),
                            Eigen::Vector3d(0.66, 0.74, -0.15).normalized(), &guess));
  const cv::Mat grey(cam.image_size().rows, cam.image_size().cols, CV_8UC1, cv::Scalar(0));
  const cv::Mat small(100, 100, CV_8UC1, cv::Scalar(0));
  DrillImageObservation obs;
  std::string why;
  EXPECT_FALSE(MeasureDrill(grey, cam, 1, scene_->drill, guess, DrillMeasureOptions(), &obs, &why,
                            nullptr, &small));
  EXPECT_NE(why.find("Bayer mosaic"), std::string::npos) << why;
}

}  // namespace
}  // namespace collinear
