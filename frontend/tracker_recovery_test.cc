// The tracker's recovery of a lost track (frontend/tracker.cc, RecoveryGuesses), with the real
// camera stages (frontend/bwb_processor.h) on frames of the cluttered room rendered here: after
// three frame sets seen by three cameras, every camera loses the drill for five sets (no fix,
// and the last drill fix too old to measure around), then a single camera sees it again. With no
// second camera there is no refinement fix; the recovery measures the drill around that camera's
// strong detection at the last fix's distance, and its chuck's silhouette width makes a
// monocular drill fix whose sigma covers its error. (Before it, those sets had no fix at all:
// cluttered300 frames 27-32 and 262-267.)
#include <gtest/gtest.h>

#include <cmath>
#include <iostream>

#include "frontend/rendered_sets.h"
#include "frontend/renderer.h"
#include "frontend/scene.h"
#include "frontend/tracker.h"
#include "frontend/trajectory.h"
#include "tests/room_tracker_fixtures.h"
#include "tests/test_support.h"

namespace collinear {
namespace {

// The cluttered room's random walk (seed 2, as /work/scratch/cluttered300): frames 279-281 (the
// drill seen by CAM0, CAM1 and CAM3 there), 282-286 with every camera's frame missing, 287-291
// with CAM1's alone (the others missing).
constexpr int kFirst = 279;
constexpr int kFull = 3, kLost = 5, kSingle = 5;
constexpr int kSingleCamera = 1;

using Sequence = RenderedWalk;

Sequence RenderSequence() {
  RenderWalkOptions o;
  o.seed = 2;
  o.first = kFirst;
  o.count = kFull + kLost + kSingle;
  // Nothing rendered while lost: every camera's frame missing.
  o.missing = [](int i) { return i >= kFull && i < kFull + kLost; };
  Sequence w = RenderWalk(testing::ConfigPath("scenes/room_cluttered.yaml"), o);
  for (int i = kFull + kLost; i < kFull + kLost + kSingle; ++i) {
    for (size_t k = 0; k < w.sets[i].frames.size(); ++k) {
      if (static_cast<int>(k) != kSingleCamera) {
        w.sets[i].frames[k].status = FrameStatus::kMissing;
        w.sets[i].frames[k].image = cv::Mat();
      }
    }
  }
  return w;
}

std::vector<TrackRecord> Track(const Sequence& w) {
  Tracker tracker(w.rig, testing::SceneCameraStages(w.scene, w.rig),
                  testing::SceneTrackerOptions(w.scene));
  std::vector<TrackRecord> out;
  for (const FrameSet& set : w.sets) out.push_back(tracker.Process(set));
  return out;
}

TEST(TrackerRecovery, OneCameraAfterTheTrackWasLostMakesHonestDrillFixes) {
  const Sequence w = RenderSequence();
  const std::vector<TrackRecord> records = Track(w);
  ASSERT_EQ(records.size(), w.sets.size());
  // The three-camera sets: drill fixes, sub-millimetre.
  for (int i = 0; i < kFull; ++i) {
    SCOPED_TRACE("frame " + std::to_string(w.samples[i].frame));
    ASSERT_TRUE(records[i].has_fix);
    EXPECT_EQ(records[i].method, "drill");
    EXPECT_LT((records[i].xyz - w.samples[i].pose.position).norm(), 0.002);
  }
  // No camera: no fix.
  for (int i = kFull; i < kFull + kLost; ++i) EXPECT_FALSE(records[i].has_fix);
  // One camera, the last drill fix six or more sets old: recovered.
  int fixes = 0, recovered = 0;
  for (int i = kFull + kLost; i < kFull + kLost + kSingle; ++i) {
    const TrackRecord& r = records[i];
    SCOPED_TRACE("frame " + std::to_string(w.samples[i].frame));
    if (!r.has_fix) continue;
    ++fixes;
    recovered += r.geometry == "recovery";
    EXPECT_EQ(r.method, "drill");
    EXPECT_EQ(r.drill_cameras, 1);
    const Eigen::Vector3d err = r.xyz - w.samples[i].pose.position;
    // A single camera's depth from the chuck's width: tens of mm, and within 4 of its sigmas
    // on every axis.
    EXPECT_LT(err.norm(), 0.1);
    for (int j = 0; j < 3; ++j) {
      EXPECT_LT(std::abs(err(j)), 4.0 * std::sqrt(r.covariance(j, j))) << "axis " << j;
    }
  }
  // The first such set is the recovery from the camera's detection; the next ones follow from
  // the recovered fix (its prior and the camera re-anchored on it).
  std::cerr << "one camera after the loss: " << fixes << " of " << kSingle << " sets fixed, "
            << recovered << " by the recovery\n";
  EXPECT_GE(recovered, 1);
  EXPECT_GE(fixes, 3);  // measured: 4 of 5 (1 by the recovery), 0 before it
}

}  // namespace
}  // namespace collinear
