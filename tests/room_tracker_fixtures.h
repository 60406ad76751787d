// The real camera stages (frontend/bwb_processor.h) and tracker options for a rendered scene, as
// `collinear track` makes them from its defaults: for tests that run the whole tracker on frames
// rendered in-process.
#ifndef COLLINEAR_TESTS_ROOM_TRACKER_FIXTURES_H_
#define COLLINEAR_TESTS_ROOM_TRACKER_FIXTURES_H_

#include <memory>
#include <vector>

#include "estimation/camera.h"
#include "estimation/rig_io.h"
#include "frontend/bwb_processor.h"
#include "frontend/rendered_sets.h"
#include "frontend/renderer.h"
#include "frontend/scene.h"
#include "frontend/tracker.h"
#include "frontend/trajectory.h"
#include "tests/test_support.h"

namespace collinear {
namespace testing {

// Consecutive frame sets of the room's random walk (configs/scenes/room.yaml, seed 1, as
// /work/scratch/room1022) from frame `first`, RGB8 as `collinear render` makes them, with their
// truth.
struct RenderedRoom {
  Scene scene;
  Rig rig;
  std::vector<TrajectorySample> samples;
  std::vector<FrameSet> sets;
};

inline RenderedRoom RenderRoom(int first, int count) {
  RenderedRoom w;
  w.scene = ReadScene(ConfigPath("scenes/room.yaml"));
  w.rig = ReadRig(w.scene.rig_path);
  TrajectoryOptions t;
  t.seed = 1;
  t.frames = first + count;
  const std::vector<TrajectorySample> all = MakeTrajectory(w.scene, w.rig, t);
  RenderOptions o;
  o.format = PixelFormat::kRgb8;
  o.seed = 1;
  Renderer renderer(w.scene, w.rig, o);
  for (int i = first; i < first + count; ++i) {
    w.samples.push_back(all[i]);
    w.sets.push_back(RenderFrameSet(&renderer, all[i], i - first));
  }
  return w;
}

// One BwbProcessor per rig camera, sharing one detector, with the scene's drill dimensions.
inline std::vector<std::unique_ptr<CameraProcessor>> SceneCameraStages(const Scene& scene,
                                                                       const Rig& rig) {
  BwbProcessorOptions p;
  p.frontend.detector.templates = SceneTemplateBankOptions(scene, rig);
  p.drill = scene.drill;
  const auto detector = std::make_shared<const Detector>(p.frontend.detector);
  std::vector<std::unique_ptr<CameraProcessor>> stages;
  for (const Camera& cam : rig.cameras) stages.push_back(MakeBwbProcessor(cam, p, detector));
  return stages;
}

// The tracker's defaults with the scene's drill dimensions, waiting for every camera (offline).
inline TrackerOptions SceneTrackerOptions(const Scene& scene) {
  TrackerOptions opt;
  opt.tip.bit_length_m = scene.drill.bit_length_m;
  opt.bwb.radius_m = scene.drill.bwb_radius_m;
  opt.drill.geometry.radius_m = scene.drill.bwb_radius_m;
  opt.drill.geometry.stripe_width_m = scene.drill.stripe_width_m;
  opt.drill.geometry.bit_length_m = scene.drill.bit_length_m;
  opt.camera_timeout_ms = 0.0;
  opt.refinement.max_sigma0_px = 5.0;
  return opt;
}

}  // namespace testing
}  // namespace collinear

#endif  // COLLINEAR_TESTS_ROOM_TRACKER_FIXTURES_H_
