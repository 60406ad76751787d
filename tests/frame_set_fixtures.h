// Frame sets without images for tracker tests whose camera stages are stand-ins (they answer from
// the frame's id and camera, not its pixels).
#ifndef COLLINEAR_TESTS_FRAME_SET_FIXTURES_H_
#define COLLINEAR_TESTS_FRAME_SET_FIXTURES_H_

#include <cstdint>

#include "estimation/camera.h"
#include "frontend/frame.h"

namespace collinear {
namespace testing {

// Frame set i at t = i x 100 ms (10 Hz): one frame per rig camera, in rig order, frame_id i,
// status kOk except camera missing_camera (kMissing).
inline FrameSet ImagelessFrameSet(const Rig& rig, int64_t i, int missing_camera = -1) {
  FrameSet set;
  set.index = i;
  set.t_ns = i * 100000000;
  for (int k = 0; k < static_cast<int>(rig.cameras.size()); ++k) {
    Frame f;
    f.camera = rig.cameras[k].name();
    f.frame_id = i;
    f.status = k == missing_camera ? FrameStatus::kMissing : FrameStatus::kOk;
    set.frames.push_back(f);
  }
  return set;
}

}  // namespace testing
}  // namespace collinear

#endif  // COLLINEAR_TESTS_FRAME_SET_FIXTURES_H_
