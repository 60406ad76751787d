// The ray-casting renderer of the synthetic world (issue 4 §2).
//
// Every pixel's ray comes from Camera::RayDirection (the lens correction of Eq. 2.16-2.18 and
// collinearity back-projection), so the distortion in the images is the model's own. Per camera
// the renderer keeps, once:
//   - a table of the rays through every pixel centre and every pixel corner (float directions:
//     1e-7 rad, far below 1e-3 px);
//   - the static scene (room, control targets, furniture) rendered with anti-aliasing into a
//     radiance image, with the region hit at each pixel corner and its depth;
//   - per 16 x 16 tile, the static shapes whose bounding spheres can reach the tile.
// Per frame only the moving groups (the target, each occluder) are cast, in the tiles their
// bounding spheres reach, over the cached background. A pixel whose four corners see the same
// region (shape and painted band/ring/square) is shaded from its centre ray; a pixel whose
// corners disagree is supersampled n x n with exact rays; with texture_supersampling m > 1 a
// pixel inside a textured surface is integrated over its area with m x m rays. With
// psf_sigma_px > 0 instead every pixel integrates the scene over its box convolved with a
// Gaussian (optical blur), from a regular grid of cells, each integrated over its area (exact
// at straight edges, psf_exact_edges), and a separable filter. Then light level, exposure,
// sensor noise (seeded) and the output format (Mono8, RGB8, BayerRG8).
//
// Shading: radiance = albedo (procedural noise texture where the material has one) x (ambient +
// (1 - ambient) |n . ray|), a light at the camera, scaled by the scene's light level.
#ifndef COLLINEAR_FRONTEND_RENDERER_H_
#define COLLINEAR_FRONTEND_RENDERER_H_

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <opencv2/core.hpp>

#include "estimation/camera.h"
#include "frontend/frame.h"
#include "frontend/scene.h"

namespace collinear {

struct RenderOptions {
  PixelFormat format = PixelFormat::kMono8;
  int supersampling = 4;        // n: n x n samples in pixels whose corners disagree (1..8)
  // m: area integration of textured surfaces. A pixel whose corners agree and whose centre ray
  // hits a noise-textured surface is the mean of m x m rays on a regular grid over the pixel
  // (the box integral of the texture by the midpoint rule) instead of its centre ray (point
  // sampling, which aliases the texture: a moved render is then not a shifted copy). 1 = point
  // sampling, the default of the recorded datasets (1..8).
  int texture_supersampling = 1;
  // Mono8 only: write CV_32FC1 images of unrounded digital numbers (sensor noise still added,
  // no 8-bit quantisation, no clamp at 255), so that tests can separate rendering from
  // quantisation. false = CV_8U as the format says.
  bool float_output = false;
  // Optical point spread function: a Gaussian of this sigma, px (0 = off). When > 0 every pixel
  // is the integral of the scene's radiance over its box convolved with the Gaussian (a lens's
  // blur on a pixel of 100 % fill factor), computed from point samples on a regular grid of
  // psf_samples x psf_samples per pixel over the kernel's support (+-(3 sigma + 1/2) px) and
  // their weights (the box-Gaussian integral). This band-limits edges and textures before the
  // pixel grid samples them, so that a moved render is a shifted copy of the first to far below
  // 0.01 px; it replaces the supersampling and texture_supersampling paths. Costs about
  // psf_samples^2 (1 + 6 sigma)^2 rays per pixel in the tiles a moving shape can reach (and once
  // for the static background).
  double psf_sigma_px = 0.0;
  // Grid samples per pixel and axis for the PSF integral (2..8). On smooth radiance (textures)
  // the grid's error is negligible from psf_samples sigma >= 2. At a sharp edge point sampling
  // (psf_exact_edges = false) is first order in the spacing: for a 190 DN edge and sigma 1.5 px,
  // up to ~4.6 DN rms at 2 samples/px and ~2 DN at 4 when the edge sits half-way between
  // samples.
  int psf_samples = 4;
  // PSF path: integrate every grid cell (1 / psf_samples px square) over its own area instead of
  // point-sampling its centre. A cell whose corners see one region is the bilinear mean of its
  // corners; a cell crossed by one boundary between two regions is split along the straight
  // segment between the boundary's crossings of the cell's sides (found by bisection), each part
  // shaded at its centroid; other cells (three or more regions: the marker's saddle) are split
  // in four, recursively. The filter also weighs each cell's first moments with the kernel's
  // derivative. The edge error is then second order in the spacing (a sub-pixel shift of the
  // marker stays a shifted copy to ~0.01 DN; see renderer_test's
  // LensBlurredMarkerMovedBySubPixelIsTheShiftedRender). false = the point-sampled grid of
  // session 4, kept for comparison.
  bool psf_exact_edges = true;
  double exposure = 0.9;        // digital numbers per unit radiance / 255 (white 0.92 -> ~211 DN)
  double read_noise_dn = 1.5;   // sensor read noise sigma, DN; 0 with shot_noise 0 = clean
  double shot_noise_gain = 0.05;  // shot noise variance per DN of signal, DN
  int motion_blur_samples = 1;  // time samples of the moving objects over the shutter (1 = off)
  double shutter_s = 0.01;      // shutter interval for motion blur, s
  int threads = 2;              // worker threads per frame set
  uint64_t seed = 1;            // sensor noise seed

  bool Check(std::string* error) const;
};

// The state of the moving parts at one scene time.
struct SceneState {
  double t_s = 0.0;         // scene time, s (occluders, light)
  // Pose of the drill or book (ignored when the scene has none). With motion blur the time
  // samples run from target (shutter opens) to target_end (shutter closes); without, target_end
  // is unused.
  TargetPose target;
  TargetPose target_end;
  bool moving_objects = true;  // false: the empty room (no target, no occluders)
};

// What a ray sees first.
struct RayHit {
  bool hit = false;
  std::string shape;   // name of the shape ("room", "bwb", "T01", "person", ...)
  int band = -1;       // painted band / ring / face index on that shape
  bool dynamic = false;  // part of the target or an occluder
  double distance_m = 0.0;
};

class Renderer {
 public:
  // Builds the per-camera tables and the static background (the expensive part, once). Every
  // camera must have image geometry. Throws InputError for bad options.
  Renderer(const Scene& scene, const Rig& rig, const RenderOptions& options);
  ~Renderer();
  Renderer(const Renderer&) = delete;
  Renderer& operator=(const Renderer&) = delete;

  const Rig& rig() const;
  const RenderOptions& options() const;

  // Renders every camera at a scene state. frame_index selects the noise realisation.
  void Render(const SceneState& state, int64_t frame_index, std::vector<cv::Mat>* images);

  // The first surface along the ray from camera's centre through a pixel, at a scene state
  // (exact ray, no tables). For visibility truth.
  RayHit CastPixel(int camera, const PixelPoint& pixel, const SceneState& state) const;

 private:
  class Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace collinear

#endif  // COLLINEAR_FRONTEND_RENDERER_H_
