// Pyramidal Lucas-Kanade feature tracking (Table 2.3, Eq. 2.25-2.36), after Bouguet's
// description that the dissertation follows and that cv::calcOpticalFlowPyrLK implements:
// per pyramid level, from the coarsest down, the gradient matrix G = [sum Ix^2, sum IxIy;
// sum IxIy, sum Iy^2] of the previous image's window is built once (Eq. 2.35) and the motion is
// refined by Newton steps d = G^-1 sum (A - B) [Ix, Iy] until the step is below epsilon
// (Eq. 2.36); the motion is doubled going down a level.
//
// Sign of It: with A the previous and B the next image, the optical flow constraint
// Ix u + Iy v = -It (Eq. 2.31) holds with It = B(x + u) - A(x), so the step is
// G^-1 sum (A - B) grad A.
// (The printed Eq. 2.33 and Table 2.3 write A - B in one place and B - A in another; the test
// LucasKanadeTest.SignOfItAgainstKnownShift pins the sign with a known shift.)
//
// Shape of OpenCV's API (reusable pyramids, per-point status and error, termination criteria)
// with typed inputs. Differences from OpenCV:
// - float arithmetic in the inner loops (SIMD through OpenCV's universal intrinsics), where
//   OpenCV uses 16-bit fixed point with 14-bit interpolation weights;
// - the gradients Ix, Iy are computed per window, from a bilinearly sampled (window + 2)^2 patch
//   of the previous image, instead of over the whole image on every level. Bilinear sampling at a
//   fixed sub-pixel offset and the gradient kernel are both shift-invariant linear filters, so
//   they commute: the window gradients equal those of gradient images sampled at the same
//   offset (LucasKanadeTest.WindowGradientsEqualSampledGradientImages), and the two full-image
//   derivative passes per level and frame (most of OpenCV's cost for a few points) disappear.
//   Tracking thousands of points would favour gradient images again; the tracker follows one.
// - a tracked point must end inside the image to get status 1.
#ifndef COLLINEAR_FRONTEND_LUCAS_KANADE_H_
#define COLLINEAR_FRONTEND_LUCAS_KANADE_H_

#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "estimation/types.h"

namespace collinear {

// How the spatial gradients Ix, Iy are computed on each pyramid level.
enum class LkGradient {
  kScharr,             // 3x3 Scharr / 32, as cv::calcOpticalFlowPyrLK (better rotation behaviour)
  kCentralDifference,  // (A(x+1) - A(x-1)) / 2, Eq. 2.33
};
const char* LkGradientName(LkGradient gradient);  // "scharr", "central"
// Throws InputError for an unknown name.
LkGradient LkGradientFromName(const std::string& name);

// How the tracker samples the images between pixel centres (both images' windows, the gradient
// patch and the final error).
enum class LkInterpolation {
  kBilinear,    // as cv::calcOpticalFlowPyrLK (the default)
  kCatmullRom,  // bicubic Catmull-Rom (= ceres::BiCubicInterpolator, the geometry tracker's)
  // 6-point (quintic) Lagrange: a near-ideal phase response. Bilinear and Catmull-Rom
  // share one phase response (Catmull-Rom is bilinear after a zero-phase 3-tap filter), which
  // biases sub-pixel shifts periodically in the phase (pixel locking, frontend/lk_motion_test).
  kLagrange6,
};
// "bilinear", "catmull_rom", "lagrange6"
const char* LkInterpolationName(LkInterpolation interpolation);
// Throws InputError for an unknown name.
LkInterpolation LkInterpolationFromName(const std::string& name);

struct LucasKanadeOptions {
  // Side of the square integration window, pixels (odd, >= 3). OpenCV's default is 21.
  int window_size = 21;
  // Highest pyramid level (0 = full resolution only), like OpenCV's maxLevel: levels 0..max_level,
  // each half the size of the one below. OpenCV's default is 3.
  int max_level = 3;
  // Newton iterations per level at most. OpenCV's default is 30.
  int max_iterations = 30;
  // Stop iterating at a level when the step is at most this long, pixels. OpenCV's default 0.01.
  double epsilon_px = 0.01;
  // A window whose gradient matrix has a smaller minimum eigenvalue per window pixel, in
  // (grey levels / pixel)^2, is untrackable (status 0). OpenCV's default minEigThreshold 1e-4 is
  // in its fixed-point units; 1e-4 * 32^2 = 0.1 here.
  double min_eigenvalue = 0.1;
  // Gradient operator on each level.
  LkGradient gradient = LkGradient::kScharr;
  // Sub-pixel sampling. Bilinear interpolation is a low-pass filter whose response depends on
  // the sub-pixel offset, so on sharp (barely band-limited) edges the matched windows differ by
  // more than the motion; Catmull-Rom's is flatter (benchmarks/README.md "Session 5: blur5b":
  // Table 4.4 at PSF 1.5 px, geometry - LK at the last frame 0.0134 -> 0.0055 mm in Z).
  LkInterpolation interpolation = LkInterpolation::kBilinear;

