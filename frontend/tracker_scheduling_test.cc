// The tracker's scheduling (frontend/tracker.h): which thread runs the cameras' work must not
// change what the tracker outputs.
//   - TrackerOptions::drill_on_workers (the cameras' drill measurements shared by the tracker's
//     thread and the cameras' workers) and help_cameras (the tracker's thread running the Process
//     of cameras whose workers have not started, when it waits for every camera) give records
//     bit-identical to the reference (every Process on its worker, the measurements one after
//     another on the tracker's thread), with the real camera stages (frontend/bwb_processor.h) on
//     room frames rendered here.
//   - With stand-in stages that record their threads: the measurements run on the tracker's
//     thread and the workers, each stage's one at a time, in parallel; the tracker's thread runs
//     some Process when it waits for every camera, never with a camera timeout.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <set>
#include <stdexcept>
#include <string>
#include <thread>

#include "estimation/rig_io.h"
#include "frontend/bwb_processor.h"
#include "frontend/rendered_sets.h"
#include "frontend/renderer.h"
#include "frontend/scene.h"
#include "frontend/tracker.h"
#include "frontend/trajectory.h"
#include "tests/frame_set_fixtures.h"
#include "tests/room_tracker_fixtures.h"
#include "tests/test_support.h"

namespace collinear {
namespace {

// ---- Real camera stages on rendered frames ------------------------------------------------

using Room = RenderedWalk;

// Consecutive frames of the room's random walk (seed 1, as /work/scratch/room1022) from frame
// `first`, RGB8 as `collinear render` makes them.
Room RenderRoom(int first, int count) {
  RenderWalkOptions o;
  o.seed = 1;
  o.first = first;
  o.count = count;
  return RenderWalk(testing::ConfigPath("scenes/room.yaml"), o);
}

// The room's stages and tracker options as `collinear track` makes them from its defaults.
// research_on_workers: the refinement's re-searches of a step in parallel; good_score: the
// refinement's (0.8, its default and bench_tracker's, re-searches the cameras whose NCC is
// 0.6-0.8); *research_sets: the sets that re-searched.
std::vector<TrackRecord> TrackRoom(const Room& w, bool drill_on_workers, bool help_cameras,
                                   bool research_on_workers, double good_score = 0.6,
                                   int* research_sets = nullptr) {
  TrackerOptions opt = testing::SceneTrackerOptions(w.scene);
  opt.refinement.good_score = good_score;
  opt.drill_on_workers = drill_on_workers;
  opt.help_cameras = help_cameras;
  opt.research_on_workers = research_on_workers;
  Tracker tracker(w.rig, testing::SceneCameraStages(w.scene, w.rig), opt);
  std::vector<TrackRecord> out;
  for (const FrameSet& set : w.sets) out.push_back(tracker.Process(set));
  if (research_sets) {
    const auto& samples = tracker.timer().samples();
    const auto it = samples.find("research");
    *research_sets = it == samples.end() ? 0 : static_cast<int>(it->second.size());
  }
  return out;
}

// The records of two runs are bit-identical; returns the number of drill fixes and of drill
// measurements in `a`.
std::pair<int, int> ExpectSameRecords(const Room& w, const std::vector<TrackRecord>& serial,
                                      const std::vector<TrackRecord>& workers) {
  EXPECT_EQ(serial.size(), workers.size());
  int drill_fixes = 0, measured = 0;
  for (size_t i = 0; i < serial.size() && i < workers.size(); ++i) {
    const TrackRecord& a = serial[i];
    const TrackRecord& b = workers[i];
    SCOPED_TRACE("frame set " + std::to_string(i));
    EXPECT_EQ(a.has_fix, b.has_fix);
    EXPECT_EQ(a.method, b.method);
    EXPECT_EQ(a.drill_measured, b.drill_measured);
    EXPECT_EQ(a.drill_cameras, b.drill_cameras);
    EXPECT_EQ(a.n_cameras, b.n_cameras);
    for (int j = 0; j < 3; ++j) {
      EXPECT_EQ(a.xyz(j), b.xyz(j));
      for (int l = 0; l < 3; ++l) EXPECT_EQ(a.covariance(j, l), b.covariance(j, l));
    }
    EXPECT_EQ(a.tip.has_value(), b.tip.has_value());
    if (a.tip && b.tip) {
      for (int j = 0; j < 3; ++j) EXPECT_EQ((*a.tip)(j), (*b.tip)(j));
    }
    EXPECT_EQ(a.cameras.size(), b.cameras.size());
    for (size_t k = 0; k < a.cameras.size() && k < b.cameras.size(); ++k) {
      EXPECT_EQ(a.cameras[k].mode, b.cameras[k].mode) << k;
      EXPECT_EQ(a.cameras[k].drill, b.cameras[k].drill) << k;
      EXPECT_EQ(a.cameras[k].c, b.cameras[k].c) << k;
      EXPECT_EQ(a.cameras[k].r, b.cameras[k].r) << k;
      EXPECT_EQ(a.cameras[k].score, b.cameras[k].score) << k;
    }
    drill_fixes += a.method == "drill";
    measured += a.drill_measured;
    // And right: the BWB centre within a few millimetres of the truth.
    if (a.has_fix) {
      EXPECT_LT((a.xyz - w.samples[i].pose.position).norm(), 0.005);
    }
  }
  return {drill_fixes, measured};
}

TEST(TrackerScheduling, TheThreadsTheWorkRunsOnDoNotChangeTheRecords) {
  // Frames 635.. of the walk: the drill seen by all four cameras (bench_tracker's stretch).
  const Room w = RenderRoom(635, 6);
  // The reference: every Process on its camera's worker, the drill measurements one after
  // another on the tracker's thread.
  const std::vector<TrackRecord> serial = TrackRoom(w, false, false, false);
  {
    SCOPED_TRACE("drill measurements on the tracker's and the workers' threads");
    const auto [drill_fixes, measured] =
        ExpectSameRecords(w, serial, TrackRoom(w, true, false, false));
    // Not vacuous: the drill path ran, with several cameras measured per set.
    EXPECT_GE(drill_fixes, 5);
    EXPECT_GE(measured, 3 * drill_fixes);
  }
  {
    SCOPED_TRACE("and the tracker's thread running cameras' Process (help_cameras)");
    ExpectSameRecords(w, serial, TrackRoom(w, true, true, false));
  }
  {
    SCOPED_TRACE("and the refinement's re-searches in parallel (research_on_workers)");
    ExpectSameRecords(w, serial, TrackRoom(w, true, true, true));
  }
}

TEST(TrackerScheduling, ParallelReSearchesDoNotChangeTheRecords) {
  // With the refinement's default good_score (0.8) the room's NCC scores of 0.6-0.8 send
  // cameras to re-search (bench_tracker: a fifth of the sets); the re-searches of a step run
  // in parallel on the tracker's and the cameras' threads, the records stay bit-identical.
  const Room w = RenderRoom(635, 6);
  int serial_sets = 0, parallel_sets = 0;
  const std::vector<TrackRecord> serial = TrackRoom(w, false, false, false, 0.8, &serial_sets);
  const std::vector<TrackRecord> parallel = TrackRoom(w, true, true, true, 0.8, &parallel_sets);
  ExpectSameRecords(w, serial, parallel);
  // Not vacuous: sets re-searched, the same ones on both paths.
  EXPECT_GE(serial_sets, 2);
  EXPECT_EQ(serial_sets, parallel_sets);
}

// ---- Where MeasureDrill runs: a stand-in stage recording its threads -----------------------

class ThreadRecorder : public CameraProcessor {
 public:
  ThreadRecorder(const Camera& cam, int measure_ms) : cam_(cam), measure_ms_(measure_ms) {}
  CameraOutput Process(const Frame&, const CameraHint&) override {
    process_thread = std::this_thread::get_id();
    // A tracked match at the projection of a fixed point, so that every set makes a fix.
    CameraOutput out;
    out.mode = "tracking";
    CameraMatch m;
    cam_.ProjectToPixel(kPoint, &m.pixel);
    m.score = 0.9;
    m.sigma_px = 0.3;
    m.from_tracking = true;
    out.candidates.push_back(m);
    PixelPoint along;
    cam_.ProjectToPixel(kPoint + Eigen::Vector3d(0.1, 0.0, 0.0), &along);
    out.bit_along = along;
    return out;
  }
  bool Research(const PixelPoint&, CameraMatch*) override { return false; }
  void Feedback(const CameraRefinement&) override {}
  bool MeasureDrill(const Eigen::Vector3d&, const Eigen::Vector3d&, DrillImageObservation*,
                    std::string* why) override {
    // Never two measurements of one stage at once (a stage is not thread-safe).
    EXPECT_EQ(busy++, 0);
    measure_threads.push_back(std::this_thread::get_id());
    std::this_thread::sleep_for(std::chrono::milliseconds(measure_ms_));
    *why = "stand-in";
    --busy;
    return false;
  }
  static inline const Eigen::Vector3d kPoint{149.5, 246.7, 351.3};  // inside the room rig's view

