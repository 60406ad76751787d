#include "frontend/rendered_sets.h"

namespace collinear {

TemplateBankOptions SceneTemplateBankOptions(const Scene& scene, const Rig& rig) {
  TemplateBankOptions bank;
  bank.bwb.stripe_width_mm = 1e3 * scene.drill.stripe_width_m;
  bank.bwb.chuck_radius_mm = 1e3 * scene.drill.bwb_radius_m;
  bank.focal_length_mm = rig.cameras.front().iop().f();
  bank.pixel_size_mm = rig.cameras.front().pixel_size_mm();
  return bank;
}

}  // namespace collinear
