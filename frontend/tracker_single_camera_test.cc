// Honest tip sigmas of single-camera drill fixes (issue 5 §3: "each reported sigma agrees with
// the measured scatter"; frontend/tracker.cc WidenSingleCameraTilt, PriorAxisSigmaRad). One
// measured camera sees the axis' tilt out of its image plane only through the stripes'
// foreshortening, which the tilt mirrored about side-on nearly repeats; the tip (C + L a) carries
// that tilt times the bit length. The room's random walk of room1022 (seed 1), two stretches
// rendered here as RGB8 and tracked with the real camera stages, each with all four cameras for
// its first frames and then only one camera's image (the others black), as a camera alone sees
// the drill behind occluders: frames 210-239 (CAM3 alone from 218) and 330-359 (CAM3 alone from
// 338). Checked over the single-camera drill fixes (n of them): the tip's and the BWB centre's
// rms(error / sigma) per axis within 1 +- b, b = 2.5 / sqrt(2 n) (1.96 / sqrt(2 n) is ~95 % for
// independent errors; a stretch's errors are correlated from set to set, so this is a regression
// guard on the 20 % target, which the whole-sequence runs in benchmarks/README.md, Session 8:
// tip8, measure). Measured: 37 fixes, tip 0.89 / 0.98 / 0.97, BWB 1.14 / 1.18 / 1.26 (band
// +-0.29). Main before session 8 (the tilt's linearised sigma alone, the previous fix's axis taken
// as an exact prior) fails both: 40 fixes, tip 1.46 / 1.49 / 1.52, BWB 1.41 / 1.40 / 1.39.
#include <gtest/gtest.h>

#include <cmath>
#include <iostream>
#include <string>
#include <vector>

#include "frontend/rendered_sets.h"
#include "frontend/scene.h"
#include "frontend/tracker.h"
#include "tests/room_tracker_fixtures.h"
#include "tests/test_support.h"

namespace collinear {
namespace {

constexpr int kAllCameras = 8;  // frames of each stretch with every camera's image
constexpr int kAlone = 3;       // rig index of the camera that sees the drill alone after them

struct Sums {
  int n = 0;
  Eigen::Vector3d tip_z2 = Eigen::Vector3d::Zero();
  Eigen::Vector3d bwb_z2 = Eigen::Vector3d::Zero();
};

// Renders frames first .. first + 29, blanks every camera but kAlone after kAllCameras frames,
// tracks them from a fresh tracker and adds the single-camera drill fixes' (error / sigma)^2.
void TrackStretch(int first, Sums* sums) {
  RenderWalkOptions o;
  o.seed = 1;
  o.walk_frames = 1022;
  o.first = first;
  o.count = 30;
  RenderedWalk w = RenderWalk(testing::ConfigPath("scenes/room.yaml"), o);
  ASSERT_EQ(w.rig.cameras.size(), 4u);
  Tracker tracker(w.rig, testing::SceneCameraStages(w.scene, w.rig),
                  testing::SceneTrackerOptions(w.scene));
  for (int i = 0; i < o.count; ++i) {
    FrameSet& set = w.sets[i];
    if (i >= kAllCameras) {
      for (int k = 0; k < static_cast<int>(set.frames.size()); ++k) {
        if (k != kAlone) set.frames[k].image.setTo(0);
      }
    }
    const TrackRecord r = tracker.Process(set);
    if (!r.has_fix || r.method != "drill" || r.drill_cameras != 1) continue;
    ASSERT_TRUE(r.tip && r.tip_covariance) << "frame " << first + i;
    const TargetPose& pose = w.samples[i].pose;
    const Eigen::Vector3d tip_err = *r.tip - TargetTip(w.scene, pose);
    const Eigen::Vector3d bwb_err = r.xyz - pose.position;
    for (int j = 0; j < 3; ++j) {
      const double st = std::sqrt((*r.tip_covariance)(j, j)), sb = std::sqrt(r.covariance(j, j));
      ASSERT_GT(st, 0.0);
      ASSERT_GT(sb, 0.0);
      sums->tip_z2(j) += std::pow(tip_err(j) / st, 2);
      sums->bwb_z2(j) += std::pow(bwb_err(j) / sb, 2);
    }
    ++sums->n;
  }
}

TEST(TrackerSingleCamera, TipAndCentreSigmasOfOneCamerasFixesAgreeWithTheirErrors) {
  Sums sums;
  TrackStretch(210, &sums);
  TrackStretch(330, &sums);
  ASSERT_GE(sums.n, 20) << "too few single-camera drill fixes to judge their sigmas";
  const double b = 2.5 / std::sqrt(2.0 * sums.n);
  const Eigen::Vector3d tip = (sums.tip_z2 / sums.n).cwiseSqrt();
  const Eigen::Vector3d bwb = (sums.bwb_z2 / sums.n).cwiseSqrt();
  std::cerr << sums.n << " single-camera drill fixes: tip rms(error / sigma) " << tip.transpose()
            << ", BWB " << bwb.transpose() << " (band 1 +- " << b << ")\n";
  for (int j = 0; j < 3; ++j) {
    EXPECT_LT(std::abs(tip(j) - 1.0), b) << "tip, axis " << j;
    EXPECT_LT(std::abs(bwb(j) - 1.0), b) << "BWB centre, axis " << j;
  }
}

}  // namespace
}  // namespace collinear
