#include "frontend/ncc.h"

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <cstdint>
#include <opencv2/imgproc.hpp>
#include <stdexcept>
#include <vector>

namespace collinear {
namespace {
// NccMap's unmasked maps of at most this many centres are computed by NccMapDirect.
constexpr int kDirectMaxCentres = 49;
// NccMapMasked's maps of more centres than this are OpenCV's.
constexpr int64_t kDirectMaxMaskedCentres = 64 * 64;
}  // namespace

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
  // A few centres (the coarse-to-fine refinement's 7 x 7, BestAround): the direct sums are
  // cheaper than OpenCV's DFT (bench_detector BM_UnmaskedNcc: about half at 3 x 3) and exact.
  const int rows = image.rows - templ.rows + 1, cols = image.cols - templ.cols + 1;
  if (image.type() == CV_8UC1 && templ.type() == CV_8UC1 && rows > 0 && cols > 0 &&
      rows * cols <= kDirectMaxCentres) {
    NccMapDirect(image, templ, cv::Mat(), scores);
  } else {
    cv::matchTemplate(image, templ, *scores, cv::TM_CCOEFF_NORMED);
  }
  if (!flat.empty()) scores->setTo(0.0f, flat);
}

void NccMapMaskedOpenCv(const cv::Mat& image,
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

namespace {

// Four doubles (one AVX2 register where the CPU has it; two SSE2 ones otherwise).
typedef double Double4 __attribute__((vector_size(32)));

// (GCC's -Wpsabi note on vector types is about calls between differently compiled units: Load4
// and CorrelateBlocks are always inlined.)
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wpsabi"
inline Double4 Load4(const double* p) {
  Double4 v;
  __builtin_memcpy(&v, p, sizeof v);
  return v;
}

// acc(y, x) = sum over the template's weights (row r, column c, value w) of
// w * pixels(y + r, x + c), for y < rows_padded and x < cols_padded (multiples of 4): blocks of
// 4 x 4 centres, four rows of four in registers (four independent multiply-add chains), one load
// per four multiply-adds. pixels has `stride` doubles a row and rows_padded + templ_rows - 1
// rows, zero beyond the image, so a block's padding reads zeros.
inline __attribute__((always_inline)) void CorrelateBlocks(
    const double* pixels, int stride, int templ_rows, const int* row_begin, const int* weight_col,
    const double* weight, int rows_padded, int cols_padded, double* acc) {
  for (int y0 = 0; y0 < rows_padded; y0 += 4) {
    for (int x0 = 0; x0 < cols_padded; x0 += 4) {
      // Two chains per row (even and odd weights): eight independent multiply-add chains.
      Double4 a0 = {0.0, 0.0, 0.0, 0.0}, a1 = a0, a2 = a0, a3 = a0;
      Double4 b0 = a0, b1 = a0, b2 = a0, b3 = a0;
      for (int r = 0; r < templ_rows; ++r) {
        const double* base = pixels + static_cast<size_t>(y0 + r) * stride + x0;
        int k = row_begin[r];
        for (; k + 1 < row_begin[r + 1]; k += 2) {
          const double* p = base + weight_col[k];
          const double* q = base + weight_col[k + 1];
          const double w = weight[k], v = weight[k + 1];
          const Double4 wv = {w, w, w, w}, vv = {v, v, v, v};
          a0 += wv * Load4(p);
          a1 += wv * Load4(p + stride);
          a2 += wv * Load4(p + 2 * stride);
          a3 += wv * Load4(p + 3 * stride);
          b0 += vv * Load4(q);
          b1 += vv * Load4(q + stride);
          b2 += vv * Load4(q + 2 * stride);
          b3 += vv * Load4(q + 3 * stride);
        }
        if (k < row_begin[r + 1]) {
          const double* p = base + weight_col[k];
          const double w = weight[k];
          const Double4 wv = {w, w, w, w};
          a0 += wv * Load4(p);
          a1 += wv * Load4(p + stride);
          a2 += wv * Load4(p + 2 * stride);
          a3 += wv * Load4(p + 3 * stride);
        }
      }
      a0 += b0;
      a1 += b1;
      a2 += b2;
      a3 += b3;
      double* out = acc + static_cast<size_t>(y0) * cols_padded + x0;
      __builtin_memcpy(out, &a0, sizeof a0);
      __builtin_memcpy(out + cols_padded, &a1, sizeof a1);
      __builtin_memcpy(out + 2 * cols_padded, &a2, sizeof a2);
      __builtin_memcpy(out + 3 * cols_padded, &a3, sizeof a3);
    }
  }
}

__attribute__((target("avx2,fma"))) void CorrelateBlocksAvx2(
    const double* pixels, int stride, int templ_rows, const int* row_begin, const int* weight_col,
    const double* weight, int rows_padded, int cols_padded, double* acc) {
  CorrelateBlocks(pixels, stride, templ_rows, row_begin, weight_col, weight, rows_padded,
                  cols_padded, acc);
}

void CorrelateBlocksDefault(const double* pixels, int stride, int templ_rows,
                            const int* row_begin, const int* weight_col, const double* weight,
                            int rows_padded, int cols_padded, double* acc) {
  CorrelateBlocks(pixels, stride, templ_rows, row_begin, weight_col, weight, rows_padded,
                  cols_padded, acc);
}

#pragma GCC diagnostic pop

void CorrelateRows(const double* pixels, int stride, int templ_rows, const int* row_begin,
                   const int* weight_col, const double* weight, int rows_padded, int cols_padded,
                   double* acc) {
  static const bool avx2 = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  (avx2 ? CorrelateBlocksAvx2 : CorrelateBlocksDefault)(pixels, stride, templ_rows, row_begin,
                                                        weight_col, weight, rows_padded,
                                                        cols_padded, acc);
}

struct MaskRun {
  int row, begin, end;  // template row, columns [begin, end) on the mask
};

}  // namespace

void NccMapDirect(const cv::Mat& image, const cv::Mat& templ, const cv::Mat& mask,
                  cv::Mat* scores) {
  if (image.type() != CV_8UC1 || templ.type() != CV_8UC1 ||
      (!mask.empty() && (mask.type() != CV_8UC1 || mask.size() != templ.size()))) {
    throw std::invalid_argument("NccMapDirect: CV_8UC1 image and template, mask of its size");
  }
  const int th = templ.rows, tw = templ.cols;
  const int rows = image.rows - th + 1, cols = image.cols - tw + 1;
  if (th < 1 || tw < 1 || rows < 1 || cols < 1) {
    throw std::invalid_argument("NccMapDirect: the template does not fit in the image");
  }
  scores->create(rows, cols, CV_32F);
  // The template on the mask: its sums (exact), its runs per row and its zero-mean values.
  thread_local std::vector<MaskRun> runs;
  thread_local std::vector<int> row_begin, weight_col;
  thread_local std::vector<double> weight;
  runs.clear();
  weight_col.clear();
  weight.clear();
  row_begin.assign(th + 1, 0);
  int64_t n = 0, st = 0, stt = 0;
  for (int r = 0; r < th; ++r) {
    const uchar* t = templ.ptr<uchar>(r);
    const uchar* m = mask.empty() ? nullptr : mask.ptr<uchar>(r);
    for (int c = 0; c < tw; ++c) {
      if (m != nullptr && m[c] == 0) continue;
      ++n;
      st += t[c];
      stt += static_cast<int64_t>(t[c]) * t[c];
      if (!runs.empty() && runs.back().row == r && runs.back().end == c) {
        ++runs.back().end;
      } else {
        runs.push_back({r, c, c + 1});
      }
    }
  }
  const int64_t tvar = n * stt - st * st;  // n^2 times the template's variance on the mask
  if (n < 2 || tvar <= 0) {
    scores->setTo(0.0f);
    return;
  }
  const double tmean = static_cast<double>(st) / static_cast<double>(n);
  for (int r = 0; r < th; ++r) {
    const uchar* t = templ.ptr<uchar>(r);
    const uchar* m = mask.empty() ? nullptr : mask.ptr<uchar>(r);
    for (int c = 0; c < tw; ++c) {
      if (m != nullptr && m[c] == 0) continue;
      weight_col.push_back(c);
      weight.push_back(t[c] - tmean);
    }
    row_begin[r + 1] = static_cast<int>(weight.size());
  }
  // The image as doubles, zero-padded to whole 4 x 4 blocks of centres, and its per-row prefix
  // sums of I and I^2 (exact in 32 bits: at most 255^2 times the width).
  const int w = image.cols, h = image.rows;
  const int rows_padded = (rows + 3) / 4 * 4, cols_padded = (cols + 3) / 4 * 4;
  const int stride = cols_padded + tw - 1, padded_rows = rows_padded + th - 1;
  thread_local std::vector<double> pixels;
  thread_local std::vector<int32_t> sum1, sum2;
  thread_local std::vector<double> acc;
  pixels.assign(static_cast<size_t>(padded_rows) * stride, 0.0);
  sum1.resize(static_cast<size_t>(h) * (w + 1));
  sum2.resize(static_cast<size_t>(h) * (w + 1));
  for (int y = 0; y < h; ++y) {
    const uchar* in = image.ptr<uchar>(y);
    double* px = &pixels[static_cast<size_t>(y) * stride];
    int32_t* p1 = &sum1[static_cast<size_t>(y) * (w + 1)];
    int32_t* p2 = &sum2[static_cast<size_t>(y) * (w + 1)];
    p1[0] = p2[0] = 0;
    for (int x = 0; x < w; ++x) {
      px[x] = in[x];
      p1[x + 1] = p1[x] + in[x];
      p2[x + 1] = p2[x] + in[x] * in[x];
    }
  }
  acc.resize(static_cast<size_t>(rows_padded) * cols_padded);
  CorrelateRows(pixels.data(), stride, th, row_begin.data(), weight_col.data(), weight.data(),
                rows_padded, cols_padded, acc.data());
  // rho = sum (I - mean I) (T - mean T) / sqrt(sum (I - mean I)^2 sum (T - mean T)^2) on the
  // mask; with the sums: acc n / sqrt((n S2 - S1^2) tvar).
  const double nd = static_cast<double>(n), tvar_d = static_cast<double>(tvar);
  for (int y = 0; y < rows; ++y) {
    float* out = scores->ptr<float>(y);
    const double* a = &acc[static_cast<size_t>(y) * cols_padded];
    for (int x = 0; x < cols; ++x) {
      int64_t s1 = 0, s2 = 0;
      for (const MaskRun& run : runs) {
        const size_t at = static_cast<size_t>(y + run.row) * (w + 1) + x;
        s1 += sum1[at + run.end] - sum1[at + run.begin];
        s2 += sum2[at + run.end] - sum2[at + run.begin];
      }
      const int64_t ivar = n * s2 - s1 * s1;  // n^2 times the window's variance on the mask
      // Flat (OpenCV's rule for the unmasked map: variance per pixel against the sum of squares).
      const double diff2 = static_cast<double>(ivar) / nd;  // S2 - S1^2 / n
      if (!(diff2 > std::min(0.5, 10.0 * FLT_EPSILON * static_cast<double>(s2)))) {
        out[x] = 0.0f;
        continue;
      }
      const double rho = a[x] * nd / std::sqrt(static_cast<double>(ivar) * tvar_d);
      out[x] = static_cast<float>(std::max(-1.0, std::min(1.0, rho)));
    }
  }
}

void NccMapMasked(const cv::Mat& image,
                  const cv::Mat& templ,
                  const cv::Mat& mask,
                  const cv::Mat& flat,
                  cv::Mat* scores) {
  // The direct sums grow with the centres times the mask, OpenCV's DFT hardly: beyond the
  // re-search's windows (bench_detector BM_MaskedNcc: 1.5x faster still at 49 x 49 for the
  // largest template) OpenCV's.
  const int rows = image.rows - templ.rows + 1, cols = image.cols - templ.cols + 1;
  if (static_cast<int64_t>(rows) * cols > kDirectMaxMaskedCentres) {
    NccMapMaskedOpenCv(image, templ, mask, flat, scores);
    return;
  }
  NccMapDirect(image, templ, mask, scores);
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
