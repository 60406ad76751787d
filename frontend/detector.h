// Detection of the BWB pattern without knowing where it was (chapter 3.2.2): colour segmentation
// of the drill body shrinks the search space; NCC template matching (Eq. 2.37-2.41) with the BWB
// template bank at every rotation, over all scale sets or the one chosen from a known distance;
// the top five candidates per image. The correct candidate is chosen across cameras later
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
  // S and V 0..255). The default is a saturated yellow.
  cv::Scalar hsv_low{18, 90, 70};
  cv::Scalar hsv_high{38, 255, 255};
  // The body mask is dilated by this many pixels (a square) so that the stripes next to the body
  // are searched; < 0: half the side of the largest template searched (the stripes' centre lies
  // 1.5 stripe widths from the body).
  int dilate_px = -1;
  // The colour mask is computed on cells of this many pixels a side (the image area-averaged
  // down first): the body is large, and the search space is dilated anyway.
  int segmentation_cell_px = 4;
  // Colour blobs with fewer pixels (before dilation) are ignored as specks.
  int min_blob_px = 30;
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

  // The top candidates in a grey image, best first, at most options().peaks.max_peaks.
  // body_mask: ColourMask() of the same frame, or empty to search everywhere (grey cameras).
  // distance_m: the pattern's distance from the camera when known (the previous 3D position):
  // only its scale set is searched. search: a rectangle to restrict the search to (the
  // refinement's projection of the 3D result), or empty for the whole image.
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

  DetectorOptions options_;
  TemplateBank bank_;
  TemplateBank coarse_bank_;  // the same templates at half the image scale
};

}  // namespace collinear

#endif  // COLLINEAR_FRONTEND_DETECTOR_H_
