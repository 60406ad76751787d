// Weak fixes on a weak track (frontend/tracker.cc; TrackerOptions::anchor_prediction_sigma_m,
// recovery_min_score), with the real camera stages on BayerRG8 frames of the room rendered here:
// the random walk of /work/scratch/drill3d/room150 (seed 4), frames 84-113. From frame 93 on
// only CAM3 sees the drill; its single-camera drill fixes take their depth from the chuck's
// apparent width, which on the demosaiced images is ~5 % of the range too close (210-230 mm,
// about twice the width's sigma). Before the anchor, each such fix was the next one's centre
// prior and the chain walked 300 mm off with rms(error / sigma) 5; and at frame 113 CAM1's weak
// detection of a still thing in its image corner (NCC 0.63), on CAM3's ray, made a two-camera
// fix 256 mm off with 1.5-3 mm sigmas. Checked: every fix's error within 4 of its sigmas on every
// axis, no fix 100 mm off with a sigma under 20 mm, rms(error / sigma) per axis at most 1.5.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <iostream>

#include "frontend/rendered_sets.h"
#include "frontend/renderer.h"
#include "frontend/scene.h"
#include "frontend/tracker.h"
#include "frontend/trajectory.h"
#include "tests/room_tracker_fixtures.h"
#include "tests/test_support.h"

namespace collinear {
namespace {

constexpr int kFirst = 84;
constexpr int kLast = 113;

TEST(TrackerAnchor, SingleCameraFixesOnBayerImagesStayHonest) {
  RenderWalkOptions o;
  o.seed = 4;
  o.first = kFirst;
  o.count = kLast + 1 - kFirst;
  o.walk_frames = 150;
  o.format = PixelFormat::kBayerRg8;
  const RenderedWalk w = RenderWalk(testing::ConfigPath("scenes/room.yaml"), o);
  Tracker tracker(w.rig, testing::SceneCameraStages(w.scene, w.rig),
                  testing::SceneTrackerOptions(w.scene));
  int fixes = 0, single = 0;
  Eigen::Vector3d z2 = Eigen::Vector3d::Zero();
  for (int f = kFirst; f <= kLast; ++f) {
    const TrackRecord r = tracker.Process(w.sets[f - kFirst]);
    if (!r.has_fix) continue;
    SCOPED_TRACE("frame " + std::to_string(f) + " method " + r.method + " cameras " +
                 std::to_string(r.n_cameras));
    ++fixes;
    single += r.method == "drill" && r.n_cameras == 1;
    const Eigen::Vector3d err = r.xyz - w.samples[f - kFirst].pose.position;
    const Eigen::Vector3d sigma = r.covariance.diagonal().cwiseSqrt();
    for (int j = 0; j < 3; ++j) {
      ASSERT_GT(sigma(j), 0.0);
      EXPECT_LT(std::abs(err(j)), 4.0 * sigma(j)) << "axis " << j << ": error " << err(j) * 1e3
                                                   << " mm, sigma " << sigma(j) * 1e3 << " mm";
      z2(j) += std::pow(err(j) / sigma(j), 2);
    }
    EXPECT_FALSE(err.norm() > 0.1 && sigma.maxCoeff() < 0.02)
        << "error " << err.norm() * 1e3 << " mm, sigmas " << sigma.transpose() * 1e3 << " mm";
  }
  ASSERT_GT(fixes, 0);
  const Eigen::Vector3d rms = (z2 / fixes).cwiseSqrt();
  std::cerr << "frames " << kFirst << "-" << kLast << ": " << fixes << " fixes (" << single
            << " of one camera), rms(error / sigma) " << rms.transpose() << "\n";
  for (int j = 0; j < 3; ++j) EXPECT_LT(rms(j), 1.5) << "axis " << j;
  // Measured: 28 of 30 (18 of one camera), rms(error / sigma) 1.22 / 1.22 / 1.23; on main 26
  // (16), 15.6 / 14.7 / 15.7. Honesty must not cost the single camera's fixes.
  EXPECT_GE(fixes, 22);
  EXPECT_GE(single, 10);
}

}  // namespace
}  // namespace collinear
