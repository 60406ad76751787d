// MeasureDrill on the room's drill rendered in-process, against the true projections: the axis
// samples' distance from the imaged true axis (C + s a through the camera), the edge samples vs
// the projection of E_j = C + s_j a + r n, from guesses 8 px and 10 deg off; rejection of
// end-on and body-occluded views; the sigmas against the scatter.
#include "frontend/drill_measure.h"

#include <gtest/gtest.h>

#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>

#include <cmath>
#include <cstdlib>
#include <limits>
#include <iostream>
#include <memory>
#include <random>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "estimation/drill_adjustment.h"
#include "estimation/errors.h"
#include "estimation/rig_io.h"
#include "frontend/rendered_sets.h"
#include "frontend/renderer.h"
#include "frontend/scene.h"
#include "frontend/trajectory.h"
#include "tests/drill_fixtures.h"
#include "tests/drill_poses.h"
#include "tests/test_support.h"

namespace collinear {
namespace {

using Vec2 = Eigen::Vector2d;

using testing::ToIdeal;

// The truth of one view.
struct TrueView {
  Vec2 line_point, line_dir;  // the imaged axis in ideal pixels
  PixelPoint edge[4];         // projections of E_j, distorted px
  Vec2 edge_dir[4];           // the imaged axis direction at E_j, distorted px
  double view_cos = 0;        // (O - C) . a / |O - C|
};

TrueView Truth(const Camera& cam, const DrillParams& drill, const Eigen::Vector3d& C,
               const Eigen::Vector3d& a) {
  TrueView t;
  PixelPoint p0, p1;
  cam.ProjectToPixel(C, &p0);
  cam.ProjectToPixel(C + 0.1 * a, &p1);
  t.line_point = ToIdeal(cam, p0);
  t.line_dir = (ToIdeal(cam, p1) - t.line_point).normalized();
  const Eigen::Vector3d v = cam.center() - C;
  t.view_cos = v.normalized().dot(a);
  const Eigen::Vector3d nn = (v - v.dot(a) * a).normalized();
  const double s[4] = {-1.5, -0.5, 0.5, 1.5};
  for (int j = 0; j < 4; ++j) {
    const Eigen::Vector3d E = C + s[j] * drill.stripe_width_m * a + drill.bwb_radius_m * nn;
    PixelPoint e, e2;
    cam.ProjectToPixel(E, &t.edge[j]);
    cam.ProjectToPixel(E + 0.001 * a, &e2);
    t.edge_dir[j] = Vec2(e2.c - t.edge[j].c, e2.r - t.edge[j].r).normalized();
  }
  return t;
}

struct Errors {
  double ss_axis = 0, ss_axis_z = 0;
  int n_axis = 0;
  double ss_edge = 0, ss_edge_z = 0, ss_edge_across = 0;
  int n_edge = 0;
  int n_edge03 = 0;
  double max_axis = 0, max_edge = 0;
  double ss_part[4] = {0, 0, 0, 0};
  int n_part[4] = {0, 0, 0, 0};
  int measured = 0, rejected = 0;
  // Silhouette half-widths: error sum, squares and normalised squares per part.
  double sum_width[4] = {0, 0, 0, 0}, ss_width[4] = {0, 0, 0, 0}, ss_width_z[4] = {0, 0, 0, 0};
  double ss_width_rel[4] = {0, 0, 0, 0};
  int n_width[4] = {0, 0, 0, 0};
  void Add(const Camera& cam, const TrueView& t, const DrillImageObservation& obs,
           const Eigen::Vector3d& C, const Eigen::Vector3d& a) {
    ++measured;
    for (const DrillAxisSample& s : obs.axis) {
      if (!(s.half_width_px > 0)) continue;
      const double truth =
          testing::TrueHalfWidth(cam, C, a, s.radius_m, s.pixel, obs.axis_dc, obs.axis_dr);
      if (!std::isfinite(truth)) continue;
      const int i = static_cast<int>(s.part);
      const double e = s.half_width_px - truth;
      if (std::getenv("DRILL_WIDTH_DEBUG")) {
        std::cout << "  width part " << i << " truth " << truth << " err " << e << " sigma "
                  << s.half_width_sigma_px << " view_cos " << t.view_cos << "\n";
      }
      sum_width[i] += e;
      ss_width[i] += e * e;
      ss_width_z[i] += (e / s.half_width_sigma_px) * (e / s.half_width_sigma_px);
      ss_width_rel[i] += (e / truth) * (e / truth);
      ++n_width[i];
    }
    const Vec2 normal(-t.line_dir.y(), t.line_dir.x());
    for (const DrillAxisSample& s : obs.axis) {
      const double e = normal.dot(ToIdeal(cam, s.pixel) - t.line_point);
      ss_axis += e * e;
      ss_axis_z += (e / s.sigma_px) * (e / s.sigma_px);
      max_axis = std::max(max_axis, std::abs(e));
      ++n_axis;
      ss_part[static_cast<int>(s.part)] += e * e;
      ++n_part[static_cast<int>(s.part)];
      if (std::getenv("DRILL_DEBUG") && std::abs(e) > 0.3) {
        std::cout << "  axis part " << static_cast<int>(s.part) << " at " << s.pixel.c << ","
                  << s.pixel.r << " err " << e << " sigma " << s.sigma_px << "\n";
      }
    }
    for (const DrillEdgeSample& s : obs.edges) {
      const Vec2 d(s.pixel.c - t.edge[s.edge].c, s.pixel.r - t.edge[s.edge].r);
      const double along = d.dot(t.edge_dir[s.edge]);
      const double across = d.dot(Vec2(-t.edge_dir[s.edge].y(), t.edge_dir[s.edge].x()));
      ss_edge += along * along;
      ss_edge_z += (along / s.sigma_px) * (along / s.sigma_px);
      ss_edge_across += across * across;
      max_edge = std::max(max_edge, std::abs(along));
      ++n_edge;
      n_edge03 += s.edge == 0 || s.edge == 3;
      if (std::getenv("DRILL_DEBUG") && std::abs(along) > 0.15) {
        std::cout << "  edge " << s.edge << " err " << along << " sigma " << s.sigma_px
                  << " view_cos " << t.view_cos << "\n";
      }
    }
  }
  double PartRms(DrillPart p) const {
    const int i = static_cast<int>(p);
    return std::sqrt(ss_part[i] / std::max(1, n_part[i]));
  }
  double AxisRms() const { return std::sqrt(ss_axis / std::max(1, n_axis)); }
  double AxisZ() const { return std::sqrt(ss_axis_z / std::max(1, n_axis)); }
  double EdgeRms() const { return std::sqrt(ss_edge / std::max(1, n_edge)); }
  double EdgeZ() const { return std::sqrt(ss_edge_z / std::max(1, n_edge)); }
  double EdgeAcrossRms() const { return std::sqrt(ss_edge_across / std::max(1, n_edge)); }
};

class DrillMeasureTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    scene_ = new Scene(ReadScene(testing::ConfigPath("scenes/room.yaml")));
    scene_->occluders.clear();
    rig_ = new Rig(ReadRig(testing::ConfigPath("room_rig.yaml")));
    RenderOptions ropt;  // Mono8 with the default sensor noise
    renderer_ = new Renderer(*scene_, *rig_, ropt);
  }
  static void TearDownTestSuite() {
    delete renderer_;
    delete rig_;
    delete scene_;
  }

