// The live path under faults: a short dataset served by the virtual rig (Aravis fake GigE cameras
// on loopback, in this test process's private network namespace), received by GigeFrameSource,
// tracked by the Tracker with "oracle" camera stages. The images are seeded noise, one per camera
// and frame, and an oracle stage recognises which dataset frame it was given by the image's
// contents (a hash of every byte) and reports the true projection of that frame's target. So the
// records show exactly what the pipeline did with the frames (which camera had a usable frame of
// which scene time, what the tracker left out and said about it), independent of the image
// detection; and a fix can be checked against the truth to 1 mm.
#ifndef COLLINEAR_TESTS_FAULT_FIXTURES_H_
#define COLLINEAR_TESTS_FAULT_FIXTURES_H_

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <sstream>
#include <string>
#include <string_view>
#include <vector>

#include "estimation/errors.h"
#include "estimation/rig_io.h"
#include "frontend/camera_health.h"
#include "frontend/gige_source.h"
#include "frontend/tracker.h"
#include "frontend/virtual_rig.h"
#include "tests/gige_test_util.h"
#include "tests/test_support.h"

namespace collinear {
namespace testing {

constexpr int kFaultFrames = 6;  // dataset frames (looping)

// The target of dataset frame f: on a circle of 0.1 m radius in the middle of the room rig's
// working volume, 60 degrees apart from one frame to the next (~0.1 m: ~50 px in the images).
inline Eigen::Vector3d FaultTruthAt(int f) {
  const double a = 2.0 * M_PI * f / kFaultFrames;
  return {149.85 + 0.1 * std::cos(a), 246.45 + 0.1 * std::sin(a), 351.2 + 0.05 * std::sin(a)};
}

inline size_t ImageHash(const cv::Mat& image) {
  if (image.empty() || !image.isContinuous()) return 0;
  return std::hash<std::string_view>()(std::string_view(
      reinterpret_cast<const char*>(image.data), image.total() * image.elemSize()));
}

// The room rig's four cameras (configs/room_rig.yaml) x kFaultFrames noise images (1292 x 964
// Mono8), written once.
struct FaultWorld {
  std::string dir;
  Rig rig;
};
inline const FaultWorld& TheFaultWorld() {
  static const FaultWorld world = [] {
    FaultWorld w;
    w.dir = MakeTempDir("collinear_fault_");
    w.rig = ReadRig(ConfigPath("room_rig.yaml"));
    WriteDataset(w.dir, static_cast<int>(w.rig.cameras.size()), kFaultFrames,
                 w.rig.cameras[0].image_size().cols, w.rig.cameras[0].image_size().rows,
                 /*colour=*/false);
    std::filesystem::copy_file(ConfigPath("room_rig.yaml"), w.dir + "/rig.yaml",
                               std::filesystem::copy_options::overwrite_existing);
    return w;
  }();
  return world;
}

// Recognises the dataset frame by the image and reports the truth there.
class OracleStage : public CameraProcessor {
 public:
  OracleStage(const Camera& camera, std::map<size_t, int> frame_of_hash)
      : camera_(camera), frame_of_hash_(std::move(frame_of_hash)) {}
  CameraOutput Process(const Frame& frame, const CameraHint&) override {
    CameraOutput out;
    out.mode = "tracking";
    const auto it = frame_of_hash_.find(ImageHash(frame.image));
    if (it == frame_of_hash_.end()) {
      out.status = FrameStatus::kError;
      out.note = "the image is no dataset frame";
      last_frame_ = -2;
      return out;
    }
    last_frame_ = it->second;
    CameraMatch m;
    if (camera_.ProjectToPixel(FaultTruthAt(it->second), &m.pixel) != ProjectionStatus::kOk) {
      out.status = FrameStatus::kError;
      out.note = "the target does not project";
      return out;
    }
    m.score = 0.95;
    m.sigma_px = 0.3;
    m.from_tracking = true;
    out.candidates.push_back(m);
    return out;
  }
  bool Research(const PixelPoint&, CameraMatch*) override { return false; }
  void Feedback(const CameraRefinement&) override {}
  // The dataset frame of the last image processed (-1 none yet, -2 unknown image).
  int last_frame() const { return last_frame_; }

