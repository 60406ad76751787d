// Float grey images and image pyramids for the photometric motion solvers (tracking from geometry,
// Lee 2014 Eq. 4.14-4.27), without OpenCV: estimation/ holds the grids, frontend/ fills them.
//
// Level convention: level l is the image low-pass filtered and subsampled by 2^l, with level-l
// pixel centre i on level-0 pixel centre 2^l i (cv::pyrDown's convention, as Lucas-Kanade's
// pyramid): a level-0 pixel (c, r) is (c, r) / 2^l on level l. Pixel centres at integer (c, r).
//
// Sampling is bicubic (the Catmull-Rom/Keys spline of ceres::BiCubicInterpolator, C1,
// estimation/catmull_rom.h), which gives the value and the gradient dI/dc, dI/dr in grey levels
// per level pixel. PhotometricSampler below samples one point at a time: away from the border it
// evaluates the spline's 4 x 4 weights itself, at the border (and for ceres::Jet) it calls ceres'
// interpolator, which clamps (equal to rounding, checked in the tests). It serves the chuck
// tracker (frontend/chuck_tracker.cc) and the tests. The photometric solvers' hot loop samples
// whole patches through SamplePatch (estimation/photometric_sampling.h: separable for a square
// patch, SIMD clones), which falls back to PhotometricSampler only where the support leaves the
// image.
#ifndef COLLINEAR_ESTIMATION_PHOTOMETRIC_IMAGE_H_
#define COLLINEAR_ESTIMATION_PHOTOMETRIC_IMAGE_H_

#include <ceres/cubic_interpolation.h>

#include <cmath>
#include <cstddef>
#include <memory>
#include <vector>

#include "estimation/catmull_rom.h"

namespace collinear {

// A row-major float image, grey levels.
struct PhotometricImage {
  int rows = 0;
  int cols = 0;
  std::vector<float> data;  // rows * cols

  void Resize(int new_rows, int new_cols) {
    rows = new_rows;
    cols = new_cols;
    data.resize(static_cast<size_t>(rows) * cols);
  }
  bool empty() const { return rows == 0 || cols == 0; }
  float at(int r, int c) const { return data[static_cast<size_t>(r) * cols + c]; }
  // True when the square of half side `half_px` around (c, r), plus the bicubic support (2 px),
  // lies inside the image.
  bool Contains(double c, double r, double half_px) const {
    const double m = half_px + 2.0;
    return c - m >= 0.0 && r - m >= 0.0 && c + m <= cols - 1.0 && r + m <= rows - 1.0;
  }
};

// Levels 0 (full resolution) .. n-1.
struct PhotometricPyramid {
  std::vector<PhotometricImage> levels;
  int num_levels() const { return static_cast<int>(levels.size()); }
};

// One frame: a pyramid per rig camera, null where the camera has no image this frame.
using PhotometricFrame = std::vector<std::shared_ptr<const PhotometricPyramid>>;

// Bicubic sampler over one image (cheap to construct: holds pointers).
class PhotometricSampler {
 public:
  explicit PhotometricSampler(const PhotometricImage& image)
      : data_(image.data.data()),
        rows_(image.rows),
        cols_(image.cols),
        grid_(image.data.data(), 0, image.rows, 0, image.cols),
        interpolator_(grid_) {}
  // The interpolator refers to grid_: not copyable.
  PhotometricSampler(const PhotometricSampler&) = delete;
  PhotometricSampler& operator=(const PhotometricSampler&) = delete;
  // Value at (c, r), level pixels; outside the image the border is repeated.
  double Value(double c, double r) const {
    double f, dfdc, dfdr;
    ValueAndGradient(c, r, &f, &dfdc, &dfdr);
    return f;
  }
  // Value and gradient (dI/dc, dI/dr), grey levels per level pixel.
  void ValueAndGradient(double c, double r, double* f, double* dfdc, double* dfdr) const {
    const double fr = std::floor(r), fc = std::floor(c);
    const int row = static_cast<int>(fr), col = static_cast<int>(fc);
    if (!(row >= 1 && col >= 1 && row + 2 < rows_ && col + 2 < cols_)) {
      interpolator_.Evaluate(r, c, f, dfdr, dfdc);  // border (and NaN): ceres clamps
      return;
    }
    double wr[4], dwr[4], wc[4], dwc[4];
    Weights(r - fr, wr, dwr);
    Weights(c - fc, wc, dwc);
    const float* p = data_ + static_cast<ptrdiff_t>(row - 1) * cols_ + (col - 1);
    double v = 0.0, vc = 0.0, vr = 0.0;
    for (int i = 0; i < 4; ++i, p += cols_) {
      const double h = wc[0] * p[0] + wc[1] * p[1] + wc[2] * p[2] + wc[3] * p[3];
      const double hc = dwc[0] * p[0] + dwc[1] * p[1] + dwc[2] * p[2] + dwc[3] * p[3];
      v += wr[i] * h;
      vr += dwr[i] * h;
      vc += wr[i] * hc;
    }
    *f = v;
    *dfdc = vc;
    *dfdr = vr;
  }
  // For ceres::Jet (tests of the analytic Jacobians).
  template <typename T>
  T Value(const T& c, const T& r) const {
    T f;
    interpolator_.Evaluate(r, c, &f);
    return f;
  }

 private:
  // Catmull-Rom weights of the samples at -1, 0, 1, 2 for 0 <= x < 1 and their derivatives
  // (estimation/catmull_rom.h: ceres::CubicHermiteSpline's coefficients).
  static void Weights(double x, double* w, double* dw) { CatmullRomWeightsAndSlopes(x, w, dw); }

  const float* data_;
  int rows_, cols_;
  ceres::Grid2D<float, 1> grid_;
  ceres::BiCubicInterpolator<ceres::Grid2D<float, 1>> interpolator_;
};

}  // namespace collinear

#endif  // COLLINEAR_ESTIMATION_PHOTOMETRIC_IMAGE_H_
