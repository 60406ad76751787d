// The chuck-model tracker (frontend/chuck_tracker.h) against rendered truth: the room scene
// (configs/scenes/room.yaml, its four cameras and drill), rendered in-process with sensor noise,
// the drill moving 12 mm and turning 4 deg (tilt) plus 3 deg (roll) per frame, as the room's
// random walk does; the analytic Jacobian of the pair residual against numeric differentiation.
#include "frontend/chuck_tracker.h"

#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>

#include "estimation/errors.h"
#include "estimation/rig_io.h"
#include "frontend/renderer.h"
#include "frontend/scene.h"
#include "tests/test_support.h"

namespace collinear {
namespace {

// The random walk's start with seed 3 (CAM1 and CAM3 see the chuck's front, CAM2 and CAM0 look
// at it past the body).
const Eigen::Vector3d kStart(149.85, 246.75, 351.4);
const Eigen::Vector3d kDir0 = Eigen::Vector3d(-0.922, -0.357, -0.149).normalized();
const Eigen::Vector3d kVelocity = 0.012 * Eigen::Vector3d(0.5, -0.6, 0.5).normalized();  // m/frame

struct Room {
  Scene scene = ReadScene(testing::ConfigPath("scenes/room.yaml"));
  Rig rig = ReadRig(scene.rig_path);
  Renderer renderer{scene, rig, RenderOptions{}};
};
Room& Shared() {
  static Room* r = new Room;
  return *r;
}

TargetPose Pose(int k) {
  TargetPose p;
  p.position = kStart + k * kVelocity;
  const Eigen::Vector3d tilt_axis = kDir0.cross(Eigen::Vector3d::UnitZ()).normalized();
  p.direction = Eigen::AngleAxisd(k * 4.0 * M_PI / 180.0, tilt_axis) * kDir0;
  p.roll_rad = k * 3.0 * M_PI / 180.0;
  return p;
}

std::vector<cv::Mat> Render(int k) {
  SceneState state;
  state.t_s = 0.1 * k;
  state.target = Pose(k);
  std::vector<cv::Mat> images;
  Shared().renderer.Render(state, k, &images);
  return images;
}

const std::vector<std::vector<cv::Mat>>& Frames() {
  static const auto* frames = [] {
    auto* f = new std::vector<std::vector<cv::Mat>>;
    for (int k = 0; k < 6; ++k) f->push_back(Render(k));
    return f;
  }();
  return *frames;
}

class ChuckTrackerWindow : public ::testing::TestWithParam<int> {};

TEST_P(ChuckTrackerWindow, FollowsATurningDrillToAMillimetre) {
  ChuckTrackerOptions o;
  o.window = GetParam();
  ChuckTracker tracker(Shared().rig, o);
  const auto& frames = Frames();
  tracker.Start(frames[0], Pose(0).position, Pose(0).direction, 0);
  double worst = 0.0;
  for (int k = 1; k < static_cast<int>(frames.size()); ++k) {
    const GeometryStep s = tracker.Track(frames[k], static_cast<int64_t>(k) * 100000000);
    ASSERT_TRUE(s.ok) << "frame " << k << ": " << s.why;
    const double e = (s.X - Pose(k).position).norm();
    worst = std::max(worst, e);
    EXPECT_LT(e, 1.5e-3) << "frame " << k << " window " << o.window;
  }
  // The axis too: 20 deg of tilt in 5 frames, followed to better than a degree.
  const double axis_deg =
      std::acos(std::min(1.0, tracker.axis().dot(Pose(5).direction))) * 180.0 / M_PI;
  EXPECT_LT(axis_deg, 1.0) << "window " << o.window;
  std::printf("window %d: largest C error %.3f mm, final axis error %.3f deg, %d re-keys\n",
              o.window, 1e3 * worst, axis_deg, tracker.rekeys());
}

INSTANTIATE_TEST_SUITE_P(Windows, ChuckTrackerWindow, ::testing::Values(2, 5));

TEST(ChuckTrackerTest, PairJacobianMatchesNumericDifferentiation) {
  const Rig& rig = Shared().rig;
  ChuckTrackerOptions o;
  o.pyramid_levels = 2;
  const auto& frames = Frames();
  ChuckTracker::FrameState ref, next;
  for (ChuckTracker::FrameState* f : {&ref, &next}) {
    const int k = f == &ref ? 0 : 1;
    f->images.assign(rig.cameras.size(), nullptr);
    for (size_t c = 0; c < rig.cameras.size(); ++c) {
      f->images[c] = BuildPhotometricPyramid(frames[k][c], o.pyramid_levels);
    }
    const TargetPose p = Pose(k);
    for (int i = 0; i < 3; ++i) f->C[i] = p.position[i];
    f->R0 = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), p.direction)
                .toRotationMatrix();
    f->brightness.assign(rig.cameras.size(), {1.05, -2.0});
  }
  // Away from the solution (and with a non-zero rotation update) so that every term matters.
  next.C[0] += 0.002;
  next.delta[0] = 0.02;
  next.delta[2] = -0.03;
  ref.delta[1] = 0.01;
  const int camera = 1;  // CAM1 sees the chuck's front
  const std::vector<ChuckTracker::Sample> samples = ChuckModelSamples(rig, o, camera, ref);
  ASSERT_GT(samples.size(), 200u);
  std::vector<Eigen::Vector3d> body;
  for (size_t i = 0; i < samples.size(); i += 7) body.push_back(samples[i].body);
  for (int level : {0, 1}) {
    for (bool robust : {false, true}) {
      Eigen::VectorXd r;
      Eigen::MatrixXd J;
      ChuckPairResiduals(rig, o, camera, level, ref, next, body, robust, &r, &J);
      ASSERT_EQ(J.cols(), 14);
      double* params[5] = {ref.C, ref.delta, next.C, next.delta,
                           next.brightness[camera].data()};
      const double steps[5] = {1e-6, 1e-6, 1e-6, 1e-6, 1e-6};
      int col = 0;
      for (int b = 0; b < 5; ++b) {
        // Per parameter block (C in grey levels per m, delta per rad, a, b0: different scales).
        double worst = 0.0, scale = 0.0;
        for (int k = 0; k < (b == 4 ? 2 : 3); ++k, ++col) {
          const double keep = params[b][k];
          Eigen::VectorXd rp, rm;
          params[b][k] = keep + steps[b];
          ChuckPairResiduals(rig, o, camera, level, ref, next, body, robust, &rp, nullptr);
          params[b][k] = keep - steps[b];
          ChuckPairResiduals(rig, o, camera, level, ref, next, body, robust, &rm, nullptr);
          params[b][k] = keep;
          const Eigen::VectorXd numeric = (rp - rm) / (2.0 * steps[b]);
          worst = std::max(worst, (numeric - J.col(col)).cwiseAbs().maxCoeff());
          scale = std::max(scale, numeric.cwiseAbs().maxCoeff());
        }
        EXPECT_GT(scale, 1.0) << "level " << level << " block " << b;
        // 1e-3: the bicubic (Catmull-Rom) interpolant is only C1, so a central difference that
        // straddles a pixel boundary is first order in the step.
        EXPECT_LT(worst, 1e-3 * scale) << "level " << level << " robust " << robust << " block "
                                       << b;
        std::printf("level %d robust %d block %d: largest |analytic - numeric| %.3g of %.3g\n",
                    level, robust, b, worst, scale);
      }
    }
  }
}