 private:
  Camera camera_;
  std::map<size_t, int> frame_of_hash_;
  std::atomic<int> last_frame_{-1};
};

struct FaultRun {
  std::vector<TrackRecord> records;
  std::vector<FrameSet> sets;          // frames without images (status, t_ns)
  // The dataset frame seen in each set by the first camera that is not degraded (-1: none).
  std::vector<int> scene_frame;
  // The same camera's dataset frame by its frame's timestamp (VirtualRig::SceneIndexAtTime), as
  // `collinear track` matches the truth.
  std::vector<int> frame_by_time;
  std::vector<GigeCameraStats> gige;   // at the end
  std::vector<VirtualCameraStats> served;
  double worst_set_s = 0.0;            // longest Next() + Process()
  double rig_start_to_first_set_s = 0.0;
  double elapsed_s = 0.0;              // first Next() to the end
};

struct FaultScenario {
  VirtualRigOptions rig;           // dataset_dir and first_address are filled in
  GigeSourceOptions source;        // cameras filled in
  TrackerOptions tracker;
  // Called after each set with the run so far; true: stop.
  std::function<bool(const FaultRun&)> done;
  double max_run_s = 30.0;
};

// Runs the scenario. Returns false (and sets *skip) when this process may not use a private
// network namespace and the rig cannot start.
inline bool RunFaultScenario(FaultScenario sc, const std::string& first_address, FaultRun* run,
                             std::string* skip, bool isolated) {
  const FaultWorld& world = TheFaultWorld();
  sc.rig.dataset_dir = world.dir;
  sc.rig.first_address = first_address;
  VirtualRig rig(sc.rig);
  try {
    rig.Start();
  } catch (const InputError& e) {
    if (!isolated) {
      *skip = std::string("no private network namespace and: ") + e.what();
      return false;
    }
    throw;
  }
  const auto rig_start = std::chrono::steady_clock::now();
  std::vector<std::unique_ptr<CameraProcessor>> stages;
  std::vector<OracleStage*> oracles;
  for (size_t k = 0; k < world.rig.cameras.size(); ++k) {
    std::map<size_t, int> hashes;
    for (int f = 0; f < rig.FrameCount(); ++f) {
      hashes[ImageHash(rig.ExpectedImage(static_cast<int>(k), f))] = f;
    }
    auto stage = std::make_unique<OracleStage>(world.rig.cameras[k], std::move(hashes));
    oracles.push_back(stage.get());
    stages.push_back(std::move(stage));
  }
  Tracker tracker(world.rig, std::move(stages), sc.tracker);
  sc.source.cameras = rig.Addresses();
  GigeFrameSource source(sc.source);
  const auto start = std::chrono::steady_clock::now();
  run->rig_start_to_first_set_s = std::chrono::duration<double>(start - rig_start).count();
  while (std::chrono::steady_clock::now() - start <
         std::chrono::duration<double>(sc.max_run_s)) {
    FrameSet set;
    const auto t0 = std::chrono::steady_clock::now();
    if (!source.Next(&set)) break;
    TrackRecord rec = tracker.Process(set);
    run->worst_set_s = std::max(
        run->worst_set_s,
        std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count());
    int frame = -1, by_time = -1;
    for (size_t k = 0; k < oracles.size() && frame < 0; ++k) {
      if (rec.cameras[k].status.empty() && rec.cameras[k].mode == "tracking") {
        frame = oracles[k]->last_frame();
        by_time = rig.SceneFrame(rig.SceneIndexAtTime(set.frames[k].t_ns));
      }
    }
    run->scene_frame.push_back(frame);
    run->frame_by_time.push_back(by_time);
    for (Frame& f : set.frames) f.image.release();
    run->sets.push_back(set);
    run->records.push_back(std::move(rec));
    if (sc.done && sc.done(*run)) break;
  }
  run->elapsed_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  run->gige = source.Stats();
  run->served = rig.Stats();
  return true;
}

// True when `camera` was out of the fix for a while and has been back in it for `sets` sets.
inline bool BackInTheFixFor(const FaultRun& run, int camera, int sets) {
  int bad = 0, good_after = 0;
  for (const TrackRecord& r : run.records) {
    if (!r.cameras[camera].used) {
      ++bad;
      good_after = 0;
    } else if (bad > 0) {
      ++good_after;
    }
  }
  return bad > 0 && good_after >= sets;
}

// Seconds from the rig's `camera` answering again (the end of its last stall) to the reception of
// its first frame that was in a fix after that (Frame::received_t_ns; both steady clock); -1 when
// it never stalled or never came back into the fix.
inline double RecoverySeconds(const FaultRun& run, int camera) {
  const double back_s = run.served[camera].last_back_s;
  if (back_s <= 0.0) return -1.0;
  for (size_t i = 0; i < run.records.size(); ++i) {
    const double received_s = run.sets[i].frames[camera].received_t_ns * 1e-9;
    if (run.records[i].cameras[camera].used && received_s >= back_s) return received_s - back_s;
  }
  return -1.0;
}

// The bound GigeFrameSource guarantees from a camera answering again to its frame back in a set,
// with one reconnection (frontend/gige_source.h, "Reconnection, bounded", which states it): a GVCP
// try pending on the old connection returns at its next try (Aravis: every 0.5 s), the next probe
// (at once after the loss, then every reconnect_interval_ms) finds the camera within
// probe_timeout_ms, the reconnection takes 0.6 s at most (0.01-0.1 s on loopback; CI load), and
// the frame comes with the set after it (two set periods). No second reconnection fits in it:
// a retry by the reconnect_after_missing rule takes that many sets of frame_timeout_ms more.
inline double ReconnectionBoundSeconds(const GigeSourceOptions& source) {
  const double kAravisGvcpTryS = 0.5, kReconnectS = 0.6;
  return kAravisGvcpTryS + source.probe_timeout_ms / 1000.0 +
         source.reconnect_interval_ms / 1000.0 + kReconnectS + 2.0 / source.fps;
}

// The source's timeline of a camera (GigeCameraStats::events) against the rig's stall, in
// seconds after the camera went silent: for failure messages.
inline std::string FormatOutage(const FaultRun& run, int camera) {
  const double down_s = run.served[camera].last_down_s;
  std::ostringstream os;
  os.setf(std::ios::fixed);
  os.precision(3);
  os << run.served[camera].name << ": silent at 0, answering again at "
     << run.served[camera].last_back_s - down_s << " s; source:\n";
  for (const auto& [t_s, what] : run.gige[camera].events) os << "  " << t_s - down_s << " " << what << "\n";
  // Each camera set by set: + in the fix, m missing, o out of step, i incomplete, b busy or
  // late (the tracker), . otherwise left out; * marks a set without a fix.
  for (size_t k = 0; k < run.served.size(); ++k) {
    os << "  " << run.served[k].name << " ";
    for (const TrackRecord& r : run.records) {
      const CameraTrackState& c = r.cameras[k];
      char ch = '.';
      if (c.used) {
        ch = '+';
      } else if (c.mode == "out-of-step") {
        ch = 'o';
      } else if (c.status.rfind("missing", 0) == 0) {
        ch = 'm';
      } else if (c.status.rfind("incomplete", 0) == 0) {
        ch = 'i';
      } else if (c.status.find("busy") != std::string::npos ||
                 c.status.find("timeout") != std::string::npos) {
        ch = 'b';
      }
      os << ch;
    }
    os << "\n";
  }
  os << "  fix  ";
  for (const TrackRecord& r : run.records) os << (r.has_fix ? ' ' : '*');
  os << "\n";
  return os.str();
}

// Every fix of the run is the truth of the frame its healthy cameras saw, within 1 mm; returns
// the fixes.
inline int CheckFixesAgainstTruth(const FaultRun& run) {
  int fixes = 0;
  for (size_t i = 0; i < run.records.size(); ++i) {
    const TrackRecord& r = run.records[i];
    if (!r.has_fix) continue;
    ++fixes;
    EXPECT_GE(run.scene_frame[i], 0) << "set " << i << ": a fix without a healthy camera";
    if (run.scene_frame[i] < 0) continue;
    EXPECT_LT((r.xyz - FaultTruthAt(run.scene_frame[i])).norm(), 1e-3)
        << "set " << i << ": the fix is not the truth of the scene its cameras saw";
    EXPECT_EQ(run.frame_by_time[i], run.scene_frame[i])
        << "set " << i << ": the frame's timestamp does not give the dataset frame it shows";
  }
  return fixes;
}

}  // namespace testing
}  // namespace collinear

#endif  // COLLINEAR_TESTS_FAULT_FIXTURES_H_
