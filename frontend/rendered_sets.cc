#include "frontend/rendered_sets.h"

#include <vector>

namespace collinear {

TemplateBankOptions SceneTemplateBankOptions(const Scene& scene, const Rig& rig) {
  TemplateBankOptions bank;
  bank.bwb.stripe_width_mm = 1e3 * scene.drill.stripe_width_m;
  bank.bwb.chuck_radius_mm = 1e3 * scene.drill.bwb_radius_m;
  bank.focal_length_mm = rig.cameras.front().iop().f();
  bank.pixel_size_mm = rig.cameras.front().pixel_size_mm();
  return bank;
}

SceneState StillSceneState(const TrajectorySample& sample) {
  SceneState state;
  state.t_s = sample.t_ns * 1e-9;
  state.target = sample.pose;
  state.target_end = sample.pose;
  return state;
}

FrameSet RenderFrameSet(Renderer* renderer, const TrajectorySample& sample, int64_t index) {
  std::vector<cv::Mat> images;
  renderer->Render(StillSceneState(sample), sample.frame, &images);
  const Rig& rig = renderer->rig();
  FrameSet set;
  set.index = index;
  set.t_ns = sample.t_ns;
  for (size_t k = 0; k < rig.cameras.size(); ++k) {
    Frame f;
    f.camera = rig.cameras[k].name();
    f.frame_id = sample.frame;
    f.t_ns = sample.t_ns;
    f.format = renderer->options().format;
    f.image = images[k];
    set.frames.push_back(f);
  }
  return set;
}

}  // namespace collinear
