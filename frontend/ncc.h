// Normalised cross-correlation (Eq. 2.37-2.41) and top-K peak extraction for template matching.
// rho = sigma_AB / (sigma_A sigma_B) with the patch means g_A, g_B (Eq. 2.37), the standard
// deviations (2.38) and the covariance (2.39); -1 <= rho <= 1 (2.41). Over a search image this is
// cv::matchTemplate with TM_CCOEFF_NORMED (the n m - 1 of Eq. 2.38-2.39 cancels in the ratio);
// NccTest.MatchTemplateEqualsEq240 checks that against CorrelationCoefficient below.
#ifndef COLLINEAR_FRONTEND_NCC_H_
#define COLLINEAR_FRONTEND_NCC_H_

#include <opencv2/core.hpp>
#include <string>
#include <vector>

#include "estimation/types.h"

namespace collinear {

// Eq. 2.40 computed directly (double sums) for two patches of the same size and one channel
// (CV_8U or CV_32F). A patch without variance has no defined rho: returns 0 then (no match), never
// NaN. Throws std::invalid_argument when sizes or types differ (a caller's bug).
double CorrelationCoefficient(const cv::Mat& a, const cv::Mat& b);

// The map of rho for every placement of templ inside image: scores(r, c) is rho for the template's
// top-left corner at (c, r); size (image - templ + 1), CV_32F. Windows of the image with a
// standard deviation below min_stddev_grey get 0 (nearly flat areas otherwise score at random).
void NccMap(const cv::Mat& image, const cv::Mat& templ, double min_stddev_grey, cv::Mat* scores);

// The same with the flat windows given: flat = FlatWindows(image, templ.size(), min_stddev_grey),
// computed once for all templates of one size.
void NccMap(const cv::Mat& image, const cv::Mat& templ, const cv::Mat& flat, cv::Mat* scores);
// rho over the template's mask only (Eq. 2.40 on the pixels where mask != 0; matchTemplate with
// a mask, computed by NccMapDirect): unbiased by whatever surrounds the pattern. Windows without
// variance on the mask score 0, and so do the flat ones given.
void NccMapMasked(const cv::Mat& image,
                  const cv::Mat& templ,
                  const cv::Mat& mask,
                  const cv::Mat& flat,
                  cv::Mat* scores);
// The same map as cv::matchTemplate(image, templ, TM_CCOEFF_NORMED, mask) (a CV_8U mask taken as
// 0 / 1, as OpenCV does), with its 4.6 workaround (a one-column result of 4 rows throws there):
// the reference NccMapMasked was before NccMapDirect, kept for the tests and benchmarks that
// compare the two. NaN (a window flat on the mask) and |rho| > 1 + 1e-4 (float round-off of
// OpenCV's DFT sums on nearly flat windows) give 0; flat as NccMapMasked.
void NccMapMaskedOpenCv(const cv::Mat& image,
                        const cv::Mat& templ,
                        const cv::Mat& mask,
                        const cv::Mat& flat,
                        cv::Mat* scores);
// rho (Eq. 2.40) over the template's mask (empty: every pixel) for every placement, by direct
// accumulation: the template's zero-mean values on the mask and their norm once per call, the
// image's masked sums of I and I^2 from per-row prefix sums over the mask's runs (exact, in
// integers), the covariance as row-wise multiply-adds in double. The same quantity as
// cv::matchTemplate with TM_CCOEFF_NORMED (and the mask), computed exactly instead of from
// OpenCV's float DFT sums; cheaper when the result is small (the re-search's and the
// verification's windows; see bench_detector BM_MaskedNcc*). A window whose variance on the
// mask is at most min(0.5, 10 FLT_EPSILON sum I^2) per pixel (flat: OpenCV's unmasked rule)
// scores 0. image and templ CV_8UC1, mask CV_8UC1 of templ's size or empty; throws
// std::invalid_argument otherwise or when templ does not fit in image.
void NccMapDirect(const cv::Mat& image, const cv::Mat& templ, const cv::Mat& mask,
                  cv::Mat* scores);
// CV_8U mask (image - size + 1) of the windows whose standard deviation is below min_stddev_grey.
cv::Mat FlatWindows(const cv::Mat& image, cv::Size size, double min_stddev_grey);

struct NccPeak {
  PixelPoint point;    // peak position in map coordinates, sub-pixel when refined
  double score = 0.0;  // rho at the peak's integer position
};

struct PeakOptions {
  int max_peaks = 5;       // the top five candidates (chapter 3)
  double min_score = 0.3;  // peaks below this rho are not reported
  // Non-maximum suppression: no two peaks closer than this in either axis, map pixels.
  int suppression_radius_px = 5;
  bool subpixel = true;  // refine each peak by a parabola through its neighbours per axis

  bool Check(std::string* error) const;
};

// The highest local maxima of a CV_32F score map, best first, with non-maximum suppression.
std::vector<NccPeak> FindPeaks(const cv::Mat& scores, const PeakOptions& options);

}  // namespace collinear

#endif  // COLLINEAR_FRONTEND_NCC_H_
