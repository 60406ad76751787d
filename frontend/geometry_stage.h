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
// when it was not tracking, when its own solve failed, or when the refinement moved the point by
// more than restart_m from its solution (the verified NCC peaks disagree with the photometric
// solution); a frame set without a fix stops it until the next fix.
#ifndef COLLINEAR_FRONTEND_GEOMETRY_STAGE_H_
#define COLLINEAR_FRONTEND_GEOMETRY_STAGE_H_

#include <memory>
#include <optional>
#include <string>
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
};

struct GeometryStageOptions {
  int window = 5;                 // frames in the sliding window (GeometryTrackerOptions::window)
  std::string solver = "ceres";   // "ceres" or "less"
  // The stage restarts from the refinement's point when it differs from the solution by more
  // than this, m.
  double restart_m = 0.01;

  bool Check(std::string* error) const;
};

// True when this build has the geometry tracker (frontend/geometry_tracker.h).
bool HaveGeometryTracker();
// Throws InputError for bad options, or when the build has no geometry tracker.
std::shared_ptr<MotionStage> MakeGeometryStage(const Rig& rig, const GeometryStageOptions& options);

}  // namespace collinear

#endif  // COLLINEAR_FRONTEND_GEOMETRY_STAGE_H_
