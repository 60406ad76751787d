#include "frontend/lucas_kanade.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <opencv2/core/hal/intrin.hpp>
#include <opencv2/imgproc.hpp>
#include <stdexcept>

#include "estimation/catmull_rom.h"
#include "estimation/errors.h"

namespace collinear {

const char* LkGradientName(LkGradient gradient) {
  switch (gradient) {
    case LkGradient::kScharr:
      return "scharr";
    case LkGradient::kCentralDifference:
      return "central";
  }
  return "?";
}

LkGradient LkGradientFromName(const std::string& name) {
  if (name == "scharr") return LkGradient::kScharr;
  if (name == "central") return LkGradient::kCentralDifference;
  throw InputError("", 0, "gradient", "unknown gradient '" + name + "' (scharr, central)");
}

const char* LkInterpolationName(LkInterpolation interpolation) {
  switch (interpolation) {
    case LkInterpolation::kBilinear:
      return "bilinear";
    case LkInterpolation::kCatmullRom:
      return "catmull_rom";
    case LkInterpolation::kLagrange6:
      return "lagrange6";
  }
  return "?";
}

LkInterpolation LkInterpolationFromName(const std::string& name) {
  if (name == "bilinear") return LkInterpolation::kBilinear;
  if (name == "catmull_rom") return LkInterpolation::kCatmullRom;
  if (name == "lagrange6") return LkInterpolation::kLagrange6;
  throw InputError("", 0, "interpolation",
                   "unknown interpolation '" + name + "' (bilinear, catmull_rom, lagrange6)");
}

bool LucasKanadeOptions::Check(std::string* error) const {
  auto fail = [error](const std::string& what) {
    if (error != nullptr) *error = what;
    return false;
  };
  if (window_size < 3 || window_size % 2 == 0 || window_size > 255) {
    return fail("window_size must be odd and in [3, 255], got " + std::to_string(window_size));
  }
  if (max_level < 0 || max_level > 10) {
    return fail("max_level must be in [0, 10], got " + std::to_string(max_level));
  }
  if (max_iterations < 1) {
    return fail("max_iterations must be >= 1, got " + std::to_string(max_iterations));
  }
  if (!(epsilon_px >= 0.0) || !std::isfinite(epsilon_px)) {
    return fail("epsilon_px must be finite and >= 0");
  }
  if (!(min_eigenvalue >= 0.0) || !std::isfinite(min_eigenvalue)) {
    return fail("min_eigenvalue must be finite and >= 0");
  }
  return true;
}

namespace {
void CheckPyramidInput(const cv::Mat& image, const LucasKanadeOptions& options) {
  std::string error;
  if (!options.Check(&error)) throw std::invalid_argument("LucasKanadeOptions: " + error);
  if (image.empty()) throw InputError("", 0, "image", "empty image given to the LK pyramid");
  if (image.type() != CV_8UC1 && image.type() != CV_8UC3) {
    throw InputError("", 0, "image",
                     "the LK pyramid needs an 8-bit grey or colour image, got OpenCV type " +
                         std::to_string(image.type()));
  }
}

// Like cv::buildOpticalFlowPyramid: levels stop before one smaller than the window.
int NumLevels(const cv::Size& full, const LucasKanadeOptions& options) {
  int num = 1;
  cv::Size below = full;
  for (int l = 1; l <= options.max_level; ++l) {
    const cv::Size size((below.width + 1) / 2, (below.height + 1) / 2);
    if (size.width <= options.window_size || size.height <= options.window_size) break;
    below = size;
    ++num;
  }
  return num;
}
}  // namespace

void LkPyramid::Build(const cv::Mat& image, const LucasKanadeOptions& options) {
  CheckPyramidInput(image, options);
  grey_.resize(options.max_level + 1);
  if (image.channels() == 3) {
    cv::cvtColor(image, grey_[0], cv::COLOR_BGR2GRAY);
  } else {
    grey_[0] = image;  // shares the caller's pixels; read only
  }
  full_size_ = image.size();
  roi_ = cv::Rect(0, 0, image.cols, image.rows);
  BuildLevels(NumLevels(full_size_, options), options);
  if (image.channels() == 1) grey_[0] = cv::Mat();  // do not keep the caller's image alive
}

void LkPyramid::BuildRoi(const cv::Mat& roi_pixels,
                         const cv::Point& origin,
                         const cv::Size& full_size,
                         const LucasKanadeOptions& options) {
  CheckPyramidInput(roi_pixels, options);
  if (roi_pixels.type() != CV_8UC1) throw std::invalid_argument("BuildRoi: CV_8UC1 pixels");
  const int align = RoiAlignPx(options);
  const cv::Rect roi(origin, roi_pixels.size());
  if (origin.x % align != 0 || origin.y % align != 0 ||
      (roi & cv::Rect(0, 0, full_size.width, full_size.height)) != roi) {
    throw std::invalid_argument("BuildRoi: ROI origin not aligned or ROI outside the image");
  }
  grey_.resize(options.max_level + 1);
  grey_[0] = roi_pixels;
  full_size_ = full_size;
  roi_ = roi;
  BuildLevels(NumLevels(full_size_, options), options);
  grey_[0] = cv::Mat();
}

void LkPyramid::BuildLevels(int num_levels, const LucasKanadeOptions& options) {
  border_px_ = options.BorderPx();
  for (int l = 1; l < num_levels; ++l) {
    const cv::Size below = grey_[l - 1].size();
    // (w + 1) / 2 as on the whole image: the origin is even on every level below the top.
    const cv::Size size(std::max(1, (below.width + 1) / 2), std::max(1, (below.height + 1) / 2));
    cv::pyrDown(grey_[l - 1], grey_[l], size);
  }
  levels_.resize(num_levels);
  const int b = border_px_;
  for (int l = 0; l < num_levels; ++l) {
    Level& level = levels_[l];
    level.cols = grey_[l].cols;
    level.rows = grey_[l].rows;
    level.x0 = roi_.x >> l;
    level.y0 = roi_.y >> l;
    cv::copyMakeBorder(grey_[l], level.image, b, b, b, b, cv::BORDER_REFLECT_101);
  }
}

cv::Rect LkPyramid::AlignRoi(const cv::Rect& wanted,
                             const cv::Size& full_size,
                             const LucasKanadeOptions& options) {
  const int align = RoiAlignPx(options);
  const cv::Rect image(0, 0, full_size.width, full_size.height);
  const cv::Rect clipped = wanted & image;
  if (clipped.empty()) return cv::Rect();
  const int x = clipped.x / align * align, y = clipped.y / align * align;
  return cv::Rect(x, y, clipped.br().x - x, clipped.br().y - y);
}

namespace {

// The row stride of the window buffers: the width rounded up to whole SIMD vectors. The extra
// columns of the gradient buffers are zero, so they add nothing to the sums.
int WindowStride(int width) { return (width + 3) / 4 * 4; }

// Whether `rows` x `stride` samples (plus the one extra column and row that bilinear
// interpolation reads, and one more on every side for Catmull-Rom) at integer top-left (x, y) of
// a level lie inside its padded image.
bool InsidePadded(const LkPyramid::Level& level,
                  int border,
                  int x,
                  int y,
                  int stride,
                  int rows,
                  LkInterpolation interpolation) {
  const int m = interpolation == LkInterpolation::kCatmullRom  ? 1
                : interpolation == LkInterpolation::kLagrange6 ? 2
                                                               : 0;
  return x + border - m >= 0 && y + border - m >= 0 &&
         x + border + stride + 1 + m <= level.image.cols &&
         y + border + rows + 1 + m <= level.image.rows;
}

// Quintic Lagrange weights of the samples at -2 .. 3 for an offset t in [0, 1): the 6-point
// interpolating polynomial, exact for polynomials up to degree 5. Its phase response is far closer
// to the ideal delay's than bilinear's, which Catmull-Rom shares (Catmull-Rom is bilinear after a
// zero-phase filter): shift error at t = 1/4 for 0.2 cycles/px -0.0023 px against -0.027.
inline void Lagrange6Weights(float t, float w[6]) {
  for (int k = 0; k < 6; ++k) {
    double p = 1.0;
    for (int m = 0; m < 6; ++m) {
      if (m != k) p *= (static_cast<double>(t) - (m - 2)) / static_cast<double>(k - m);
    }
    w[k] = static_cast<float>(p);
  }
}

// Separable samples of src at (x + a + i, y + b + j) with kTaps weights per axis from tap -kFirst
// (rows first); kTaps is a constant so that the inner loops unroll.
template <int kTaps, int kFirst>
void SampleSeparable(const cv::Mat& src,
                     int border,
                     int x,
                     int y,
                     const float* wx_in,
                     const float* wy_in,
                     int rows,
                     int stride,
                     float* dst) {
  // Local copies: the outputs cannot alias them, so they stay in registers.
  float wx[kTaps], wy[kTaps];
  for (int k = 0; k < kTaps; ++k) {
    wx[k] = wx_in[k];
    wy[k] = wy_in[k];
  }
  thread_local std::vector<float> h;
  h.resize(static_cast<size_t>(rows + kTaps - 1) * stride);
  for (int j = 0; j < rows + kTaps - 1; ++j) {
    const uchar* s = src.ptr<uchar>(y + border + j - kFirst) + x + border - kFirst;
    float* hj = h.data() + static_cast<size_t>(j) * stride;
    for (int i = 0; i < stride; ++i) {
      float v = wx[0] * s[i];
      for (int k = 1; k < kTaps; ++k) v += wx[k] * s[i + k];
      hj[i] = v;
    }
  }
  for (int j = 0; j < rows; ++j) {
    const float* h0 = h.data() + static_cast<size_t>(j) * stride;
    float* d = dst + j * stride;
    for (int i = 0; i < stride; ++i) {
      float v = wy[0] * h0[i];
      for (int k = 1; k < kTaps; ++k) v += wy[k] * h0[i + k * stride];
      d[i] = v;
    }
  }
}

// Catmull-Rom (4 taps from -1) or quintic Lagrange (6 taps from -2) samples of src at
// (x + a + i, y + b + j), as SampleWindow.
void SampleWindowSeparable(const cv::Mat& src,
                           int border,
                           int x,
                           int y,
                           float a,
                           float b,
                           int rows,
                           int stride,
                           LkInterpolation interpolation,
                           float* dst) {
  float wx[6], wy[6];
  if (interpolation == LkInterpolation::kLagrange6) {
    Lagrange6Weights(a, wx);
    Lagrange6Weights(b, wy);
    SampleSeparable<6, 2>(src, border, x, y, wx, wy, rows, stride, dst);
  } else {
    CatmullRomWeights(a, wx);
    CatmullRomWeights(b, wy);
    SampleSeparable<4, 1>(src, border, x, y, wx, wy, rows, stride, dst);
  }
}

inline cv::v_float32x4 LoadU8(const uchar* p) {
  return cv::v_cvt_f32(cv::v_reinterpret_as_s32(cv::v_load_expand_q(p)));
}

// Bilinear samples of src at (x + a + i, y + b + j), i < stride, j < rows, into dst (row stride
// `stride`). (x, y) are level coordinates (the border is added here); a, b in [0, 1).
void SampleWindow(const cv::Mat& src,
                  int border,
                  int x,
                  int y,
                  float a,
                  float b,
                  int rows,
                  int stride,
                  LkInterpolation interpolation,
                  float* dst) {
  if (interpolation != LkInterpolation::kBilinear) {
    SampleWindowSeparable(src, border, x, y, a, b, rows, stride, interpolation, dst);
    return;
  }
  const cv::v_float32x4 w00 = cv::v_setall_f32((1.f - a) * (1.f - b));
  const cv::v_float32x4 w01 = cv::v_setall_f32(a * (1.f - b));
  const cv::v_float32x4 w10 = cv::v_setall_f32((1.f - a) * b);
  const cv::v_float32x4 w11 = cv::v_setall_f32(a * b);
  for (int j = 0; j < rows; ++j) {
    const uchar* s0 = src.ptr<uchar>(y + border + j) + x + border;
    const uchar* s1 = s0 + src.step;
    float* d = dst + j * stride;
    for (int i = 0; i < stride; i += 4) {
      cv::v_float32x4 v = LoadU8(s0 + i) * w00;
      v = cv::v_muladd(LoadU8(s0 + i + 1), w01, v);
      v = cv::v_muladd(LoadU8(s1 + i), w10, v);
      v = cv::v_muladd(LoadU8(s1 + i + 1), w11, v);
      cv::v_store(d + i, v);
    }
  }
}

}  // namespace

bool SampleLkWindow(const LkPyramid::Level& level,
                    int border,
                    const PixelPoint& centre,
                    const LucasKanadeOptions& options,
                    LkWindow* window) {
  const int w = options.window_size;
  const int stride = WindowStride(w);
  const int pstride = WindowStride(w + 2);
  const float half = static_cast<float>((w - 1) / 2);
  const float px = static_cast<float>(centre.c) - half;
  const float py = static_cast<float>(centre.r) - half;
  const int x = static_cast<int>(std::floor(px));
  const int y = static_cast<int>(std::floor(py));
  if (!InsidePadded(level, border, x - 1, y - 1, pstride, w + 2, options.interpolation)) {
    return false;
  }
  window->size = w;
  window->stride = stride;
  window->patch.resize(static_cast<size_t>(w + 2) * pstride);
  window->vs.resize(pstride);
  window->vd.resize(pstride);
  window->image.assign(static_cast<size_t>(w) * stride, 0.f);
  window->grad_x.assign(static_cast<size_t>(w) * stride, 0.f);
  window->grad_y.assign(static_cast<size_t>(w) * stride, 0.f);
  SampleWindow(level.image, border, x - 1, y - 1, px - x, py - y, w + 2, pstride,
               options.interpolation, window->patch.data());
  const float* p = window->patch.data();
  float* vs = window->vs.data();
  float* vd = window->vd.data();
  for (int j = 0; j < w; ++j) {
    const float* p0 = p + j * pstride;
    const float* p1 = p0 + pstride;
    const float* p2 = p1 + pstride;
    float* iw = window->image.data() + j * stride;
    float* gx = window->grad_x.data() + j * stride;
    float* gy = window->grad_y.data() + j * stride;
    for (int i = 0; i < w; ++i) iw[i] = p1[i + 1];
    if (options.gradient == LkGradient::kScharr) {
      for (int i = 0; i < w + 2; ++i) {
        vs[i] = 3.f * (p0[i] + p2[i]) + 10.f * p1[i];
        vd[i] = p2[i] - p0[i];
      }
      for (int i = 0; i < w; ++i) {
        gx[i] = (vs[i + 2] - vs[i]) * (1.f / 32.f);
        gy[i] = (3.f * (vd[i] + vd[i + 2]) + 10.f * vd[i + 1]) * (1.f / 32.f);
      }
    } else {
      for (int i = 0; i < w; ++i) {  // Eq. 2.33
        gx[i] = 0.5f * (p1[i + 2] - p1[i]);
        gy[i] = 0.5f * (p2[i + 1] - p0[i + 1]);
      }
    }
  }
  return true;
}

namespace {

// One point through all levels (Table 2.3). Coordinates inside are window top-left corners in the
// whole image's level pixels, as in OpenCV's tracker; a level of an ROI pyramid is read at them
// minus its origin (x0, y0).
LkTrack TrackPoint(const LkPyramid& prev,
                   const LkPyramid& next,
                   int top_level,
                   const PixelPoint& prev_point,
                   const PixelPoint* guess,
                   const LucasKanadeOptions& options,
                   LkWindow* win,
                   std::vector<float>* scratch) {
  const int w = options.window_size;
  const int stride = WindowStride(w);
  const int border = prev.border_px();
  const float half = static_cast<float>((w - 1) / 2);
  const float eps2 = static_cast<float>(options.epsilon_px * options.epsilon_px);
  const float min_eig = static_cast<float>(options.min_eigenvalue);
  const float area = static_cast<float>(w * w);

  LkTrack track;
  track.tracked = true;
  if (!std::isfinite(prev_point.c) || !std::isfinite(prev_point.r) ||
      (guess != nullptr && (!std::isfinite(guess->c) || !std::isfinite(guess->r)))) {
    track.point = prev_point;  // a point that is not a number cannot be tracked
    track.tracked = false;
    track.error = std::numeric_limits<float>::infinity();
    return track;
  }
  // Centre of the tracked window in the current level's pixels.
  float cx = 0.f, cy = 0.f;
  for (int l = top_level; l >= 0; --l) {
    const LkPyramid::Level& B = next.level(l);
    const float scale = 1.0f / static_cast<float>(1 << l);
    if (l == top_level) {
      const PixelPoint& start = guess != nullptr ? *guess : prev_point;
      cx = static_cast<float>(start.c) * scale;
      cy = static_cast<float>(start.r) * scale;
    } else {
      cx *= 2.f;  // the motion doubles going down a level (Table 2.3)
      cy *= 2.f;
    }
    // The previous image's window and its gradients, fixed through the iterations (Table 2.3).
    const LkPyramid::Level& A = prev.level(l);
    const PixelPoint centre{prev_point.c * scale - A.x0, prev_point.r * scale - A.y0};
    if (!SampleLkWindow(A, border, centre, options, win)) {
      if (l == 0) track.tracked = false;
      continue;
    }
    const float* iw = win->image.data();
    const float* ixw = win->grad_x.data();
    const float* iyw = win->grad_y.data();
    cv::v_float32x4 s_xx = cv::v_setzero_f32(), s_xy = s_xx, s_yy = s_xx;
    for (int k = 0; k < w * stride; k += 4) {
      const cv::v_float32x4 vx = cv::v_load(ixw + k), vy = cv::v_load(iyw + k);
      s_xx = cv::v_muladd(vx, vx, s_xx);
      s_xy = cv::v_muladd(vx, vy, s_xy);
      s_yy = cv::v_muladd(vy, vy, s_yy);
    }
    // Eq. 2.35: the gradient matrix G.
    const float a11 = cv::v_reduce_sum(s_xx), a12 = cv::v_reduce_sum(s_xy),
                a22 = cv::v_reduce_sum(s_yy);
    const float det = a11 * a22 - a12 * a12;
    const float eig_min =
        (a11 + a22 - std::sqrt((a11 - a22) * (a11 - a22) + 4.f * a12 * a12)) / (2.f * area);
    if (eig_min < min_eig || det < std::numeric_limits<float>::epsilon()) {
      if (l == 0) track.tracked = false;
      continue;
    }
    const float inv_det = 1.f / det;
    float qx = cx - half, qy = cy - half;
    float prev_dx = 0.f, prev_dy = 0.f;
    int it = 0;
    for (; it < options.max_iterations; ++it) {
      const int iqx = static_cast<int>(std::floor(qx)) - B.x0;  // in the level's ROI
      const int iqy = static_cast<int>(std::floor(qy)) - B.y0;
      if (!InsidePadded(B, border, iqx, iqy, stride, w, options.interpolation)) {
        if (l == 0) track.tracked = false;
        break;
      }
      const float qa = qx - std::floor(qx), qb = qy - std::floor(qy);
      const cv::v_float32x4 w00 = cv::v_setall_f32((1.f - qa) * (1.f - qb));
      const cv::v_float32x4 w01 = cv::v_setall_f32(qa * (1.f - qb));
      const cv::v_float32x4 w10 = cv::v_setall_f32((1.f - qa) * qb);
      const cv::v_float32x4 w11 = cv::v_setall_f32(qa * qb);
      cv::v_float32x4 b1 = cv::v_setzero_f32(), b2 = b1;
      if (options.interpolation != LkInterpolation::kBilinear) {
        scratch->resize(static_cast<size_t>(w) * stride);
        SampleWindowSeparable(B.image, border, iqx, iqy, qa, qb, w, stride, options.interpolation,
                              scratch->data());
        for (int k = 0; k < w * stride; k += 4) {
          const cv::v_float32x4 diff = cv::v_load(iw + k) - cv::v_load(scratch->data() + k);
          b1 = cv::v_muladd(diff, cv::v_load(ixw + k), b1);
          b2 = cv::v_muladd(diff, cv::v_load(iyw + k), b2);
        }
      }
      for (int j = 0; options.interpolation == LkInterpolation::kBilinear && j < w; ++j) {
        const uchar* s0 = B.image.ptr<uchar>(iqy + border + j) + iqx + border;
        const uchar* s1 = s0 + B.image.step;
        const float* a_row = iw + j * stride;
        const float* gx = ixw + j * stride;
        const float* gy = iyw + j * stride;
        for (int i = 0; i < stride; i += 4) {
          cv::v_float32x4 v = LoadU8(s0 + i) * w00;
          v = cv::v_muladd(LoadU8(s0 + i + 1), w01, v);
          v = cv::v_muladd(LoadU8(s1 + i), w10, v);
          v = cv::v_muladd(LoadU8(s1 + i + 1), w11, v);
          const cv::v_float32x4 diff = cv::v_load(a_row + i) - v;  // A - B = -It
          b1 = cv::v_muladd(diff, cv::v_load(gx + i), b1);
          b2 = cv::v_muladd(diff, cv::v_load(gy + i), b2);
        }
      }
      const float sb1 = cv::v_reduce_sum(b1), sb2 = cv::v_reduce_sum(b2);
      // Eq. 2.36: [du dv] = G^-1 sum (A - B) [Ix Iy].
      const float dx = (a22 * sb1 - a12 * sb2) * inv_det;
      const float dy = (a11 * sb2 - a12 * sb1) * inv_det;
      qx += dx;
      qy += dy;
      if (dx * dx + dy * dy <= eps2) {
        ++it;
        break;
      }
      // An oscillation between two positions (OpenCV's rule): settle in the middle.
      if (it > 0 && std::abs(dx + prev_dx) < 0.01f && std::abs(dy + prev_dy) < 0.01f) {
        qx -= dx * 0.5f;
        qy -= dy * 0.5f;
        ++it;
        break;
      }
      prev_dx = dx;
      prev_dy = dy;
    }
    cx = qx + half;
    cy = qy + half;
    if (l == 0) track.iterations = it;
  }
  track.point.c = cx;
  track.point.r = cy;
  const cv::Size& full = prev.full_size();
  if (track.tracked &&
      (cx < -0.5f || cy < -0.5f || cx > full.width - 0.5f || cy > full.height - 0.5f)) {
    track.tracked = false;
  }
  // OpenCV's error: the mean absolute difference of the windows at the final position.
  const LkPyramid::Level& B0 = next.level(0);
  const float qx = cx - half, qy = cy - half;
  const int iqx = static_cast<int>(std::floor(qx)) - B0.x0;
  const int iqy = static_cast<int>(std::floor(qy)) - B0.y0;
  if (track.tracked && !InsidePadded(B0, border, iqx, iqy, stride, w, options.interpolation)) {
    track.tracked = false;
  }
  if (!track.tracked) {
    track.error = std::numeric_limits<float>::infinity();
    return track;
  }
  scratch->resize(static_cast<size_t>(w) * stride);
  float* bw = scratch->data();
  SampleWindow(B0.image, border, iqx, iqy, qx - std::floor(qx), qy - std::floor(qy), w, stride,
               options.interpolation, bw);
  const float* iw = win->image.data();
  double sum = 0.0;
  for (int j = 0; j < w; ++j) {
    for (int i = 0; i < w; ++i) sum += std::abs(iw[j * stride + i] - bw[j * stride + i]);
  }
  track.error = static_cast<float>(sum / area);
  return track;
}

}  // namespace

void TrackLucasKanade(const LkPyramid& prev,
                      const LkPyramid& next,
                      const std::vector<PixelPoint>& prev_points,
                      const LucasKanadeOptions& options,
                      std::vector<LkTrack>* tracks,
                      const std::vector<PixelPoint>* initial_guess) {
  std::string error;
  if (!options.Check(&error)) throw std::invalid_argument("LucasKanadeOptions: " + error);
  if (prev.num_levels() == 0 || next.num_levels() == 0) {
    throw std::invalid_argument("TrackLucasKanade: pyramid not built");
  }
  if (prev.border_px() < options.BorderPx() || next.border_px() != prev.border_px()) {
    throw std::invalid_argument("TrackLucasKanade: pyramids built for another window size");
  }
  if (prev.full_size() != next.full_size()) {
    throw std::invalid_argument("TrackLucasKanade: the two images differ in size");
  }
  if (initial_guess != nullptr && initial_guess->size() != prev_points.size()) {
    throw std::invalid_argument("TrackLucasKanade: initial_guess differs in size from the points");
  }
  const int top_level = std::min({options.max_level, prev.num_levels() - 1, next.num_levels() - 1});
  const int n = static_cast<int>(prev_points.size());
  tracks->resize(n);
  auto body = [&](const cv::Range& range) {
    // Per thread and kept: no allocation per frame once the buffers have their size.
    thread_local LkWindow window;
    thread_local std::vector<float> scratch;
    for (int i = range.start; i < range.end; ++i) {
      (*tracks)[i] = TrackPoint(prev, next, top_level, prev_points[i],
                                initial_guess != nullptr ? &(*initial_guess)[i] : nullptr, options,
                                &window, &scratch);
    }
  };
  // Parallel only when there is enough work to pay for the threads' start.
  if (n >= 16) {
    cv::parallel_for_(cv::Range(0, n), body, std::max(1, n / 8));
  } else {
    body(cv::Range(0, n));
  }
}

std::vector<LkTrack> TrackLucasKanade(const cv::Mat& prev,
                                      const cv::Mat& next,
                                      const std::vector<PixelPoint>& prev_points,
                                      const LucasKanadeOptions& options) {
  LkPyramid prev_pyramid, next_pyramid;
  prev_pyramid.Build(prev, options);
  next_pyramid.Build(next, options);
  std::vector<LkTrack> tracks;
  TrackLucasKanade(prev_pyramid, next_pyramid, prev_points, options, &tracks);
  return tracks;
}

}  // namespace collinear
