// Detection of the BWB pattern without knowing where it was (chapter 3.2.2): colour segmentation
// of the drill body shrinks the search space; NCC template matching (Eq. 2.37-2.41) with the BWB
// template bank; the top five candidates per image.
//   Colour frames (a body mask given): every connected body-colour blob whose size and
//   elongation are plausible for the drill's body at the working distances gives the chuck-axis
//   angle (its principal axis), the scale (its width is the body's diameter) and the two places
//   where the chuck can be (beyond either end of the body, 1.5 stripe widths along the axis).
//   Only there, only at the 1-2 scale sets nearest the blob's (or the known distance's) and the
//   angles next to the blob's axis, are the templates matched: a few small windows per image.
//   Grey frames (no mask): every template angle at every scale set (or the known distance's)
//   over the whole image or the search rectangle, coarse-to-fine; slower. The correct candidate is
//   chosen across cameras later
// (epipolar correspondence, outside this file). Verify() is the tracking mode's check: NCC at a
// given position with the template of the tracked scale and angle.
#ifndef COLLINEAR_FRONTEND_DETECTOR_H_
#define COLLINEAR_FRONTEND_DETECTOR_H_

#include <opencv2/core.hpp>
#include <optional>
#include <string>
#include <vector>

#include "estimation/types.h"
#include "frontend/ncc.h"
#include "frontend/templates.h"

namespace collinear {

struct DetectorOptions {
  TemplateBankOptions templates;
  // Colour segmentation: the drill body's colour as an HSV box in OpenCV's units (H 0..180,
  // S and V 0..255). The default is the room drill's saturated yellow (linear RGB 0.85, 0.62,
  // 0.06: H 21, S 237), which the renderer's multiplicative shading and texture keep; S >= 190
  // excludes the room's brown boxes (crate and table S ~110, cabinet S ~168, H 13) with margin,
  // V >= 30 keeps the body's shaded side under the ambient light alone.
  cv::Scalar hsv_low{15, 190, 30};
  cv::Scalar hsv_high{28, 255, 255};
  // The body mask is dilated by this many pixels (a square) so that the stripes next to the body
  // are searched; < 0: half the side of the largest template searched (the stripes' centre lies
  // 1.5 stripe widths from the body).
  int dilate_px = -1;
  // The colour mask is computed on cells of this many pixels a side (the image area-averaged
  // down first): the body is large, and the search space is dilated anyway.
  int segmentation_cell_px = 4;
  // Colour blobs with fewer pixels (before dilation) are ignored as specks.
  int min_blob_px = 30;
  // Blob search (colour frames, see the top of this file); false: session 1's search of the
  // dilated body mask at every angle and scale set (slow, kept for comparison).
  bool blob_search = true;
  // The drill's body (configs/scenes/room.yaml target:), a cylinder ending next to the chuck's
  // first black stripe: its diameter gives a blob's scale, its length the plausible elongation.
  double body_radius_mm = 45.0;
  double body_length_mm = 220.0;
  // Blobs whose principal-axis length over width is below this are not searched: a body seen
  // nearly end-on shows no side-on stripes (nor a usable axis).
  double min_elongation = 1.35;
  // Above (body_length / (2 body_radius) + 1) * max_elongation_factor: not a drill body.
  double max_elongation_factor = 1.5;
  // Blobs whose scale (width / body diameter) is more than this factor outside the template
  // bank's range are not the drill at a working distance.
  double blob_scale_tolerance = 1.6;
  // Scale sets searched per blob without a known distance: the nearest ones to the blob's scale.
  int blob_scales = 2;
  // Template angles either side of the one nearest the blob's axis.
  int blob_angle_neighbours = 1;
  // Half side of the window of template centres around each predicted chuck centre, in stripe
  // widths at the blob's scale (at least blob_window_min_px), widened by the uncertainty of the
  // view's foreshortening.
  double blob_window_stripes = 1.0;
  int blob_window_min_px = 6;
  // The drill's black pistol grip hangs beside the rear half of the body: dark pixels (grey below
  // handle_max_grey) beside the blob, within handle_reach_widths body widths of its axis and
  // between its ends, whose mean position along the axis lies at least handle_min_offset of the
  // blob's length behind its centre, mark that end as the rear: only the other end is searched.
  // Without such evidence both ends are. Off by default: in oblique views the long grip's image
  // leans along the body and its mean lands on the wrong half (room1022 CAM2).
  bool handle_cue = false;
  int handle_max_grey = 30;
  double handle_reach_widths = 0.4;
  double handle_min_offset = 0.06;
  int handle_min_px = 40;
  // Blob search: a body whose image is foreshortened below this (its length against a side-on
  // view's, see DetectAroundBlobs) is matched with templates shortened along the axis by that
  // much, drawn for the blob (the bank's side-on stripes do not fit an oblique chuck), as well
  // as with the side-on ones (the estimate fails when the body is partly hidden or is not the
  // drill of body_length_mm).
  double foreshortened_below = 0.8;
  // A shortened template's peak is a candidate only where it beats the side-on templates' best
  // rho in the same window by this much.
  double oblique_margin = 0.1;
  // Blob search: rho over the template's pattern pixels only (NccMapMasked): the yellow body and
  // the grey nose beside the chuck do not dilute the score.
  bool blob_masked_ncc = true;
  // Scale sets whose stripes are at least this wide, pixels, are searched at half resolution
  // with every other angle first, then refined at full resolution (the angles either side,
  // positions within 3 px) around each coarse peak; 0 disables the coarse-to-fine search.
  double coarse_min_stripe_px = 4.5;
  // Image windows flatter than this standard deviation score 0, grey levels.
  double min_stddev_grey = 8.0;
  // Top-K peaks; max_peaks = 5 as the dissertation. suppression_radius_px < 0: half the pattern's
  // length at the scale searched.
  PeakOptions peaks{5, 0.4, -1, true};

