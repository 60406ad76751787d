#include "estimation/photometric_sampling.h"

#include <cmath>
#include <cstddef>
#include <cstring>
#include <vector>

#include "estimation/catmull_rom.h"

namespace collinear {
namespace {

// Four doubles (GCC/Clang vector extension: one AVX register, two SSE2 ones on the baseline).
typedef double V4 __attribute__((vector_size(32)));
typedef float F4 __attribute__((vector_size(16)));

// (By reference: a V4 passed by value changes the ABI between the clones, -Wpsabi.)
inline void Load(const float* p, V4* out) {
  F4 x;
  std::memcpy(&x, p, sizeof(x));
  *out = __builtin_convertvector(x, V4);
}
inline double Sum(const V4& x) { return (x[0] + x[1]) + (x[2] + x[3]); }

// The Catmull-Rom weights (estimation/catmull_rom.h) as polynomials in x, lowest power first:
// kW[i] holds the x^i coefficients of the four weights, kDw those of their derivatives.
// (Brace-initialised: a function returning a V4 would change the ABI between the clones.)
constexpr double W(int i, int k) { return CatmullRomWeightCoefficient(i, k); }
constexpr double Dw(int i, int k) { return CatmullRomSlopeCoefficient(i, k); }
constexpr V4 kW[4] = {{W(0, 0), W(0, 1), W(0, 2), W(0, 3)},
                      {W(1, 0), W(1, 1), W(1, 2), W(1, 3)},
                      {W(2, 0), W(2, 1), W(2, 2), W(2, 3)},
                      {W(3, 0), W(3, 1), W(3, 2), W(3, 3)}};
constexpr V4 kDw[4] = {{Dw(0, 0), Dw(0, 1), Dw(0, 2), Dw(0, 3)},
                       {Dw(1, 0), Dw(1, 1), Dw(1, 2), Dw(1, 3)},
                       {Dw(2, 0), Dw(2, 1), Dw(2, 2), Dw(2, 3)},
                       {Dw(3, 0), Dw(3, 1), Dw(3, 2), Dw(3, 3)}};
inline void Poly(const V4* k, double x, V4* out) {
  *out = k[0] + x * (k[1] + x * (k[2] + x * k[3]));
}

}  // namespace

#if defined(__GNUC__) && defined(__x86_64__) && !defined(__clang__)
// AVX2 + FMA where the CPU has them (the 4-wide double rows of the spline), else the baseline.
__attribute__((target_clones("arch=x86-64-v3", "default")))
#endif
void SamplePatch(const PhotometricImage& image,
                 double c0,
                 double r0,
                 const Eigen::Matrix2d& a,
                 int half_px,
                 double* f,
                 double* dfdc,
                 double* dfdr) {
  const int n = 2 * half_px + 1;
  const int rows = image.rows, cols = image.cols;
  const float* data = image.data.data();
  const double flc = std::floor(c0), flr = std::floor(r0);
  const bool square = a(0, 0) == 1.0 && a(0, 1) == 0.0 && a(1, 0) == 0.0 && a(1, 1) == 1.0;
  if (square && flc - half_px - 1 >= 0.0 && flr - half_px - 1 >= 0.0 && flc + half_px + 2 < cols &&
      flr + half_px + 2 < rows) {
    // One fractional position: the spline along c on the n + 3 support rows, then along r.
    V4 wr, dwr, wc, dwc;
    Poly(kW, r0 - flr, &wr);
    Poly(kDw, r0 - flr, &dwr);
    Poly(kW, c0 - flc, &wc);
    Poly(kDw, c0 - flc, &dwc);
    const int row0 = static_cast<int>(flr) - half_px - 1,
              col0 = static_cast<int>(flc) - half_px - 1;
    thread_local std::vector<double> scratch;
    scratch.resize(2 * static_cast<size_t>(n + 3) * n);
    double* h = scratch.data();                       // (n + 3) x n: along c
    double* hc = h + static_cast<size_t>(n + 3) * n;  // its derivative
    for (int i = 0; i < n + 3; ++i) {
      const float* p = data + static_cast<ptrdiff_t>(row0 + i) * cols + col0;
      double* hi = h + static_cast<size_t>(i) * n;
      double* hci = hc + static_cast<size_t>(i) * n;
      for (int j = 0; j < n; ++j) {
        const double p0 = p[j], p1 = p[j + 1], p2 = p[j + 2], p3 = p[j + 3];
        hi[j] = wc[0] * p0 + wc[1] * p1 + wc[2] * p2 + wc[3] * p3;
        hci[j] = dwc[0] * p0 + dwc[1] * p1 + dwc[2] * p2 + dwc[3] * p3;
      }
    }
    for (int i = 0; i < n; ++i) {
      const double* h0 = h + static_cast<size_t>(i) * n;
      const double* hc0 = hc + static_cast<size_t>(i) * n;
      double* fi = f + static_cast<size_t>(i) * n;
      double* fci = dfdc + static_cast<size_t>(i) * n;
      double* fri = dfdr + static_cast<size_t>(i) * n;
      for (int j = 0; j < n; ++j) {
        fi[j] = wr[0] * h0[j] + wr[1] * h0[j + n] + wr[2] * h0[j + 2 * n] + wr[3] * h0[j + 3 * n];
        fri[j] =
            dwr[0] * h0[j] + dwr[1] * h0[j + n] + dwr[2] * h0[j + 2 * n] + dwr[3] * h0[j + 3 * n];
        fci[j] =
            wr[0] * hc0[j] + wr[1] * hc0[j + n] + wr[2] * hc0[j + 2 * n] + wr[3] * hc0[j + 3 * n];
      }
    }
    return;
  }
  // Pixel by pixel: the 4 x 4 support summed down its columns, then across.
  const PhotometricSampler border(image);
  size_t k = 0;
  for (int dr = -half_px; dr <= half_px; ++dr) {
    for (int dc = -half_px; dc <= half_px; ++dc, ++k) {
      const double c = c0 + (a(0, 0) * dc + a(0, 1) * dr);
      const double r = r0 + (a(1, 0) * dc + a(1, 1) * dr);
      const double fr = std::floor(r), fc = std::floor(c);
      if (!(fr >= 1.0 && fc >= 1.0 && fr + 2 < rows && fc + 2 < cols)) {
        border.ValueAndGradient(c, r, &f[k], &dfdc[k], &dfdr[k]);
        continue;
      }
      V4 wr, dwr, wc, dwc, p0, p1, p2, p3;
      Poly(kW, r - fr, &wr);
      Poly(kDw, r - fr, &dwr);
      Poly(kW, c - fc, &wc);
      Poly(kDw, c - fc, &dwc);
      const float* p =
          data + (static_cast<ptrdiff_t>(fr) - 1) * cols + (static_cast<ptrdiff_t>(fc) - 1);
      Load(p, &p0);
      Load(p + cols, &p1);
      Load(p + 2 * cols, &p2);
      Load(p + 3 * cols, &p3);
      // Down the 4 columns, then across.
      const V4 v = wr[0] * p0 + wr[1] * p1 + wr[2] * p2 + wr[3] * p3;
      const V4 vr = dwr[0] * p0 + dwr[1] * p1 + dwr[2] * p2 + dwr[3] * p3;
      f[k] = Sum(wc * v);
      dfdc[k] = Sum(dwc * v);
      dfdr[k] = Sum(wc * vr);
    }
  }
}

}  // namespace collinear