  // Random poses inside the tracking volume, bit tilted 10-80 deg from the vertical.
  static SceneState RandomPose(std::mt19937* rng) {
    return testing::RandomDrillPose(*scene_, rng);
  }

  // The guess: the true projection moved by 8 px and the direction turned by 10 deg.
  static DrillImageGuess Perturbed(const Camera& cam, const SceneState& state, std::mt19937* rng,
                                   bool with_sin_view) {
    return testing::PerturbedGuess(cam, state, rng, 8.0, 10.0, with_sin_view);
  }

  // Whether the chuck's stripes face the camera unoccluded: the rays through the true E_1, E_2
  // and the centre's projection hit the chuck, and the view is not end-on.
  static bool Measurable(int k, const SceneState& state, const TrueView& t) {
    const Camera& cam = rig_->cameras[k];
    PixelPoint c;
    if (cam.ProjectToPixel(state.target.position, &c) != ProjectionStatus::kOk) return false;
    if (c.c < 60 || c.r < 60 || c.c > cam.image_size().cols - 60 ||
        c.r > cam.image_size().rows - 60) {
      return false;
    }
    if (std::sqrt(1 - t.view_cos * t.view_cos) < 0.4) return false;
    for (const PixelPoint& p : {c, t.edge[1], t.edge[2]}) {
      // Half a pixel towards the centre, so the ray is on the chuck, not its silhouette.
      const RayHit hit = renderer_->CastPixel(k, p, state);
      if (!hit.hit || hit.shape != "bwb") return false;
    }
    return true;
  }

