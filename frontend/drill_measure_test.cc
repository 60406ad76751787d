// MeasureDrill on the room's drill rendered in-process, against the true projections: the axis
// samples' distance from the imaged true axis (C + s a through the camera), the edge samples vs
// the projection of E_j = C + s_j a + r n, from guesses 8 px and 10 deg off; rejection of
// end-on and body-occluded views; the sigmas against the scatter.
#include "frontend/drill_measure.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdlib>
#include <iostream>
#include <memory>
#include <random>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "estimation/rig_io.h"
#include "frontend/renderer.h"
#include "frontend/scene.h"
#include "tests/test_support.h"

namespace collinear {
namespace {

using Vec2 = Eigen::Vector2d;

Vec2 ToIdeal(const Camera& cam, const PixelPoint& px) {
  const PixelPoint q = cam.PhotoToPixel(cam.CorrectPhoto(cam.PixelToPhoto(px)));
  return Vec2(q.c, q.r);
}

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
  void Add(const Camera& cam, const TrueView& t, const DrillImageObservation& obs) {
    ++measured;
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
    std::uniform_real_distribution<double> uni(0.0, 1.0);
    SceneState state;
    const Eigen::Vector3d lo = scene_->volume_min, hi = scene_->volume_max;
    for (int i = 0; i < 3; ++i) state.target.position[i] = lo[i] + (hi[i] - lo[i]) * uni(*rng);
    const double tilt = (10.0 + 70.0 * uni(*rng)) * M_PI / 180.0;
    const double azimuth = 2 * M_PI * uni(*rng);
    const double down = uni(*rng) < 0.7 ? -1.0 : 1.0;
    state.target.direction = Eigen::Vector3d(std::sin(tilt) * std::cos(azimuth),
                                             std::sin(tilt) * std::sin(azimuth),
                                             down * std::cos(tilt));
    state.target.roll_rad = 2 * M_PI * uni(*rng);
    state.target_end = state.target;
    return state;
  }

  // The guess: the true projection moved by 8 px and the direction turned by 10 deg.
  static DrillImageGuess Perturbed(const Camera& cam, const SceneState& state, std::mt19937* rng,
                                   bool with_sin_view) {
    DrillImageGuess guess;
    EXPECT_TRUE(GuessFromPose(cam, state.target.position, state.target.direction, &guess));
    std::uniform_real_distribution<double> uni(0.0, 2 * M_PI);
    const double phi = uni(*rng);
    guess.centre.c += 8.0 * std::cos(phi);
    guess.centre.r += 8.0 * std::sin(phi);
    const double turn = (uni(*rng) < M_PI ? 10.0 : -10.0) * M_PI / 180.0;
    const double dc = guess.dir_c, dr = guess.dir_r;
    guess.dir_c = std::cos(turn) * dc - std::sin(turn) * dr;
    guess.dir_r = std::sin(turn) * dc + std::cos(turn) * dr;
    if (!with_sin_view) guess.sin_view = -1;
    return guess;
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
      err.Add(cam, t, obs);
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
            << " / " << view_side_known << "\n";
  ASSERT_GE(views, 20);
  EXPECT_GE(err.measured, 0.9 * views);
  // Measured (12 poses, seed 5): axis 0.054 px, edges 0.041 px along the axis.
  EXPECT_LT(err.AxisRms(), 0.08);
  EXPECT_LT(err.EdgeRms(), 0.07);
  EXPECT_LT(err.EdgeAcrossRms(), 0.1);
  EXPECT_EQ(view_side_right, view_side_known);
}

}  // namespace
}  // namespace collinear
