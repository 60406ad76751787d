// One camera's model-based measurement of the drill: the interface between the image measurement
// (frontend/drill_measure.h: silhouettes and stripe edges found in one image) and the 3D drill
// adjustment (estimation/drill_adjustment.h: the BWB centre, the axis and the tip from all
// cameras at once). Plain data, no images.
//
// The drill's geometry (frontend/scene.cc TargetShapes, DrillParams): the chuck is a cylinder of
// radius r (bwb_radius_m) around the unit axis a through the BWB centre C, a pointing from the
// body to the bit. Along a, with w = stripe_width_m:
//   body (yellow, radius body_radius_m)        s < -1.5 w
//   black stripe                               -1.5 w .. -0.5 w   (radius r)
//   white stripe                               -0.5 w .. +0.5 w   (radius r)
//   black stripe                               +0.5 w .. +1.5 w   (radius r)
//   nose (grey, radius 0.7 r)                  +1.5 w .. +1.5 w + nose_length_m
//   bit (dark grey, radius bit_radius_m)       .. bit_length_m - 0.03, then the tip cone
//   tip                                        C + bit_length_m a
//
// Stripe edges. Edge j (0..3) is the circle of radius r at s_j = (-1.5, -0.5, +0.5, +1.5) w. The
// plane through a camera's perspective centre O and the axis cuts it in two points; the near
// one, E_j = C + s_j a + r n with n the unit component of (O - C) perpendicular to a, is where
// the edge crosses the image of the axis (the far one is hidden by the chuck). An edge sample is
// the measured pixel of E_j: exact for any camera position, no empirical offset.
//
// Axis samples. On a profile across the imaged axis, the midpoint of a part's two silhouette
// edges (the two planes from O tangent to a cylinder are symmetric about the plane through O
// and the axis). An axis sample is a measured pixel on the image of the axis line; only its
// distance from that line carries information. With its half-width (the distance between the
// part's two silhouettes, halved) it also measures the part's apparent size.
#ifndef COLLINEAR_ESTIMATION_DRILL_OBSERVATION_H_
#define COLLINEAR_ESTIMATION_DRILL_OBSERVATION_H_

#include <vector>

#include "estimation/types.h"

namespace collinear {

enum class DrillPart { kChuck = 0, kNose = 1, kBit = 2, kBody = 3 };

struct DrillAxisSample {
  PixelPoint pixel;       // measured (distorted) pixel on the imaged axis, px
  double sigma_px = 0.2;  // a priori sigma of its distance from the imaged axis, px
  DrillPart part = DrillPart::kChuck;
  // The part's silhouette half-width on the same profile (across the imaged axis, distorted
  // px) and its sigma, px; 0: not measured. With the part's radius (radius_m, m, > 0 when the
  // half-width is given) it is the image of the two planes from the camera's perspective centre
  // tangent to the part's cylinder: the distance of the axis from the camera, i.e. the depth
  // that makes a single camera's fix well posed.
  double half_width_px = 0.0;
  double half_width_sigma_px = 0.0;
  double radius_m = 0.0;
};

struct DrillEdgeSample {
  int edge = 1;           // 0..3, see above (1 and 2: the white stripe's edges)
  PixelPoint pixel;       // measured (distorted) pixel of E_edge, px
  double sigma_px = 0.1;  // a priori sigma along the imaged axis, px
  // Its sigma across the imaged axis, px (the edge crossing is located along the axis; across
  // it, the sample only repeats the axis line).
  double across_sigma_px = 1.0;
};

struct DrillImageObservation {
  int camera = -1;  // index into the rig
  std::vector<DrillAxisSample> axis;
  std::vector<DrillEdgeSample> edges;
  // Measured image direction of a (from the body towards the bit), unit, in pixels (c, r).
  double axis_dc = 0.0;
  double axis_dr = 0.0;
};

}  // namespace collinear

#endif  // COLLINEAR_ESTIMATION_DRILL_OBSERVATION_H_