  static Scene* scene_;
  static Rig* rig_;
  static Renderer* renderer_;
};

Scene* DrillMeasureTest::scene_ = nullptr;
Rig* DrillMeasureTest::rig_ = nullptr;
Renderer* DrillMeasureTest::renderer_ = nullptr;

TEST_F(DrillMeasureTest, OptionsCheckNamesTheField) {
  DrillMeasureOptions o;
  std::string error;
  EXPECT_TRUE(o.Check(&error)) << error;
  o.num_lateral_profiles = 2;
  EXPECT_FALSE(o.Check(&error));
  EXPECT_NE(error.find("num_lateral_profiles"), std::string::npos) << error;
}

TEST_F(DrillMeasureTest, RandomPosesFromPerturbedGuessesMatchTheTrueProjections) {
  std::mt19937 rng(5);
  DrillMeasureOptions options;
  Errors err;
  int views = 0;
  int view_side_right = 0, view_side_known = 0;
  // The stripe edges' tilt about the expected one (DrillMeasureStats::edge_tilt_rad): on right
  // lines it is noise (the expectation, from the camera alone, is up to 4 deg off the line's
  // normal in the room's corners).
  double ss_tilt_z = 0.0, max_tilt_rad = 0.0;
  for (int pose = 0; pose < 12; ++pose) {
    const SceneState state = RandomPose(&rng);
    std::vector<cv::Mat> images;
    renderer_->Render(state, pose, &images);
    for (int k = 0; k < static_cast<int>(rig_->cameras.size()); ++k) {
      const Camera& cam = rig_->cameras[k];
      const TrueView t = Truth(cam, scene_->drill, state.target.position, state.target.direction);
      if (!Measurable(k, state, t)) continue;
      ++views;
      const DrillImageGuess guess = Perturbed(cam, state, &rng, /*with_sin_view=*/pose % 2 == 0);
      DrillImageObservation obs;
      DrillMeasureStats stats;
      std::string why;
      if (!MeasureDrill(images[k], cam, k, scene_->drill, guess, options, &obs, &why, &stats)) {
        ++err.rejected;
        std::cout << "pose " << pose << " cam " << k << " rejected: " << why
                  << " (view_cos " << t.view_cos << ")\n";
        continue;
      }
      EXPECT_EQ(obs.camera, k);
      ss_tilt_z += std::pow(stats.edge_tilt_rad / stats.edge_tilt_sigma_rad, 2);
      max_tilt_rad = std::max(max_tilt_rad, std::abs(stats.edge_tilt_rad));
      if (std::abs(t.view_cos) > 0.3) {
        ++view_side_known;
        view_side_right += (stats.view_cos > 0) == (t.view_cos > 0);
      }
      if (std::getenv("DRILL_DEBUG")) {
        std::cout << "pose " << pose << " cam " << k << " view_cos " << t.view_cos
                  << " measured " << stats.view_cos << " sin " << stats.sin_view << " R "
                  << guess.pixels_per_metre * scene_->drill.bwb_radius_m << "\n";
      }
      if (const char* dump = std::getenv("DRILL_DUMP")) {
        cv::Mat rgb;
        cv::cvtColor(images[k], rgb, cv::COLOR_GRAY2BGR);
        const int x0 = std::max(0, static_cast<int>(t.edge[1].c) - 80);
        const int y0 = std::max(0, static_cast<int>(t.edge[1].r) - 80);
        cv::Mat crop = rgb(cv::Rect(x0, y0, std::min(160, rgb.cols - x0), std::min(160, rgb.rows - y0))).clone();
        cv::resize(crop, crop, cv::Size(), 4, 4, cv::INTER_NEAREST);
        auto mark = [&](const PixelPoint& p, cv::Scalar colour) {
          cv::circle(crop, cv::Point2d(4 * (p.c - x0) + 2, 4 * (p.r - y0) + 2), 2, colour, -1);
        };
        for (int s = -10; s <= 40; ++s) {
          PixelPoint q;
          cam.ProjectToPixel(state.target.position + 0.01 * s * state.target.direction, &q);
          mark(q, cv::Scalar(0, 255, 0));
        }
        for (const DrillAxisSample& a : obs.axis) mark(a.pixel, cv::Scalar(0, 0, 255));
        for (const DrillEdgeSample& e : obs.edges) mark(e.pixel, cv::Scalar(255, 0, 0));
        cv::imwrite(std::string(dump) + "/pose" + std::to_string(pose) + "_cam" + std::to_string(k) + ".png", crop);
      }
      err.Add(cam, t, obs, state.target.position, state.target.direction);
    }
  }
  std::cout << "views " << views << " measured " << err.measured << " rejected " << err.rejected
            << "\naxis samples " << err.n_axis << " rms " << err.AxisRms() << " px max "
            << err.max_axis << " rms(err/sigma) " << err.AxisZ() << " (chuck "
            << err.PartRms(DrillPart::kChuck) << ", nose " << err.PartRms(DrillPart::kNose)
            << ", bit " << err.PartRms(DrillPart::kBit) << ")\nedge samples "
            << err.n_edge << " (0/3: " << err.n_edge03 << ") rms along " << err.EdgeRms()
            << " px max " << err.max_edge << " across " << err.EdgeAcrossRms()
            << " rms(err/sigma) " << err.EdgeZ() << "\nview side right " << view_side_right
            << " / " << view_side_known << "\nedge tilt rms(tilt/sigma) "
            << std::sqrt(ss_tilt_z / std::max(1, err.measured)) << " max "
            << max_tilt_rad * 180.0 / M_PI << " deg\n";
  for (int i = 0; i < 3; ++i) {
    const int m = std::max(1, err.n_width[i]);
    std::cout << "half-widths part " << i << ": " << err.n_width[i] << " bias "
              << err.sum_width[i] / m << " px rms " << std::sqrt(err.ss_width[i] / m)
              << " px (relative " << std::sqrt(err.ss_width_rel[i] / m) << ") rms(err/sigma) "
              << std::sqrt(err.ss_width_z[i] / m) << "\n";
  }
  ASSERT_GE(views, 20);
  EXPECT_GE(err.measured, 0.8 * views);
  // Measured (12 poses, seed 5): 20 of 22 views (one oblique view's stripe edges off their
  // ellipses, one with too few bit profiles), axis 0.052 px, edges 0.035 px along the axis,
  // rms(err/sigma) 1.04 and 0.97 with the calibrated sigma scales.
  EXPECT_LT(err.AxisRms(), 0.08);
  EXPECT_LT(err.EdgeRms(), 0.07);
  EXPECT_LT(err.EdgeAcrossRms(), 0.1);
  EXPECT_GT(err.AxisZ(), 0.7);
  EXPECT_LT(err.AxisZ(), 1.4);
  EXPECT_GT(err.EdgeZ(), 0.7);
  EXPECT_LT(err.EdgeZ(), 1.4);
  EXPECT_EQ(view_side_right, view_side_known);
  EXPECT_LT(std::sqrt(ss_tilt_z / std::max(1, err.measured)), 1.3);
  EXPECT_LT(max_tilt_rad, 1.5 * M_PI / 180.0);
}

