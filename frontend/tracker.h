// The real-time multi-camera tracker (chapter 3): per-camera stages running in parallel, one
// worker thread per camera fed through a bounded queue, then the estimation layer's epipolar
// correspondence, refinement (Table 3.3), intersection and drill-bit tip, and a TrackRecord per
// frame set.
//
// The per-camera stage (detection <-> tracking state machine, Figure 3.9) is behind the
// CameraProcessor interface, so that the image work lives in frontend/ and the tracker only
// orchestrates; estimation is asked for every adjustment. A camera whose result does not arrive
// within camera_timeout_ms is treated as missing for that frame set: a late or lost camera never
// stalls the others.
#ifndef COLLINEAR_FRONTEND_TRACKER_H_
#define COLLINEAR_FRONTEND_TRACKER_H_

#include <atomic>
#include <chrono>
#include <future>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "estimation/bwb_model.h"
#include "estimation/camera.h"
#include "estimation/correspondence.h"
#include "estimation/refinement.h"
#include "estimation/tip.h"
#include "frontend/bounded_queue.h"
#include "frontend/frame.h"
#include "frontend/geometry_stage.h"
#include "frontend/track_output.h"
#include "frontend/track_report.h"

namespace collinear {

// What the tracker tells a camera's stage before it processes a frame.
struct CameraHint {
  std::optional<PixelPoint> predicted;  // projection of the previous 3D fix, px
  std::optional<double> distance_m;     // camera-to-target distance of the previous fix, m
};

// What a camera's stage found in one frame.
struct CameraOutput {
  std::string mode = "detection";       // "detection" or "tracking" (the state it ran in)
  std::vector<CameraMatch> candidates;  // best first; one in tracking mode, up to five in detection
  // A second image point on the drill bit, towards the tip, for the best candidate (px), when the
  // stage measured the bit's 2D direction.
  std::optional<PixelPoint> bit_along;
  FrameStatus status = FrameStatus::kOk;
  std::string note;  // why the camera is degraded, "" when it is not
  CameraStageTimes times;  // the stage's own timing, ms (added to the tracker's StageTimer)
  // Set by the tracker's worker, not by the stage: the worker thread's CPU time in Process, and
  // the wait from the job's hand-off to the start of Process (queue + wake-up), ms. With the
  // wall-clock times they tell cost from load on a shared machine.
  double cpu_ms = -1.0;
  double wake_ms = -1.0;
};

class CameraProcessor {
 public:
  virtual ~CameraProcessor() = default;
  // Runs on the camera's worker thread.
  virtual CameraOutput Process(const Frame& frame, const CameraHint& hint) = 0;
  // A small-window search near `predicted` in the frame last processed (refinement step 3/4).
  // Runs on the tracker's thread after Process returned.
  virtual bool Research(const PixelPoint& predicted, CameraMatch* found) = 0;
  // The refinement's verdict for this camera: the state for the next frame (tracking from the
  // final pixel when there is one, else detection).
  virtual void Feedback(const CameraRefinement& refinement) = 0;
};

struct TrackerOptions {
  RefinementOptions refinement;
  CorrespondenceOptions correspondence;
  TipOptions tip;
  bool estimate_tip = true;
  // The BWB centre model (estimation/bwb_model.h): the final adjustment of a fix intersects the
  // matched centres as images of C + k r n_i, with the chuck axis from the used cameras' bit
  // lines (or the previous frame's axis), so that the reported centre, covariance and tip are
  // the chuck's, not the flat template's. Off: the plain intersection of the refinement.
  bool bwb_model = true;
  BwbModelOptions bwb;
  // The chuck axis is taken from the bit planes only when they are this well conditioned (the
  // middle/largest singular value of the stacked plane normals, tip.h; 0.3 ~ planes 33 deg
  // apart), because an axis error of a degree moves the centre by ~0.4 mm; otherwise the last
  // well-conditioned axis is used, and without one the centre is the plain intersection.
  double bwb_min_axis_ratio = 0.3;
  // A camera's result later than this after the frame set is dispatched is missing, ms; 0 waits
  // for every camera (offline sources such as a recorded dataset).
  double camera_timeout_ms = 200.0;
  // Frames waiting per camera worker.
  int queue_capacity = 2;
  // For cameras with synchronized clocks (PTP-synchronized cameras, the virtual rig, a recorded
  // dataset): a frame whose timestamp (Frame::t_ns) is more than this from the median of the
  // set's frames shows another scene time (a lagging camera) and is left out of the set, ms;
  // 0: the cameras' clocks are not comparable, no check.
  double max_camera_skew_ms = 0.0;
  // The joint tracking stage (tracking from geometry, frontend/geometry_stage.h); null: the
  // cameras track on their own (per-camera LK from the previous fix's projection).
  std::shared_ptr<MotionStage> motion_stage;

  bool Check(std::string* error) const;
};

class Tracker {
 public:
  // processors[k] serves rig camera k.
  Tracker(const Rig& rig,
          std::vector<std::unique_ptr<CameraProcessor>> processors,
          const TrackerOptions& options);
  ~Tracker();
  Tracker(const Tracker&) = delete;
  Tracker& operator=(const Tracker&) = delete;

  // Processes one synchronized frame set (frames in rig order, as FrameSource delivers them).
  TrackRecord Process(const FrameSet& set);

  const StageTimer& timer() const { return timer_; }

 private:
  struct Job {
    Frame frame;
    CameraHint hint;
    std::chrono::steady_clock::time_point handed_off;
    std::shared_ptr<std::promise<CameraOutput>> result;
  };
  struct Worker {
    std::unique_ptr<CameraProcessor> processor;
    std::unique_ptr<BoundedQueue<Job>> queue;
    std::thread thread;
    // A job still running from an earlier set: the camera is busy (late) and skips new sets
    // until it finishes.
    std::shared_future<CameraOutput> pending;
    bool has_pending = false;
  };

  Rig rig_;
  TrackerOptions options_;
  std::vector<Worker> workers_;
  std::optional<Eigen::Vector3d> previous_;  // the refinement's (plain) point of the last fix
  std::optional<Eigen::Vector3d> previous_axis_;  // the last chuck axis measured, unit
  StageTimer timer_;
};

}  // namespace collinear

#endif  // COLLINEAR_FRONTEND_TRACKER_H_