  std::thread::id process_thread;
  std::vector<std::thread::id> measure_threads;
  std::atomic<int> busy{0};

 private:
  Camera cam_;
  int measure_ms_;
};

// A tracker on stand-in stages (one per rig camera, measure_ms per MeasureDrill); *rec gets
// the stages.
std::unique_ptr<Tracker> RecorderTracker(const Rig& rig, int measure_ms, const TrackerOptions& opt,
                                         std::vector<ThreadRecorder*>* rec) {
  std::vector<std::unique_ptr<CameraProcessor>> stages;
  for (const Camera& cam : rig.cameras) {
    auto s = std::make_unique<ThreadRecorder>(cam, measure_ms);
    rec->push_back(s.get());
    stages.push_back(std::move(s));
  }
  return std::make_unique<Tracker>(rig, std::move(stages), opt);
}

TEST(TrackerScheduling, DrillMeasurementsRunOnTheTrackersAndTheCamerasThreads) {
  const Rig rig = ReadRig(testing::ConfigPath("room_rig.yaml"));
  constexpr int kSets = 4;
  for (const bool on_workers : {true, false}) {
    SCOPED_TRACE(on_workers ? "on the workers" : "serial");
    TrackerOptions opt;
    opt.camera_timeout_ms = 0.0;
    opt.drill_on_workers = on_workers;
    opt.help_cameras = false;  // every Process on its camera's worker (tested below)
    std::vector<ThreadRecorder*> rec;
    // 30 ms per measurement: long enough for the workers to wake up and take some.
    const std::unique_ptr<Tracker> tracker_ptr = RecorderTracker(rig, 30, opt, &rec);
    Tracker& tracker = *tracker_ptr;
    std::set<std::thread::id> workers;
    for (int64_t i = 1; i <= kSets; ++i) {
      const TrackRecord r = tracker.Process(testing::ImagelessFrameSet(rig, i));
      ASSERT_TRUE(r.has_fix) << i;
      for (size_t k = 0; k < rec.size(); ++k) {
        EXPECT_EQ(r.cameras[k].drill, "not measured: stand-in") << k;
        workers.insert(rec[k]->process_thread);
      }
    }
    // Every camera measured once per set, by the tracker's thread or a camera worker.
    ASSERT_EQ(workers.size(), rec.size());
    EXPECT_EQ(workers.count(std::this_thread::get_id()), 0u);
    std::set<std::thread::id> measured_on;
    for (ThreadRecorder* r : rec) {
      EXPECT_EQ(r->measure_threads.size(), static_cast<size_t>(kSets));
      for (const std::thread::id& t : r->measure_threads) {
        EXPECT_TRUE(t == std::this_thread::get_id() || workers.count(t) == 1);
        measured_on.insert(t);
      }
    }
    if (on_workers) {
      // In parallel: 16 measurements of 30 ms were not all made by the tracker's thread.
      EXPECT_GE(measured_on.size(), 2u);
    } else {
      EXPECT_EQ(measured_on.size(), 1u);
      EXPECT_EQ(measured_on.count(std::this_thread::get_id()), 1u);
    }
  }
}

TEST(TrackerScheduling, WaitingForEveryCameraTheTrackersThreadRunsSomeProcess) {
  const Rig rig = ReadRig(testing::ConfigPath("room_rig.yaml"));
  TrackerOptions opt;
  opt.camera_timeout_ms = 0.0;
  opt.drill_model = false;
  std::vector<ThreadRecorder*> rec;
  const std::unique_ptr<Tracker> tracker_ptr = RecorderTracker(rig, 0, opt, &rec);
  Tracker& tracker = *tracker_ptr;
  int on_tracker = 0;
  for (int64_t i = 1; i <= 20; ++i) {
    const TrackRecord r = tracker.Process(testing::ImagelessFrameSet(rig, i));
    ASSERT_TRUE(r.has_fix) << i;
    ASSERT_EQ(r.n_cameras, 4) << i;
    // The last camera's job is taken by the tracker's thread first, unless its worker was
    // quicker.
    for (ThreadRecorder* c : rec) on_tracker += c->process_thread == std::this_thread::get_id();
  }
  EXPECT_GE(on_tracker, 1);
  // With a camera timeout the tracker's thread never runs a camera's Process.
  TrackerOptions timed = opt;
  timed.camera_timeout_ms = 1000.0;
  std::vector<ThreadRecorder*> rec2;
  const std::unique_ptr<Tracker> timed_tracker = RecorderTracker(rig, 0, timed, &rec2);
  for (int64_t i = 1; i <= 5; ++i) {
    ASSERT_TRUE(timed_tracker->Process(testing::ImagelessFrameSet(rig, i)).has_fix);
    for (ThreadRecorder* c : rec2) EXPECT_NE(c->process_thread, std::this_thread::get_id());
  }
}

// ---- Errors of the work shared out (Tracker::ShareOut) ------------------------------------

// A stand-in whose re-search and verdict throw when armed; `lost`: no candidate (re-searched).
class ThrowingStage : public CameraProcessor {
 public:
  ThrowingStage(const Camera& cam, int index, bool lost) : cam_(cam), index_(index), lost_(lost) {}
  CameraOutput Process(const Frame&, const CameraHint&) override {
    CameraOutput out;
    out.mode = lost_ ? "detection" : "tracking";
    if (lost_) return out;
    CameraMatch m;
    cam_.ProjectToPixel(ThreadRecorder::kPoint, &m.pixel);
    m.score = 0.9;
    m.sigma_px = 0.3;
    m.from_tracking = true;
    out.candidates.push_back(m);
    return out;
  }
  bool Research(const PixelPoint&, CameraMatch*) override {
    ++researched;
    if (throw_research) throw std::runtime_error("research " + std::to_string(index_));
    return false;
  }
  void Feedback(const CameraRefinement&) override {
    ++fed_back;
    if (throw_feedback) throw std::runtime_error("feedback " + std::to_string(index_));
  }
  std::atomic<bool> throw_research{false}, throw_feedback{false};
  std::atomic<int> researched{0}, fed_back{0};

