#include "frontend/rendered_sets.h"

#include <string>
#include <vector>

#include "estimation/errors.h"
#include "estimation/rig_io.h"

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

RenderedWalk RenderWalk(const std::string& scene_path, const RenderWalkOptions& options) {
  RenderedWalk w;
  w.scene = ReadScene(scene_path);
  RigReadOptions ro;
  ro.require_image_geometry = true;  // the renderer needs it
  w.rig = ReadRigFile(w.scene.rig_path, ro).rig;
  int first = options.first, count = options.count;
  TrajectoryOptions t;
  t.seed = options.seed;
  t.frames = options.walk_frames > 0 ? options.walk_frames : first + count;
  const std::vector<TrajectorySample> walk = MakeTrajectory(w.scene, w.rig, t);
  auto check = [&] {
    if (first < 0 || count < 0 || first + count > static_cast<int>(walk.size())) {
      throw InputError(scene_path, 0, "frames",
                       "frames " + std::to_string(first) + ".." +
                           std::to_string(first + count - 1) + " asked of a walk of " +
                           std::to_string(walk.size()));
    }
  };
  if (!options.choose) check();  // before the renderer's tables (the expensive part)
  RenderOptions o;
  o.format = options.format;
  o.threads = options.threads;
  o.seed = options.seed;
  Renderer renderer(w.scene, w.rig, o);
  if (options.choose) {
    options.choose(walk, renderer, &first, &count);
    check();
  }
  for (int i = 0; i < count; ++i) {
    const TrajectorySample& s = walk[first + i];
    w.samples.push_back(s);
    if (options.missing && options.missing(i)) {
      FrameSet set;
      set.index = i;
      set.t_ns = s.t_ns;
      for (const Camera& cam : w.rig.cameras) {
        Frame f;
        f.camera = cam.name();
        f.frame_id = s.frame;
        f.t_ns = s.t_ns;
        f.format = options.format;
        f.status = FrameStatus::kMissing;
        set.frames.push_back(f);
      }
      w.sets.push_back(std::move(set));
    } else {
      w.sets.push_back(RenderFrameSet(&renderer, s, i));
    }
  }
  return w;
}

}  // namespace collinear
