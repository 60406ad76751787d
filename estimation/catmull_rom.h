// The Catmull-Rom spline (Keys' cubic convolution with a = -1/2; ceres::CubicHermiteSpline, so
// ceres::BiCubicInterpolator's), one definition for every bicubic sampler of the project: the
// photometric solvers' (estimation/photometric_image.h PhotometricSampler,
// estimation/photometric_sampling.cc SamplePatch) and Lucas-Kanade's kCatmullRom windows
// (frontend/lucas_kanade.cc).
//
// The value at an offset 0 <= x < 1 past sample 0 is sum_k w_k(x) I(k - 1), k = 0..3 (the samples
// at -1, 0, 1, 2); each weight is a cubic in x. The evaluators below differ only in how they
// order the sums (the rounding), which each sampler kept from before this header so that its
// outputs stay bit-identical (checked for every float offset and 2e8 double ones);
// SamplePatch evaluates the same coefficients by Horner's rule, 4 wide.
#ifndef COLLINEAR_ESTIMATION_CATMULL_ROM_H_
#define COLLINEAR_ESTIMATION_CATMULL_ROM_H_

namespace collinear {

// Twice the weights' coefficients (the spline's basis matrix, whole numbers): kCatmullRomBasis[i][k]
// is the coefficient of x^i in 2 w_k(x), lowest power first.
inline constexpr double kCatmullRomBasis[4][4] = {
    {0.0, 2.0, 0.0, 0.0}, {-1.0, 0.0, 1.0, 0.0}, {2.0, -5.0, 4.0, -1.0}, {-1.0, 3.0, -3.0, 1.0}};
// The coefficient of x^i in w_k(x), and in its derivative dw_k/dx.
constexpr double CatmullRomWeightCoefficient(int i, int k) { return 0.5 * kCatmullRomBasis[i][k]; }
constexpr double CatmullRomSlopeCoefficient(int i, int k) {
  return i < 3 ? 0.5 * (i + 1) * kCatmullRomBasis[i + 1][k] : 0.0;
}

// The weights w[0..3] at offset x in [0, 1), as 0.5 ((b3 x^3 + b2 x^2) + b1 x + b0) with b the
// basis (Lucas-Kanade's float windows).
template <typename T>
inline void CatmullRomWeights(T x, T w[4]) {
  const T x2 = x * x, x3 = x2 * x;
  for (int k = 0; k < 4; ++k) {
    w[k] = T(0.5) * (T(kCatmullRomBasis[3][k]) * x3 + T(kCatmullRomBasis[2][k]) * x2 +
                     T(kCatmullRomBasis[1][k]) * x + T(kCatmullRomBasis[0][k]));
  }
}

// The weights w[0..3] and their derivatives dw[0..3] at offset x in [0, 1), lowest power first:
// w = b0 / 2 + 0.5 ((b1 x + b2 x^2) + b3 x^3), dw = 0.5 ((b1 + 2 b2 x) + 3 b3 x^2)
// (PhotometricSampler).
inline void CatmullRomWeightsAndSlopes(double x, double w[4], double dw[4]) {
  const double x2 = x * x, x3 = x2 * x;
  for (int k = 0; k < 4; ++k) {
    const double b0 = kCatmullRomBasis[0][k], b1 = kCatmullRomBasis[1][k],
                 b2 = kCatmullRomBasis[2][k], b3 = kCatmullRomBasis[3][k];
    w[k] = 0.5 * b0 + 0.5 * ((b1 * x + b2 * x2) + b3 * x3);
    dw[k] = 0.5 * ((b1 + 2.0 * b2 * x) + 3.0 * b3 * x2);
  }
}

}  // namespace collinear

#endif  // COLLINEAR_ESTIMATION_CATMULL_ROM_H_
