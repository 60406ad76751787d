// The drill-bit tip (Figure 3.20) and the refinement stage (Table 3.3) against synthetic truth
// on the dissertation's room rig.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <random>

#include <Eigen/Geometry>

#include "estimation/errors.h"
#include "estimation/intersection.h"
#include "estimation/refinement.h"
#include "estimation/rig_io.h"
#include "estimation/tip.h"
#include "tests/test_support.h"

namespace collinear {
namespace {

Rig Room() { return ReadRig(testing::ConfigPath("room_rig.yaml")); }

PixelPoint Project(const Rig& rig, int cam, const Eigen::Vector3d& x) {
  PixelPoint p;
  EXPECT_EQ(rig.cameras[cam].ProjectToPixel(x, &p), ProjectionStatus::kOk);
  return p;
}

TEST(Tip, RecoversTheTipFromExactImagesOfTheBit) {
  const Rig rig = Room();
  const Eigen::Vector3d x(149.8, 246.7, 351.4);
  for (const Eigen::Vector3d& dir : {Eigen::Vector3d(0.3, -0.2, -0.93), Eigen::Vector3d(1, 0, 0),
                                     Eigen::Vector3d(-0.5, 0.7, 0.2)}) {
    const Eigen::Vector3d d = dir.normalized();
    TipOptions opt;
    opt.bit_length_m = 0.16;
    std::vector<BitObservation> obs;
    for (int c = 0; c < 4; ++c) {
      BitObservation o;
      o.camera = c;
      o.bwb = Project(rig, c, x);
      o.along = Project(rig, c, x + 0.7 * opt.bit_length_m * d);
      obs.push_back(o);
    }
    const TipResult r = EstimateTip(rig, x, Eigen::Matrix3d::Zero(), obs, opt);
    EXPECT_NEAR((r.tip - (x + opt.bit_length_m * d)).norm(), 0.0, 1e-9) << d.transpose();
    EXPECT_NEAR(r.direction.dot(d), 1.0, 1e-12);
    EXPECT_EQ(r.num_cameras, 4);
    // Two cameras suffice when their back-projected planes are well apart; when they are within
    // a few degrees the direction is refused. The angle is computed here independently.
    for (int a = 0; a < 4; ++a) {
      for (int b = a + 1; b < 4; ++b) {
        const std::vector<BitObservation> two = {obs[a], obs[b]};
        const Eigen::Vector3d na = (x - rig.cameras[a].center()).cross(d).normalized();
        const Eigen::Vector3d nb = (x - rig.cameras[b].center()).cross(d).normalized();
        const double angle = std::acos(std::min(1.0, std::abs(na.dot(nb))));
        if (angle > 0.2) {
          EXPECT_NEAR((EstimateTip(rig, x, Eigen::Matrix3d::Zero(), two, opt).tip -
                       (x + opt.bit_length_m * d)).norm(), 0.0, 1e-9) << a << b;
        } else if (angle < 0.08) {
          EXPECT_THROW(EstimateTip(rig, x, Eigen::Matrix3d::Zero(), two, opt), GeometryError);
        }
      }
    }
  }
}

TEST(Tip, DegenerateGeometryIsReported) {
  const Rig rig = Room();
  const Eigen::Vector3d x(149.8, 246.7, 351.4);
  TipOptions opt;
  BitObservation o;
  o.camera = 0;
  o.bwb = Project(rig, 0, x);
  o.along = Project(rig, 0, x + Eigen::Vector3d(0, 0, -0.1));
  EXPECT_THROW(EstimateTip(rig, x, Eigen::Matrix3d::Zero(), {o}, opt), GeometryError);
  // The bit in the epipolar plane of CAM0 and CAM1: both back-projected planes are that plane.
  const Eigen::Vector3d d =
      ((rig.cameras[0].center() - x).normalized() + (rig.cameras[1].center() - x).normalized())
          .normalized();
  std::vector<BitObservation> obs;
  for (int c = 0; c < 2; ++c) {
    BitObservation b;
    b.camera = c;
    b.bwb = Project(rig, c, x);
    b.along = Project(rig, c, x + 0.1 * d);
    obs.push_back(b);
  }
  try {
    EstimateTip(rig, x, Eigen::Matrix3d::Zero(), obs, opt);
    ADD_FAILURE() << "no GeometryError";
  } catch (const GeometryError& e) {
    EXPECT_NE(std::string(e.what()).find("nearly parallel"), std::string::npos) << e.what();
  }
}

TEST(Tip, ReportedCovarianceMatchesMonteCarloScatter) {
  const Rig rig = Room();
  const Eigen::Vector3d x(149.8, 246.7, 351.4);
  const Eigen::Vector3d d = Eigen::Vector3d(0.3, -0.2, -0.93).normalized();
  TipOptions opt;
  opt.bit_length_m = 0.16;
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, 0.5);
  const int kRuns = 2000;
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d reported = Eigen::Matrix3d::Zero();
  for (int k = 0; k < kRuns; ++k) {
    std::vector<BitObservation> obs;
    for (int c = 0; c < 4; ++c) {
      BitObservation o;
      o.camera = c;
      o.sigma_px = 0.5;
      o.bwb = Project(rig, c, x);
      o.along = Project(rig, c, x + 0.1 * d);
      o.bwb.c += noise(rng);
      o.bwb.r += noise(rng);
      o.along.c += noise(rng);
      o.along.r += noise(rng);
      obs.push_back(o);
    }
    const TipResult r = EstimateTip(rig, x, Eigen::Matrix3d::Zero(), obs, opt);
    const Eigen::Vector3d e = r.tip - (x + opt.bit_length_m * d);
    scatter += e * e.transpose() / kRuns;
    reported += r.covariance / kRuns;
  }
  // The direction is a unit vector: compare the total variance and each axis.
  const double ratio = std::sqrt(scatter.trace() / reported.trace());
  EXPECT_GT(ratio, 0.9);
  EXPECT_LT(ratio, 1.1);
  for (int i = 0; i < 3; ++i) {
    EXPECT_NEAR(std::sqrt(scatter(i, i) / reported(i, i)), 1.0, 0.15) << "axis " << i;
  }
}

// A frontend stand-in: re-search finds the target at its true projection.
struct Truth {
  Rig rig = Room();
  Eigen::Vector3d x{149.8, 246.7, 351.4};
  CameraMatch Match(int cam, double score, bool tracking, double dc = 0.0, double dr = 0.0) const {
    CameraMatch m;
    m.camera = cam;
    m.pixel = Project(rig, cam, x);
    m.pixel.c += dc;
    m.pixel.r += dr;
    m.score = score;
    m.from_tracking = tracking;
    return m;
  }
  ResearchFunction Research(int* calls) const {
    return [this, calls](int cam, const PixelPoint&, CameraMatch* found) {
      ++*calls;
      *found = Match(cam, 0.95, false);
      return true;
    };
  }
};

TEST(Refinement, AllGoodMatchesAreUsedAsTheyAre) {
  const Truth t;
  int calls = 0;
  std::vector<CameraMatch> m = {t.Match(0, 0.9, true), t.Match(1, 0.9, true),
                                t.Match(2, 0.9, false), t.Match(3, 0.9, false)};
  const RefinementResult r = RefineMatches(t.rig, m, std::nullopt, t.Research(&calls), {});
  ASSERT_TRUE(r.has_fix);
  EXPECT_EQ(r.geometry, GeometrySource::kCurrent);
  EXPECT_NEAR((r.point - t.x).norm(), 0.0, 1e-8);
  EXPECT_EQ(calls, 0);
  EXPECT_EQ(r.cameras[0].match_class, MatchClass::kTracking);
  EXPECT_EQ(r.cameras[2].match_class, MatchClass::kDetection);
  EXPECT_EQ(MatchClassIndex(r.cameras[2].match_class), 0);
  EXPECT_EQ(r.redundancy, 5);
}

TEST(Refinement, AWrongMatchWithAGoodScoreIsFoundAndRefined) {
  const Truth t;
  int calls = 0;
  // CAM1 tracked a distractor 40 px away with a good score.
  std::vector<CameraMatch> m = {t.Match(0, 0.9, true), t.Match(1, 0.92, true, 40, -15),
                                t.Match(2, 0.9, true), t.Match(3, 0.9, true)};
  const RefinementResult r = RefineMatches(t.rig, m, std::nullopt, t.Research(&calls), {});
  ASSERT_TRUE(r.has_fix);
  EXPECT_EQ(r.cameras[1].match_class, MatchClass::kRefinedLargeResidual);
  EXPECT_EQ(MatchClassIndex(r.cameras[1].match_class), 2);
  EXPECT_TRUE(r.cameras[1].used);
  EXPECT_EQ(calls, 1);
  EXPECT_NEAR((r.point - t.x).norm(), 0.0, 1e-8);
  EXPECT_LT(r.sigma0_px, 1e-6);
}

TEST(Refinement, DistractorOnTheEpipolarLineIsRejected) {
  const Truth t;
  // In CAM1, a distractor exactly on the epipolar line of CAM0's match: a point 0.4 m further
  // along CAM0's ray projects there. CAM2 and CAM3 disagree with it.
  const Eigen::Vector3d ray = (t.x - t.rig.cameras[0].center()).normalized();
  const PixelPoint on_line = Project(t.rig, 1, t.x + 0.4 * ray);
  const PixelPoint truth1 = Project(t.rig, 1, t.x);
  std::vector<CameraMatch> m = {t.Match(0, 0.9, false),
                                t.Match(1, 0.95, false, on_line.c - truth1.c, on_line.r - truth1.r),
                                t.Match(2, 0.9, false), t.Match(3, 0.9, false)};
  const RefinementResult r = RefineMatches(t.rig, m, std::nullopt, nullptr, {});
  ASSERT_TRUE(r.has_fix);
  EXPECT_FALSE(r.cameras[1].used);
  EXPECT_TRUE(r.cameras[0].used && r.cameras[2].used && r.cameras[3].used);
  EXPECT_NEAR((r.point - t.x).norm(), 0.0, 1e-8);
}

TEST(Refinement, CaseOneTwoTrackingTwoDetectingTwoWrong) {
  // Figure 3.11: CAM0 tracked the wrong object, CAM1 detected the wrong object; the poor-score
  // camera and the rejected one are found again near the projection.
  const Truth t;
  int calls = 0;
  std::vector<CameraMatch> m = {t.Match(0, 0.5, true, 60, 0), t.Match(1, 0.9, false, -35, 20),
                                t.Match(2, 0.9, true), t.Match(3, 0.9, false)};
  const RefinementResult r = RefineMatches(t.rig, m, std::nullopt, t.Research(&calls), {});
  ASSERT_TRUE(r.has_fix);
  EXPECT_EQ(r.geometry, GeometrySource::kCurrent);
  // Three good scores (CAM1..3), so CAM0's poor match is refined with "# of good scores > 2".
  EXPECT_EQ(r.cameras[0].match_class, MatchClass::kRefinedCurrentMoreThanTwo);
  EXPECT_EQ(r.cameras[1].match_class, MatchClass::kRefinedLargeResidual);
  EXPECT_EQ(r.cameras[2].match_class, MatchClass::kTracking);
  EXPECT_EQ(r.cameras[3].match_class, MatchClass::kDetection);
  EXPECT_NEAR((r.point - t.x).norm(), 0.0, 1e-8);
  for (int c = 0; c < 4; ++c) EXPECT_TRUE(r.cameras[c].used) << c;
}

TEST(Refinement, CaseThreeOneGoodMatchUsesThePreviousGeometry) {
  const Truth t;
  int calls = 0;
  std::vector<CameraMatch> m = {t.Match(0, 0.9, true), t.Match(1, 0.3, true, 50, 50),
                                t.Match(2, 0.2, true, -20, 0)};
  const Eigen::Vector3d previous = t.x + Eigen::Vector3d(0.01, -0.005, 0.0);
  const RefinementResult r = RefineMatches(t.rig, m, previous, t.Research(&calls), {});
  ASSERT_TRUE(r.has_fix);
  EXPECT_EQ(r.geometry, GeometrySource::kPrevious);
  EXPECT_EQ(calls, 4);
  EXPECT_EQ(r.cameras[1].match_class, MatchClass::kRefinedPreviousLessThanTwo);
  EXPECT_EQ(MatchClassIndex(r.cameras[1].match_class), 5);
  EXPECT_NEAR((r.point - t.x).norm(), 0.0, 1e-8);
  // Without a previous fix there is no geometry: no fix, poor matches unrefined.
  const RefinementResult none = RefineMatches(t.rig, m, std::nullopt, t.Research(&calls), {});
  EXPECT_FALSE(none.has_fix);
  EXPECT_EQ(none.cameras[1].match_class, MatchClass::kUnrefined);
  EXPECT_EQ(none.cameras[3].match_class, MatchClass::kNone);
}

// ds10 frames 0 and 2: CAM1 and CAM3 detect the target 4-5 px off the truth with the
// detector's own sigma of ~2.5 px; the unit-weighted two-ray sigma0 was 6.2 px > 5 px, so the
// only two good matches were rejected and the frame had no fix. The test is now whitened by
// max(1 px, sigma_px): such a pair passes, the same pixels claimed at 1 px (tracking) do not.
TEST(Refinement, CoarseDetectionsAreTestedAgainstTheirOwnSigma) {
  const Truth t;
  // CAM3 off by 9 px across CAM1's epipolar line (ds10: ~4.5 px in each camera).
  const Eigen::Vector3d ray = (t.x - t.rig.cameras[1].center()).normalized();
  const PixelPoint p0 = Project(t.rig, 3, t.x);
  const PixelPoint p1 = Project(t.rig, 3, t.x + 0.2 * ray);
  const double len = std::hypot(p1.c - p0.c, p1.r - p0.r);
  CameraMatch a = t.Match(1, 0.9, false);
  CameraMatch b = t.Match(3, 0.85, false, -9.0 * (p1.r - p0.r) / len, 9.0 * (p1.c - p0.c) / len);
  // Independent check of the premise: the unit-weighted sigma0 (px) is above the 5 px threshold
  // and below 5 x 2.5 px.
  std::vector<IntersectionObservation> obs(2);
  for (int i = 0; i < 2; ++i) {
    const CameraMatch& m = i == 0 ? a : b;
    obs[i].camera = m.camera;
    obs[i].measured = t.rig.cameras[m.camera].PixelToPhoto(m.pixel);
    obs[i].sigma_mm = t.rig.cameras[m.camera].pixel_size_mm();
  }
  const IntersectionResult unit = IntersectPoint(t.rig, obs);
  ASSERT_GT(unit.sigma0_hat, 5.0);
  ASSERT_LT(unit.sigma0_hat, 12.0);
  // Claimed at 1 px (a tracking match): rejected as before.
  const RefinementResult tight = RefineMatches(t.rig, {a, b}, std::nullopt, nullptr, {});
  EXPECT_FALSE(tight.has_fix);
  // Claimed at 2.5 px (a coarse detection): a fix, near the truth, sigma0 whitened.
  a.sigma_px = b.sigma_px = 2.5;
  const RefinementResult coarse = RefineMatches(t.rig, {a, b}, std::nullopt, nullptr, {});
  ASSERT_TRUE(coarse.has_fix);
  EXPECT_TRUE(coarse.cameras[1].used && coarse.cameras[3].used);
  EXPECT_NEAR(coarse.sigma0_px, unit.sigma0_hat / 2.5, 1e-6);
  EXPECT_LT((coarse.point - t.x).norm(), 0.05);  // m: 5 px at ~4 m
}

TEST(Refinement, BadInputIsReported) {
  const Truth t;
  std::vector<CameraMatch> m = {t.Match(0, 0.9, true), t.Match(0, 0.9, true)};
  EXPECT_THROW(RefineMatches(t.rig, m, std::nullopt, nullptr, {}), InputError);
  m[1].camera = 9;
  EXPECT_THROW(RefineMatches(t.rig, m, std::nullopt, nullptr, {}), InputError);
  RefinementOptions bad;
  bad.max_sigma0_px = 0.0;
  EXPECT_THROW(RefineMatches(t.rig, {}, std::nullopt, nullptr, bad), InputError);
}

}  // namespace
}  // namespace collinear
