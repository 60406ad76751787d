// The GigE path end to end: virtual rig (Aravis fake GigE cameras on loopback) -> GVCP/GVSP ->
// Aravis stream -> GigeFrameSource. The test process runs in its own network namespace (when it
// may, i.e. as root), so nothing leaves its private loopback.
#include "frontend/gige_source.h"

#include <arv.h>
#include <gtest/gtest.h>

#include <signal.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <fstream>
#include <iterator>
#include <opencv2/imgcodecs.hpp>
#include <regex>
#include <thread>

#include "estimation/errors.h"
#include "frontend/virtual_rig.h"
#include "tests/gige_test_util.h"
#include "tests/test_support.h"

namespace collinear {
namespace {

using testing::SameImage;
using testing::SceneFrameOf;

// Before any thread exists.
const bool kIsolated = testing::EnterPrivateNetwork();

constexpr int kWidth = 1292;
constexpr int kHeight = 964;

// Two cameras x 5 frames of 1292 x 964 colour noise, written once for all tests.
const std::string& Dataset() {
  static const std::string dir = [] {
    const std::string d = testing::MakeTempDir("collinear_gige_");
    testing::WriteDataset(d, 2, 5, kWidth, kHeight, /*colour=*/true);
    return d;
  }();
  return dir;
}

VirtualRigOptions RigOptions(const std::string& first_address) {
  VirtualRigOptions o;
  o.dataset_dir = Dataset();
  o.fps = 10.0;
  o.first_address = first_address;
  return o;
}

// Starts the rig, or skips when this process may neither use a private network namespace nor add
// loopback addresses (not root).
#define START_RIG_OR_SKIP(rig)                                                                 \
  do {                                                                                         \
    try {                                                                                      \
      (rig).Start();                                                                           \
    } catch (const InputError& e) {                                                            \
      if (!kIsolated) GTEST_SKIP() << "no private network namespace and: " << e.what();        \
      FAIL() << e.what();                                                                      \
    }                                                                                          \
  } while (0)

GigeSourceOptions SourceOptions(const VirtualRig& rig) {
  GigeSourceOptions o;
  o.cameras = rig.Addresses();
  o.fps = 10.0;
  o.frame_timeout_ms = 1500;  // generous: a loaded 2-core machine
  return o;
}

TEST(GigeFrameSource, DeliversEveryFrameBitForBitAt10HzForTwoCameras) {
  VirtualRig rig(RigOptions("127.0.0.10"));
  START_RIG_OR_SKIP(rig);
  const int kSets = 12;  // loops the 5-frame dataset twice
  GigeSourceOptions o = SourceOptions(rig);
  // The capture thread triggers ahead of the consumer (queue_sets): a schedule of kSets sets,
  // so that the rig serves exactly the sets taken.
  o.max_sets = kSets;
  GigeFrameSource source(o);
  EXPECT_EQ(source.CameraNames(), (std::vector<std::string>{"CAM0", "CAM1"}));  // serials

  const auto start = std::chrono::steady_clock::now();
  int first = -1;
  std::vector<int64_t> last_id(2, -1);
  for (int k = 0; k < kSets; ++k) {
    FrameSet set;
    ASSERT_TRUE(source.Next(&set));
    EXPECT_EQ(set.index, k);
    ASSERT_EQ(set.frames.size(), 2u);
    for (int c = 0; c < 2; ++c) {
      const Frame& f = set.frames[c];
      ASSERT_EQ(f.status, FrameStatus::kOk) << "set " << k << " camera " << c;
      EXPECT_EQ(f.camera, "CAM" + std::to_string(c));
      EXPECT_EQ(f.format, PixelFormat::kMono8);
      ASSERT_EQ(f.image.cols, kWidth);
      ASSERT_EQ(f.image.rows, kHeight);
      const int frame = SceneFrameOf(rig, c, f.image);
      ASSERT_GE(frame, 0) << "set " << k << " camera " << c << ": image is no dataset frame";
      if (first < 0) first = frame;
      // Same scene frame in both cameras, advancing by one per trigger, looping.
      EXPECT_EQ(frame, (first + k) % rig.FrameCount()) << "set " << k << " camera " << c;
      if (last_id[c] >= 0) {
        EXPECT_EQ(f.frame_id, last_id[c] % 65535 + 1);  // consecutive GVSP block ids
      }
      last_id[c] = f.frame_id;
      EXPECT_GT(f.t_ns, 0);
    }
  }
  const double elapsed_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  EXPECT_GE(elapsed_s, (kSets - 1) / 10.0 - 0.02);  // paced at 10 Hz, not faster
  for (const GigeCameraStats& s : source.Stats()) {
    EXPECT_EQ(s.ok, kSets) << s.name;
    EXPECT_EQ(s.incomplete, 0) << s.name;
    EXPECT_EQ(s.missing, 0) << s.name;
    EXPECT_EQ(s.missing_packets, 0u) << s.name;
  }
  // One frame per software trigger, no more.
  for (const VirtualCameraStats& s : rig.Stats()) EXPECT_EQ(s.frames_served, kSets) << s.name;
}

TEST(GigeFrameSource, GenicamFeaturesAndBayerRg8) {
  VirtualRig rig(RigOptions("127.0.0.14"));
  START_RIG_OR_SKIP(rig);
  {
    GError* error = nullptr;
    ArvCamera* camera = arv_camera_new(rig.Addresses()[1].c_str(), &error);
    ASSERT_TRUE(camera != nullptr && error == nullptr) << (error ? error->message : "");
    EXPECT_STREQ(arv_camera_get_device_serial_number(camera, nullptr), "CAM1");
    EXPECT_EQ(arv_camera_get_integer(camera, "Width", nullptr), kWidth);
    EXPECT_EQ(arv_camera_get_integer(camera, "Height", nullptr), kHeight);
    EXPECT_STREQ(arv_camera_get_pixel_format_as_string(camera, nullptr), "Mono8");
    EXPECT_NEAR(arv_camera_get_exposure_time(camera, nullptr), 5000.0, 1.0);
    EXPECT_NEAR(arv_camera_get_frame_rate(camera, nullptr), 10.0, 1e-6);
    EXPECT_TRUE(arv_camera_is_software_trigger_supported(camera, nullptr));
    g_object_unref(camera);
  }
  GigeSourceOptions o = SourceOptions(rig);
  o.pixel_format = "BayerRG8";
  o.exposure_us = 2000.0;
  GigeFrameSource source(o);
  int first = -1;
  for (int k = 0; k < 3; ++k) {
    FrameSet set;
    ASSERT_TRUE(source.Next(&set));
    for (int c = 0; c < 2; ++c) {
      const Frame& f = set.frames[c];
      ASSERT_EQ(f.status, FrameStatus::kOk);
      EXPECT_EQ(f.format, PixelFormat::kBayerRg8);
      // Independent of the rig: the RGGB samples of the dataset's colour PNG.
      int frame = -1;
      for (int n = 0; n < rig.FrameCount() && frame < 0; ++n) {
        const cv::Mat bgr =
            cv::imread(DatasetFramePath(Dataset(), "CAM" + std::to_string(c), n));
        bool same = true;
        for (int r = 0; r < kHeight && same; r += 7) {
          for (int col = 0; col < kWidth && same; col += 5) {
            const cv::Vec3b px = bgr.at<cv::Vec3b>(r, col);
            const uint8_t want = (r % 2 == 0 && col % 2 == 0)   ? px[2]
                                 : (r % 2 == 1 && col % 2 == 1) ? px[0]
                                                                : px[1];
            same = f.image.at<uint8_t>(r, col) == want;
          }
        }
        if (same && SameImage(f.image, ToSensorFormat(bgr, PixelFormat::kBayerRg8))) frame = n;
      }
      ASSERT_GE(frame, 0) << "set " << k << " camera " << c;
      if (first < 0) first = frame;
      EXPECT_EQ(frame, (first + k) % rig.FrameCount());
    }
  }
}

// The schedule tests below count sets against the wall clock, so the source's own capture must
// take much less than a period: with Aravis' default packets (~930 of 1.3 kB per 1292 x 964
// frame) two frames took more than half a period at load 10-18 and the source itself made sets
// late (LateSets 2 for 0, gaps 3-11 for >= 12); with 65000-byte packets (~20 a frame, as the live
// path uses) a capture takes a few ms.
VirtualRigOptions ScheduleRigOptions(const std::string& first_address) {
  VirtualRigOptions o = RigOptions(first_address);
  o.packet_size_bytes = 65000;
  return o;
}

TEST(GigeFrameSource, AravisCameraTestOpensAndStreamsAVirtualCamera) {
  // 65000-byte packets: ~20 a frame instead of ~930 for arv-camera-test's stream thread.
  VirtualRig rig(ScheduleRigOptions("127.0.0.20"));
  START_RIG_OR_SKIP(rig);
  std::string out;
  const std::string address = rig.Addresses()[0];
  ASSERT_EQ(testing::RunCommand("arv-camera-test-0.8 -n " + address + " --duration=3", &out), 0)
      << out;
  std::smatch m;
  ASSERT_TRUE(std::regex_search(out, m, std::regex("n_completed_buffers\\s*=\\s*(\\d+)"))) << out;
  const int completed = std::stoi(m[1]);
  EXPECT_GE(completed, 15) << out;  // free running at the rig's 10 Hz for 3 s
  EXPECT_LE(completed, 40) << out;
  ASSERT_TRUE(std::regex_search(out, m, std::regex("n_failures\\s*=\\s*(\\d+)"))) << out;
  const int failures = std::stoi(m[1]);
  ASSERT_TRUE(std::regex_search(out, m, std::regex("n_timeouts\\s*=\\s*(\\d+)"))) << out;
  const int timeouts = std::stoi(m[1]);
  // Loopback loses nothing: the only failure allowed is a frame timed out by a stream thread
  // starved of CPU (1 in 21 at load ~10 with the suite beside it), and rarely.
  EXPECT_EQ(failures, timeouts) << out;
  EXPECT_LE(timeouts * 10, completed) << out;
  EXPECT_NE(out.find("CAM0"), std::string::npos) << out;  // the serial number it printed
}

TEST(GigeFrameSource, AravisToolReadsFeaturesOfAVirtualCamera) {
  // Debian 12 ships arv-tool-0.8 in aravis-tools-cli, which scripts/install_deps.sh installs.
  ASSERT_EQ(testing::RunCommand("command -v arv-tool-0.8"), 0)
      << "arv-tool-0.8 is missing: install aravis-tools-cli (make deps)";
  VirtualRig rig(RigOptions("127.0.0.22"));
  START_RIG_OR_SKIP(rig);
  std::string out;
  const std::string address = rig.Addresses()[0];
  ASSERT_EQ(testing::RunCommand("arv-tool-0.8 -a " + address + " control Width Height", &out), 0)
      << out;
  EXPECT_NE(out.find("1292"), std::string::npos) << out;
  EXPECT_NE(out.find("964"), std::string::npos) << out;
}

TEST(GigeFrameSource, LostPacketsAreCountedAndTheirFramesFlaggedIncomplete) {
  VirtualRigOptions ro = RigOptions("127.0.0.24");
  // ~930 packets per frame: about 40% of the frames arrive complete.
  ro.lost_packet_ratio = 0.001;
  VirtualRig rig(ro);
  START_RIG_OR_SKIP(rig);
  GigeSourceOptions o = SourceOptions(rig);
  GigeFrameSource source(o);
  const int kSets = 20;
  int ok = 0, incomplete = 0;
  for (int k = 0; k < kSets; ++k) {
    FrameSet set;
    ASSERT_TRUE(source.Next(&set));
    for (int c = 0; c < 2; ++c) {
      const Frame& f = set.frames[c];
      ASSERT_TRUE(f.status == FrameStatus::kOk || f.status == FrameStatus::kIncomplete)
          << FrameStatusName(f.status);
      if (f.status == FrameStatus::kOk) {
        ++ok;
        EXPECT_GE(SceneFrameOf(rig, c, f.image), 0) << "a complete frame must be exact";
      } else {
        ++incomplete;
        EXPECT_TRUE(f.image.empty());
      }
    }
  }
  EXPECT_GT(ok, 0);
  EXPECT_GT(incomplete, 0);
  int64_t counted_ok = 0, counted_incomplete = 0;
  uint64_t requests = 0, missing_packets = 0;
  for (const GigeCameraStats& s : source.Stats()) {
    counted_ok += s.ok;
    counted_incomplete += s.incomplete;
    requests += s.resend_requests;
    missing_packets += s.missing_packets;
    EXPECT_EQ(s.missing, 0) << s.name;
  }
  EXPECT_EQ(counted_ok, ok);
  EXPECT_EQ(counted_incomplete, incomplete);
  // Every lost packet was asked for again; Aravis 0.8's fake camera does not answer resend
  // requests, so none comes back and the frames stay incomplete.
  EXPECT_GE(requests, static_cast<uint64_t>(incomplete));
  EXPECT_GE(missing_packets, static_cast<uint64_t>(incomplete));
}

// LateSets counts the sets the caller asked for more than half a period after they were due
// (the tracker's processing not keeping the rate), one per slow call, and none when it keeps up.
TEST(GigeFrameSource, LateSetsCountsSetsAskedForAfterTheirDueTime) {
  VirtualRig rig(ScheduleRigOptions("127.0.0.44"));
  START_RIG_OR_SKIP(rig);
  GigeSourceOptions o = SourceOptions(rig);
  o.fps = 5.0;  // period 200 ms: a late set is one asked for > 100 ms after it was due
  o.queue_sets = 0;  // no capture queue: Next() triggers, and a late call drops the set
  GigeFrameSource source(o);
  FrameSet set;
  for (int k = 0; k < 3; ++k) ASSERT_TRUE(source.Next(&set));
  EXPECT_EQ(source.LateSets(), 0) << "the caller kept up with the rate";
  // Set 3 is due 200 ms after set 2; asking 330 ms after set 2 returned is >= 130 ms late.
  std::this_thread::sleep_for(std::chrono::milliseconds(330));
  ASSERT_TRUE(source.Next(&set));
  EXPECT_EQ(source.LateSets(), 1);
  // Back in time for set 4 (due 400 ms after set 2): the schedule was kept, no second count.
  ASSERT_TRUE(source.Next(&set));
  EXPECT_EQ(source.LateSets(), 1);
  EXPECT_EQ(source.DroppedSets(), 1);
  for (const GigeCameraStats& s : source.Stats()) EXPECT_EQ(s.ok, 5) << s.name;
}

// With the capture queue (queue_sets) a consumer's transient stall of 2.5 periods loses no set:
// the capture thread keeps the schedule, the sets wait in the queue, and the consumer gets every
// set of the schedule in order, each complete.
TEST(GigeFrameSource, CaptureQueueAbsorbsATransientStall) {
  VirtualRig rig(ScheduleRigOptions("127.0.0.46"));
  START_RIG_OR_SKIP(rig);
  GigeSourceOptions o = SourceOptions(rig);
  o.fps = 10.0;  // period 100 ms
  o.queue_sets = 3;
  o.max_sets = 10;
  GigeFrameSource source(o);
  FrameSet set;
  std::vector<int64_t> indices;
  for (int k = 0; k < 10; ++k) {
    ASSERT_TRUE(source.Next(&set));
    indices.push_back(set.index);
    for (const Frame& f : set.frames) EXPECT_EQ(f.status, FrameStatus::kOk) << "set " << k;
    // One slow frame set: 250 ms, 2.5 periods (pull mode would drop two sets here).
    if (k == 3) std::this_thread::sleep_for(std::chrono::milliseconds(250));
  }
  EXPECT_FALSE(source.Next(&set)) << "max_sets reached";
  for (int k = 0; k < 10; ++k) EXPECT_EQ(indices[k], k);
  EXPECT_EQ(source.DroppedSets(), 0);
  for (const GigeCameraStats& s : source.Stats()) EXPECT_EQ(s.ok, 10) << s.name;
}

// A consumer steadily slower than the rate (150 ms per set at 20 Hz) drops sets and says so,
// instead of falling ever further behind: every set it gets is at most the queue's length plus
// its own processing old, and the schedule's sets it did not get are counted as dropped.
TEST(GigeFrameSource, SlowConsumerDropsSetsAndStaysCurrent) {
  VirtualRig rig(ScheduleRigOptions("127.0.0.48"));
  START_RIG_OR_SKIP(rig);
  GigeSourceOptions o = SourceOptions(rig);
  o.fps = 20.0;  // period 50 ms
  o.queue_sets = 2;
  GigeFrameSource source(o);
  FrameSet set;
  int64_t last = -1, gaps = 0;
  for (int k = 0; k < 10; ++k) {
    ASSERT_TRUE(source.Next(&set));
    // The set's age when handed over: trigger time (host clock, ns) to now.
    const double age_ms = (g_get_real_time() * 1000 - set.t_ns) * 1e-6;
    EXPECT_LT(age_ms, 2 * 50 + 150 + 150) << "set " << set.index << " (queue 2 x 50 ms + one "
                                              << "150 ms set + slack for a loaded machine)";
    EXPECT_GT(set.index, last);
    if (last >= 0) gaps += set.index - last - 1;
    last = set.index;
    std::this_thread::sleep_for(std::chrono::milliseconds(150));
  }
  // 10 sets took 1.5 s, 30 of the schedule: about 20 were dropped, all counted.
  EXPECT_GE(gaps, 12);
  EXPECT_GE(source.DroppedSets(), gaps);
}

// The trigger schedule phase-locked to the cameras' trigger-check grid (trigger_grid_hz): the
// virtual cameras look for a trigger only every 1 / trigger_poll_hz s of the wall clock (here
// 100 ms, once per set), so an unlocked trigger waits up to a period (50 ms on average) for its
// frame to leave; locked, each set is triggered trigger_grid_lead_ms (20 ms) before a look, and
// its frames are in lead + transfer after the trigger. Each camera still serves the same scene
// frame, one new one per set, and each look sends at most one frame.
TEST(GigeFrameSource, ScheduleLockedToTheTriggerGridGetsItsFramesALeadAfterTheTrigger) {
  VirtualRigOptions ro = RigOptions("127.0.0.50");
  ro.trigger_poll_hz = 10.0;  // the grid: once per 100 ms set
  ro.packet_size_bytes = 65000;  // as the live path: ~20 packets a frame, not ~930
  VirtualRig rig(ro);
  START_RIG_OR_SKIP(rig);
  GigeSourceOptions o = SourceOptions(rig);
  o.fps = 10.0;
  o.queue_sets = 0;  // Next() triggers: its return time minus the trigger time is the capture's
  o.trigger_grid_hz = 10.0;
  o.trigger_grid_lead_ms = 20.0;
  GigeFrameSource source(o);
  FrameSet set;
  std::vector<double> capture_ms;
  std::vector<double> after_look_ms;  // a frame's arrival after the grid's look that served it
  std::vector<double> lead_ms;        // the grid's look after the set's trigger time
  std::vector<int> frames;
  const int64_t grid_ns = 100000000;  // the fake cameras' grid: CLOCK_REALTIME, every 100 ms
  for (int k = 0; k < 16; ++k) {
    ASSERT_TRUE(source.Next(&set));
    const int64_t real_now_ns = g_get_real_time() * 1000;
    capture_ms.push_back((real_now_ns - set.t_ns) * 1e-6);
    const int64_t real_minus_steady_ns =
        real_now_ns - std::chrono::duration_cast<std::chrono::nanoseconds>(
                          std::chrono::steady_clock::now().time_since_epoch())
                          .count();
    // The trigger went out after set.t_ns, so the camera served it at the first look after that.
    const int64_t look_ns = (set.t_ns + grid_ns - 1) / grid_ns * grid_ns;
    lead_ms.push_back((look_ns - set.t_ns) * 1e-6);
    for (const Frame& f : set.frames) {
      after_look_ms.push_back((f.received_t_ns + real_minus_steady_ns - look_ns) * 1e-6);
    }
    ASSERT_EQ(set.frames.size(), 2u);
    for (const Frame& f : set.frames) ASSERT_EQ(f.status, FrameStatus::kOk) << "set " << k;
    const int frame = SceneFrameOf(rig, 0, set.frames[0].image);
    EXPECT_EQ(SceneFrameOf(rig, 1, set.frames[1].image), frame) << "set " << k;
    frames.push_back(frame);
    if (k > 0) {
      // Triggered a whole number of grid periods (100 ms) apart, on the same phase of the grid.
      EXPECT_EQ(frame, (frames[k - 1] + 1) % rig.FrameCount()) << "set " << k;
    }
  }
  // The first sets of an acquisition come late in Aravis' fake camera (virtual_rig.cc); then
  // lead 20 ms + the transfer of two 1292 x 964 frames in 65000-byte packets on loopback (a few
  // ms, more when the machine is loaded). Unlocked, the median would be ~50 ms + the transfer.
  std::vector<double> tail(capture_ms.begin() + 4, capture_ms.end());
  std::sort(tail.begin(), tail.end());
  // Against the grid itself, not against set.t_ns: under load the pacing thread wakes a few ms
  // after its due time (set.t_ns is then less than the lead before the look; gige_source_test
  // failed at 12-17 ms for 19 at load 13-17). 1 ms for reading the two clocks apart.
  // Only sets triggered in the half period before a look: a trigger just after a look can still
  // be taken by it when the camera's thread itself looked late (load; seen at -80 ms).
  for (size_t i = 8; i < after_look_ms.size(); ++i) {
    if (lead_ms[i / 2] > 50.0) continue;
    EXPECT_GE(after_look_ms[i], -1.0) << "a frame cannot leave before the grid's look (frame "
                                      << i << ", trigger " << lead_ms[i / 2] << " ms before it)";
  }
  // Locked: each set triggered the lead (20 ms) before a look, less the pacing thread's wake-up
  // latency; unlocked the trigger would fall anywhere in the 100 ms (median 50 ms).
  std::vector<double> leads(lead_ms.begin() + 4, lead_ms.end());
  std::sort(leads.begin(), leads.end());
  EXPECT_LE(leads[leads.size() / 2], 20.0 + 1.0) << "median trigger lead before the look, ms";
  EXPECT_GE(leads[leads.size() / 2], 20.0 - 10.0) << "median trigger lead before the look, ms";
  // So the capture: the lead + the transfer (a few ms, more under load); unlocked ~50 ms + it.
  EXPECT_LT(tail[tail.size() / 2], 45.0) << "median capture time, ms";
  for (const VirtualCameraStats& s : rig.Stats()) EXPECT_EQ(s.frames_served, 16) << s.name;
}

TEST(GigeSourceOptions, TriggerGridNeedsAsManyLooksAsSetsAndALeadWithinAPeriod) {
  GigeSourceOptions o;
  o.cameras = {"127.0.0.1"};
  o.fps = 30.0;
  o.trigger_grid_hz = 20.0;
  std::string error;
  EXPECT_FALSE(o.Check(&error));
  EXPECT_EQ(error.rfind("trigger_grid_hz", 0), 0u) << error;
  o.trigger_grid_hz = 30.0;
  o.trigger_grid_lead_ms = 40.0;  // the grid's period is 33.3 ms
  EXPECT_FALSE(o.Check(&error));
  EXPECT_EQ(error.rfind("trigger_grid_lead_ms", 0), 0u) << error;
  o.trigger_grid_lead_ms = 6.0;
  EXPECT_TRUE(o.Check(&error)) << error;
}

TEST(GigeFrameSource, LaggingCameraServesThePreviousSceneFrame) {
  VirtualRigOptions ro = RigOptions("127.0.0.28");
  ro.lags.push_back(ParseLagFault("CAM1:1"));
  VirtualRig rig(ro);
  START_RIG_OR_SKIP(rig);
  GigeFrameSource source(SourceOptions(rig));
  for (int k = 0; k < 6; ++k) {
    FrameSet set;
    ASSERT_TRUE(source.Next(&set));
    ASSERT_EQ(set.frames[0].status, FrameStatus::kOk);
    ASSERT_EQ(set.frames[1].status, FrameStatus::kOk);
    const int f0 = SceneFrameOf(rig, 0, set.frames[0].image);
    const int f1 = SceneFrameOf(rig, 1, set.frames[1].image);
    ASSERT_GE(f0, 0);
    ASSERT_GE(f1, 0);
    EXPECT_EQ(f1, (f0 + rig.FrameCount() - 1) % rig.FrameCount()) << "set " << k;
  }
}

TEST(GigeFrameSource, StalledCameraGivesMissingSlotsWhileTheOtherDeliversAndComesBack) {
  VirtualRigOptions ro = RigOptions("127.0.0.32");
  ro.stalls.push_back(ParseStallFault("CAM1:3s@1.5s"));
  VirtualRig rig(ro);
  START_RIG_OR_SKIP(rig);
  GigeSourceOptions o = SourceOptions(rig);
  o.frame_timeout_ms = 400;
  o.reconnect_interval_ms = 300;
  GigeFrameSource source(o);
  int cam0_ok = 0, cam1_bad = 0, cam1_ok_after = 0, sets = 0;
  double worst_next_s = 0.0;
  const auto start = std::chrono::steady_clock::now();
  // Until CAM1 has been silent and then delivered 10 sets again (at most 30 s).
  while (cam1_ok_after < 10 &&
         std::chrono::steady_clock::now() - start < std::chrono::seconds(30)) {
    FrameSet set;
    const auto t0 = std::chrono::steady_clock::now();
    ASSERT_TRUE(source.Next(&set));
    worst_next_s = std::max(
        worst_next_s,
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    ++sets;
    const Frame& f0 = set.frames[0];
    const Frame& f1 = set.frames[1];
    ASSERT_EQ(f0.status, FrameStatus::kOk) << "set " << sets << ": the healthy camera stalled";
    ++cam0_ok;
    const int s0 = SceneFrameOf(rig, 0, f0.image);
    ASSERT_GE(s0, 0);
    if (getenv("GIGE_DEBUG")) {
      const GigeCameraStats st = source.Stats()[1];
      fprintf(stderr, "t=%.2f set %d CAM1 %s s0=%d s1=%d conn=%d rec=%ld stale=%ld (%s)\n",
              std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count(),
              sets, FrameStatusName(f1.status), s0,
              f1.status == FrameStatus::kOk ? SceneFrameOf(rig, 1, f1.image) : -1,
              st.connected, st.reconnects, st.stale, st.last_error.c_str());
    }
    if (f1.status == FrameStatus::kOk) {
      // In step with CAM0, also after it came back.
      EXPECT_EQ(SceneFrameOf(rig, 1, f1.image), s0) << "set " << sets;
      if (cam1_bad > 0) ++cam1_ok_after;
    } else {
      EXPECT_TRUE(f1.status == FrameStatus::kMissing || f1.status == FrameStatus::kError)
          << FrameStatusName(f1.status);
      ++cam1_bad;
      cam1_ok_after = 0;
    }
  }
  EXPECT_GE(cam1_bad, 15) << "CAM1 was silent for 3 s at 10 Hz";
  EXPECT_EQ(cam1_ok_after, 10) << "CAM1 did not come back";
  // A set never waits for the silent camera longer than its deadline (plus scheduling).
  EXPECT_LT(worst_next_s, 0.1 + o.frame_timeout_ms / 1000.0 + 0.5);
  const std::vector<GigeCameraStats> stats = source.Stats();
  EXPECT_EQ(stats[0].ok, sets);
  EXPECT_EQ(stats[0].disconnects, 0);
  EXPECT_GE(stats[1].disconnects, 1);
  EXPECT_GE(stats[1].reconnects, 1);
  EXPECT_EQ(stats[1].missing + stats[1].errors, cam1_bad);
  EXPECT_EQ(rig.Stats()[1].stalls, 1);
}

// A stream opened while another camera streams on the same interface gets its own camera's frames.
// CAM0 free-runs ahead (its GVSP block ids ~30-90 ahead of CAM1's, which has served no frame);
// CAM1 is opened five times meanwhile and must deliver its triggered frames each time. With
// Aravis' packet-socket receiver (GigeSourceOptions::packet_socket) the ring opened for CAM1's
// stream took CAM0's packets until its filter was attached, the first such block id became its
// last frame, and CAM1's own frames, with ids below it, were discarded as late: the restarted
// camera of tracker_fault_test that got no frame after its reconnection (benchmarks/README.md,
// "Session 8: flt8").
TEST(GigeFrameSource, AStreamOpenedWhileAnotherCameraStreamsGetsItsOwnCamerasFrames) {
  VirtualRig rig(RigOptions("127.0.0.52"));
  START_RIG_OR_SKIP(rig);
  GigeSourceOptions busy = SourceOptions(rig);
  busy.cameras = {rig.Addresses()[0]};
  busy.trigger = GigeTrigger::kFreeRun;
  busy.fps = 30.0;
  busy.queue_sets = 0;
  GigeFrameSource source0(busy);
  std::atomic<bool> stop{false};
  std::atomic<int> cam0_frames{0};
  std::thread consumer([&] {
    FrameSet set;
    while (!stop && source0.Next(&set)) cam0_frames += set.frames[0].status == FrameStatus::kOk;
  });
  const auto start = std::chrono::steady_clock::now();
  while (cam0_frames < 30 && std::chrono::steady_clock::now() - start < std::chrono::seconds(20)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  }
  EXPECT_GE(cam0_frames, 30) << "CAM0 does not free-run";
  for (int session = 0; session < 5; ++session) {
    GigeSourceOptions o = SourceOptions(rig);
    o.cameras = {rig.Addresses()[1]};
    o.queue_sets = 0;
    o.frame_timeout_ms = 1000;
    o.reconnect_after_missing = 0;  // no second chance: the first connection must work
    GigeFrameSource source1(o);
    int ok = 0;
    for (int k = 0; k < 3; ++k) {
      FrameSet set;
      ASSERT_TRUE(source1.Next(&set));
      ok += set.frames[0].status == FrameStatus::kOk;
    }
    const GigeCameraStats stats = source1.Stats()[0];
    EXPECT_GE(ok, 2) << "session " << session << ": CAM1's frames did not come ("
                     << stats.missing << " missing) while CAM0 streamed";
  }
  stop = true;
  consumer.join();
}

TEST(GigeFrameSource, UnreachableAddressIsAnInputError) {
  GigeSourceOptions o;
  o.cameras = {"127.0.0.99"};  // nothing listens there
  try {
    GigeFrameSource source(o);
    FAIL() << "opened a camera that does not exist";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("127.0.0.99"), std::string::npos) << e.what();
  }
  o.cameras = {"CAM0"};  // a serial: needs broadcast discovery, refused by default
  EXPECT_THROW(GigeFrameSource source(o), InputError);
}

TEST(GigeFrameSource, OpensBySerialThroughDiscoveryInsideAPrivateNamespace) {
  if (!kIsolated) {
    GTEST_SKIP() << "discovery broadcasts on every interface: only inside a private namespace";
  }
  VirtualRig rig(RigOptions("127.0.0.36"));
  START_RIG_OR_SKIP(rig);
  GigeSourceOptions o = SourceOptions(rig);
  o.cameras = {"CAM1", "CAM0"};  // serial numbers, in another order than the addresses
  o.allow_discovery = true;
  GigeFrameSource source(o);
  EXPECT_EQ(source.CameraNames(), (std::vector<std::string>{"CAM1", "CAM0"}));
  FrameSet set;
  ASSERT_TRUE(source.Next(&set));
  ASSERT_EQ(set.frames[0].status, FrameStatus::kOk);
  ASSERT_EQ(set.frames[1].status, FrameStatus::kOk);
  const int f1 = SceneFrameOf(rig, 1, set.frames[0].image);  // slot 0 is CAM1
  EXPECT_GE(f1, 0);
  EXPECT_EQ(SceneFrameOf(rig, 0, set.frames[1].image), f1);
}

// Runs a shell command in a thread; the destructor stops the process it started (SIGTERM to the
// pid the command wrote to pid_file) and joins.
class BackgroundCommand {
 public:
  BackgroundCommand(const std::string& command, const std::string& pid_file)
      : pid_file_(pid_file), thread_([this, command] { status_ = testing::RunCommand(command); }) {}
  ~BackgroundCommand() { Stop(); }
  int Stop() {
    if (thread_.joinable()) {
      std::ifstream in(pid_file_);
      long pid = 0;
      if (in >> pid && pid > 0) kill(static_cast<pid_t>(pid), SIGTERM);
      thread_.join();
    }
    return status_;
  }