// A pose of the drill seen by camera k from a chosen angle: centre at distance_m along the ray
// through pixel, axis at view_deg from the direction towards the camera, turned about that
// direction by spin_deg.
SceneState PoseForCamera(const Camera& cam, const PixelPoint& pixel, double distance_m,
                         double view_deg, double spin_deg) {
  SceneState state;
  const Eigen::Vector3d ray = cam.RayDirection(pixel);
  state.target.position = cam.center() + distance_m * ray;
  const Eigen::Vector3d to_cam = -ray;
  Eigen::Vector3d side = to_cam.cross(Eigen::Vector3d::UnitZ()).normalized();
  const Eigen::Vector3d up = to_cam.cross(side);
  const double spin = spin_deg * M_PI / 180.0, view = view_deg * M_PI / 180.0;
  side = std::cos(spin) * side + std::sin(spin) * up;
  state.target.direction = (std::cos(view) * to_cam + std::sin(view) * side).normalized();
  state.target_end = state.target;
  return state;
}

TEST_F(DrillMeasureTest, RejectsEndOnAndBodyHiddenViewsAndSaysWhy) {
  const int k = 1;
  const Camera& cam = rig_->cameras[k];
  const PixelPoint centre{646, 482};
  const DrillMeasureOptions options;
  struct Case {
    const char* name;
    double view_deg;
  };
  // Bit towards the camera, 12 deg off (stripes 0.2 of their width), and the body towards it,
  // 25 deg off (the chuck hidden behind the body).
  for (const Case& c : {Case{"end-on", 12.0}, Case{"behind the body", 155.0}}) {
    const SceneState state = PoseForCamera(cam, centre, 3.0, c.view_deg, 30.0);
    std::vector<cv::Mat> images;
    renderer_->Render(state, 1, &images);
    DrillImageGuess guess;
    ASSERT_TRUE(GuessFromPose(cam, state.target.position, state.target.direction, &guess));
    guess.sin_view = -1;  // unknown: the image must tell
    DrillImageObservation obs;
    std::string why;
    EXPECT_FALSE(MeasureDrill(images[k], cam, k, scene_->drill, guess, options, &obs, &why))
        << c.name;
    EXPECT_FALSE(why.empty()) << c.name;
    std::cout << c.name << ": " << why << "\n";
    // With the 3D guess's sin(view) the end-on view is refused before looking.
    if (c.view_deg < 90) {
      ASSERT_TRUE(GuessFromPose(cam, state.target.position, state.target.direction, &guess));
      EXPECT_FALSE(MeasureDrill(images[k], cam, k, scene_->drill, guess, options, &obs, &why));
      EXPECT_NE(why.find("end-on"), std::string::npos) << why;
    }
  }
}

