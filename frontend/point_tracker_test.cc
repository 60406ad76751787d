// LK-then-triangulation on frames rendered in-process from the stereo book scene (Figure 4.7):
// the tracked marker centre against the trajectory's truth.
#include "frontend/point_tracker.h"

#include <gtest/gtest.h>

#include "estimation/errors.h"
#include "estimation/rig_io.h"
#include "frontend/rendered_sets.h"
#include "frontend/renderer.h"
#include "frontend/scene.h"
#include "frontend/trajectory.h"
#include "tests/render_fixtures.h"
#include "tests/test_support.h"

namespace collinear {
namespace {

struct Sequence {
  Rig rig;
  std::vector<Eigen::Vector3d> truth;
  std::vector<int64_t> t_ns;
  std::vector<std::vector<cv::Mat>> images;
};

// The first `frames` frames of the book trajectory, clean Mono8.
const Sequence& BookSequence() {
  static const Sequence* seq = [] {
    auto* s = new Sequence;
    const Scene scene = ReadScene(testing::ConfigPath("scenes/stereo.yaml"));
    s->rig = ReadRig(scene.rig_path);
    TrajectoryOptions t;
    t.kind = TrajectoryKind::kBook;
    const std::vector<TrajectorySample> traj = MakeTrajectory(scene, s->rig, t);
    Renderer renderer(scene, s->rig, testing::NoiseFreeRender());
    for (int i = 0; i < 8; ++i) {
      std::vector<cv::Mat> images;
      renderer.Render(StillSceneState(traj[i]), i, &images);
      s->images.push_back(images);
      s->truth.push_back(TargetTip(scene, traj[i].pose));
      s->t_ns.push_back(traj[i].t_ns);
    }
    return s;
  }();
  return *seq;
}

TEST(LkPointTrackerTest, FollowsTheBookMarkerToTheTruth) {
  const Sequence& s = BookSequence();
  LkPointTracker tracker(s.rig, PointTrackerOptions{});
  EXPECT_FALSE(tracker.started());
  tracker.Start(s.images[0], s.truth[0], s.t_ns[0]);
  EXPECT_TRUE(tracker.started());
  double max_error = 0.0;
  for (size_t i = 1; i < s.images.size(); ++i) {
    const PointStep step = tracker.Track(s.images[i], s.t_ns[i]);
    ASSERT_TRUE(step.ok) << "frame " << i << ": " << step.why;
    EXPECT_EQ(step.cameras_used, 2);
    ASSERT_EQ(step.pixels.size(), 2u);
    // The per-camera point lies on the projection of the fix (two cameras: no redundancy beyond
    // the one epipolar degree of freedom, so within a pixel).
    for (int k = 0; k < 2; ++k) {
      ASSERT_TRUE(step.pixels[k]);
      PixelPoint p;
      ASSERT_EQ(s.rig.cameras[k].ProjectToPixel(step.X, &p), ProjectionStatus::kOk);
      EXPECT_NEAR(p.c, step.pixels[k]->c, 1.0);
      EXPECT_NEAR(p.r, step.pixels[k]->r, 1.0);
    }
    max_error = std::max(max_error, (step.X - s.truth[i]).norm());
  }
  // The marker moves about 2.2 mm per frame at about 3 m; LK on clean images follows it to a
  // small fraction of a pixel (1 px is about 2 mm there).
  EXPECT_LT(max_error, 2e-3);
  // The motion is real: the tracker did not just return its start.
  EXPECT_GT((s.truth.back() - s.truth.front()).norm(), 0.01);
}

TEST(LkPointTrackerTest, NoFixWithOneCameraMissingAndRecoversAfter) {
  const Sequence& s = BookSequence();
  LkPointTracker tracker(s.rig, PointTrackerOptions{});
  tracker.Start(s.images[0], s.truth[0], s.t_ns[0]);
  std::vector<cv::Mat> one = s.images[1];
  one[1] = cv::Mat();
  const PointStep lost = tracker.Track(one, s.t_ns[1]);
  EXPECT_FALSE(lost.ok);
  EXPECT_FALSE(lost.why.empty());
  // CAM5 resumes from its last good frame (frame 0) with the next one.
  const PointStep back = tracker.Track(s.images[2], s.t_ns[2]);
  ASSERT_TRUE(back.ok) << back.why;
  EXPECT_LT((back.X - s.truth[2]).norm(), 2e-3);
}

TEST(LkPointTrackerTest, TrackBeforeStartHasNoFix) {
  const Sequence& s = BookSequence();
  LkPointTracker tracker(s.rig, PointTrackerOptions{});
  const PointStep step = tracker.Track(s.images[1], s.t_ns[1]);
  EXPECT_FALSE(step.ok);
  EXPECT_EQ(step.why, "not started");
}

TEST(QuadrantMarkerTest, FoundAtTheTrueProjectionInBothCameras) {
  const Sequence& s = BookSequence();
  // The marker (30 mm radius) is about 18 px in radius at 2.2 m: the inscribed square's half
  // side is about 12 px. Two sizes and 15 degree steps keep the test short.
  MarkerDetectionOptions o;
  o.half_sizes_px = {9, 13};
  o.angle_step_deg = 15;
  for (int k = 0; k < 2; ++k) {
    const std::optional<MarkerDetection> d = DetectQuadrantMarker(s.images[0][k], o);
    ASSERT_TRUE(d) << "camera " << k;
    PixelPoint truth;
    ASSERT_EQ(s.rig.cameras[k].ProjectToPixel(s.truth[0], &truth), ProjectionStatus::kOk);
    EXPECT_NEAR(d->centre.c, truth.c, 1.0) << "camera " << k;
    EXPECT_NEAR(d->centre.r, truth.r, 1.0) << "camera " << k;
    EXPECT_GT(d->score, 0.7);
  }
  // A flat image has no marker.
  EXPECT_FALSE(DetectQuadrantMarker(cv::Mat(200, 300, CV_8UC1, cv::Scalar(90))));
  MarkerDetectionOptions bad;
  bad.half_sizes_px = {2};
  EXPECT_THROW(DetectQuadrantMarker(s.images[0][0], bad), InputError);
}

TEST(LkPointTrackerTest, OptionsNameTheBadField) {
  PointTrackerOptions o;
  o.sigma_px = 0.0;
  std::string error;
  EXPECT_FALSE(o.Check(&error));
  EXPECT_NE(error.find("sigma_px"), std::string::npos);
  EXPECT_THROW(LkPointTracker(testing::StereoRig(), o), InputError);
  o = PointTrackerOptions{};
  o.max_residual_px = -1.0;
  EXPECT_FALSE(o.Check(&error));
  EXPECT_NE(error.find("max_residual_px"), std::string::npos);
}

TEST(LkPointTrackerTest, WrongImageCountIsAnInputError) {
  const Sequence& s = BookSequence();
  LkPointTracker tracker(s.rig, PointTrackerOptions{});
  EXPECT_THROW(tracker.Start({s.images[0][0]}, s.truth[0], 0), InputError);
}

}  // namespace
}  // namespace collinear
