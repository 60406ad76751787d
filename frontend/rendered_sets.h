// Helpers for tests and benchmarks that run the frontend on a scene rendered in-process: the
// template bank a scene's drill and rig call for.
#ifndef COLLINEAR_FRONTEND_RENDERED_SETS_H_
#define COLLINEAR_FRONTEND_RENDERED_SETS_H_

#include "estimation/camera.h"
#include "frontend/scene.h"
#include "frontend/templates.h"

namespace collinear {

// The default template bank for the scene's BWB (stripe width and chuck radius) as the rig's
// first camera sees it (its focal length and pixel pitch); the other fields keep their defaults.
TemplateBankOptions SceneTemplateBankOptions(const Scene& scene, const Rig& rig);

}  // namespace collinear

#endif  // COLLINEAR_FRONTEND_RENDERED_SETS_H_