TEST_F(DrillMeasureTest, RejectsAChuckHiddenByAnOccluder) {
  const int k = 1;
  Rig one;
  one.cameras = {rig_->cameras[k]};
  const Camera& cam = one.cameras[0];
  const SceneState state = PoseForCamera(cam, {700, 450}, 3.0, 80.0, 20.0);
  Scene scene = *scene_;
  Occluder ball;
  ball.shape.kind = ShapeKind::kSphere;
  ball.shape.name = "ball";
  // Between the camera and the chuck, 0.4 m in front of it: ~15 px radius over a 10 px chuck.
  ball.shape.origin = state.target.position + 0.4 * (cam.center() - state.target.position).normalized();
  ball.shape.size = {0.04, 0, 0};
  ball.shape.material.albedo = {0.5, 0.45, 0.4};
  ball.offset = Eigen::Vector3d::Zero();
  scene.occluders = {ball};
  Renderer renderer(scene, one, RenderOptions());
  std::vector<cv::Mat> images;
  renderer.Render(state, 2, &images);
  DrillImageGuess guess;
  ASSERT_TRUE(GuessFromPose(cam, state.target.position, state.target.direction, &guess));
  DrillImageObservation obs;
  std::string why;
  EXPECT_FALSE(MeasureDrill(images[0], cam, 0, scene.drill, guess, DrillMeasureOptions(), &obs,
                            &why));
  EXPECT_FALSE(why.empty());
  std::cout << "occluded: " << why << "\n";
}

// A camera with heavy lens distortion (tests/test_support WithHeavyDistortion), the drill near
// the corners and the edges of the image, near (2 m) and far (4.5 m), from perturbed guesses.
TEST_F(DrillMeasureTest, HeavilyDistortedCameraNearTheCornersFarAndNear) {
  Rig one;
  one.cameras = {testing::WithHeavyDistortion(rig_->cameras[2])};
  const Camera& cam = one.cameras[0];
  Renderer renderer(*scene_, one, RenderOptions());
  std::mt19937 rng(9);
  Errors err;
  int views = 0;
  // Towards the corners (the correction there is ~60 px), the top edge and the centre.
  const PixelPoint places[] = {{330, 250}, {960, 250}, {330, 720}, {960, 720}, {646, 150},
                               {646, 482}};
  int frame = 0;
  for (const PixelPoint& place : places) {
    for (double distance : {2.0, 4.5}) {
      const SceneState state = PoseForCamera(cam, place, distance, 70.0 + 10 * (frame % 3),
                                             40.0 * frame);
      std::vector<cv::Mat> images;
      renderer.Render(state, frame++, &images);
      const TrueView t = Truth(cam, scene_->drill, state.target.position, state.target.direction);
      ++views;
      const DrillImageGuess guess = Perturbed(cam, state, &rng, frame % 2 == 0);
      DrillImageObservation obs;
      std::string why;
      if (!MeasureDrill(images[0], cam, 0, scene_->drill, guess, DrillMeasureOptions(), &obs,
                        &why)) {
        ++err.rejected;
        std::cout << "place " << place.c << "," << place.r << " at " << distance
                  << " m rejected: " << why << "\n";
        continue;
      }
      if (std::getenv("DRILL_DEBUG")) {
        Errors one;
        one.Add(cam, t, obs, state.target.position, state.target.direction);
        std::cout << "place " << place.c << "," << place.r << " at " << distance << " m: axis "
                  << one.AxisRms() << " (n " << one.n_axis << ") edges " << one.EdgeRms() << "\n";
      }
      err.Add(cam, t, obs, state.target.position, state.target.direction);
    }
  }
  std::cout << "distorted: views " << views << " measured " << err.measured << "\naxis samples "
            << err.n_axis << " rms " << err.AxisRms() << " px max " << err.max_axis
            << " rms(err/sigma) " << err.AxisZ() << "\nedge samples " << err.n_edge
            << " rms along " << err.EdgeRms() << " px max " << err.max_edge << " across "
            << err.EdgeAcrossRms() << " rms(err/sigma) " << err.EdgeZ() << "\n";
  // Measured: 10 of 12 views (two lose the bit's profiles near the corners and are rejected
  // for too few axis samples), axis 0.100 px, edges 0.039 px, rms(err/sigma) 1.64 and 0.88.
  EXPECT_GE(err.measured, views - 3);
  EXPECT_LT(err.AxisRms(), 0.13);
  EXPECT_LT(err.EdgeRms(), 0.08);
  EXPECT_LT(err.EdgeAcrossRms(), 0.1);
}

}  // namespace
}  // namespace collinear

