// What limits Table 4.4 (issue 6 §3) once the lens-blurred renders are exact at edges
// (RenderOptions::psf_exact_edges): the 8-bit quantisation of the images, or the trackers?
// The clean stereo book sequence (configs/scenes/stereo.yaml, trajectory book, 90 frames,
// PSF sigma 1.5 px, 2 samples/px) rendered in-process as float digital numbers and as their
// 8-bit rounding (what `collinear render` writes), tracked from the truth at frame 0 by tracking
// from geometry (GeometryTracker, Ceres, window 2, as compare-trackers) on both, and by
// LK-then-triangulation on the 8-bit images (LK reads 8-bit only). Printed per frame and
// summarised: each tracker's error against the truth (X is the depth: 1 mm = 0.17 px of
// disparity). Label long: about 4 minutes of rendering.
// Measured (s5-blur5, 2026-12-13), X Y Z mm, rms over frames 1..89: geometry on float images
// 0.025 0.006 0.005 from the truth, on the 8-bit images 0.026 0.006 0.005, LK 0.027 0.004 0.007;
// last frame geometry (float) - LK (8-bit) +0.0013 -0.0071 +0.0127 (8-bit: -0.0100 -0.0053
// +0.0134). The quantisation is not what keeps Table 4.4 from 0.01 mm. Neither are the geometry
// tracker's iterations (50 per level), patch (21 x 21), loss (none) or brightness model (none):
// the variants printed last change its rms by <= 0.0004 mm.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <memory>

#include "estimation/rig_io.h"
#include "frontend/geometry_tracker.h"
#include "frontend/point_tracker.h"
#include "frontend/renderer.h"
#include "frontend/scene.h"
#include "frontend/trajectory.h"
#include "tests/render_fixtures.h"
#include "tests/test_support.h"

