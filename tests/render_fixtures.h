// Render options of the tests that need images without sensor noise (the renderer's exact
// camera model only), with or without the lens blur of the PSF path.
#ifndef COLLINEAR_TESTS_RENDER_FIXTURES_H_
#define COLLINEAR_TESTS_RENDER_FIXTURES_H_

#include "frontend/renderer.h"

namespace collinear {
namespace testing {

// No read or shot noise; everything else the renderer's defaults.
inline RenderOptions NoiseFreeRender() {
  RenderOptions o;
  o.read_noise_dn = 0.0;
  o.shot_noise_gain = 0.0;
  return o;
}

// No noise, a Gaussian lens blur of psf_sigma_px (px) integrated with 2 x 2 samples per pixel
// (enough from psf_samples * sigma >= 2, RenderOptions), 8-bit or unrounded float images.
inline RenderOptions NoiseFreeBlurRender(double psf_sigma_px, bool float_output) {
  RenderOptions o = NoiseFreeRender();
  o.psf_sigma_px = psf_sigma_px;
  o.psf_samples = 2;
  o.float_output = float_output;
  return o;
}

}  // namespace testing
}  // namespace collinear

#endif  // COLLINEAR_TESTS_RENDER_FIXTURES_H_
