// Model-based measurement of the drill in one camera image (issue 5 §3 accuracy): from a rough
// guess of the chuck's image and the axis direction, the samples of
// estimation/drill_observation.h (read its geometry first):
//   - axis samples: profiles across the imaged axis over the chuck's three stripes, the nose and
//     the bit; on each, a model of the shaded cylinder's silhouette (constant backgrounds either
//     side, the Lambertian bulge P + Q sqrt(1 - u^2) inside, box-filtered by the pixel) fitted by
//     variable projection; its centre t0 is the midpoint of the two silhouettes. The axis line is
//     fitted robustly (Tukey IRLS) through the samples in lens-corrected ("ideal") pixels, where
//     it is straight, and the profiles follow it back into the distorted image.
//   - edge samples: profiles along the fitted axis at several lateral offsets l; the sub-pixel
//     edge on each by the area method (exact for a box-filtered step between flat plateaus, and
//     along a generator line of the cylinder the shading is flat); the crossings follow the
//     edge's ellipse e(l) = e0 + beta l/R + gamma (1 - sqrt(1 - (l/R)^2)), so e0 is the crossing
//     with the imaged axis, the point E_j of the header, exactly.
//   gamma / R is the signed cosine of the angle between the axis and the viewing direction
//   (positive: the camera sees the chuck from the bit's side). Edge 0 (body / black) is the
//   chuck's circle only when the camera sees the body's front face (gamma > 0), edge 3 (black /
//   nose) only when the chuck's nose-side cap is hidden (gamma < 0): the other one is the body's
//   rim or the nose's circle, and is dropped; near the square view both are dropped.
// Sigmas: from the fits' residual scatter (profile fit covariance; the ellipse fit's residuals
// pooled with the noise prediction), times a calibration factor measured on rendered images, with
// a floor (DrillMeasureOptions).
#ifndef COLLINEAR_FRONTEND_DRILL_MEASURE_H_
#define COLLINEAR_FRONTEND_DRILL_MEASURE_H_

#include <string>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "estimation/camera.h"
#include "estimation/drill_observation.h"
#include "estimation/types.h"
#include "frontend/scene.h"

namespace collinear {

// A rough image of the drill: what detection or LK give (~8 px, ~10 deg).
struct DrillImageGuess {
  PixelPoint centre;            // rough pixel of the BWB centre (distorted), px
  double dir_c = 1.0;           // rough unit image direction body -> bit (distorted), px
  double dir_r = 0.0;
  double pixels_per_metre = 0;  // image scale at the chuck, across the axis, px/m
  // sin of the angle between the axis and the viewing ray (the stripes' foreshortening), when
  // known (from a 3D guess); <= 0: unknown, searched.
  double sin_view = -1.0;
};

// The guess for camera from a 3D guess of the centre C (m) and the unit axis a (body -> bit).
// false when C does not project into the image (behind, outside the distortion domain or the
// sensor).
bool GuessFromPose(const Camera& camera, const Eigen::Vector3d& C, const Eigen::Vector3d& a,
                   DrillImageGuess* guess);

struct DrillMeasureOptions {
  double search_px = 10.0;          // the coarse search's half range around the guess, px
  double min_radius_px = 4.0;       // smaller chucks (radius in the image) are rejected, px
  double min_stripe_px = 3.0;       // smaller imaged stripe widths (end-on, far) rejected, px
  double min_sin_view = 0.3;        // more end-on views are rejected (sin of the view angle)
  double min_contrast_dn = 25.0;    // white minus black stripe, grey levels (of a 0..255 image)
  double max_width_error = 0.3;     // fitted silhouette radius vs expected, relative
  double max_stripe_ratio_error = 0.25;  // stripe widths vs the white stripe's, relative
  int num_bit_profiles = 10;        // across-profiles on the bit
  int num_lateral_profiles = 5;     // along-profiles for the edges, over l in [-0.6, 0.6] R
  double lateral_extent = 0.6;      // their half range, in chuck radii
  double min_view_cos = 0.15;       // |gamma / R| above which edge 0 or 3 is used
  int iterations = 4;               // refinement rounds (profiles re-placed on the new line)
  double max_line_residual_px = 0.6;  // a chuck sample further from the line rejects the view
  double max_bit_offset_px = 1.0;  // bit samples further from the chuck's line are dropped, px
  // The black stripes' silhouettes (next to the body's face and the chuck's cap) steer the line
  // with their sigma times this, and are not output.
  double black_stripe_deweight = 4.0;
  // The first walk along the bit: search half range 1.5 px + this x the distance (px) from the
  // last bit sample found.
  double walk_search_per_px = 0.2;
  double max_edge_rms_px = 0.3;  // the white stripe's edges about their ellipses, px
  // |sin^2 + cos^2 - 1| of the stripe's width and its ellipse's curvature above this rejects.
  // (Loose: in close oblique views perspective makes the orthographic relation off by ~0.5.)
  double max_view_inconsistency = 0.8;
  // The axis line's direction against the white stripe's edges: where the imaged axis crosses
  // them their tangent is the image of the normal of the plane through the perspective centre and
  // the axis (the view's plane of symmetry). A line turned from the axis by t turns the measured
  // tangent (the ellipse fit's beta) by -t from that image. Rejected above this many sigmas, the
  // sigma the fit's pooled with edge_tilt_model_sigma_rad (the shading and perspective's share,
  // from room1022: correct lines' tilts are within +-0.6 deg, the fit's own sigmas 0.1-0.5 deg).
  // When the rejected line was the oblique one (white stripe + bit), the chuck's line is tried.
  double max_edge_tilt_sigma = 3.5;
  double edge_tilt_model_sigma_rad = 0.005;
  double max_sample_sigma_px = 0.5;  // an axis profile fit less precise than this is dropped
  int min_axis_samples = 5;  // fewer (white stripe, nose, bit) reject the view
  // A nose or bit profile whose part differs from the background by less than this on either
  // side is dropped, grey levels.
  double min_part_contrast_dn = 4.0;
  // Sigma calibration (measured on rendered images, see drill_measure_test) and floors, px.
  double axis_sigma_scale = 1.5;
  double edge_sigma_scale = 1.4;
  double axis_sigma_floor_px = 0.02;
  double edge_sigma_floor_px = 0.02;
  double edge_across_sigma_px = 1.0;  // DrillEdgeSample::across_sigma_px
  // On a BayerRG8 frame (bayer_mosaic given) the edge samples' sigmas are edge_sigma_scale's
  // times this (dimensionless): the edges are measured on the bilinear-demosaiced grey, whose
  // interpolation adds an error the fits' residuals do not show. Measured (drill_measure_bayer_test
  // DatasetExperiment, views from the true pose, the RGB8 renders mosaicked as the virtual rig
  // serves them): rms(error / sigma) of the edges 1.33 on the mosaic vs 1.06 on RGB8 (room1022
  // frames 200-319, 312 / 326 views), 1.24 vs 1.08 (frames 0-99); per camera 1.08-1.39. With
  // 1 the Bayer three-camera fixes of room1022 frames 200-499 had rms(err/sigma) 1.35 / 1.28 /
  // 0.92 (RGB8: 1.00 / 0.99 / 0.86), with this 1.11 / 1.07 / 0.90 (benchmarks/README.md,
  // Session 7: sig7). The axis samples (fitted on the raw sites) and the widths need none:
  // their rms(error / sigma) is the same on both formats within 0.1.
  double bayer_edge_sigma_factor = 1.25;
  // The white stripe's axis sample carries the chuck's silhouette half-width
  // (DrillAxisSample::half_width_px, its apparent size: a single camera's depth), its sigma the
  // profile fit's times the scale, with a floor, px. Measured on renders (drill_measure_test,
  // 12 random poses): the chuck's errors are 0.14 px rms (1.6 %) with a bias of 0.02 px, mostly
  // the shading model's, not noise (the fit's own sigma is ~0.04 px): hence the floor. The
  // nose's (10 %) and the bit's (bias 0.08 px, 2.7 % of its ~3 px) are not output.
  bool output_widths = true;
  double width_sigma_scale = 1.5;
  double width_sigma_floor_px = 0.15;

