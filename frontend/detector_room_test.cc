// The detector on the rendered room (configs/scenes/room.yaml, rendered in-process): the BWB is
// found near its true projection in the cameras that see it side-on, and the room's brown
// boxes (crate, table, cabinet) are no body colour.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <opencv2/imgproc.hpp>
#include <vector>

#include "estimation/rig_io.h"
#include "frontend/detector.h"
#include "frontend/rendered_sets.h"
#include "frontend/renderer.h"
#include "frontend/scene.h"
#include "frontend/trajectory.h"
#include "tests/test_support.h"

namespace collinear {
namespace {

DetectorOptions RoomOptions(const Scene& scene, const Rig& rig) {
  DetectorOptions o;
  o.templates = SceneTemplateBankOptions(scene, rig);
  o.body_radius_mm = 1e3 * scene.drill.body_radius_m;
  o.body_length_mm = 1e3 * scene.drill.body_length_m;
  return o;
}

class RoomDetectionTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    scene_ = new Scene(ReadScene(testing::ConfigPath("scenes/room.yaml")));
    rig_ = new Rig(ReadRig(scene_->rig_path));
    RenderOptions r;
    r.format = PixelFormat::kRgb8;  // with the default sensor noise
    renderer_ = new Renderer(*scene_, *rig_, r);
  }
  static void TearDownTestSuite() {
    delete renderer_;
    delete rig_;
    delete scene_;
  }
  static Scene* scene_;
  static Rig* rig_;
  static Renderer* renderer_;
};
Scene* RoomDetectionTest::scene_ = nullptr;
Rig* RoomDetectionTest::rig_ = nullptr;
Renderer* RoomDetectionTest::renderer_ = nullptr;

// Six frame sets spread over a random walk (24 camera images): wherever the BWB centre's ray
// first meets the striped chuck (truth_2d's `visible`), the best candidate lies within 8 px of
// its projection and most within 3 px (the NCC centre of an oblique view is biased along the
// axis by several px: fixed in 3D downstream); the scale and angle are filled.
TEST_F(RoomDetectionTest, FindsTheBwbInTheCamerasThatSeeIt) {
  const Detector detector(RoomOptions(*scene_, *rig_));
  TrajectoryOptions t;
  t.frames = 300;
  t.seed = 7;
  const std::vector<TrajectorySample> traj = MakeTrajectory(*scene_, *rig_, t);
  int visible = 0, within3 = 0, within8 = 0;
  for (const int i : {0, 60, 120, 180, 240, 299}) {
    const SceneState state = StillSceneState(traj[i]);
    std::vector<cv::Mat> images;
    renderer_->Render(state, i, &images);
    for (size_t k = 0; k < rig_->cameras.size(); ++k) {
      const Camera& cam = rig_->cameras[k];
      PixelPoint truth;
      if (cam.ProjectToPixel(traj[i].pose.position, &truth) != ProjectionStatus::kOk ||
          !cam.InImage(truth)) {
        continue;
      }
      const RayHit hit = renderer_->CastPixel(static_cast<int>(k), truth, state);
      if (!hit.hit || hit.shape != "bwb") continue;
      ++visible;
      cv::Mat grey;
      cv::cvtColor(images[k], grey, cv::COLOR_RGB2GRAY);
      const std::vector<Candidate> c = detector.Detect(grey, detector.ColourMask(images[k]));
      ASSERT_FALSE(c.empty()) << "frame " << i << " " << cam.name();
      EXPECT_LE(c.size(), 5u);
      const double d = std::hypot(c[0].point.c - truth.c, c[0].point.r - truth.r);
      EXPECT_LE(d, 8.0) << "frame " << i << " " << cam.name() << " best at (" << c[0].point.c
                        << ", " << c[0].point.r << "), truth (" << truth.c << ", " << truth.r
                        << ")";
      within3 += d <= 3.0;
      within8 += d <= 8.0;
      EXPECT_GT(c[0].score, 0.5);
      EXPECT_GT(c[0].px_per_mm, 0.0);
      // The scale set chosen is within one step of the true distance's.
      const double distance = (cam.center() - traj[i].pose.position).norm();
      EXPECT_LE(std::abs(c[0].scale_index - detector.bank().ScaleForDistance(distance)), 1)
          << "frame " << i << " " << cam.name();
      for (size_t j = 1; j < c.size(); ++j) EXPECT_LE(c[j].score, c[j - 1].score);
    }
  }
  EXPECT_GE(visible, 10);
  // Measured: 8 of 16 (the others are oblique views, 3-8 px off along the axis).
  EXPECT_GE(5 * within3, 2 * visible) << within3 << " of " << visible << " within 3 px";
}

// The empty room (no drill): no pixel of the crate, table, cabinet (brown, S 0.42-0.66) or the
// other objects passes the body-colour test, so no candidate is found in any camera. The
// previous default HSV box (S >= 90) took the boxes for the drill: checked here so that this
// test shows the difference.
TEST_F(RoomDetectionTest, RejectsTheBoxTextures) {
  const Detector detector(RoomOptions(*scene_, *rig_));
  DetectorOptions loose = RoomOptions(*scene_, *rig_);
  loose.hsv_low = cv::Scalar(18, 90, 70);
  loose.hsv_high = cv::Scalar(38, 255, 255);
  const Detector old_box(loose);
  SceneState state;
  state.moving_objects = false;
  std::vector<cv::Mat> images;
  renderer_->Render(state, 0, &images);
  int old_cells = 0;
  for (size_t k = 0; k < images.size(); ++k) {
    const cv::Mat mask = detector.ColourMask(images[k]);
    EXPECT_EQ(cv::countNonZero(mask), 0) << rig_->cameras[k].name();
    old_cells += cv::countNonZero(old_box.ColourMask(images[k]));
    cv::Mat grey;
    cv::cvtColor(images[k], grey, cv::COLOR_RGB2GRAY);
    EXPECT_TRUE(detector.Detect(grey, mask).empty()) << rig_->cameras[k].name();
  }
  EXPECT_GT(old_cells, 1000);
}

}  // namespace
}  // namespace collinear
