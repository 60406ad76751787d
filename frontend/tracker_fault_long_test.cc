// The stall exactly: one camera silent for five seconds, then back (label long).
#include <gtest/gtest.h>

#include <iostream>

#include "tests/fault_fixtures.h"

namespace collinear {
namespace {

const bool kIsolated = testing::EnterPrivateNetwork();

TEST(TrackerFaultsLong, OneCameraStopsForFiveSecondsAndComesBackByItself) {
  testing::FaultScenario sc;
  sc.rig.fps = 10.0;
  sc.rig.packet_size_bytes = 65000;
  sc.rig.stalls.push_back(ParseStallFault("CAM3:5s@2s"));
  sc.source.fps = 10.0;
  sc.source.frame_timeout_ms = 500;
  sc.tracker.max_camera_skew_ms = 50.0;
  sc.max_run_s = 40.0;
  sc.done = [](const testing::FaultRun& run) { return testing::BackInTheFixFor(run, 3, 20); };
  testing::FaultRun run;
  std::string skip;
  if (!testing::RunFaultScenario(sc, "127.0.0.90", &run, &skip, kIsolated)) GTEST_SKIP() << skip;
  const std::vector<CameraHealth> health = SummarizeCameraHealth(run.records);
  const std::string text = FormatCameraHealth(health);
  ASSERT_EQ(health.size(), 4u);
  EXPECT_EQ(health[3].outages, 1) << text;
  // 5 s at 10 Hz = 50 sets, plus up to 1.5 s to notice the loss and reconnect (reconnection
  // every reconnect_interval_ms = 1 s by default).
  EXPECT_GE(health[3].longest_outage, 40) << text;
  EXPECT_LE(health[3].longest_outage, 50 + 25) << text;
  EXPECT_TRUE(health[3].recovered) << text;
  // Back within what the source guarantees once the camera answers again, with one reconnection
  // (testing::ReconnectionBoundSeconds, as in tracker_fault_test).
  const double bound_s = testing::ReconnectionBoundSeconds(sc.source);
  const double recovery_s = testing::RecoverySeconds(run, 3);
  const std::string timeline = testing::FormatOutage(run, 3);
  EXPECT_GE(recovery_s, 0.0) << timeline;
  EXPECT_LE(recovery_s, bound_s) << timeline << text;
  int fixes_during = 0, sets_during = 0;
  for (const TrackRecord& r : run.records) {
    if (r.cameras[3].used) continue;
    ++sets_during;
    fixes_during += r.has_fix && r.n_cameras == 3;
  }
  EXPECT_GE(fixes_during, sets_during * 9 / 10) << text;
  EXPECT_GE(testing::CheckFixesAgainstTruth(run), static_cast<int>(run.records.size()) * 9 / 10);
  EXPECT_LT(run.worst_set_s, 0.1 + sc.source.frame_timeout_ms / 1000.0 + 0.3);
  EXPECT_GE(run.gige[3].reconnects, 1);
  std::cerr << text << "fixes during the outage: " << fixes_during << " of " << sets_during
            << " sets; " << run.records.size() << " sets in " << run.elapsed_s << " s; CAM3 back in a fix "
            << recovery_s << " s after it answered again (bound " << bound_s << " s)\n"
            << timeline;
}

}  // namespace
}  // namespace collinear
