// The shared Catmull-Rom weights (estimation/catmull_rom.h) against ceres::CubicHermiteSpline (an
// independent evaluation of the same spline from the four samples) and the spline's defining
// properties: interpolation at the samples, partition of unity, exact on quadratics.
#include "estimation/catmull_rom.h"

#include <gtest/gtest.h>

#include <ceres/cubic_interpolation.h>

#include <cmath>

namespace collinear {
namespace {

// Sample values at -1, 0, 1, 2 and offsets in [0, 1).
constexpr double kSamples[4] = {17.0, -3.5, 42.25, 8.0};
constexpr double kOffsets[] = {0.0, 1e-9, 0.1, 0.25, 0.5, 0.61803398875, 0.9, 0.999999};

TEST(CatmullRomTest, WeightsAndSlopesEqualCeresCubicHermiteSpline) {
  const Eigen::Matrix<double, 1, 1> p[4] = {
      Eigen::Matrix<double, 1, 1>(kSamples[0]), Eigen::Matrix<double, 1, 1>(kSamples[1]),
      Eigen::Matrix<double, 1, 1>(kSamples[2]), Eigen::Matrix<double, 1, 1>(kSamples[3])};
  for (const double x : kOffsets) {
    double f_ceres, df_ceres;
    ceres::CubicHermiteSpline<1>(p[0], p[1], p[2], p[3], x, &f_ceres, &df_ceres);
    double w[4], dw[4], wt[4];
    CatmullRomWeightsAndSlopes(x, w, dw);
    CatmullRomWeights(x, wt);
    float wf[4];
    CatmullRomWeights(static_cast<float>(x), wf);
    double f = 0.0, df = 0.0, ft = 0.0, ff = 0.0;
    for (int k = 0; k < 4; ++k) {
      f += w[k] * kSamples[k];
      df += dw[k] * kSamples[k];
      ft += wt[k] * kSamples[k];
      ff += wf[k] * kSamples[k];
      // The coefficient tables SamplePatch uses (Horner) give the same weights.
      const double horner =
          CatmullRomWeightCoefficient(0, k) +
          x * (CatmullRomWeightCoefficient(1, k) +
               x * (CatmullRomWeightCoefficient(2, k) + x * CatmullRomWeightCoefficient(3, k)));
      const double horner_slope =
          CatmullRomSlopeCoefficient(0, k) +
          x * (CatmullRomSlopeCoefficient(1, k) +
               x * (CatmullRomSlopeCoefficient(2, k) + x * CatmullRomSlopeCoefficient(3, k)));
      EXPECT_NEAR(horner, w[k], 1e-15) << "x " << x << " k " << k;
      EXPECT_NEAR(horner_slope, dw[k], 1e-14) << "x " << x << " k " << k;
    }
    EXPECT_NEAR(f, f_ceres, 1e-12) << "x " << x;
    EXPECT_NEAR(df, df_ceres, 1e-12) << "x " << x;
    EXPECT_NEAR(ft, f_ceres, 1e-12) << "x " << x;
    EXPECT_NEAR(ff, f_ceres, 1e-4) << "x " << x;  // float weights
  }
}

TEST(CatmullRomTest, InterpolatesSumsToOneAndIsExactOnQuadratics) {
  double w[4], dw[4];
  CatmullRomWeightsAndSlopes(0.0, w, dw);
  EXPECT_EQ(w[0], 0.0);
  EXPECT_EQ(w[1], 1.0);
  EXPECT_EQ(w[2], 0.0);
  EXPECT_EQ(w[3], 0.0);
  // Slope at a sample: the central difference (I(1) - I(-1)) / 2.
  EXPECT_EQ(dw[0], -0.5);
  EXPECT_EQ(dw[2], 0.5);
  for (const double x : kOffsets) {
    CatmullRomWeightsAndSlopes(x, w, dw);
    EXPECT_NEAR(w[0] + w[1] + w[2] + w[3], 1.0, 1e-15);
    EXPECT_NEAR(dw[0] + dw[1] + dw[2] + dw[3], 0.0, 1e-14);
    // q(t) = 3 - 2 t + 0.75 t^2 at the samples t = -1..2: value and slope at t = x exactly.
    auto q = [](double t) { return 3.0 - 2.0 * t + 0.75 * t * t; };
    double f = 0.0, df = 0.0;
    for (int k = 0; k < 4; ++k) {
      f += w[k] * q(k - 1);
      df += dw[k] * q(k - 1);
    }
    EXPECT_NEAR(f, q(x), 1e-13) << "x " << x;
    EXPECT_NEAR(df, -2.0 + 1.5 * x, 1e-13) << "x " << x;
  }
}

}  // namespace
}  // namespace collinear
