// Helpers for tests and benchmarks that run the frontend on a scene rendered in-process: the
// template bank a scene's drill and rig call for, a trajectory sample rendered into a frame set
// as `collinear render` would write it (the target still over the exposure), and a stretch of a
// scene's random walk rendered so.
#ifndef COLLINEAR_FRONTEND_RENDERED_SETS_H_
#define COLLINEAR_FRONTEND_RENDERED_SETS_H_

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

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

// Consecutive frames of a scene's random walk, rendered.
struct RenderedWalk {
  Scene scene;
  Rig rig;                                // the scene's rig_path
  std::vector<TrajectorySample> samples;  // the walk's frames first .. first + count - 1
  std::vector<FrameSet> sets;             // sets[i]: samples[i] rendered, index i
};

struct RenderWalkOptions {
  uint64_t seed = 1;  // the walk's and the sensor noise's (TrajectoryOptions / RenderOptions::seed)
  int first = 0;      // the first frame of the walk rendered
  int count = 1;      // frames rendered
  int walk_frames = 0;  // the walk's length (TrajectoryOptions::frames); 0 = first + count
  PixelFormat format = PixelFormat::kRgb8;
  int threads = RenderOptions().threads;  // the renderer's workers per frame set
  // Optional: chooses first and count from the whole walk before anything is rendered (the
  // renderer is there for CastPixel's visibility truth); count may shrink to what is there.
  std::function<void(const std::vector<TrajectorySample>& walk, const Renderer& renderer,
                     int* first, int* count)>
      choose;
  // Optional: the sets (i = 0 .. count - 1) that are not rendered: every camera's frame is
  // kMissing with no image, as a source reports a set that no camera delivered.
  std::function<bool(int i)> missing;
};

// Reads the scene (its rig with image geometry), makes its random walk (seed) and renders the
// frames first .. first + count - 1 into sets as `collinear render --seed` writes them (the
// format, the renderer's other options at their defaults). Throws InputError when the walk is
// shorter than first + count.
RenderedWalk RenderWalk(const std::string& scene_path, const RenderWalkOptions& options);

}  // namespace collinear

#endif  // COLLINEAR_FRONTEND_RENDERED_SETS_H_