  // False with a message naming the bad field.
  bool Check(std::string* error) const;
  // Border, pixels, that pyramids used with these options carry on every side.
  int BorderPx() const { return window_size + 1; }
};

// A Gaussian image pyramid (cv::pyrDown, as cv::buildOpticalFlowPyramid) of one grey image, each
// level stored with a border (BORDER_REFLECT_101) so that windows near the edge read defined
// values. Build() reuses the buffers of an earlier build of the same size: keep one pyramid per
// camera and swap previous/next between frames.
//
// A pyramid may cover only a region of interest of the image (BuildRoi): the tracker follows one
// point, so it needs the pyramid of a window around it, not of the whole frame. The ROI's origin
// is a multiple of 2^max_level, so level l of the ROI is the same pixel grid as level l of the
// whole image shifted by origin / 2^l; cv::pyrDown's 5-tap kernel makes the two differ only
// within RoiEdgePx() level pixels of an ROI edge that is not an image edge (the image's own edges
// are reflected alike). TrackLucasKanade takes points in whole-image pixels either way, and two
// pyramids of different ROIs of the same image size can be tracked between.
class LkPyramid {
 public:
  struct Level {
    cv::Mat image;  // CV_8UC1, (rows + 2 border) x (cols + 2 border)
    int cols = 0;   // size of the level (of its ROI) without the border, pixels
    int rows = 0;
    int x0 = 0;  // the level's first column and row in the whole image's level pixels (ROI)
    int y0 = 0;
  };

  // image: CV_8UC1, or CV_8UC3 in B, G, R order (converted to grey). Throws InputError for any
  // other type or an empty image.
  void Build(const cv::Mat& image, const LucasKanadeOptions& options);
  // The pyramid of an ROI: roi_pixels (CV_8UC1, e.g. a view into the frame or the grey of the
  // ROI alone) are the image's pixels from `origin` on, in an image of full_size. origin must be
  // a multiple of RoiAlignPx (std::invalid_argument otherwise: use AlignRoi). The number of levels
  // is the whole image's (Build's rule on full_size).
  void BuildRoi(const cv::Mat& roi_pixels,
                const cv::Point& origin,
                const cv::Size& full_size,
                const LucasKanadeOptions& options);

  // The ROI origin's alignment, pixels: 2^max_level.
  static int RoiAlignPx(const LucasKanadeOptions& options) { return 1 << options.max_level; }
  // Level pixels next to an inner ROI edge that differ from the whole image's pyramid.
  static constexpr int RoiEdgePx() { return 3; }
  // Half side, level-0 pixels, of the ROI around a point that LK needs to track it exactly as on
  // the whole image with up to motion_px of motion from the starting position: the window, its
  // gradient and interpolation pixels and RoiEdgePx() on the top level.
  static int RoiHalfPx(const LucasKanadeOptions& options, int motion_px) {
    return ((options.window_size - 1) / 2 + 2 + RoiEdgePx()) * RoiAlignPx(options) + motion_px;
  }
  // wanted grown to aligned origin and clipped to an image of full_size.
  static cv::Rect AlignRoi(const cv::Rect& wanted,
                           const cv::Size& full_size,
                           const LucasKanadeOptions& options);

  int num_levels() const { return static_cast<int>(levels_.size()); }
  int border_px() const { return border_px_; }
  const Level& level(int i) const { return levels_[i]; }
  // The whole image's size and the ROI (the whole image after Build), level-0 pixels.
  const cv::Size& full_size() const { return full_size_; }
  const cv::Rect& roi() const { return roi_; }

 private:
  void BuildLevels(int num_levels, const LucasKanadeOptions& options);

  std::vector<Level> levels_;
  std::vector<cv::Mat> grey_;  // the unpadded levels, kept for reuse
  int border_px_ = 0;
  cv::Size full_size_;
  cv::Rect roi_;
};

// Per-point outcome, like OpenCV's status and err outputs.
struct LkTrack {
  PixelPoint point;      // the tracked position in the next image (pixel centres at integers)
  bool tracked = false;  // status: true when tracked
  // Mean absolute grey-level difference between the two windows at the final position, grey
  // levels (OpenCV's default error measure); +inf when not tracked.
  float error = 0.0f;
  int iterations = 0;  // Newton iterations on level 0
};

// Tracks prev_points (whole-image pixels) from prev to next. Both pyramids need the options' border
// (std::invalid_argument otherwise: a broken invariant of the caller, not user input).
// initial_guess, when given (same size as prev_points), is the starting position in next (OpenCV's
// OPTFLOW_USE_INITIAL_FLOW). Points run in parallel (cv::parallel_for_). With ROI pyramids a
// point is tracked only while its windows stay inside both ROIs (status 0 otherwise).
void TrackLucasKanade(const LkPyramid& prev,
                      const LkPyramid& next,
                      const std::vector<PixelPoint>& prev_points,
                      const LucasKanadeOptions& options,
                      std::vector<LkTrack>* tracks,
                      const std::vector<PixelPoint>* initial_guess = nullptr);

// The previous image's window around `centre` (pixels of the level's ROI) with its gradients, as the tracker
// uses it: row-major, row stride `stride`, the columns from `size` to `stride` zero in the
// gradients. Exposed for tests and diagnostics.
struct LkWindow {
  int size = 0;
  int stride = 0;
  std::vector<float> image, grad_x, grad_y;  // grey levels; grey levels per pixel
  std::vector<float> patch, vs, vd;          // scratch
};
// False when the window (plus one pixel) leaves the padded level.
bool SampleLkWindow(const LkPyramid::Level& level,
                    int border,
                    const PixelPoint& centre,
                    const LucasKanadeOptions& options,
                    LkWindow* window);

// Convenience for one image pair: builds both pyramids, then tracks.
std::vector<LkTrack> TrackLucasKanade(const cv::Mat& prev,
                                      const cv::Mat& next,
                                      const std::vector<PixelPoint>& prev_points,
                                      const LucasKanadeOptions& options);

}  // namespace collinear

#endif  // COLLINEAR_FRONTEND_LUCAS_KANADE_H_
