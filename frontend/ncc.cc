#include "frontend/ncc.h"

#include <cmath>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

namespace collinear {

double CorrelationCoefficient(const cv::Mat& a, const cv::Mat& b) {
  if (a.size() != b.size() || a.channels() != 1 || b.channels() != 1 || a.empty()) {
    throw std::invalid_argument("CorrelationCoefficient: patches differ in size or are not grey");
  }
  cv::Mat da, db;
  a.convertTo(da, CV_64F);
  b.convertTo(db, CV_64F);
  const double nm = static_cast<double>(a.total());
  double sum_a = 0.0, sum_b = 0.0;
  for (int r = 0; r < da.rows; ++r) {
    for (int c = 0; c < da.cols; ++c) {
      sum_a += da.at<double>(r, c);
      sum_b += db.at<double>(r, c);
    }
  }
  const double g_a = sum_a / nm, g_b = sum_b / nm;  // Eq. 2.37
  double saa = 0.0, sbb = 0.0, sab = 0.0;
  for (int r = 0; r < da.rows; ++r) {
    for (int c = 0; c < da.cols; ++c) {
      const double ea = da.at<double>(r, c) - g_a, eb = db.at<double>(r, c) - g_b;
      saa += ea * ea;
      sbb += eb * eb;
      sab += ea * eb;
    }
  }
  if (nm < 2.0) return 0.0;
  const double sigma_a = std::sqrt(saa / (nm - 1.0));  // Eq. 2.38
  const double sigma_b = std::sqrt(sbb / (nm - 1.0));
  const double sigma_ab = sab / (nm - 1.0);  // Eq. 2.39
  if (sigma_a <= 1e-12 || sigma_b <= 1e-12) return 0.0;
  return sigma_ab / (sigma_a * sigma_b);  // Eq. 2.40
}

cv::Mat FlatWindows(const cv::Mat& image, cv::Size size, double min_stddev_grey) {
  // Local variance of every window: E[x^2] - E[x]^2 over the template's footprint.
  cv::Mat f, mean, mean_sq;
  image.convertTo(f, CV_32F);
  cv::boxFilter(f, mean, CV_32F, size, cv::Point(0, 0), true, cv::BORDER_CONSTANT);
  cv::boxFilter(f.mul(f), mean_sq, CV_32F, size, cv::Point(0, 0), true, cv::BORDER_CONSTANT);
  const cv::Rect valid(0, 0, image.cols - size.width + 1, image.rows - size.height + 1);
  const cv::Mat var = mean_sq(valid) - mean(valid).mul(mean(valid));
  return var < static_cast<float>(min_stddev_grey * min_stddev_grey);
}

void NccMap(const cv::Mat& image, const cv::Mat& templ, const cv::Mat& flat, cv::Mat* scores) {
  cv::matchTemplate(image, templ, *scores, cv::TM_CCOEFF_NORMED);
  if (!flat.empty()) scores->setTo(0.0f, flat);
}

void NccMapMasked(const cv::Mat& image,
                  const cv::Mat& templ,
                  const cv::Mat& mask,
                  const cv::Mat& flat,
                  cv::Mat* scores) {
  // OpenCV 4.6 thresholds a CV_8U mask to 0 / 1 in place: the templates' masks are shared by
  // the camera workers, so it gets its own 0 / 1 CV_32F copy (used as given) instead.
  cv::Mat weights;
  cv::Mat(mask != 0).convertTo(weights, CV_32F, 1.0 / 255.0);
  if (image.cols == templ.cols && image.rows > templ.rows) {
    // OpenCV 4.6's masked matchTemplate throws ("different types ... arithm_op") when the result
    // is a single column of 4 rows (its arithmetic takes a 4 x 1 matrix for a Scalar). One
    // replicated column on the right gives a second result column and leaves the first one's
    // windows, and scores, untouched.
    cv::Mat padded, two;
    cv::copyMakeBorder(image, padded, 0, 0, 0, 1, cv::BORDER_REPLICATE);
    cv::matchTemplate(padded, templ, two, cv::TM_CCOEFF_NORMED, weights);
    *scores = two.colRange(0, 1).clone();
  } else {
    cv::matchTemplate(image, templ, *scores, cv::TM_CCOEFF_NORMED, weights);
  }
  // A window flat on the mask divides 0 by 0: no match, not NaN.
  cv::patchNaNs(*scores, 0.0);
  scores->setTo(0.0f, *scores > 1.0f + 1e-4f);
  scores->setTo(0.0f, *scores < -1.0f - 1e-4f);
  if (!flat.empty()) scores->setTo(0.0f, flat);
}

void NccMap(const cv::Mat& image, const cv::Mat& templ, double min_stddev_grey, cv::Mat* scores) {
  NccMap(image, templ,
         min_stddev_grey > 0.0 ? FlatWindows(image, templ.size(), min_stddev_grey) : cv::Mat(),
         scores);
}

bool PeakOptions::Check(std::string* error) const {
  auto fail = [error](const std::string& what) {
    if (error != nullptr) *error = what;
    return false;
  };
  if (max_peaks < 1) return fail("max_peaks must be >= 1");
  if (!(min_score >= -1.0 && min_score <= 1.0)) return fail("min_score must be in [-1, 1]");
  if (suppression_radius_px < 0) return fail("suppression_radius_px must be >= 0");
  return true;
}

namespace {

// Offset of a parabola's vertex through (-1, l), (0, c), (1, r), clamped to [-0.5, 0.5].
double ParabolaOffset(double l, double c, double r) {
  const double den = l - 2.0 * c + r;
  if (!(den < 0.0)) return 0.0;  // not a maximum
  return std::max(-0.5, std::min(0.5, 0.5 * (l - r) / den));
}

}  // namespace

std::vector<NccPeak> FindPeaks(const cv::Mat& scores, const PeakOptions& options) {
  std::string error;
  if (!options.Check(&error)) throw std::invalid_argument("PeakOptions: " + error);
  if (scores.type() != CV_32F) throw std::invalid_argument("FindPeaks: CV_32F score map");
  std::vector<NccPeak> peaks;
  if (scores.empty()) return peaks;
  // Only local maxima (>= their 8 neighbours) are peaks: the shoulder of a suppressed peak is not.
  cv::Mat dilated;
  cv::dilate(scores, dilated, cv::Mat());
  cv::Mat work = scores.clone();
  work.setTo(-2.0f, scores < dilated);
  const int rad = options.suppression_radius_px;
  for (int k = 0; k < options.max_peaks; ++k) {
    double best = 0.0;
    cv::Point at;
    cv::minMaxLoc(work, nullptr, &best, nullptr, &at);
    if (best < options.min_score || !std::isfinite(best)) break;
    NccPeak peak;
    peak.score = best;
    peak.point = {static_cast<double>(at.x), static_cast<double>(at.y)};
    if (options.subpixel) {
      if (at.x > 0 && at.x + 1 < scores.cols) {
        peak.point.c += ParabolaOffset(scores.at<float>(at.y, at.x - 1), best,
                                       scores.at<float>(at.y, at.x + 1));
      }
      if (at.y > 0 && at.y + 1 < scores.rows) {
        peak.point.r += ParabolaOffset(scores.at<float>(at.y - 1, at.x), best,
                                       scores.at<float>(at.y + 1, at.x));
      }
    }
    peaks.push_back(peak);
    const cv::Rect box = cv::Rect(at.x - rad, at.y - rad, 2 * rad + 1, 2 * rad + 1) &
                         cv::Rect(0, 0, work.cols, work.rows);
    work(box).setTo(-2.0f);
  }
  return peaks;
}

}  // namespace collinear
