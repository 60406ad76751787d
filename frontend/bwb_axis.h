// The chuck axis' direction in one image, finer than the template bank's angle step: the BWB
// centre model (estimation/bwb_model.h) needs the 3D axis to about a degree, and the axis comes
// from the back-projected 2D axes (estimation/tip.h), where a 5 degree template step becomes a
// 3D error of 10-20 degrees with two nearly coplanar views.
#ifndef COLLINEAR_FRONTEND_BWB_AXIS_H_
#define COLLINEAR_FRONTEND_BWB_AXIS_H_

#include <opencv2/core.hpp>

#include "estimation/types.h"
#include "frontend/detector.h"

namespace collinear {

// The axis angle, deg in [0, 180): the masked NCC (Detector::Verify, within 1 px of point) of
// the scale's templates at the angle step nearest angle_deg and its two neighbours, and the
// vertex of the parabola through the three scores (clamped to one step either side). angle_deg
// itself when the scores have no maximum there.
double RefineBwbAngle(const Detector& detector,
                      const cv::Mat& grey,
                      const PixelPoint& point,
                      int scale_index,
                      double angle_deg);

}  // namespace collinear

#endif  // COLLINEAR_FRONTEND_BWB_AXIS_H_
