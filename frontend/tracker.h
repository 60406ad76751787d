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
#include <functional>
#include <future>
#include <memory>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "estimation/bwb_model.h"
#include "estimation/camera.h"
#include "estimation/correspondence.h"
#include "estimation/drill_adjustment.h"
#include "estimation/drill_observation.h"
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
  // false: this set's detection is budgeted out (TrackerOptions::failing_detection_every): a
  // camera in detection mode keeps the frame for the refinement's re-search and verdict
  // (Research, Feedback) but does not detect in it. A tracking camera tracks either way.
  bool detect = true;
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
  // Runs after Process returned, on the tracker's thread or another camera's worker
  // (TrackerOptions::research_on_workers), never at the same time as another call of this stage.
  virtual bool Research(const PixelPoint& predicted, CameraMatch* found) = 0;
  // The refinement's verdict for this camera: the state for the next frame (tracking from the
  // final pixel when there is one, else detection). Runs like Research.
  virtual void Feedback(const CameraRefinement& refinement) = 0;
  // The model-based measurement of the drill (frontend/drill_measure.h) in the frame last
  // processed, from a 3D guess of the BWB centre and the unit axis (body -> bit), m. False with
  // *why when the view is rejected or the stage cannot measure. Runs on the tracker's thread
  // after Process returned (before Feedback). The default: no such measurement.
  virtual bool MeasureDrill(const Eigen::Vector3d& centre,
                            const Eigen::Vector3d& axis,
                            DrillImageObservation* out,
                            std::string* why) {
    (void)centre;
    (void)axis;
    (void)out;
    *why = "this camera stage has no drill measurement";
    return false;
  }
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
  // The model-based drill measurement and 3D adjustment (CameraProcessor::MeasureDrill,
  // estimation/drill_adjustment.h): when a fix is made, every camera whose image holds the
  // chuck measures the drill's silhouettes and stripe edges around the fix, and the drill
  // adjustment replaces the fix's centre, covariance and tip; the cameras' tracked points are
  // then re-anchored on the adjusted model's projection. When it fails, the BWB-model /
  // intersection fix above stands.
  bool drill_model = true;
  DrillAdjustmentOptions drill;
  // The last drill axis is the measurement's guess while it is at most this many frame sets
  // old; older, the axis from the bit lines is used.
  int drill_axis_max_age = 3;
  // The previous drill fix is a prior of the adjustment when it is this recent (frame sets): its
  // axis with drill_prior_axis_sigma_rad per component (rad), and for a single measured camera
  // also its centre, carried forward at constant velocity, with drill_prior_sigma_m per axis
  // added (m); else one camera gives no drill fix. Defaults from the rendered room sequence's
  // motion at 10 Hz: the axis turns 4 deg per frame (median, 8 at p90), the centre's
  // constant-velocity prediction misses by 11 mm rms.
  // The refinement's cameras without a drill measurement join the drill adjustment with their
  // matched BWB centres (DrillCentreObservation). Off: on the rendered room sequence (300
  // frames) they made the BWB RMSE worse (2.1 vs 1.6 mm on drill fixes), the matches of the
  // cameras the measurement rejects being the unreliable ones.
  bool drill_bwb_centres = false;
  // With a single measured camera, though, they join: one camera's depth from the stripes'
  // scale is ~10 mm uncertain, a second camera's ray fixes it.
  bool drill_single_bwb_centres = true;
  // Their sigmas along / across the projected axis, px (at least the match's own sigma_px
  // times BwbModelOptions' along / across scale): the tracked matches' scatter about the true
  // pose's apparent centre (ApparentBwbCentre) in the cameras that joined single-camera fixes,
  // BayerRG8 and RGB8 alike: 0.23 px along, 1.45 px across (rms, n = 45 over room150 Bayer /
  // RGB8, demo100b, room1022 frames 200-499 and 560-630 Bayer, room1022 RGB8; the across
  // errors heavy-tailed, median 0.3-1.2 px; drill_measure_bayer_test CentreExperiment,
  // benchmarks/README.md Session 7: sig7b). Until session 7 these were the template path's
  // track_ray_sigma_px (2 px) times the scales, 0.74 / 2.74 px: such fixes' rms(err/sigma)
  // was 0.5-0.6 (room150 BayerRG8, 13 fixes), with these 0.9-1.0.
  double drill_single_centre_along_sigma_px = 0.25;
  double drill_single_centre_across_sigma_px = 1.45;
  int drill_prior_max_age = 1;
  double drill_prior_sigma_m = 0.015;
  double drill_prior_axis_sigma_rad = 0.08;
  // A single camera's drill fix (DrillAdjustmentResult::monocular: its depth from the chuck's
  // silhouette width, and the prior when recent) is used when its centre's largest sigma is at
  // most this, m.
  double drill_monocular_max_sigma_m = 0.1;
  // A drill fix farther than this from the refinement's point is not used (a measurement of
  // something else), m.
  double drill_max_shift_m = 0.05;
  // A drill fix of two or more cameras farther than drill_max_shift_m from the refinement's
  // point (and from the prediction) is still used when, in every camera both used, the
  // refinement's match is within this of the drill fix's projected apparent centre, px: the
  // images agree, the refinement's geometry does not (on room1022 frames 721-730 the two
  // cameras CAM1 and CAM3 face each other across the drill, their rays nearly collinear, and a
  // third camera's match 15 px off moved the refinement's point 60-84 mm while the drill fix
  // was right). The refinement's cameras whose match is farther are sent back to detection.
  double drill_max_match_offset_px = 4.0;
  // The drill track: the drill fixes (and the fixes re-made from its prediction, below), carried
  // forward at constant velocity. When there is no drill fix and the refinement's point is
  // farther than drill_max_shift_m per frame set from the track's prediction, the refinement
  // locked onto something else or its rays are nearly collinear: the fix is re-made from the
  // refinement's rays with the prediction as a prior (method "drill track"), its covariance
  // from both, the rays off by more than track_max_ray_chi (normalised) dropped and their
  // cameras sent back to detection. The prediction's sigma per axis grows by
  // track_prediction_sigma_m per frame set (room1022's truth: the constant-velocity prediction
  // misses by 5.6 / 6.5 / 6.8 mm rms in X / Y / Z, 75-86 mm at the sharpest turns). The track
  // coasts on such fixes for at most track_max_coast_sets frame sets after the last drill fix.
  int track_max_coast_sets = 10;
  double track_prediction_sigma_m = 0.008;
  // A template match's sigma as a ray of the re-made fix, px: its scatter about the true
  // centre's image on room1022 (1-6 px: the apparent centre and LK drift), not the NCC fit's.
  double track_ray_sigma_px = 2.0;
  double track_max_ray_chi = 3.0;
  // ... and only when the refinement's point is also this far from the prediction in their
  // combined covariance (sqrt of the Mahalanobis distance, dimensionless). A sudden turn moves
  // the drill off the prediction too (room1022 frame 340: 75 mm, chi 4.8, the refinement of
  // three cameras right): there the second drill measurement, around the refinement's point,
  // makes the fix before this test. A single camera's drill fix competes with the re-made fix
  // whenever there is a prediction. The re-made fix's rays are also dropped (worst first) while
  // it is farther than this from the prediction.
  double track_min_chi = 4.0;
  // Recovery of a lost track (the drill measurement from single cameras' strong candidates when
  // no refinement fix is made, tracker.cc RecoveryGuesses): tried while the drill track's last
  // point is at most recovery_max_age_sets frame sets old (its distance from the camera is the
  // guess of the depth), from candidates with an NCC score of at least recovery_min_score, the
  // recovery_max_guesses strongest ones. On cluttered300 frames 27-32 and 262-267 the drill is
  // visible in one or two cameras only, for up to 10 frame sets. On a weak track (an anchor,
  // below, at most recovery_max_age_sets old but none in the last drill_prior_max_age sets) a
  // detection weaker than recovery_min_score is not used as a template match in a refinement
  // fix of two cameras (only its own drill measurement may use it): two cameras have no
  // redundancy to check it by (room150 BayerRG8 frame 113: CAM1's candidate on a still thing
  // in its image corner, NCC 0.63, on CAM3's ray 256 mm off the drill, made a fix with 1.5-3 mm
  // sigmas).
  int recovery_max_age_sets = 30;
  double recovery_min_score = 0.8;
  int recovery_max_guesses = 2;
  // A single camera's drill fix (one measured camera, with or without other cameras' BWB
  // centres) is a weak fix: its depth rests on the chuck's apparent width, which on demosaiced
  // BayerRG8 images is biased by ~2 of its sigmas (room150 BayerRG8 frames 97-124: 210-230 mm
  // along the ray, sigma ~100 mm). Weak fixes are not fed back as the next one's centre prior (a
  // chain of them walked 300 mm off, each one's prior the last one's error): their prior is the
  // anchor, the last drill fix of two or more cameras, carried forward at constant velocity with
  // its sigma per axis growing by anchor_prediction_sigma_m per frame set since (room1022's
  // truth: that prediction misses by 43 / 104 / 248 mm rms per axis after 5 / 10 / 20 frame
  // sets, 8.6-12.4 mm per set).
  double anchor_prediction_sigma_m = 0.011;
  // ... for at most this many frame sets after the anchor; older, a single camera's depth rests
  // on its chuck's apparent width alone (on room150 BayerRG8 5 % of the range too close,
  // 210-230 mm, twice its sigma: a bias of the drill measurement on demosaiced images).
  int anchor_max_age_sets = 30;
  // A drill fix far from the refinement's point and the prediction overrules the refinement only
  // when at least this many cameras are in both and agree (drill_max_match_offset_px): with one,
  // the second camera of the drill fix is unchecked (cluttered300 frame 158: CAM2 agreed, CAM3
  // measured something 64 mm off, and the fix overruled CAM0's right match).
  int agree_min_shared_cameras = 2;
  // A fix not made by the drill adjustment (a template-path fix, a fix re-made from the drill
  // track) farther than this from the drill track's prediction (or its last point, with the
  // motion's sigma since), in their combined covariance (sqrt of the Mahalanobis distance,
  // dimensionless), carries the distance in its covariance: one of the two is wrong, and which
  // one the images do not say; the covariance covers either. Farther than
  // drill_monocular_max_sigma_m: no fix. (cluttered300: matches on distractors 53-114 mm off
  // with 3-11 mm sigmas, 1-10 frame sets after a drill fix.)
  double template_max_chi = 2.0;
  // Added to the covariance of a fix made without the drill adjustment (the template path),
  // per axis, m: the template matches' systematic offsets (above) are not in the refinement's
  // covariance. Measured on room1022 (see benchmarks/README.md, Session 4: lock).
  double template_sigma_floor_m = 0.003;
  // The reported tip covariance of a drill fix is the adjustment's (centre and axis propagated,
  // DrillAdjustmentResult::tip_covariance, its image samples already scaled by
  // drill_sigma_scale) times this squared, dimensionless. (Until session 7 the whole tip
  // covariance was scaled by 1.4, the same as drill_sigma_scale: for fixes of two or more
  // cameras without a centre prior the same as 1 now.)
  double drill_tip_sigma_scale = 1.0;
  // The reported covariance of a drill fix is the adjustment's (a priori) with its measured
  // cameras' image samples (axis samples, stripe edges) at their sigmas times this
  // (dimensionless; DrillAdjustmentOptions::image_covariance_scale): the calibration against
  // the measured scatter. The silhouette half-widths (a single camera's depth), the other
  // cameras' BWB centres and the priors keep their own sigmas, each measured for itself (until
  // session 7 the whole covariance was scaled: room150 BayerRG8's single-camera fixes had
  // rms(err/sigma) 0.44 along the ray). The robust thresholds of the adjustment stay on the
  // measurement's own sigmas. Measured on
  // the rendered room sequence (room1022, first 300 frames, drill fixes with 2-3 cameras), with
  // drill_measure's calibrated sample sigmas (DrillMeasureOptions axis/edge_sigma_scale 1.5 /
  // 1.4): rms(error / sigma) 1.42 / 1.46 / 1.30 in X / Y / Z with this at 1, while sigma0_hat
  // is 0.93 (median): the samples' errors are correlated within an image (and across the
  // cameras' shared truth), which their scatter does not show. (1.85 before drill_measure
  // calibrated its own sample sigmas.) Checked on cluttered300 in benchmarks/README.md.
  double drill_sigma_scale = 1.4;
  // Drill fixes of two or more measured cameras on BayerRG8 frames report instead the sandwich
  // covariance with errors shared by each image's samples (DrillAdjustmentOptions::common,
  // DrillCommonErrors): the samples' own sigmas (independent_scale 1) plus per camera a common
  // offset of the imaged axis line (across_px) and a common shift of the stripe edges along it
  // (along_px), px. Fitted to the drill fixes' errors against the truth (Gaussian likelihood
  // over 538 fixes of two and three cameras on four BayerRG8 sequences, benchmarks/README.md
  // "Session 8: sig8"; the per-view residuals against the true pose give 0.006-0.014 /
  // 0.013-0.026 px). drill_sigma_scale scaled every direction alike: two-camera Z 0.69-0.82
  // with X / Y ~1. On RGB8 / Mono8 frames drill_common_errors (default: disabled, the scalar
  // drill_sigma_scale: room1022's likelihood fit gives scale 1.3 with commons of 0.005 / 0.01
  // px, no better than the scalar 1.4). Single-camera fixes keep drill_sigma_scale (min_cameras).
  DrillCommonErrors drill_common_errors;
  DrillCommonErrors drill_common_errors_bayer{0.015, 0.0, 0.03, 0.0, 1.0, 2};
  // A drill fix of exactly two measured cameras whose residuals' chi-square exceeds its
  // (1 - this) quantile at the fix's redundancy r is no fix (DrillAdjustmentOptions::
  // two_camera_gate_probability; 0: no gate): sigma0_hat above 1.70 at r 27, 1.57 at r 40, 1.50
  // at r 50. b200 frame 342: sigma0_hat 2.56 at r ~40, 9 mm off with a 0.7 mm sigma. The good
  // fixes' sigma0_hat has a heavier tail than chi-square (the errors shared within an image):
  // room1022's two-camera fixes reach 1.59 at r 27 (frame 628, 0.3 mm off), hence 1e-6.
  double drill_two_camera_gate_probability = 1e-6;
  // Where the cameras' drill measurements run (CameraProcessor::MeasureDrill): true, on the
  // tracker's thread and the cameras' worker threads together, each taking the next measurement
  // left (each stage has its own frame and buffers, and its worker is idle between its Process
  // and the next set); false, one after another on the tracker's thread (the reference: the same
  // results, tested).
  bool drill_on_workers = true;
  // The same for the refinement's re-searches (CameraProcessor::Research) of one step and for
  // the cameras' verdicts (CameraProcessor::Feedback) at the end of a set: each group runs in
  // parallel on the tracker's thread and the cameras' workers (true), or one after another on
  // the tracker's thread (false, the reference: the same results, tested). Both were the long
  // sets' tail in bench_tracker's tracking mode (benchmarks/README.md, Session 4: p99).
  bool research_on_workers = true;
  // With camera_timeout_ms == 0 (waiting for every camera anyway): the tracker's thread, rather
  // than wait idle for the cameras' workers to wake up, runs the Process of the cameras whose
  // workers have not started theirs (the same results, tested). Not with a camera timeout: there
  // the tracker's thread must stay free to give up on a late camera.
  bool help_cameras = true;
  // A camera's result later than this after the frame set is dispatched is missing, ms; 0 waits
  // for every camera (offline sources such as a recorded dataset).
  double camera_timeout_ms = 200.0;
  // Frames waiting per camera worker.
  int queue_capacity = 2;
  // The detection budget of a failing camera: one left out of the fix for at least
  // failing_after_sets consecutive frame sets while two or more other cameras made it runs its
  // own detection (CameraHint::detect) only in every failing_detection_every-th set from then on;
  // in the others it is only re-searched around the fix's projection (the refinement's step 3,
  // every set) and drill-measured. 1: every set detects (the reference). A camera that cannot
  // see the BWB for long (the demo's CAM0, hidden by the drill body in every frame; room1022's
  // CAM0 in 901 of 1022 sets) then costs one detection per failing_detection_every sets instead
  // of one per set; one that becomes visible is back within that many sets even when the
  // re-search misses it (tracker_budget_test). failing_after_sets keeps short outages on a
  // detection every set: on room1022 (10 Hz offline) CAM2 is left out 54 times, 49 of them for
  // at most 10 sets, and there its own detection (40 px around the last fix's projection)
  // brings it back sooner than the re-search (24 px around the current one): budgeted from the
  // 2nd set, 15 more fixes had only two cameras and the tip RMSE rose from 0.47 to 0.54 mm
  // (benchmarks/README.md, Session 7: rate7).
  int failing_detection_every = 4;
  int failing_after_sets = 10;
  // The same budget for the rest of such a camera's per-set work: the refinement's re-search
  // around the fix's projection and its drill measurement, frame sets apart (the sets it
  // detects in, when equal to failing_detection_every): in the others it costs nothing. 1: every
  // set (the reference). The demo's CAM0 (never in the fix) was re-searched and drill-measured
  // in every set: about a third of the tracker's CPU per set (benchmarks/README.md, Session 8:
  // rs8). A camera shown again is back within this many sets (tracker_budget_test).
  int failing_research_every = 1;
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
    // Set: the job is this task on the camera's worker (a drill measurement) instead of
    // Process; it reports through its own means.
    std::function<void()> task;
    // Set when the tracker's thread may run the job too (help_cameras): whoever sets it first
    // runs it.
    std::shared_ptr<std::atomic<bool>> claimed;
  };
  // Whether camera k detects in this set (TrackerOptions::failing_detection_every).
  bool DetectsThisSet(int k) const;
  // Runs a Process job and fulfils its promise, unless another thread claimed it (false).
  static bool RunJob(CameraProcessor* processor, Job* job);
  // One camera's drill measurement (CameraProcessor::MeasureDrill) and its thread's CPU time, ms.
  struct DrillJob {
    DrillImageObservation observation;
    std::string why;
    bool ok = false;
    double cpu_ms = 0.0;
    bool on_worker = false;  // made on a camera's worker, not the tracker's thread
  };
  // Runs task(i, on_worker) once for every i < cameras.size(), each on one thread: this one and
  // (when on_workers) the idle workers of cameras[0..size-2], each taking the next i left, and
  // returns when all ran. on_worker: the task ran on a camera's worker, not this thread. A task
  // for camera cameras[i] must touch only that camera's stage (or its own i's data).
  void ShareOut(const std::vector<int>& cameras, bool on_workers,
                const std::function<void(size_t i, bool on_worker)>& task);
  // MeasureDrill of every camera in `cameras` from the same guess, on this thread and (when
  // options_.drill_on_workers) the cameras' workers, into jobs[k] for each k in `cameras`.
  // Returns the CPU time the workers spent on them, ms.
  double MeasureDrills(const std::vector<int>& cameras, const Eigen::Vector3d& centre,
                     const Eigen::Vector3d& axis, std::vector<DrillJob>* jobs);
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
  // The last drill adjustment: its centre, axis (body -> bit) and covariance, and the frame set
  // count it was made at.
  std::optional<DrillAdjustmentResult> last_drill_;
  int64_t last_drill_set_ = -1;
  // The drill track (TrackerOptions::track_max_coast_sets): its last point and the one before,
  // with their covariances (m^2) and frame set counts.
  struct TrackPoint {
    Eigen::Vector3d xyz = Eigen::Vector3d::Zero();
    Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
    int64_t set = -1;
  };
  std::optional<TrackPoint> track_, track_before_;
  // The anchor (TrackerOptions::anchor_prediction_sigma_m): the last drill fix of two or more
  // measured cameras, and the one before it.
  std::optional<TrackPoint> anchor_, anchor_before_;
  int64_t sets_ = 0;  // frame sets processed
  // Per camera: consecutive frame sets it was left out of a fix of two or more other cameras
  // (TrackerOptions::failing_detection_every).
  std::vector<int> left_out_sets_;
  StageTimer timer_;
};

}  // namespace collinear

#endif  // COLLINEAR_FRONTEND_TRACKER_H_
