// The real camera stages (frontend/bwb_processor.h) and tracker options for a rendered scene, as
// `collinear track` makes them from its defaults: for tests that run the whole tracker on frames
// rendered in-process.
#ifndef COLLINEAR_TESTS_ROOM_TRACKER_FIXTURES_H_
#define COLLINEAR_TESTS_ROOM_TRACKER_FIXTURES_H_

#include <memory>
#include <vector>

#include "estimation/camera.h"
#include "frontend/bwb_processor.h"
#include "frontend/rendered_sets.h"
#include "frontend/scene.h"
#include "frontend/tracker.h"

namespace collinear {
namespace testing {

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
