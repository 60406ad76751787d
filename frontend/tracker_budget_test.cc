// The detection budget of a failing camera (TrackerOptions::failing_detection_every): on room
// frames rendered here, one camera is hidden (its frames a uniform grey: it cannot see the BWB)
// for a stretch while the other three track, then shown again.
//   - While hidden it runs its own detection in at most failing_after_sets + one in every
//     failing_detection_every sets (the reference, every = 1, detects in every hidden set), and
//     the other cameras keep the fix right in every set.
//   - Shown again it is back in the fix within failing_detection_every sets: through the
//     re-search around the fix's projection (every set), and, with that camera's re-searches
//     all missing, through its drill measurement or its budgeted detection.
//   - With failing_research_every too, its re-searches and drill measurements while hidden are
//     as few as its detections, and it is back within that budget as well.
#include <gtest/gtest.h>

#include <memory>
#include <string>
#include <vector>

#include "frontend/bwb_processor.h"
#include "frontend/rendered_sets.h"
#include "frontend/tracker.h"
#include "tests/room_tracker_fixtures.h"
#include "tests/test_support.h"

namespace collinear {
namespace {

using Room = RenderedWalk;

// A camera stage that counts the frames it was asked to detect in (CameraHint::detect while in
// detection mode: the mode the stage reports it ran in); with research false its re-searches
// all miss.
class CountingStage : public CameraProcessor {
 public:
  // worked: per frame set, whether it was re-searched or drill-measured in it.
  CountingStage(std::unique_ptr<CameraProcessor> inner, std::vector<bool>* detected,
                std::vector<bool>* worked, bool research)
      : inner_(std::move(inner)), detected_(detected), worked_(worked), research_(research) {}
  CameraOutput Process(const Frame& frame, const CameraHint& hint) override {
    CameraOutput out = inner_->Process(frame, hint);
    detected_->push_back(hint.detect && out.mode == "detection");
    worked_->push_back(false);
    return out;
  }
  bool Research(const PixelPoint& predicted, CameraMatch* found) override {
    worked_->back() = true;
    return research_ && inner_->Research(predicted, found);
  }
  void Feedback(const CameraRefinement& refinement) override { inner_->Feedback(refinement); }
  bool MeasureDrill(const Eigen::Vector3d& centre, const Eigen::Vector3d& axis,
                    DrillImageObservation* out, std::string* why) override {
    worked_->back() = true;
    return inner_->MeasureDrill(centre, axis, out, why);
  }