 private:
  std::string pid_file_;
  int status_ = -1;
  std::thread thread_;
};

TEST(VirtualRigApp, ServesTheDatasetAsASubprocessAndStopsOnSigterm) {
  const std::string address = "127.0.0.40";
  const int kSets = 4;
  const std::string log = testing::MakeTempDir("collinear_gige_app_") + "/rig.log";
  const std::string pid_file = log + ".pid";
  // Runs until SIGTERM (sent after the source closed, as a user stops it).
  BackgroundCommand app(testing::CollinearBinary() + " virtual-rig --dataset=" + Dataset() +
                            " --fps=10 --address=" + address + " --duration_s=120 > " + log +
                            " 2>&1 & echo $! > " + pid_file + "; wait $!",
                        pid_file);
  auto read_log = [&] {
    std::ifstream in(log);
    return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  };
  const auto start = std::chrono::steady_clock::now();
  while (read_log().find("virtual-rig: ready") == std::string::npos &&
         std::chrono::steady_clock::now() - start < std::chrono::seconds(30)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  if (read_log().find("virtual-rig: ready") == std::string::npos) {
    app.Stop();
    if (!kIsolated) GTEST_SKIP() << "no private network namespace: " << read_log();
    FAIL() << "the virtual-rig subprocess did not come up: " << read_log();
  }
  GigeSourceOptions o;
  o.cameras = {address, "127.0.0.41"};
  o.fps = 10.0;
  o.frame_timeout_ms = 1500;
  // The capture thread triggers ahead of the consumer (queue_sets): a schedule of kSets sets,
  // so that exactly the sets taken are triggered.
  o.max_sets = kSets;
  auto source = std::make_unique<GigeFrameSource>(o);
  // The expected images, from an in-process rig on the same dataset (no Start: no network).
  VirtualRig reference(RigOptions(address));
  int first = -1;
  for (int k = 0; k < kSets; ++k) {
    FrameSet set;
    ASSERT_TRUE(source->Next(&set));
    for (int c = 0; c < 2; ++c) {
      ASSERT_EQ(set.frames[c].status, FrameStatus::kOk);
      const int frame = SceneFrameOf(reference, c, set.frames[c].image);
      ASSERT_GE(frame, 0);
      if (first < 0) first = frame;
      EXPECT_EQ(frame, (first + k) % reference.FrameCount());
    }
  }
  source.reset();
  EXPECT_EQ(app.Stop(), 0) << read_log();
  const std::string out = read_log();
  EXPECT_NE(out.find("CAM1 at 127.0.0.41"), std::string::npos) << out;
  // The final status line: each camera served exactly the triggered frames.
  EXPECT_NE(out.find("CAM0 " + std::to_string(kSets) + "  CAM1 " + std::to_string(kSets)),
            std::string::npos)
      << out;
}

}  // namespace
}  // namespace collinear
