// Helpers for tests and benchmarks that run the frontend on a scene rendered in-process: the
// template bank a scene's drill and rig call for, and a trajectory sample rendered into a frame
// set as `collinear render` would write it (the target still over the exposure).
#ifndef COLLINEAR_FRONTEND_RENDERED_SETS_H_
#define COLLINEAR_FRONTEND_RENDERED_SETS_H_

#include <cstdint>

#include "estimation/camera.h"
#include "frontend/frame.h"
#include "frontend/renderer.h"
#include "frontend/scene.h"
#include "frontend/templates.h"
#include "frontend/trajectory.h"

namespace collinear {

// The default template bank for the scene's BWB (stripe width and chuck radius) as the rig's
// first camera sees it (its focal length and pixel pitch); the other fields keep their defaults.
TemplateBankOptions SceneTemplateBankOptions(const Scene& scene, const Rig& rig);

// The scene state at a trajectory sample: scene time t_ns, the target at the sample's pose for
// the whole exposure (no motion blur).
SceneState StillSceneState(const TrajectorySample& sample);

// Renders every camera of renderer's rig at the sample into a frame set: index `index`, t_ns and
// frame_id from the sample, one kOk frame per camera in rig order in the renderer's format.
FrameSet RenderFrameSet(Renderer* renderer, const TrajectorySample& sample, int64_t index);

}  // namespace collinear

#endif  // COLLINEAR_FRONTEND_RENDERED_SETS_H_