namespace collinear {
namespace {

// One camera, no prior: the monocular drill fix (DrillAdjustment with the chuck's silhouette
// width) from the measurement of rendered views, started 5 cm and 10 deg off, against the truth:
// the centre's error in its own covariance's frame (the depth direction is the weak one).
TEST_F(DrillMeasureTest, MonocularFixOnRenderedViewsAgreesWithItsSigma) {
  std::mt19937 rng(11);
  DrillAdjustmentOptions aopt;
  aopt.geometry.radius_m = scene_->drill.bwb_radius_m;
  aopt.geometry.stripe_width_m = scene_->drill.stripe_width_m;
  aopt.geometry.bit_length_m = scene_->drill.bit_length_m;
  int fixes = 0, tried = 0;
  double ss_z = 0, ss_weak_z = 0, ss_err = 0, ss_weak = 0, ss_weak_sigma = 0;
  for (int pose = 0; pose < 16; ++pose) {
    const SceneState state = RandomPose(&rng);
    std::vector<cv::Mat> images;
    renderer_->Render(state, 100 + pose, &images);
    for (int k = 0; k < static_cast<int>(rig_->cameras.size()); ++k) {
      const Camera& cam = rig_->cameras[k];
      const TrueView t = Truth(cam, scene_->drill, state.target.position, state.target.direction);
      if (!Measurable(k, state, t)) continue;
      const DrillImageGuess guess = Perturbed(cam, state, &rng, true);
      DrillImageObservation obs;
      std::string why;
      if (!MeasureDrill(images[k], cam, k, scene_->drill, guess, DrillMeasureOptions(), &obs,
                        &why)) {
        continue;
      }
      ++tried;
      const Eigen::Vector3d C = state.target.position, a = state.target.direction;
      const Eigen::Vector3d off = Eigen::Vector3d(0.03, -0.03, 0.03);
      const Eigen::Vector3d a0 =
          (a + 0.17 * a.cross(Eigen::Vector3d::UnitZ()).normalized()).normalized();
      DrillAdjustmentResult r;
      try {
        r = AdjustDrill(*rig_, {obs}, C + off, a0, aopt);
      } catch (const GeometryError& e) {
        std::cout << "pose " << pose << " cam " << k << ": " << e.what() << "\n";
        continue;
      }
      ++fixes;
      EXPECT_TRUE(r.monocular);
      EXPECT_EQ(r.num_widths, 1);
      const Eigen::Vector3d e = r.centre - C;
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(r.centre_covariance);
      const Eigen::Vector3d weak = eig.eigenvectors().col(2);
      const double z2 = e.dot(r.centre_covariance.inverse() * e);
      const double weak_sigma = std::sqrt(eig.eigenvalues()(2));
      ss_z += z2 / 3.0;
      ss_weak_z += std::pow(e.dot(weak) / weak_sigma, 2);
      ss_err += e.squaredNorm();
      ss_weak += std::pow(e.dot(weak), 2);
      ss_weak_sigma += weak_sigma * weak_sigma;
      std::cout << "pose " << pose << " cam " << k << " err " << e.norm() * 1e3 << " mm, weak "
                << e.dot(weak) * 1e3 << " mm sigma " << weak_sigma * 1e3 << " mm, axis err "
                << std::acos(std::min(1.0, r.axis.dot(a))) * 180 / M_PI << " deg, view_cos "
                << t.view_cos << ", depth " << (C - cam.center()).norm() << " m\n";
    }
  }
  const double n = std::max(1, fixes);
  std::cout << "monocular: " << fixes << " fixes of " << tried << " measured views; rms err "
            << std::sqrt(ss_err / n) * 1e3 << " mm, along the weak direction "
            << std::sqrt(ss_weak / n) * 1e3 << " mm (rms sigma "
            << std::sqrt(ss_weak_sigma / n) * 1e3 << " mm), rms(err/sigma) 3D "
            << std::sqrt(ss_z / n) << ", weak " << std::sqrt(ss_weak_z / n) << "\n";
  // Measured (16 poses, seed 11): 29 fixes of 34 measured views (5 solves do not converge: no
  // fix), rms error 76 mm, nearly all along the weak direction (the depth, its sigma 74 mm rms:
  // 1-2 % of the 2.4-5.2 m distance, from the chuck width's 1.6 %), rms(err/sigma) there 0.93.
  ASSERT_GE(tried, 20);
  EXPECT_GE(fixes, 0.75 * tried);
  const double weak_z = std::sqrt(ss_weak_z / n);
  EXPECT_GT(weak_z, 0.7);
  EXPECT_LT(weak_z, 1.3);
  EXPECT_LT(std::sqrt(ss_err / n), 0.15);
}

}  // namespace
}  // namespace collinear