 private:
  std::unique_ptr<CameraProcessor> inner_;
  std::vector<bool>* detected_;
  std::vector<bool>* worked_;
  bool research_;  // false: every re-search misses
};

constexpr int kHidden = 1;       // CAM1: sees the BWB in every frame of this stretch
constexpr int kHideFrom = 2;     // frame sets kHideFrom .. kShowAt - 1 hidden
constexpr int kShowAt = 15;
constexpr int kSets = 22;

struct HiddenRun {
  std::vector<TrackRecord> records;
  std::vector<bool> detected;  // per frame set: the hidden camera detected in it
  std::vector<bool> worked;    // ... was re-searched or drill-measured in it
};

HiddenRun TrackWithHiddenCamera(const Room& w, int every, bool research, int research_every = 1) {
  TrackerOptions opt = testing::SceneTrackerOptions(w.scene);
  opt.failing_detection_every = every;
  opt.failing_research_every = research_every;
  opt.failing_after_sets = 2;
  HiddenRun run;
  std::vector<std::unique_ptr<CameraProcessor>> stages = testing::SceneCameraStages(w.scene, w.rig);
  stages[kHidden] = std::make_unique<CountingStage>(std::move(stages[kHidden]), &run.detected,
                                                    &run.worked, research);
  Tracker tracker(w.rig, std::move(stages), opt);
  for (int i = 0; i < static_cast<int>(w.sets.size()); ++i) {
    FrameSet set = w.sets[i];
    if (i >= kHideFrom && i < kShowAt) {
      Frame& f = set.frames[kHidden];
      f.image = cv::Mat(f.image.size(), f.image.type(), cv::Scalar::all(128));
    }
    run.records.push_back(tracker.Process(set));
  }
  return run;
}

// Frames 637 .. 658 of the room's random walk (seed 1, as /work/scratch/room1022; all four
// cameras in every fix there), RGB8 as `collinear render` makes them.
const Room& TheRoom() {
  static const Room* room = [] {
    RenderWalkOptions o;
    o.seed = 1;
    o.first = 637;
    o.count = kSets;
    return new Room(RenderWalk(testing::ConfigPath("scenes/room.yaml"), o));
  }();
  return *room;
}

int HiddenDetections(const HiddenRun& run) {
  int n = 0;
  for (int i = kHideFrom; i < kShowAt; ++i) n += run.detected[i];
  return n;
}

// The hidden sets in which the hidden camera was re-searched or drill-measured.
int HiddenWork(const HiddenRun& run) {
  int n = 0;
  for (int i = kHideFrom; i < kShowAt; ++i) n += run.worked[i];
  return n;
}

// The first frame set from kShowAt on in which the hidden camera is in the fix (its match or
// its drill measurement used), -1 none.
int BackAt(const HiddenRun& run) {
  for (int i = kShowAt; i < static_cast<int>(run.records.size()); ++i) {
    const CameraTrackState& c = run.records[i].cameras[kHidden];
    if (c.used || c.drill.rfind("used", 0) == 0) return i;
  }
  return -1;
}

void ExpectRightFixes(const Room& w, const HiddenRun& run) {
  for (size_t i = 0; i < run.records.size(); ++i) {
    SCOPED_TRACE("frame set " + std::to_string(i));
    ASSERT_TRUE(run.records[i].has_fix);
    EXPECT_LT((run.records[i].xyz - w.samples[i].pose.position).norm(), 0.005);
    if (static_cast<int>(i) >= kHideFrom && static_cast<int>(i) < kShowAt) {
      EXPECT_FALSE(run.records[i].cameras[kHidden].used);
    }
  }
}

TEST(TrackerBudget, AHiddenCameraDetectsOncePerBudgetAndComesBackThroughTheReSearch) {
  const Room& w = TheRoom();
  const int every = 4;
  const HiddenRun reference = TrackWithHiddenCamera(w, 1, true);
  const HiddenRun budget = TrackWithHiddenCamera(w, every, true);
  ASSERT_EQ(budget.detected.size(), w.sets.size());
  ExpectRightFixes(w, reference);
  ExpectRightFixes(w, budget);
  // The reference detects in every hidden set (the camera stays in detection mode).
  EXPECT_EQ(HiddenDetections(reference), kShowAt - kHideFrom);
  // 13 hidden sets: at most the first 2 (left out fewer than 2 times before them) and then one
  // in every 4 of the remaining 11 (CAM1, already left out in sets 0-1 near the image border,
  // detects in sets 5, 9 and 13 only).
  const int hidden = kShowAt - kHideFrom;
  EXPECT_LE(HiddenDetections(budget), 2 + (hidden - 2 + every - 1) / every);
  EXPECT_GE(HiddenDetections(budget), 2);
  // Shown again: back in the fix within the budget (the re-search finds it at the projection).
  const int back = BackAt(budget);
  ASSERT_GE(back, kShowAt);
  EXPECT_LT(back, kShowAt + every);
  EXPECT_LE(back, BackAt(reference) + every - 1);
}

TEST(TrackerBudget, WithoutTheReSearchItIsStillBackWithinTheBudget) {
  const Room& w = TheRoom();
  const int every = 4;
  // The hidden camera's re-searches all miss: what brings it back is its drill measurement
  // around the fix (the drill model re-anchors it) or its own budgeted detection.
  const HiddenRun budget = TrackWithHiddenCamera(w, every, false);
  ExpectRightFixes(w, budget);
  const int hidden = kShowAt - kHideFrom;
  EXPECT_LE(HiddenDetections(budget), 2 + (hidden - 2 + every - 1) / every);
  const int back = BackAt(budget);
  ASSERT_GE(back, kShowAt);
  EXPECT_LT(back, kShowAt + every);
}

TEST(TrackerBudget, AHiddenCameraIsReSearchedAndMeasuredOncePerBudget) {
  const Room& w = TheRoom();
  const int every = 4;
  const HiddenRun reference = TrackWithHiddenCamera(w, every, true, 1);  // detection budget only
  const HiddenRun budget = TrackWithHiddenCamera(w, every, true, every);
  ASSERT_EQ(budget.worked.size(), w.sets.size());
  ExpectRightFixes(w, reference);
  ExpectRightFixes(w, budget);
  const int hidden = kShowAt - kHideFrom;
  // The reference re-searches or drill-measures it in every hidden set; the budget in the
  // first 2 and one in every 4 of the remaining 11, the sets it detects in.
  EXPECT_EQ(HiddenWork(reference), hidden);
  EXPECT_LE(HiddenWork(budget), 2 + (hidden - 2 + every - 1) / every);
  EXPECT_GE(HiddenWork(budget), 2);
  for (int i = kHideFrom; i < kShowAt; ++i) {
    if (budget.worked[i]) {
      EXPECT_TRUE(i < kHideFrom + 2 || budget.detected[i]) << "frame set " << i;
    }
  }
  EXPECT_LE(HiddenDetections(budget), 2 + (hidden - 2 + every - 1) / every);
  // Shown again: back within the budget (in its first working set at the latest).
  const int back = BackAt(budget);
  ASSERT_GE(back, kShowAt);
  EXPECT_LT(back, kShowAt + every);
  std::printf("hidden sets %d: worked in %d (reference %d), detected in %d; back at set %d "
              "(reference %d)\n",
              hidden, HiddenWork(budget), HiddenWork(reference), HiddenDetections(budget), back,
              BackAt(reference));
}

}  // namespace
}  // namespace collinear
