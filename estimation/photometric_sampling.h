// Bicubic sampling of a whole patch at once, for the photometric solvers' hot loop (tracking from
// geometry, Lee 2014 Eq. 4.21-4.27; photometric_window.cc). The same Catmull-Rom spline as
// PhotometricSampler (photometric_image.h), value and gradient, equal to it to rounding (tested):
//   - a square patch (A = I: the earlier frame's patch, the translation warp) has one fractional
//     position for all its pixels, so the 4 x 4 weights are formed once and the spline is applied
//     separably (rows, then columns), about a quarter of the per-sample arithmetic;
//   - a warped patch (A != I) is sampled pixel by pixel without the per-sample border test of
//     PhotometricSampler when its support is inside the image.
// On x86-64 both are compiled twice, for the baseline and for AVX2 + FMA, chosen at load time by
// the CPU (GCC's target_clones): the rounding of the two differs (FMA), not the spline.
#ifndef COLLINEAR_ESTIMATION_PHOTOMETRIC_SAMPLING_H_
#define COLLINEAR_ESTIMATION_PHOTOMETRIC_SAMPLING_H_

#include <Eigen/Core>

#include "estimation/photometric_image.h"

namespace collinear {

// The value f and gradient (dfdc, dfdr) (grey levels, per level pixel) of `image` at the
// (2 half_px + 1)^2 positions (c0, r0) + A o, o = (dc, dr) with dr, dc in [-half_px, half_px],
// row by row (PatchOffsets' order), level pixels. Outputs hold (2 half_px + 1)^2 values each.
// Where the bicubic support leaves the image the border is repeated (as PhotometricSampler).
void SamplePatch(const PhotometricImage& image,
                 double c0,
                 double r0,
                 const Eigen::Matrix2d& a,
                 int half_px,
                 double* f,
                 double* dfdc,
                 double* dfdr);

}  // namespace collinear

#endif  // COLLINEAR_ESTIMATION_PHOTOMETRIC_SAMPLING_H_
