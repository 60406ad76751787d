// One camera's stage of the real-time tracker: the tracker's CameraProcessor on the frontend's
// Detection <-> Tracking state machine (frontend/camera_state.h, Figure 3.9), plus what the
// tracker needs around it: re-search near a projection (refinement steps 3-4) and the bit's 2D
// direction for the tip. The bit points along the matched template's chuck axis, away from the
// drill body (the side with less body colour).
#ifndef COLLINEAR_FRONTEND_BWB_PROCESSOR_H_
#define COLLINEAR_FRONTEND_BWB_PROCESSOR_H_

#include <memory>
#include <string>

#include "estimation/camera.h"
#include "frontend/camera_state.h"
#include "frontend/drill_measure.h"
#include "frontend/scene.h"
#include "frontend/tracker.h"

namespace collinear {

struct BwbProcessorOptions {
  CameraFrontendOptions frontend;
  // Re-search window half side around a projection (refinement), px, beyond the template.
  int research_half_px = 24;
  // The re-search's images. In a frame the camera's stage detected in, detection's own whole
  // grey image and body mask are reused (no work). In a tracked frame, true: only the window's
  // grey pixels are made, and the body mask only on the cells within research_reach of the
  // window, grown until every body-colour blob touching them is whole (the blobs give the
  // detector its chuck windows): the same candidates as the whole frame's (tested), at a
  // fraction of the cost. false: grey and mask of the whole frame (the reference). Detector
  // options that look beyond the window (handle_cue, blob_search off) or a frame size that is
  // not a whole number of mask cells use the whole frame either way.
  bool local_research = true;
  // A priori sigma of a tracked BWB centre, px (the position sigma given to the adjustment).
  double sigma_px = 0.3;
  // A priori sigma of a detected candidate, as a fraction of its template's side, px/px, and at
  // least sigma_px: the template bank's discrete scales and angles leave the peak a few pixels
  // off, more so for a near (large) pattern. This widens the epipolar buffer with the scale,
  // as the dissertation widened it with distance.
  double detection_sigma_per_side = 0.08;
  // Distance from the BWB centre to the point given as `bit_along`, in stripe widths (it only
  // fixes a direction).
  double bit_along_stripes = 3.0;
  // The drill's dimensions and the model-based measurement (MeasureDrill,
  // frontend/drill_measure.h).
  DrillParams drill;
  DrillMeasureOptions drill_measure;

  bool Check(std::string* error) const;
};

// One per camera; `detector` may be shared by all cameras (it is immutable).
std::unique_ptr<CameraProcessor> MakeBwbProcessor(const Camera& camera,
                                                  const BwbProcessorOptions& options,
                                                  std::shared_ptr<const Detector> detector);

}  // namespace collinear

#endif  // COLLINEAR_FRONTEND_BWB_PROCESSOR_H_
