// Faults on the live path (issue 5 section 4), in seconds: 2% packet loss on every camera, one
// camera that stops and returns (2 s here; 5 s in tracker_fault_long_test), one camera a frame
// late. The tracker must keep producing records and fixes from the cameras it has, say in every
// record and in the summary which camera is degraded and why, and take a camera back by itself.
// See tests/fault_fixtures.h for the set-up (virtual rig -> GigE -> tracker with oracle stages).
#include <gtest/gtest.h>

#include <cmath>
#include <iostream>

#include "tests/fault_fixtures.h"

namespace collinear {
namespace {

using testing::FaultRun;
using testing::FaultScenario;

// Before any thread exists.
const bool kIsolated = testing::EnterPrivateNetwork();

FaultScenario BaseScenario() {
  FaultScenario sc;
  sc.rig.fps = 10.0;
  sc.rig.packet_size_bytes = 65000;
  sc.source.fps = 10.0;
  sc.source.frame_timeout_ms = 500;
  sc.source.reconnect_interval_ms = 300;
  sc.tracker.camera_timeout_ms = 200.0;
  sc.tracker.max_camera_skew_ms = 50.0;  // half a period: the virtual cameras' clocks agree
  return sc;
}

#define RUN_OR_SKIP(sc, address, run)                                                 \
  do {                                                                                \
    std::string skip;                                                                 \
    if (!testing::RunFaultScenario(sc, address, &run, &skip, kIsolated)) {            \
      GTEST_SKIP() << skip;                                                           \
    }                                                                                 \
  } while (0)

int CountStatus(const FaultRun& run, int camera, const std::string& prefix) {
  int n = 0;
  for (const TrackRecord& r : run.records) n += r.cameras[camera].status.rfind(prefix, 0) == 0;
  return n;
}

TEST(TrackerFaults, TwoPercentPacketLossOnEveryCamera) {
  FaultScenario sc = BaseScenario();
  sc.rig.lost_packet_ratio = 0.02;
  // An incomplete frame is given up after this: on loopback a whole frame takes a few ms, so
  // waiting Aravis' usual 200 ms would only slow every set with a lossy camera down.
  sc.source.frame_retention_ms = 60;
  const int kSets = 30;
  sc.done = [&](const FaultRun& run) { return static_cast<int>(run.records.size()) >= kSets; };
  FaultRun run;
  RUN_OR_SKIP(sc, "127.0.0.50", run);
  ASSERT_EQ(run.records.size(), static_cast<size_t>(kSets));
  int with_two = 0, missing = 0;
  for (size_t i = 0; i < run.records.size(); ++i) {
    const TrackRecord& r = run.records[i];
    int complete = 0;
    for (int k = 0; k < 4; ++k) {
      const FrameStatus s = run.sets[i].frames[k].status;
      ASSERT_NE(s, FrameStatus::kError) << "set " << i << " camera " << k;
      complete += s == FrameStatus::kOk;
      // Each record says which camera lost packets (or, when the loss hit the frame's leader
      // or trailer so that it was not delivered in time, that it is missing), and leaves it out.
      if (s == FrameStatus::kIncomplete) {
        EXPECT_EQ(r.cameras[k].status, "incomplete: the frame lost packets") << "set " << i;
        EXPECT_EQ(r.cameras[k].mode, "missing");
        EXPECT_FALSE(r.cameras[k].used);
      } else if (s == FrameStatus::kMissing) {
        ++missing;
        EXPECT_EQ(r.cameras[k].status, "missing: no frame from the source in time") << "set " << i;
        EXPECT_FALSE(r.cameras[k].used);
      } else {
        EXPECT_EQ(r.cameras[k].status, "") << "set " << i << " camera " << k;
      }
    }
    for (int k = 0; k < 4; ++k) {
      // A whole frame is in the fix whenever there is a fix (two whole frames or more).
      EXPECT_EQ(r.cameras[k].used, complete >= 2 && run.sets[i].frames[k].status == FrameStatus::kOk)
          << "set " << i << " camera " << k;
    }
    // A fix from the cameras it has, whenever at least two delivered a whole frame.
    if (complete >= 2) {
      ++with_two;
      EXPECT_TRUE(r.has_fix) << "set " << i;
      EXPECT_EQ(r.n_cameras, complete) << "set " << i;
    }
    // The streamed JSON line says it too, camera by camera.
    const std::string json = TrackJsonLine(r);
    const bool json_says = json.find("\"status\":\"incomplete") != std::string::npos ||
                           json.find("\"status\":\"missing") != std::string::npos;
    EXPECT_EQ(json_says, complete < 4) << json;
  }
  // ~20 packets of 65000 bytes per frame: P(complete) = 0.98^20 = 0.67 per camera, so about 89%
  // of the sets have two whole frames or more; 50% is far in the tail.
  EXPECT_GE(with_two, kSets / 2);
  EXPECT_LE(missing, kSets * 4 / 10) << "of 120 camera slots";
  EXPECT_EQ(testing::CheckFixesAgainstTruth(run), with_two);
  const std::vector<CameraHealth> health = SummarizeCameraHealth(run.records);
  ASSERT_EQ(health.size(), 4u);
  for (int k = 0; k < 4; ++k) {
    // Every camera lost whole frames (P(none in 30) = 0.67^30 < 1e-5) and came back each time.
    EXPECT_GT(health[k].degraded, 0) << health[k].camera;
    EXPECT_LT(health[k].degraded, kSets) << health[k].camera;
    EXPECT_EQ(health[k].degraded, CountStatus(run, k, "incomplete") + CountStatus(run, k, "missing"))
        << health[k].camera;
    EXPECT_LE(health[k].longest_outage, 10) << health[k].camera;
    EXPECT_GT(run.gige[k].missing_packets, 0u) << run.gige[k].name;
    EXPECT_EQ(run.gige[k].incomplete + run.gige[k].missing, health[k].degraded)
        << run.gige[k].name;
  }
  const std::string text = FormatCameraHealth(health);
  EXPECT_NE(text.find("CAM2: in the fix in"), std::string::npos) << text;
  EXPECT_NE(text.find("x incomplete: the frame lost packets"), std::string::npos) << text;
  // Never held up beyond a set's deadline.
  EXPECT_LT(run.worst_set_s, 0.1 + sc.source.frame_timeout_ms / 1000.0 + 0.3);
  std::cerr << FormatCameraHealth(health) << "sets with >= 2 whole frames: " << with_two << " of "
            << kSets << ", in " << run.elapsed_s << " s\n";
}

// Until CAM1 has been back in the fix for 10 sets after an outage, at most max_run_s.
bool BackForTen(const FaultRun& run) { return testing::BackInTheFixFor(run, 1, 10); }

TEST(TrackerFaults, OneCameraStopsForTwoSecondsAndComesBackByItself) {
  FaultScenario sc = BaseScenario();
  // 1 s after the rig served its first frame (~10 sets), however long the source took to connect.
  sc.rig.stalls.push_back(ParseStallFault("CAM1:2s@1s"));
  sc.done = BackForTen;
  sc.max_run_s = 25.0;
  FaultRun run;
  RUN_OR_SKIP(sc, "127.0.0.60", run);
  ASSERT_TRUE(BackForTen(run)) << "CAM1 did not come back within 25 s\n"
                               << testing::FormatOutage(run, 1);
  const std::vector<CameraHealth> health = SummarizeCameraHealth(run.records);
  ASSERT_EQ(health.size(), 4u);
  const std::string timeline = testing::FormatOutage(run, 1);
  // What the source guarantees once the camera answers again, with one reconnection
  // (testing::ReconnectionBoundSeconds, frontend/gige_source.h).
  const double period_s = 1.0 / sc.source.fps;
  const double bound_s = testing::ReconnectionBoundSeconds(sc.source);
  const double recovery_s = testing::RecoverySeconds(run, 1);
  EXPECT_GE(recovery_s, 0.0) << timeline;
  EXPECT_LE(recovery_s, bound_s) << "from answering again to its first frame in a fix\n"
                                 << timeline << FormatCameraHealth(health);
  // One outage of about the stall (2 s = 20 sets) plus that: the sets of the schedule in that
  // time, and the one in which the camera went silent.
  EXPECT_EQ(health[1].outages, 1) << FormatCameraHealth(health);
  EXPECT_GE(health[1].longest_outage, 12) << FormatCameraHealth(health);
  EXPECT_LE(health[1].longest_outage, std::ceil((2.0 + bound_s) / period_s) + 1)
      << FormatCameraHealth(health) << timeline;
  EXPECT_TRUE(health[1].recovered);
  int missing = 0, out_of_step = 0;
  for (size_t i = 0; i < run.records.size(); ++i) {
    const CameraTrackState& c = run.records[i].cameras[1];
    if (c.used) continue;
    if (c.mode == "out-of-step") {
      // The first frames after the camera came back may show another scene time (the late
      // answer to an earlier trigger, or one the virtual rig's epoch logic missed while the
      // camera reconnected): seen by the timestamp, and left out.
      EXPECT_TRUE(c.status.find("ms newer than the others' (out of step)") != std::string::npos ||
                  c.status.find("ms older than the others' (out of step)") != std::string::npos)
          << "set " << i << ": " << c.status;
      ++out_of_step;
      continue;
    }
    EXPECT_EQ(c.mode, "missing") << "set " << i;
    EXPECT_TRUE(c.status.rfind("missing", 0) == 0 || c.status.rfind("error", 0) == 0)
        << "set " << i << ": " << c.status;
    ++missing;
  }
  EXPECT_LE(out_of_step, 2);
  EXPECT_EQ(missing + out_of_step, health[1].degraded);
  // The others never stopped: a fix from the three others through the outage (less one that
  // is itself degraded in that set: under load a trigger can reach a camera more than 3/4 of a
  // period after the others', which the rig takes for the next scene time, out of step; at most
  // 2 sets per camera, below).
  int fixes_without_cam1 = 0;
  for (size_t i = 0; i < run.records.size(); ++i) {
    const TrackRecord& r = run.records[i];
    if (!r.cameras[1].used && r.has_fix) {
      ++fixes_without_cam1;
      int others = 0;
      for (int k : {0, 2, 3}) others += r.cameras[k].used;
      EXPECT_EQ(r.n_cameras, others) << "set " << i;
      EXPECT_GE(others, 2) << "set " << i;
    }
  }
  EXPECT_GE(fixes_without_cam1, (missing + out_of_step) * 9 / 10);
  for (int k : {0, 2, 3}) EXPECT_LE(health[k].degraded, 2) << FormatCameraHealth(health);
  EXPECT_GE(testing::CheckFixesAgainstTruth(run), static_cast<int>(run.records.size()) * 9 / 10);
  // A set never waited for the silent camera beyond its deadline.
  EXPECT_LT(run.worst_set_s, 0.1 + sc.source.frame_timeout_ms / 1000.0 + 0.3);
  EXPECT_GE(run.gige[1].disconnects, 1);
  EXPECT_GE(run.gige[1].reconnects, 1);
  EXPECT_EQ(run.served[1].stalls, 1);
  const std::string text = FormatCameraHealth(health);
  EXPECT_NE(text.find("CAM1: in the fix in"), std::string::npos) << text;
  EXPECT_NE(text.find("recovered by itself"), std::string::npos) << text;
  std::cerr << text << "fixes without CAM1: " << fixes_without_cam1 << "; " << run.records.size()
            << " sets in " << run.elapsed_s << " s; CAM1 back in a fix " << recovery_s
            << " s after it answered again (bound " << bound_s << " s)\n"
            << timeline;
}

// CAM2 serves the scene frame before the others' for kLagSets sets.
constexpr int kLagSets = 15;
FaultScenario LagScenario(double max_camera_skew_ms) {
  FaultScenario sc = BaseScenario();
  sc.rig.lags.push_back(ParseLagFault("CAM2:1"));
  sc.tracker.max_camera_skew_ms = max_camera_skew_ms;
  sc.done = [](const FaultRun& run) { return static_cast<int>(run.records.size()) >= kLagSets; };
  return sc;
}

TEST(TrackerFaults, ACameraAFrameLateIsLeftOutByItsTimestamp) {
  const int kSets = kLagSets;
  FaultRun run;
  RUN_OR_SKIP(LagScenario(50.0), "127.0.0.70", run);
  ASSERT_EQ(run.records.size(), static_cast<size_t>(kSets));
  int out_of_step = 0;
  for (size_t i = 0; i < run.records.size(); ++i) {
    const TrackRecord& r = run.records[i];
    const CameraTrackState& c = r.cameras[2];
    if (run.sets[i].frames[2].status != FrameStatus::kOk) continue;
    // The virtual cameras stamp their frames with the scene time: CAM2's is one period older.
    EXPECT_EQ(c.mode, "out-of-step") << "set " << i;
    EXPECT_EQ(c.status, "frame 100.0 ms older than the others' (out of step)") << "set " << i;
    EXPECT_FALSE(c.used);
    out_of_step += c.mode == "out-of-step";
    if (r.has_fix) {
      EXPECT_EQ(r.n_cameras, 3) << "set " << i;
    }
  }
  EXPECT_GE(out_of_step, kSets - 2);
  EXPECT_GE(testing::CheckFixesAgainstTruth(run), kSets - 2);
  const std::string text = FormatCameraHealth(SummarizeCameraHealth(run.records));
  EXPECT_NE(text.find("x frame 100.0 ms older than the others' (out of step)"), std::string::npos)
      << text;
}

TEST(TrackerFaults, ACameraAFrameLateIsRejectedByTheRefinementWithoutComparableClocks) {
  const int kSets = kLagSets;
  FaultRun run;
  // No timestamp check, as for cameras without synchronized clocks.
  RUN_OR_SKIP(LagScenario(0.0), "127.0.0.80", run);
  ASSERT_EQ(run.records.size(), static_cast<size_t>(kSets));
  int rejected = 0;
  for (size_t i = 0; i < run.records.size(); ++i) {
    const TrackRecord& r = run.records[i];
    if (!r.has_fix || run.sets[i].frames[2].status != FrameStatus::kOk) continue;
    // Its match is one frame's motion (~0.1 m, ~50 px) away from where the others put the target.
    EXPECT_FALSE(r.cameras[2].used) << "set " << i;
    EXPECT_EQ(r.cameras[2].status.rfind("rejected by the refinement", 0), 0u)
        << "set " << i << ": " << r.cameras[2].status;
    rejected += !r.cameras[2].used;
  }
  EXPECT_GE(rejected, kSets - 2);
  EXPECT_GE(testing::CheckFixesAgainstTruth(run), kSets - 2);
}

}  // namespace
}  // namespace collinear