 private:
  Camera cam_;
  int index_;
  bool lost_;
};

// What Process throws, "" when it returns.
std::string ProcessError(Tracker* tracker, const FrameSet& set) {
  try {
    tracker->Process(set);
  } catch (const std::runtime_error& e) {
    return e.what();
  }
  return "";
}

TEST(TrackerScheduling, AReSearchOrFeedbackErrorReachesTheCallerFirstCameraFirst) {
  const Rig rig = ReadRig(testing::ConfigPath("room_rig.yaml"));
  for (const bool on_workers : {true, false}) {
    SCOPED_TRACE(on_workers ? "on the workers" : "serial");
    TrackerOptions opt;
    opt.camera_timeout_ms = 0.0;
    opt.drill_model = false;
    opt.research_on_workers = on_workers;
    std::vector<ThrowingStage*> st;
    std::vector<std::unique_ptr<CameraProcessor>> stages;
    for (size_t k = 0; k < rig.cameras.size(); ++k) {
      // Cameras 1 and 3 lost: re-searched near the fix of cameras 0 and 2.
      auto s = std::make_unique<ThrowingStage>(rig.cameras[k], static_cast<int>(k), k % 2 == 1);
      st.push_back(s.get());
      stages.push_back(std::move(s));
    }
    Tracker tracker(rig, std::move(stages), opt);
    // Both re-searches throw: every one ran, the first camera's error is the one reported.
    st[1]->throw_research = true;
    st[3]->throw_research = true;
    EXPECT_EQ(ProcessError(&tracker, testing::ImagelessFrameSet(rig, 1)), "research 1");
    EXPECT_EQ(st[1]->researched, 1);
    EXPECT_EQ(st[3]->researched, 1);
    st[1]->throw_research = false;
    st[3]->throw_research = false;
    // The verdicts of cameras 2 and 3 throw (in a set that re-searched: given in parallel).
    st[2]->throw_feedback = true;
    st[3]->throw_feedback = true;
    EXPECT_EQ(ProcessError(&tracker, testing::ImagelessFrameSet(rig, 2)), "feedback 2");
    for (ThrowingStage* s : st) EXPECT_EQ(s->fed_back, 1);
    st[2]->throw_feedback = false;
    st[3]->throw_feedback = false;
    // The tracker and its workers carry on.
    const TrackRecord r = tracker.Process(testing::ImagelessFrameSet(rig, 3));
    EXPECT_TRUE(r.has_fix);
    EXPECT_EQ(r.n_cameras, 2);
    for (ThrowingStage* s : st) EXPECT_EQ(s->fed_back, 2);
  }
}

}  // namespace
}  // namespace collinear
