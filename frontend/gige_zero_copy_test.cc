// Zero-copy frames out of Aravis (GigeSourceOptions::consumer_sets): a delivered Frame's image is
// the memory Aravis wrote the frame into, taken out of the stream until the last Frame referring
// to it is released. Over the virtual rig in a private network namespace (as gige_source_test).
#include <gtest/gtest.h>
#include <pthread.h>
#include <sched.h>

#include <string>
#include <thread>
#include <vector>

#include "estimation/errors.h"
#include "frontend/gige_source.h"
#include "frontend/thread_priority.h"
#include "frontend/virtual_rig.h"
#include "tests/gige_test_util.h"
#include "tests/test_support.h"

namespace collinear {
namespace {

using testing::SameImage;

const bool kIsolated = testing::EnterPrivateNetwork();

constexpr int kWidth = 1292;
constexpr int kHeight = 964;

const std::string& Dataset() {
  static const std::string dir = [] {
    const std::string d = testing::MakeTempDir("collinear_gige_zc_");
    testing::WriteDataset(d, 2, 5, kWidth, kHeight, /*colour=*/false);
    return d;
  }();
  return dir;
}

VirtualRigOptions RigOptions(const std::string& first_address) {
  VirtualRigOptions o;
  o.dataset_dir = Dataset();
  o.fps = 10.0;
  o.first_address = first_address;
  o.packet_size_bytes = 65000;  // as the live path: ~20 packets a frame
  return o;
}

#define START_RIG_OR_SKIP(rig)                                                          \
  do {                                                                                  \
    try {                                                                               \
      (rig).Start();                                                                    \
    } catch (const InputError& e) {                                                     \
      if (!kIsolated) GTEST_SKIP() << "no private network namespace and: " << e.what(); \
      FAIL() << e.what();                                                               \
    }                                                                                   \
  } while (0)

// The dataset frame a frame shows, by its GVSP timestamp (the rig stamps the scene time of the
// image it serves), not by its content: what the content must be.
int ServedFrame(const VirtualRig& rig, const Frame& f) {
  return rig.SceneFrame(rig.SceneIndexAtTime(f.t_ns));
}

bool HasEvent(const GigeCameraStats& s, const std::string& what) {
  for (const auto& e : s.events) {
    if (e.second.find(what) != std::string::npos) return true;
  }
  return false;
}

// Frames held across many later sets keep their content bit for bit, while the stream goes on
// with the pool's other buffers.
TEST(GigeZeroCopy, HeldFramesKeepTheirContentAcrossManyLaterSets) {
  VirtualRig rig(RigOptions("127.0.0.60"));
  START_RIG_OR_SKIP(rig);
  GigeSourceOptions o;
  o.cameras = rig.Addresses();
  o.fps = 20.0;
  o.frame_timeout_ms = 1500;
  o.n_buffers = 3;
  o.queue_sets = 2;
  o.consumer_sets = 8;  // pool at most 3 + 2 + 8 + 1 = 14 per camera
  const int kHeld = 6, kLater = 24;
  o.max_sets = kHeld + kLater;
  GigeFrameSource source(o);
  std::vector<FrameSet> held;
  for (int k = 0; k < kHeld + kLater; ++k) {
    FrameSet set;
    ASSERT_TRUE(source.Next(&set));
    for (int c = 0; c < 2; ++c) {
      const Frame& f = set.frames[c];
      ASSERT_EQ(f.status, FrameStatus::kOk) << "set " << k << " camera " << c;
      ASSERT_EQ(f.image.rows, kHeight);
      ASSERT_EQ(f.image.cols, kWidth);
      // Right when delivered (the later sets each check their own and are then released).
      ASSERT_TRUE(SameImage(f.image, rig.ExpectedImage(c, ServedFrame(rig, f))))
          << "set " << k << " camera " << c;
    }
    if (k < kHeld) held.push_back(set);
  }
  // 24 sets later (the stream's 3 buffers each refilled ~8 times): still the images of their own
  // scene frames, and each held frame in memory of its own.
  std::vector<const uchar*> data;
  for (int k = 0; k < kHeld; ++k) {
    for (int c = 0; c < 2; ++c) {
      const Frame& f = held[k].frames[c];
      EXPECT_TRUE(SameImage(f.image, rig.ExpectedImage(c, ServedFrame(rig, f))))
          << "held set " << k << " camera " << c << " changed under its Frame";
      for (const uchar* p : data) EXPECT_NE(p, f.image.data);
      data.push_back(f.image.data);
    }
  }
  for (const GigeCameraStats& s : source.Stats()) {
    EXPECT_EQ(s.ok, kHeld + kLater) << s.name;
    EXPECT_EQ(s.no_buffer, 0) << s.name;
    // The pool: n_buffers + queue_sets + consumer_sets + 1 = 14 buffers for 30 frames held
    // 6 at a time (recycled, not one buffer per frame).
    EXPECT_EQ(s.pool_buffers, o.n_buffers + o.queue_sets + o.consumer_sets + 1) << s.name;
  }
}

// A consumer that holds more sets than the pool has buffers for: the camera is not triggered,
// its slot is missing with the reason counted and on the timeline (never a held frame
// overwritten), and it delivers again as soon as frames are released; no reconnection.
TEST(GigeZeroCopy, ExhaustedPoolGivesMissingFramesWithTheReasonAndRecovers) {
  VirtualRig rig(RigOptions("127.0.0.62"));
  START_RIG_OR_SKIP(rig);
  GigeSourceOptions o;
  o.cameras = rig.Addresses();
  o.fps = 10.0;
  o.frame_timeout_ms = 1500;
  o.n_buffers = 2;
  o.queue_sets = 0;     // Next() triggers each set itself
  o.consumer_sets = 1;  // pool at most 2 + 0 + 1 + 1 = 4 buffers per camera
  GigeFrameSource source(o);
  std::vector<FrameSet> held;
  for (int k = 0; k < 4; ++k) {
    FrameSet set;
    ASSERT_TRUE(source.Next(&set));
    for (const Frame& f : set.frames) ASSERT_EQ(f.status, FrameStatus::kOk) << "set " << k;
    held.push_back(set);
  }
  // All 4 buffers of each camera held: the next sets get no frame.
  for (int k = 4; k < 7; ++k) {
    FrameSet set;
    ASSERT_TRUE(source.Next(&set));
    for (const Frame& f : set.frames) {
      EXPECT_EQ(f.status, FrameStatus::kMissing) << "set " << k;
      EXPECT_TRUE(f.image.empty());
    }
  }
  for (const GigeCameraStats& s : source.Stats()) {
    EXPECT_EQ(s.no_buffer, 3) << s.name;
    EXPECT_EQ(s.missing, 3) << s.name;
    EXPECT_EQ(s.pool_buffers, 4) << s.name;
    EXPECT_EQ(s.disconnects, 0) << s.name << ": a full pool is no camera fault";
    EXPECT_TRUE(HasEvent(s, "no free frame buffer")) << s.name;
  }
  // Not triggered while dry: the rig served only the 4 held frames per camera.
  for (const VirtualCameraStats& s : rig.Stats()) EXPECT_EQ(s.frames_served, 4) << s.name;
  // The held frames are intact.
  for (size_t k = 0; k < held.size(); ++k) {
    for (int c = 0; c < 2; ++c) {
      const Frame& f = held[k].frames[c];
      EXPECT_TRUE(SameImage(f.image, rig.ExpectedImage(c, ServedFrame(rig, f))))
          << "held set " << k << " camera " << c;
    }
  }
  // Released (all but the newest set): delivered again, bit for bit.
  held.erase(held.begin(), held.begin() + 3);
  for (int k = 7; k < 12; ++k) {
    FrameSet set;
    ASSERT_TRUE(source.Next(&set));
    for (int c = 0; c < 2; ++c) {
      const Frame& f = set.frames[c];
      ASSERT_EQ(f.status, FrameStatus::kOk) << "set " << k << " camera " << c;
      EXPECT_TRUE(SameImage(f.image, rig.ExpectedImage(c, ServedFrame(rig, f))))
          << "set " << k << " camera " << c;
    }
  }
  const Frame& kept = held[0].frames[0];
  EXPECT_TRUE(SameImage(kept.image, rig.ExpectedImage(0, ServedFrame(rig, kept))));
  for (const GigeCameraStats& s : source.Stats()) {
    EXPECT_EQ(s.no_buffer, 3) << s.name;
    EXPECT_EQ(s.ok, 4 + 5) << s.name;
    EXPECT_EQ(s.pool_buffers, 4) << s.name;
    EXPECT_TRUE(HasEvent(s, "frame buffers free again")) << s.name;
  }
}

TEST(ThreadPriority, SetsSchedFifoOnTheCallingThreadOnlyOrSaysWhy) {
  std::string why;
  EXPECT_TRUE(SetCurrentThreadRealtime(0, &why));  // 0: nothing to do
  EXPECT_FALSE(SetCurrentThreadRealtime(100, &why));
  EXPECT_NE(why.find("maximum"), std::string::npos) << why;
  int policy = -1;
  bool ok = false;
  std::thread t([&] {
    std::string error;
    ok = SetCurrentThreadRealtime(3, &error);
    sched_param p{};
    pthread_getschedparam(pthread_self(), &policy, &p);
    if (ok) {
      EXPECT_EQ(p.sched_priority, 3);
    } else {
      EXPECT_FALSE(error.empty());
    }
  });
  t.join();
  if (!ok) GTEST_SKIP() << "SCHED_FIFO not permitted here (not root?)";
  EXPECT_EQ(policy, SCHED_FIFO);
  sched_param p{};
  int mine = -1;
  pthread_getschedparam(pthread_self(), &mine, &p);
  EXPECT_EQ(mine, SCHED_OTHER) << "only the calling thread";
}

}  // namespace
}  // namespace collinear