  bool Check(std::string* error) const;
};

struct Candidate {
  PixelPoint point;    // the pattern's centre, pixels
  double score = 0.0;  // rho (Eq. 2.40)
  int scale_index = 0;
  double px_per_mm = 0.0;
  int angle_index = 0;
  double angle_deg = 0.0;  // chuck axis direction, [0, 180)
};

class Detector {
 public:
  // Builds the template bank; throws InputError naming the field for bad options.
  explicit Detector(const DetectorOptions& options);

  const DetectorOptions& options() const { return options_; }
  const TemplateBank& bank() const { return bank_; }

  // The body-colour mask (CV_8U 0/255) of an RGB image (R, G, B order, as Frame's RGB8), one
  // value per cell of segmentation_cell_px pixels: ceil(cols / k) x ceil(rows / k).
  cv::Mat ColourMask(const cv::Mat& rgb) const;

  // A body-colour blob that passed the plausibility tests, in full-image pixels.
  struct Blob {
    PixelPoint centroid;
    double angle_deg = 0.0;  // principal axis, [0, 180)
    double length_px = 0.0;  // along the axis (uniform-rectangle equivalent)
    double width_px = 0.0;   // across it
    double px_per_mm = 0.0;  // width / body diameter
    int area_px = 0;
    // +1: the chuck is beyond the end at +axis (angle_deg), -1: at -axis, 0: either (no
    // handle seen). Set by Detect from the grey image (handle_cue).
    int chuck_side = 0;
  };
  // The plausible blobs of a ColourMask(), largest first.
  std::vector<Blob> BodyBlobs(const cv::Mat& body_mask) const;

  // The top candidates in a grey image, best first, at most options().peaks.max_peaks.
  // body_mask: ColourMask() of the same frame, or empty to search everywhere (grey cameras).
  // distance_m: the pattern's distance from the camera when known (the previous 3D position):
  // only its scale set is searched. search: a rectangle to restrict the search to (the
  // refinement's projection of the 3D result), or empty for the whole image; with a body mask,
  // a search rectangle where the blob search finds nothing is searched as in a grey image.
  std::vector<Candidate> Detect(const cv::Mat& grey,
                                const cv::Mat& body_mask,
                                std::optional<double> distance_m = std::nullopt,
                                const cv::Rect& search = cv::Rect()) const;

  // The tracking mode's verification: the best rho of the templates of scale_index with angles
  // within angle_neighbours steps of angle_index, centred within search_radius_px of point, over
  // the pattern's pixels only (NccMapMasked: the surroundings do not pull the peak), with the
  // peak refined to sub-pixel. Score 0 when the window leaves the image.
  Candidate Verify(const cv::Mat& grey,
                   const PixelPoint& point,
                   int scale_index,
                   int angle_index,
                   int search_radius_px = 1,
                   int angle_neighbours = 1) const;

 private:
  // The best rho around point (see Verify); masked: over the pattern's pixels only.
  Candidate BestAround(const cv::Mat& grey,
                       const PixelPoint& point,
                       int scale_index,
                       int angle_index,
                       int search_radius_px,
                       int angle_neighbours,
                       bool masked) const;
  // Session 1's search: every angle of the given scale sets over the dilated body mask's
  // regions (or the whole region without a mask).
  std::vector<Candidate> DetectEverywhere(const cv::Mat& grey,
                                          const cv::Mat& body_mask,
                                          const std::vector<int>& scales,
                                          int max_side,
                                          const cv::Rect& region,
                                          const PeakOptions& peak_options) const;
  // Best first, at least min_score, separated (see Detect), at most max_peaks.
  std::vector<Candidate> BestSeparated(std::vector<Candidate> all,
                                       const PeakOptions& peak_options) const;
  // The template of (scale_index, angle_index) shortened along the axis, drawn into *out.
  const BwbTemplate& Foreshortened(int scale_index,
                                   int angle_index,
                                   double along_scale,
                                   BwbTemplate* out) const;
  // The side of the blob its chuck is on (Blob::chuck_side), from the handle's dark pixels.
  int ChuckSide(const cv::Mat& grey, const Blob& blob) const;
  // The blob search (colour frames).
  std::vector<Candidate> DetectAroundBlobs(const cv::Mat& grey,
                                           const cv::Mat& body_mask,
                                           std::optional<double> distance_m,
                                           const cv::Rect& region) const;

  DetectorOptions options_;
  TemplateBank bank_;
  TemplateBank coarse_bank_;  // the same templates at half the image scale
};

}  // namespace collinear

#endif  // COLLINEAR_FRONTEND_DETECTOR_H_
