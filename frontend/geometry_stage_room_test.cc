// The geometry stage (frontend/geometry_stage.h, `collinear track --tracker=geometry`) on room
// frames rendered here (the random walk of /work/scratch/room1022, seed 1, RGB8 as `collinear
// render` writes them):
//   - driven directly with the true BWB centre as the refinement's fix: its predictions land
//     near the true projections; with the target hidden behind a flat occluder in every camera
//     it says lost at once (no prediction), stops asking while there is no fix, and predicts
//     again after the next fix;
//   - its images of a region around the target give the same solutions as the whole frames';
//   - inside the real tracker (the real camera stages, as `collinear track` makes them) every
//     frame set has a fix near the truth, and the stage gave the cameras their start.
#include <gtest/gtest.h>

#include <cmath>
#include <opencv2/imgproc.hpp>

#include "frontend/geometry_stage.h"
#include "frontend/rendered_sets.h"
#include "frontend/renderer.h"
#include "frontend/scene.h"
#include "frontend/tracker.h"
#include "frontend/trajectory.h"
#include "tests/room_tracker_fixtures.h"
#include "tests/test_support.h"

namespace collinear {
namespace {

constexpr int kFirst = 260;  // room1022 frames 260-269 (the drill in view of the cameras)
constexpr int kCount = 10;

using Room = RenderedWalk;

const Room& TheRoom() {
  static const Room* room = [] {
    RenderWalkOptions o;
    o.seed = 1;
    o.first = kFirst;
    o.count = kCount;
    return new Room(RenderWalk(testing::ConfigPath("scenes/room.yaml"), o));
  }();
  return *room;
}

Eigen::Vector3d Truth(const Room& w, int i) { return w.samples[i].pose.position; }

std::optional<PixelPoint> TrueProjection(const Camera& cam, const Eigen::Vector3d& X) {
  PixelPoint p;
  if (cam.ProjectToPixel(X, &p) != ProjectionStatus::kOk || !cam.InImage(p)) return std::nullopt;
  return p;
}

// The worst distance of the prediction's pixels from the true projections, px, over the cameras
// that have both; *cameras: how many had both.
double WorstPixelError(const Room& w, int i, const std::vector<std::optional<PixelPoint>>& pred,
                       int* cameras) {
  double worst = 0.0;
  *cameras = 0;
  for (size_t k = 0; k < w.rig.cameras.size() && k < pred.size(); ++k) {
    const auto t = TrueProjection(w.rig.cameras[k], Truth(w, i));
    if (!t || !pred[k]) continue;
    ++*cameras;
    worst = std::max(worst, std::hypot(pred[k]->c - t->c, pred[k]->r - t->r));
  }
  return worst;
}

// The set with a flat grey disc (radius 80 px) over the BWB centre's true projection in every
// camera: an occluder between the cameras and the drill. Copies the pixels it paints.
FrameSet Occluded(const Room& w, int i) {
  FrameSet set = w.sets[i];
  for (size_t k = 0; k < set.frames.size(); ++k) {
    Frame& f = set.frames[k];
    f.image = f.image.clone();
    PixelPoint p;
    if (w.rig.cameras[k].ProjectToPixel(Truth(w, i), &p) != ProjectionStatus::kOk) continue;
    cv::circle(f.image, cv::Point(static_cast<int>(p.c), static_cast<int>(p.r)), 80,
               cv::Scalar(128, 128, 128), cv::FILLED);
  }
  return set;
}

TEST(GeometryStageRoomTest, SaysLostBehindAnOccluderAndResumesAfterTheNextFix) {
  const Room& w = TheRoom();
  const std::shared_ptr<MotionStage> stage = MakeGeometryStage(w.rig, GeometryStageOptions());
  // Frames 0-3 clean, 4-6 occluded in every camera, 7-9 clean again.
  auto occluded = [](int i) { return i >= 4 && i <= 6; };
  stage->Feedback(w.sets[0], Truth(w, 0));  // the refinement's first fix: the stage starts
  int attempted = 0;
  for (int i = 1; i < kCount; ++i) {
    const FrameSet set = occluded(i) ? Occluded(w, i) : w.sets[i];
    const auto pred = stage->Predict(set);
    if (i <= 3 || i >= 8) {
      // Tracking (restarted at frame 7 by its fix): near the true projections.
      ++attempted;
      ASSERT_TRUE(pred) << "frame " << i;
      int cameras = 0;
      const double worst = WorstPixelError(w, i, *pred, &cameras);
      EXPECT_GE(cameras, 2) << "frame " << i;
      EXPECT_LT(worst, 8.0) << "frame " << i;
    } else if (i == 4) {
      // The first occluded frame: the solve is asked and says lost instead of predicting.
      ++attempted;
      EXPECT_FALSE(pred) << "frame 4 (occluded) was predicted";
      EXPECT_EQ(stage->lost(), 1);
    } else {
      // Occluded without a fix since (5, 6), and frame 7 before its own fix: not tracking.
      EXPECT_FALSE(pred) << "frame " << i;
    }
    EXPECT_EQ(stage->attempted(), attempted) << "frame " << i;
    // The refinement: no fix while the drill is hidden, the truth otherwise.
    stage->Feedback(set, occluded(i) ? std::nullopt : std::optional<Eigen::Vector3d>(Truth(w, i)));
  }
  EXPECT_EQ(stage->predicted(), 5);  // frames 1-3, 8, 9
  EXPECT_EQ(stage->lost(), 1);
}

TEST(GeometryStageRoomTest, RegionImagesGiveTheWholeFramesSolutions) {
  const Room& w = TheRoom();
  GeometryStageOptions roi, whole;
  whole.roi = false;
  const std::shared_ptr<MotionStage> a = MakeGeometryStage(w.rig, roi);
  const std::shared_ptr<MotionStage> b = MakeGeometryStage(w.rig, whole);
  a->Feedback(w.sets[0], Truth(w, 0));
  b->Feedback(w.sets[0], Truth(w, 0));
  double worst = 0.0;
  int compared = 0;
  for (int i = 1; i < kCount; ++i) {
    const auto pa = a->Predict(w.sets[i]);
    const auto pb = b->Predict(w.sets[i]);
    ASSERT_EQ(pa.has_value(), pb.has_value()) << "frame " << i;
    if (pa) {
      ASSERT_EQ(pa->size(), pb->size());
      for (size_t k = 0; k < pa->size(); ++k) {
        ASSERT_EQ((*pa)[k].has_value(), (*pb)[k].has_value()) << i << " " << k;
        if (!(*pa)[k]) continue;
        worst = std::max(worst, std::hypot((*pa)[k]->c - (*pb)[k]->c, (*pa)[k]->r - (*pb)[k]->r));
        ++compared;
      }
    }
    a->Feedback(w.sets[i], Truth(w, i));
    b->Feedback(w.sets[i], Truth(w, i));
  }
  EXPECT_GE(compared, 2 * (kCount - 1));
  EXPECT_LT(worst, 1e-6) << "px";
  std::printf("region vs whole frame: %d projections, worst %.3g px\n", compared, worst);
}

TEST(GeometryStageRoomTest, TrackerWithTheGeometryStageKeepsFixesNearTheTruth) {
  const Room& w = TheRoom();
  TrackerOptions opt = testing::SceneTrackerOptions(w.scene);
  const std::shared_ptr<MotionStage> stage = MakeGeometryStage(w.rig, GeometryStageOptions());
  opt.motion_stage = stage;
  Tracker tracker(w.rig, testing::SceneCameraStages(w.scene, w.rig), opt);
  double sum2 = 0.0, worst = 0.0;
  for (int i = 0; i < kCount; ++i) {
    const TrackRecord r = tracker.Process(w.sets[i]);
    ASSERT_TRUE(r.has_fix) << "frame " << i;
    const double e = (r.xyz - Truth(w, i)).norm();
    sum2 += e * e;
    worst = std::max(worst, e);
  }
  const double rmse = std::sqrt(sum2 / kCount);
  std::printf("geometry stage in the tracker: %d of %d sets predicted, %d lost, BWB RMSE %.3f mm, "
              "max %.3f mm\n",
              stage->predicted(), stage->attempted(), stage->lost(), 1e3 * rmse, 1e3 * worst);
  EXPECT_EQ(stage->attempted(), kCount - 1);  // every set after the first fix
  EXPECT_GE(stage->predicted(), kCount - 3);
  EXPECT_LT(rmse, 1e-3);
  EXPECT_LT(worst, 3e-3);
  EXPECT_GT(tracker.timer().samples().at("geometry solve").size(), 0u);
}

}  // namespace
}  // namespace collinear
