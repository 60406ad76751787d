// Per-camera health over a tracking run, from the per-frame records: how often each camera was in
// the fix, how often and why it was degraded (its slot missing or incomplete, its stage late, its
// frame out of step with the others', its match rejected by the refinement), its outages (runs of
// consecutive degraded frame sets) and whether it came back by itself. The end-of-run report of
// `collinear track` prints it, so that a run says which camera was degraded and why.
#ifndef COLLINEAR_FRONTEND_CAMERA_HEALTH_H_
#define COLLINEAR_FRONTEND_CAMERA_HEALTH_H_

#include <map>
#include <string>
#include <vector>

#include "frontend/track_output.h"

namespace collinear {

struct CameraHealth {
  std::string camera;
  int sets = 0;      // frame sets with a slot for this camera
  int used = 0;      // sets in which it was in the 3D adjustment
  int degraded = 0;  // sets with a status (CameraTrackState::status not empty)
  // Why, by kind: the status with its numbers replaced by '#' -> (sets, the last such status).
  std::map<std::string, std::pair<int, std::string>> reasons;
  int outages = 0;         // runs of consecutive degraded sets
  int longest_outage = 0;  // sets
  int last_outage_end = -1;  // position (0-based, in record order) of the first good set after
                             // the last outage; -1 when there was none or it never ended
  bool recovered = true;   // false when the run ended inside an outage
};

// One entry per camera of the first record, in its order.
std::vector<CameraHealth> SummarizeCameraHealth(const std::vector<TrackRecord>& records);

// "cameras:" and one block per camera; cameras never degraded get one line.
std::string FormatCameraHealth(const std::vector<CameraHealth>& health);

}  // namespace collinear

#endif  // COLLINEAR_FRONTEND_CAMERA_HEALTH_H_