TEST(ChuckTrackerTest, SamplesLieOnTheModelAndProjectOntoTheChuck) {
  const Rig& rig = Shared().rig;
  ChuckTrackerOptions o;
  ChuckTracker::FrameState f;
  f.images.assign(rig.cameras.size(), nullptr);
  for (size_t c = 0; c < rig.cameras.size(); ++c) {
    f.images[c] = BuildPhotometricPyramid(Frames()[0][c], 1);
  }
  const TargetPose p = Pose(0);
  for (int i = 0; i < 3; ++i) f.C[i] = p.position[i];
  f.R0 = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), p.direction)
             .toRotationMatrix();
  SceneState state;
  state.target = p;
  const double h = 1.5 * o.stripe_width_m;
  for (int camera : {1, 3}) {
    const auto samples = ChuckModelSamples(rig, o, camera, f);
    ASSERT_GT(samples.size(), 200u) << "camera " << camera;
    int on_drill = 0;
    for (const auto& s : samples) {
      const double rho = std::hypot(s.body.x(), s.body.y());
      const double z = s.body.z();
      // On a side or a cap of the modelled parts (independent of the ray casting).
      const bool chuck = std::abs(z) <= h + 1e-9 && rho <= o.radius_m + 1e-9;
      const bool nose = z >= h - 1e-9 && z <= h + o.nose_length_m + 1e-9 &&
                        rho <= 0.7 * o.radius_m + 1e-9;
      const bool body = z <= -h + 1e-9 && z >= -h - o.body_crop_m - 1e-9 &&
                        rho <= o.body_radius_m + 1e-9;
      EXPECT_TRUE(chuck || nose || body) << "z " << z << " rho " << rho;
      // The renderer's own ray cast at the sample's pixel hits the drill there.
      PixelPoint px;
      ASSERT_EQ(rig.cameras[camera].ProjectToPixel(
                    p.position + f.R0 * s.body, &px), ProjectionStatus::kOk);
      const RayHit hit = Shared().renderer.CastPixel(camera, px, state);
      const double range = (p.position + f.R0 * s.body - rig.cameras[camera].center()).norm();
      on_drill += hit.hit && (hit.shape == "bwb" || hit.shape == "nose" || hit.shape == "body") &&
                  std::abs(hit.distance_m - range) < 1e-3;
    }
    // The renderer also draws the bit and the handle, which the model leaves out.
    EXPECT_GT(on_drill, 0.95 * samples.size()) << "camera " << camera;
  }
}

TEST(ChuckTrackerTest, BadOptionsAndAxis) {
  ChuckTrackerOptions o;
  o.window = 1;
  std::string error;
  EXPECT_FALSE(o.Check(&error));
  EXPECT_NE(error.find("window"), std::string::npos);
  EXPECT_THROW(ChuckTracker(Shared().rig, o), InputError);
  ChuckTracker t(Shared().rig, ChuckTrackerOptions{});
  EXPECT_THROW(t.Start(Frames()[0], kStart, Eigen::Vector3d::Zero(), 0), InputError);
  EXPECT_FALSE(t.Track(Frames()[1], 1).ok);
}

}  // namespace
}  // namespace collinear
