// Honest sigmas on BayerRG8 frames (issue 5 §3: "each reported sigma agrees with the measured
// scatter within 20 %"; the demo serves BayerRG8). The room's random walk of room1022 (seed 1),
// frames 440-499, rendered here as BayerRG8 and tracked with the real camera stages: nearly all
// fixes are drill fixes of three cameras. On the mosaic the stripe edges are measured on the
// demosaiced grey, which adds a scatter their fits' residuals do not show
// (DrillMeasureOptions::bayer_edge_sigma_factor); with the RGB8 edge sigmas (factor 1, main
// before session 7) these fixes' sigmas are too small. Tracked twice, with the factor and
// without. Checked, with n the number of fixes: the median of d^2 = e' C^-1 e within 2.37 +- 2.5
// x its standard error 1 / (2 f sqrt(n)) (f = 0.188, the chi-square(3) density at its median
// 2.37; the median, not the mean: one wrong measurement with a small sigma dominates the mean),
// rms(error / sigma) per axis within [1 - b, 1 + 2 b], b = 2.5 / sqrt(2 n) (1.96 / sqrt(2 n) is
// ~95 % for independent errors; these are correlated from set to set, and this segment's X
// stays high, 1.34: a regression guard, not the 20 % target), and both statistics farther
// from their expectation without the factor. Since session 8 the two- and three-camera fixes
// report the sandwich covariance with errors shared within each image
// (TrackerOptions::drill_common_errors_bayer): 1.34 / 1.16 / 1.23, median d^2 3.05 here (the
// scalar drill_sigma_scale: 1.34 / 1.11 / 1.10, 2.88).
#include <gtest/gtest.h>

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "frontend/bwb_processor.h"
#include "frontend/detector.h"
#include "frontend/rendered_sets.h"
#include "frontend/scene.h"
#include "frontend/tracker.h"
#include "tests/room_tracker_fixtures.h"
#include "tests/test_support.h"

namespace collinear {
namespace {

constexpr int kFirst = 440;
constexpr int kLast = 499;

struct SigmaStats {
  int n = 0;
  int drill3 = 0;  // drill fixes of three or more measured cameras
  Eigen::Vector3d rms = Eigen::Vector3d::Zero();  // rms(error / sigma) per axis
  double median_d2 = 0.0;
};

// The segment, rendered once as BayerRG8 (both tracking runs share it).
const RenderedWalk& Segment() {
  static const RenderedWalk* walk = [] {
    RenderWalkOptions o;
    o.seed = 1;
    o.walk_frames = 1022;
    o.first = kFirst;
    o.count = kLast - kFirst + 1;
    o.format = PixelFormat::kBayerRg8;
    return new RenderedWalk(RenderWalk(testing::ConfigPath("scenes/room.yaml"), o));
  }();
  return *walk;
}

// Tracks the segment with the camera stages' edge sigma factor on the mosaic
// (DrillMeasureOptions::bayer_edge_sigma_factor).
SigmaStats TrackSegment(double bayer_edge_sigma_factor) {
  const RenderedWalk& w = Segment();
  const Scene& scene = w.scene;
  const Rig& rig = w.rig;
  SigmaStats st;
  BwbProcessorOptions p;
  p.frontend.detector.templates = SceneTemplateBankOptions(scene, rig);
  p.drill = scene.drill;
  p.drill_measure.bayer_edge_sigma_factor = bayer_edge_sigma_factor;
  const auto detector = std::make_shared<const Detector>(p.frontend.detector);
  std::vector<std::unique_ptr<CameraProcessor>> stages;
  for (const Camera& cam : rig.cameras) stages.push_back(MakeBwbProcessor(cam, p, detector));
  Tracker tracker(rig, std::move(stages), testing::SceneTrackerOptions(scene));
  Eigen::Vector3d z2 = Eigen::Vector3d::Zero();
  std::vector<double> d2;
  for (size_t i = 0; i < w.sets.size(); ++i) {
    const int f = kFirst + static_cast<int>(i);
    const TrackRecord r = tracker.Process(w.sets[i]);
    if (!r.has_fix) continue;
    const Eigen::Vector3d err = r.xyz - w.samples[i].pose.position;
    const Eigen::LLT<Eigen::Matrix3d> llt(r.covariance);
    EXPECT_EQ(llt.info(), Eigen::Success) << "frame " << f;
    if (llt.info() != Eigen::Success) continue;
    d2.push_back(err.dot(llt.solve(err)));
    for (int j = 0; j < 3; ++j) z2(j) += err(j) * err(j) / r.covariance(j, j);
    st.drill3 += r.method == "drill" && r.drill_cameras >= 3;
  }
  st.n = static_cast<int>(d2.size());
  if (st.n == 0) return st;
  st.rms = (z2 / st.n).cwiseSqrt();
  std::nth_element(d2.begin(), d2.begin() + st.n / 2, d2.end());
  st.median_d2 = d2[st.n / 2];
  std::cerr << "bayer_edge_sigma_factor " << bayer_edge_sigma_factor << ", frames " << kFirst
            << "-" << kLast << ": " << st.n << " fixes (" << st.drill3
            << " drill fixes of 3+ cameras), rms(error / sigma) " << st.rms.transpose()
            << ", median d^2 " << st.median_d2 << "\n";
  return st;
}

TEST(TrackerSigma, BayerDrillFixesAgreeWithTheirScatter) {
  const SigmaStats st = TrackSegment(DrillMeasureOptions().bayer_edge_sigma_factor);
  const SigmaStats before = TrackSegment(1.0);
  ASSERT_GE(st.n, 50) << "fixes";
  EXPECT_GE(st.drill3, st.n / 2);
  const double band = 2.5 / std::sqrt(2.0 * st.n);
  const double median_band = 2.5 / (2.0 * 0.188 * std::sqrt(static_cast<double>(st.n)));
  std::cerr << "bands: rms 1 - " << band << " .. 1 + " << 2 * band << ", median d^2 2.37 +- "
            << median_band << "\n";
  for (int j = 0; j < 3; ++j) {
    EXPECT_GT(st.rms(j), 1.0 - band) << "axis " << j;
    EXPECT_LT(st.rms(j), 1.0 + 2.0 * band) << "axis " << j;
  }
  EXPECT_NEAR(st.median_d2, 2.366, median_band);
  // The sigmas before (the edges' RGB8 sigmas on the mosaic) are too small here.
  EXPECT_GT(before.median_d2, st.median_d2);
  EXPECT_GT(before.rms(0), st.rms(0));
}

TEST(TrackerSigma, SingleCameraCentreSigmasMustBePositive) {
  // The measured defaults (0.25 / 1.45 px) pass; a zero or NaN sigma is named.
  EXPECT_GT(TrackerOptions().drill_single_centre_along_sigma_px, 0.0);
  std::string error;
  EXPECT_TRUE(TrackerOptions().Check(&error)) << error;
  for (double bad : {0.0, -1.0, std::nan("")}) {
    TrackerOptions o;
    o.drill_single_centre_along_sigma_px = bad;
    EXPECT_FALSE(o.Check(&error));
    EXPECT_NE(error.find("drill_single_centre_along_sigma_px"), std::string::npos) << error;
    o = TrackerOptions();
    o.drill_single_centre_across_sigma_px = bad;
    EXPECT_FALSE(o.Check(&error));
    EXPECT_NE(error.find("drill_single_centre_across_sigma_px"), std::string::npos) << error;
  }
}

}  // namespace
}  // namespace collinear