namespace collinear {
namespace {

TEST(Table44FloatLongTest, QuantisationAgainstTrackerOnTheLensBlurredBook) {
  const Scene scene = ReadScene(testing::ConfigPath("scenes/stereo.yaml"));
  const Rig rig = ReadRig(testing::ConfigPath("stereo_rig.yaml"));
  TrajectoryOptions t;
  t.kind = TrajectoryKind::kBook;
  const std::vector<TrajectorySample> samples = MakeTrajectory(scene, rig, t);
  ASSERT_EQ(samples.size(), 90u);
  const RenderOptions o = testing::NoiseFreeBlurRender(1.5, /*float_output=*/true);
  Renderer renderer(scene, rig, o);
  GeometryTrackerOptions go;  // compare-trackers' defaults, window 2
  go.window = 2;
  GeometryTracker geo_float(rig, go), geo_8bit(rig, go);
  LkPointTracker lk(rig, PointTrackerOptions{});
  // Variants of the geometry tracker on the float images: which of its settings matter here.
  struct Variant {
    const char* name;
    GeometryTrackerOptions options;
    std::unique_ptr<GeometryTracker> tracker;
    Eigen::Vector3d sum2 = Eigen::Vector3d::Zero(), last = Eigen::Vector3d::Zero();
  };
  std::vector<Variant> variants(4);
  variants[0].name = "50 iterations per level";
  variants[0].options = go;
  variants[0].options.max_iterations = 50;
  variants[1].name = "21 x 21 patch (LK's window)";
  variants[1].options = go;
  variants[1].options.patch_half_px = 10;
  variants[2].name = "no robust loss";
  variants[2].options = go;
  variants[2].options.loss = "none";
  variants[3].name = "no affine brightness";
  variants[3].options = go;
  variants[3].options.affine_brightness = false;
  for (Variant& v : variants) v.tracker = std::make_unique<GeometryTracker>(rig, v.options);
  Eigen::Vector3d sum2_float = Eigen::Vector3d::Zero(), sum2_8bit = Eigen::Vector3d::Zero(),
                  sum2_lk = Eigen::Vector3d::Zero(), sum2_diff = Eigen::Vector3d::Zero(),
                  sum2_diff_float = Eigen::Vector3d::Zero();
  Eigen::Vector3d last_float = Eigen::Vector3d::Zero(), last_8bit = last_float, last_lk = last_float;
  std::vector<cv::Mat> img;
  for (size_t i = 0; i < samples.size(); ++i) {
    SceneState state;
    state.t_s = samples[i].t_ns * 1e-9;
    state.target = state.target_end = samples[i].pose;
    renderer.Render(state, samples[i].frame, &img);
    std::vector<cv::Mat> img8(img.size());
    for (size_t k = 0; k < img.size(); ++k) img[k].convertTo(img8[k], CV_8U);  // round, clamp
    const Eigen::Vector3d truth = samples[i].pose.position;
    if (i == 0) {
      geo_float.Start(img, truth, samples[i].t_ns);
      geo_8bit.Start(img8, truth, samples[i].t_ns);
      lk.Start(img8, truth, samples[i].t_ns);
      for (Variant& v : variants) v.tracker->Start(img, truth, samples[i].t_ns);
      continue;
    }
    const GeometryStep a = geo_float.Track(img, samples[i].t_ns);
    const GeometryStep b = geo_8bit.Track(img8, samples[i].t_ns);
    const PointStep c = lk.Track(img8, samples[i].t_ns);
    ASSERT_TRUE(a.ok && b.ok && c.ok) << "frame " << i;
    for (Variant& v : variants) {
      const GeometryStep st = v.tracker->Track(img, samples[i].t_ns);
      ASSERT_TRUE(st.ok) << v.name << " frame " << i;
      v.last = st.X - truth;
      v.sum2 += v.last.cwiseAbs2();
    }
    last_float = a.X - truth;
    last_8bit = b.X - truth;
    last_lk = c.X - truth;
    sum2_float += last_float.cwiseAbs2();
    sum2_8bit += last_8bit.cwiseAbs2();
    sum2_lk += last_lk.cwiseAbs2();
    sum2_diff += (b.X - c.X).cwiseAbs2();
    sum2_diff_float += (a.X - c.X).cwiseAbs2();
    std::printf("%2zu  geometry float - truth %8.4f %8.4f %8.4f  8-bit %8.4f %8.4f %8.4f  "
                "LK 8-bit %8.4f %8.4f %8.4f mm\n",
                i, 1e3 * last_float[0], 1e3 * last_float[1], 1e3 * last_float[2],
                1e3 * last_8bit[0], 1e3 * last_8bit[1], 1e3 * last_8bit[2], 1e3 * last_lk[0],
                1e3 * last_lk[1], 1e3 * last_lk[2]);
  }
  const double n = samples.size() - 1.0;
  auto rms = [&](const Eigen::Vector3d& s2) { return Eigen::Vector3d((s2 / n).cwiseSqrt() * 1e3); };
  const Eigen::Vector3d rf = rms(sum2_float), r8 = rms(sum2_8bit), rl = rms(sum2_lk),
                        rd = rms(sum2_diff), rdf = rms(sum2_diff_float);
  std::printf("rms over frames 1..89, X Y Z mm: geometry float - truth %.4f %.4f %.4f, geometry "
              "8-bit - truth %.4f %.4f %.4f, LK 8-bit - truth %.4f %.4f %.4f, geometry 8-bit - LK "
              "%.4f %.4f %.4f, geometry float - LK %.4f %.4f %.4f\n",
              rf[0], rf[1], rf[2], r8[0], r8[1], r8[2], rl[0], rl[1], rl[2], rd[0], rd[1], rd[2],
              rdf[0], rdf[1], rdf[2]);
  std::printf("last frame - truth, mm: geometry float %.4f %.4f %.4f, geometry 8-bit %.4f %.4f "
              "%.4f, LK 8-bit %.4f %.4f %.4f\n",
              1e3 * last_float[0], 1e3 * last_float[1], 1e3 * last_float[2], 1e3 * last_8bit[0],
              1e3 * last_8bit[1], 1e3 * last_8bit[2], 1e3 * last_lk[0], 1e3 * last_lk[1],
              1e3 * last_lk[2]);
  for (const Variant& v : variants) {
    const Eigen::Vector3d r = rms(v.sum2);
    std::printf("geometry float, %s: rms - truth %.4f %.4f %.4f mm, last frame %.4f %.4f %.4f mm\n",
                v.name, r[0], r[1], r[2], 1e3 * v.last[0], 1e3 * v.last[1], 1e3 * v.last[2]);
  }
  // What this test establishes is printed above; it fails only when the sequence cannot be
  // tracked at all (every tracker within 0.1 mm of the truth at every frame: measured < 0.08).
  EXPECT_LT(rf.maxCoeff(), 0.1);
  EXPECT_LT(r8.maxCoeff(), 0.1);
  EXPECT_LT(rl.maxCoeff(), 0.1);
}

}  // namespace
}  // namespace collinear
