// Tracking from geometry as the tracking stage of the real-time pipeline (issue 6 §2,
// `collinear track --tracker=geometry`). When the previous frame set has a 3D fix, one joint
// solve of the BWB centre's 3D motion over all cameras' images (frontend/geometry_tracker.h)
// gives this frame set's point; its projection into each camera replaces the per-camera LK
// prediction: the camera stages start from it (their LK starts there as its initial flow, so
// with a right solution it has nothing left to move), verify it by NCC and the refinement runs as
// before. Detection is unchanged (the projection narrows its search window as the projection of
// the previous fix did).
//
// The stage follows the refinement's fixes: it (re)starts from the final 3D point of a frame set
// when it was not tracking, when its own solve failed or said it is lost, or when the refinement
// moved the point by more than restart_m from its solution (the verified NCC peaks disagree with
// the photometric solution); a frame set without a fix stops it until the next fix.
//
// Lost: a solve whose newest position is not determined by the images (its largest standard
// deviation above lost_max_sigma_m: the target's texture gone, e.g. behind an occluder, which
// the affine brightness of each camera can otherwise fit by a flat patch), whose patches do not
// match (the window's sigma0, the rms of its normalised residuals, above lost_max_sigma0, or
// fewer than lost_min_cameras cameras with a photometric rms of at most lost_max_rms), or whose
// solution left the images' regions (below) does not predict: the cameras start from the
// previous fix's projection, and the stage restarts from the refinement's next fix.
//
// Speed (issue 5 section 3 targets): the stage converts and filters only a region of each frame
// around the target (roi = true): the projections of the last solution and of its
// constant-velocity prediction, widened by what the coarsest level's patch reaches plus
// roi_slack_px for a motion off the prediction. Its pyramid values are the whole frame's there
// (the region is aligned to the pyramid's subsampling; the filters' edge effects lie in a
// margin outside the region used), kept in frame-sized buffers re-used from frame to frame.
#ifndef COLLINEAR_FRONTEND_GEOMETRY_STAGE_H_
#define COLLINEAR_FRONTEND_GEOMETRY_STAGE_H_

#include <memory>
#include <optional>
#include <string>
#include <utility>
#include <vector>

#include <Eigen/Core>

#include "estimation/camera.h"
#include "estimation/types.h"
#include "frontend/frame.h"

namespace collinear {

// The tracker's hook for a joint (all-camera) tracking stage.
class MotionStage {
 public:
  virtual ~MotionStage() = default;
  // Before the camera stages run (tracker thread): the per-camera pixels of this frame set's
  // point from the joint solve (nullopt where it does not project), or nullopt when the stage is
  // not tracking or its solve failed (the cameras then get the previous fix's projection).
  virtual std::optional<std::vector<std::optional<PixelPoint>>> Predict(const FrameSet& set) = 0;
  // After the refinement: this frame set's final 3D point, nullopt without a fix.
  virtual void Feedback(const FrameSet& set, const std::optional<Eigen::Vector3d>& fix) = 0;
  // Frame sets the joint solve gave the cameras their start, and frame sets it was asked for.
  virtual int predicted() const = 0;
  virtual int attempted() const = 0;
  // Solves that said the track is lost (see above), of those attempted.
  virtual int lost() const { return 0; }
  // The stage's own timing since the last call (stage name, ms), for the tracker's StageTimer.
  virtual std::vector<std::pair<std::string, double>> TakeTimes() { return {}; }
};

struct GeometryStageOptions {
  int window = 5;                 // frames in the sliding window (GeometryTrackerOptions::window)
  std::string solver = "ceres";   // "ceres" or "less"
  // The stage restarts from the refinement's point when it differs from the solution by more
  // than this, m.
  double restart_m = 0.01;
  // Lost (see above): the newest position's largest standard deviation, m; the window's sigma0,
  // grey levels; the photometric rms of a camera's newest pair that still counts it as
  // matching, grey levels; the cameras needed. Defaults from room1022 frames 225-345 (lock/s230,
  // benchmarks/README.md, Session 6: geo6): with the point patch at the BWB centre, solutions
  // 20-100 mm from the refinement's fix came with sigma0 17.5-26, good ones (< 10 mm) with
  // 7-17 (a few bad ones too: sigma0 separates only roughly); per-camera rms reach 54 on good
  // solutions; the largest sigma stays below 0.5 mm on every solve with images.
  double lost_max_sigma_m = 0.003;
  double lost_max_sigma0 = 17.5;
  double lost_max_rms = 60.0;
  int lost_min_cameras = 2;
  // Images of a region around the target only (above); false: the whole frames (the reference).
  bool roi = true;
  // Iterations of the window solve per pyramid level (GeometryTrackerOptions::max_iterations;
  // the coarse levels use at most 4 of them).
  int max_iterations = 10;
  // Residuals against a key frame too (GeometryTrackerOptions::key_frame). Off for the stage:
  // the refinement's fixes re-anchor it (restart_m) where the key frame would stop the drift of
  // a long free-running track, and without them the window has about half the residuals. In
  // bench_tracker (250 sets, load ~10, benchmarks/README.md, Session 6: geo6) off gave the same
  // fixes (RMSE 0.2487 mm either way), a joint start in 70.8 % of the sets against 69.2 %, and the
  // solve 3.4 / 5.1 ms median / p99 against 6.9 / 35 ms.
  bool key_frame = false;
  // The region's allowance for a motion off the constant-velocity prediction, px (level 0),
  // besides the coarsest level's patch reach; at least half the predicted image motion is added.
  double roi_slack_px = 40.0;

  bool Check(std::string* error) const;
};

// True when this build has the geometry tracker (frontend/geometry_tracker.h).
bool HaveGeometryTracker();
// Throws InputError for bad options, or when the build has no geometry tracker.
std::shared_ptr<MotionStage> MakeGeometryStage(const Rig& rig, const GeometryStageOptions& options);

}  // namespace collinear

#endif  // COLLINEAR_FRONTEND_GEOMETRY_STAGE_H_