  bool Check(std::string* error) const;
};

// Diagnostics of one measurement.
struct DrillMeasureStats {
  double view_cos = 0.0;        // gamma / R: signed cos(axis, viewing ray), + = from the bit side
  double sin_view = 0.0;        // measured white stripe width / (stripe width x scale)
  double contrast_dn = 0.0;     // white minus black
  double line_rms_px = 0.0;     // weighted rms of the axis samples about the fitted line
  int num_axis_rejected = 0;    // profiles rejected by the fit checks or the robust line fit
  PixelPoint chuck;             // the white stripe's midpoint on the axis (distorted), px
  bool oblique_line = false;    // the line through the white stripe and the bit was taken
  // The axis line's direction minus the stripe edges' (DrillMeasureOptions::max_edge_tilt_sigma)
  // and its sigma, rad.
  double edge_tilt_rad = 0.0;
  double edge_tilt_sigma_rad = 0.0;
};

// Measures the drill in a grey image (CV_8UC1, or CV_32FC1 on the same 0..255 scale). false
// with *why when the view is rejected: guess out of the image, chuck too small or end-on, low
// contrast, the stripe pattern not found (occluded, by the drill's body or anything else), the
// silhouettes not consistent with the chuck. On success *out holds camera_index, the axis
// samples (chuck, nose, bit), the edge samples (1 and 2, and 0 or 3 when valid) and the measured
// image direction.
// bayer_mosaic: the raw BayerRG8 frame (CV_8UC1, R at even rows and columns, grey's size and
// pixel coordinates) that grey was demosaiced from, or null. Given, the silhouette profiles (the
// axis samples) are fitted on its raw sites, each colour with its own levels (P, Q, BL, BR) and
// the shared (t0, R), instead of on grey. Why: demosaicing (bilinear, edge-aware, any) moves a
// silhouette against a coloured background by an amount that depends on where it falls on the
// 2 px colour grid; along a line close to a row or column that phase drifts slowly, so the
// samples' errors are correlated and tilt the axis line, which the fits' residuals do not see
// (the demo's BayerRG8 two-camera tips: 1.47 mm, rms(err/sigma) 1.46 / 1.41 / 1.54; on the raw
// sites 0.67 mm, 0.86 / 0.95 / 0.93; drill_measure_bayer_test). The stripe edges (black / white,
// neutral) stay on grey.
bool MeasureDrill(const cv::Mat& grey, const Camera& camera, int camera_index,
                  const DrillParams& drill, const DrillImageGuess& guess,
                  const DrillMeasureOptions& options, DrillImageObservation* out,
                  std::string* why, DrillMeasureStats* stats = nullptr,
                  const cv::Mat* bayer_mosaic = nullptr);

}  // namespace collinear

#endif  // COLLINEAR_FRONTEND_DRILL_MEASURE_H_