namespace collinear {
namespace {
// Oblique views from the bit's side in CAM2 of the room rig (the room1022 sequence's CAM2 sees
// the chuck so in most frames): the bit towards the camera, 25-65 deg off its direction, turned
// four ways, 3.5 m away. Before the white-stripe-and-bit line (drill_measure.cc) 13 of the 20
// were measured (two more missed the bit: its samples off the black stripes' tilted line, "only
// 2-4 axis samples"); now 15 (the rest: three 25 deg views, stripes and ellipse disagreeing or
// the bit hidden, one low contrast, one white stripe edge not found), axis 0.042 px, edges
// 0.031 px.
TEST_F(DrillMeasureTest, ObliqueBitSideViewsOfCam2) {
  const int k = 2;
  const Camera& cam = rig_->cameras[k];
  std::mt19937 rng(3);
  Errors err;
  int views = 0;
  for (double view : {25.0, 35.0, 45.0, 55.0, 65.0}) {
    for (double spin : {0.0, 90.0, 180.0, 270.0}) {
      const SceneState state = PoseForCamera(cam, {646, 482}, 3.5, view, spin);
      std::vector<cv::Mat> images;
      renderer_->Render(state, 7, &images);
      ++views;
      const DrillImageGuess guess = Perturbed(cam, state, &rng, true);
      DrillImageObservation obs;
      std::string why;
      if (!MeasureDrill(images[k], cam, k, scene_->drill, guess, DrillMeasureOptions(), &obs,
                        &why)) {
        ++err.rejected;
        std::cout << "view " << view << " spin " << spin << " rejected: " << why << "\n";
        continue;
      }
      const TrueView t = Truth(cam, scene_->drill, state.target.position, state.target.direction);
      err.Add(cam, t, obs, state.target.position, state.target.direction);
    }
  }
  std::cout << "oblique CAM2: views " << views << " measured " << err.measured << " axis rms "
            << err.AxisRms() << " px (max " << err.max_axis << ") rms(err/sigma) " << err.AxisZ()
            << ", edges rms " << err.EdgeRms() << " px (max " << err.max_edge << ")\n";
  EXPECT_GE(err.measured, 15);
  EXPECT_LT(err.AxisRms(), 0.08);
  EXPECT_LT(err.EdgeRms(), 0.07);
}
// The failure of room1022 frame 578 (seed 1): in CAM2's oblique bit-side view the line through
// the white stripe and the bit samples (the "oblique" line, taken when the chuck's line misses
// the bit) went through something else, 3.3 deg off in the image: with CAM3 the only other
// camera, the 3D axis was 6.6 deg off and the tip 36 mm, with a sigma of 1.4 mm. The frame
// rendered again exactly as the dataset was (same scene, trajectory, noise seed; grey from RGB8
// as the tracker makes it), measured from the tracker's guess (the true centre, the previous
// frame's true axis): without the check against the stripe edges' tilt the line is the wrong
// one; with it (the default) the chuck's line is taken and agrees with the true imaged axis.
TEST(DrillMeasureRoom1022, Frame578Cam2ObliqueLineThroughSomethingElseIsNotTaken) {
  const Scene scene = ReadScene(testing::ConfigPath("scenes/room.yaml"));
  RigReadOptions rro;
  rro.require_image_geometry = true;
  const Rig rig = ReadRigFile(scene.rig_path, rro).rig;
  TrajectoryOptions to;
  to.frames = 1022;
  to.seed = 1;
  const std::vector<TrajectorySample> traj = MakeTrajectory(scene, rig, to);
  ASSERT_EQ(traj.size(), 1022u);
  const int frame = 578, k = 2;
  RenderOptions ro;
  ro.format = PixelFormat::kRgb8;
  ro.seed = 1;
  Renderer renderer(scene, rig, ro);
  const SceneState state = StillSceneState(traj[frame]);
  std::vector<cv::Mat> images;
  renderer.Render(state, frame, &images);
  cv::Mat grey;
  cv::cvtColor(images[k], grey, cv::COLOR_RGB2GRAY);
  const Camera& cam = rig.cameras[k];
  const Eigen::Vector3d C = traj[frame].pose.position, a = traj[frame].pose.direction;
  DrillImageGuess guess;
  ASSERT_TRUE(GuessFromPose(cam, C, traj[frame - 1].pose.direction, &guess));
  // The tracker's guess of that frame (logged: its point's projection 2.7 px right of and
  // 1.3 px above the true centre's, with the previous frame's axis): from the true centre's
  // projection the chuck's line keeps the bit and the oblique line is not tried.
  guess.centre = {1051.560, 365.552};
  guess.dir_c = -0.38193;
  guess.dir_r = -0.92419;
  guess.pixels_per_metre = 331.21;
  guess.sin_view = 0.553;
  const TrueView t = Truth(cam, scene.drill, C, a);
  // The largest distance (px) of the output axis samples from the true imaged axis.
  auto max_axis_error = [&](const DrillImageObservation& obs) {
    Errors e;
    e.Add(cam, t, obs, C, a);
    return e.max_axis;
  };
  DrillMeasureOptions unchecked;
  unchecked.max_edge_tilt_sigma = 1e9;
  DrillImageObservation before, after;
  std::string why;
  DrillMeasureStats sb, sa;
  ASSERT_TRUE(MeasureDrill(grey, cam, k, scene.drill, guess, unchecked, &before, &why, &sb))
      << why;
  const double before_px = max_axis_error(before);
  ASSERT_TRUE(MeasureDrill(grey, cam, k, scene.drill, guess, DrillMeasureOptions(), &after, &why,
                           &sa))
      << why;
  const double after_px = max_axis_error(after);
  std::cout << "frame 578 CAM2: unchecked oblique " << sb.oblique_line << " tilt "
            << sb.edge_tilt_rad * 180 / M_PI << " deg (sigma "
            << sb.edge_tilt_sigma_rad * 180 / M_PI << "), max axis error " << before_px
            << " px; checked oblique " << sa.oblique_line << " tilt "
            << sa.edge_tilt_rad * 180 / M_PI << " deg, max axis error " << after_px << " px\n";
  // The failure reproduced: the oblique line, its bit samples pixels off the true axis.
  EXPECT_TRUE(sb.oblique_line);
  EXPECT_GT(before_px, 3.0);
  EXPECT_GT(std::abs(sb.edge_tilt_rad),
            DrillMeasureOptions().max_edge_tilt_sigma * sb.edge_tilt_sigma_rad);
  // Fixed: the chuck's line, on the true axis to a fraction of a pixel.
  EXPECT_FALSE(sa.oblique_line);
  EXPECT_LT(after_px, 0.5);
  EXPECT_LT(std::abs(sa.edge_tilt_rad), DrillMeasureOptions().max_edge_tilt_sigma *
                                            sa.edge_tilt_sigma_rad);
}
}  // namespace
}  // namespace collinear
