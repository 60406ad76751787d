// Epipolar correspondence among detection candidates (Figure 3.8) on the room rig.
#include <gtest/gtest.h>

#include <random>

#include "estimation/correspondence.h"
#include "estimation/rig_io.h"
#include "tests/test_support.h"

namespace collinear {
namespace {

TEST(Correspondence, PicksTheTrueCandidateInEveryCameraAmongDistractors) {
  const Rig rig = ReadRig(testing::ConfigPath("room_rig.yaml"));
  std::mt19937 rng(11);
  std::normal_distribution<double> noise(0.0, 0.3);
  std::uniform_real_distribution<double> uc(20, 1270), ur(20, 940), us(0.5, 0.95);
  std::uniform_int_distribution<int> slot(0, 4);
  int right = 0, runs = 0;
  for (int run = 0; run < 200; ++run) {
    const Eigen::Vector3d x(148.6 + 2.5 * (run % 7) / 7.0, 245.4 + 2.7 * (run % 5) / 5.0,
                            350.7 + 1.4 * (run % 3) / 3.0);
    // A look-alike on CAM0's ray, 0.5 m further, seen by CAM1 only (occluded elsewhere): it lies
    // on CAM0's epipolar line in CAM1 and scores better than the truth there.
    const Eigen::Vector3d along = x + 0.5 * (x - rig.cameras[0].center()).normalized();
    std::vector<std::vector<CameraMatch>> cands(4);
    std::vector<int> truth_slot(4);
    bool all_visible = true;
    for (int c = 0; c < 4; ++c) {
      PixelPoint p, q;
      if (rig.cameras[c].ProjectToPixel(x, &p) != ProjectionStatus::kOk || !rig.cameras[c].InImage(p)) {
        all_visible = false;
      }
      const bool has_decoy = rig.cameras[c].ProjectToPixel(along, &q) == ProjectionStatus::kOk;
      truth_slot[c] = slot(rng);
      for (int i = 0; i < 5; ++i) {
        CameraMatch m;
        m.camera = c;
        m.sigma_px = 0.5;
        m.score = us(rng);
        if (i == truth_slot[c]) {
          m.pixel = {p.c + noise(rng), p.r + noise(rng)};
        } else if (i == (truth_slot[c] + 1) % 5 && has_decoy && c == 1) {
          m.pixel = q;
          m.score = 0.99;  // the decoy scores better than the truth
        } else {
          m.pixel = {uc(rng), ur(rng)};
        }
        cands[c].push_back(m);
      }
    }
    if (!all_visible) continue;
    ++runs;
    const CorrespondenceResult r = ChooseByEpipolarCorrespondence(rig, cands, {});
    bool ok = r.matches.size() == 4;
    for (const CameraMatch& m : r.matches) {
      const CameraMatch& t = cands[m.camera][truth_slot[m.camera]];
      ok = ok && m.pixel.c == t.pixel.c && m.pixel.r == t.pixel.r;
    }
    right += ok;
    if (ok) EXPECT_LT((r.point - x).norm(), 0.01);
  }
  ASSERT_GT(runs, 100);
  // Random distractors can, rarely, fall inside every buffer; the decoy never can.
  EXPECT_GE(right, runs - 2) << right << " of " << runs;
}

TEST(Correspondence, AMissingCameraLeavesTheOthersAndNoPairGivesNothing) {
  const Rig rig = ReadRig(testing::ConfigPath("room_rig.yaml"));
  const Eigen::Vector3d x(149.8, 246.7, 351.4);
  std::vector<std::vector<CameraMatch>> cands(4);
  for (int c = 1; c < 4; ++c) {
    CameraMatch m;
    m.camera = c;
    m.score = 0.9;
    ASSERT_EQ(rig.cameras[c].ProjectToPixel(x, &m.pixel), ProjectionStatus::kOk);
    cands[c].push_back(m);
  }
  const CorrespondenceResult r = ChooseByEpipolarCorrespondence(rig, cands, {});
  ASSERT_EQ(r.matches.size(), 3u);
  EXPECT_LT((r.point - x).norm(), 1e-8);
  // Only one camera has a candidate: no correspondence.
  std::vector<std::vector<CameraMatch>> one(4);
  one[2] = cands[2];
  EXPECT_TRUE(ChooseByEpipolarCorrespondence(rig, one, {}).matches.empty());
  // Outside the depth range of the vertical line locus: refused.
  CorrespondenceOptions near;
  near.max_depth_m = 1.0;
  EXPECT_TRUE(ChooseByEpipolarCorrespondence(rig, cands, near).matches.empty());
}

}  // namespace
}  // namespace collinear
