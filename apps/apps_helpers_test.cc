// The small helpers of the apps: angle branches, grouping of observations, partner checks,
// medians, and the flag-to-options functions.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "apps/common_flags.h"
#include "apps/report.h"
#include "estimation/camera_model.h"
#include "estimation/errors.h"
#include "tests/test_support.h"
#include "estimation/rig_io.h"

namespace collinear {
namespace apps {
namespace {

Eigen::Matrix3d Rotation(const Eop& e) { return RotationMatrix(e.omega(), e.phi(), e.kappa()); }

TEST(NearestAngleBranch, SameRotationAndTheAnglesNearestTheReference) {
  std::mt19937_64 rng(4);
  std::uniform_real_distribution<double> u(-7.0, 7.0);
  const double pi = 3.14159265358979323846;
  for (int trial = 0; trial < 500; ++trial) {
    Eop reference;
    for (int i = 0; i < 6; ++i) reference[i] = u(rng);
    // The solver's normal form of the same rotation: phi in [-pi/2, pi/2], others in (-pi, pi].
    Eop normal = reference;
    if (std::cos(reference.phi()) < 0) {
      normal.omega() += pi;
      normal.phi() = pi - normal.phi();
      normal.kappa() += pi;
    }
    for (int i = 0; i < 3; ++i) normal[i] = std::remainder(normal[i], 2 * pi);
    ASSERT_LT((Rotation(normal) - Rotation(reference)).cwiseAbs().maxCoeff(), 1e-12);
    // A small estimation error on top.
    Eop estimate = normal;
    estimate.omega() += 1e-3;
    const Eop near = NearestAngleBranch(estimate, reference);
    EXPECT_LT((Rotation(near) - Rotation(estimate)).cwiseAbs().maxCoeff(), 1e-12);
    EXPECT_NEAR(near.omega(), reference.omega() + 1e-3, 1e-9);
    EXPECT_NEAR(near.phi(), reference.phi(), 1e-9);
    EXPECT_NEAR(near.kappa(), reference.kappa(), 1e-9);
    for (int i = 3; i < 6; ++i) EXPECT_EQ(near[i], estimate[i]);
  }
}

TEST(NearestAngleBranch, ReproducesTheDissertationsPrintedAngles) {
  // Table 3.2 prints CAM0's phi = -2.14026551 rad: the other branch of phi = -1.00132714.
  const Rig rig = ReadRig(testing::ConfigPath("room_rig.yaml"));
  for (const Camera& c : rig.cameras) {
    const double pi = 3.14159265358979323846;
    Eop other = c.eop();
    other.omega() = std::remainder(other.omega() + pi, 2 * pi);
    other.phi() = pi - other.phi();
    other.kappa() = std::remainder(other.kappa() + pi, 2 * pi);
    const Eop back = NearestAngleBranch(other, c.eop());
    for (int i = 0; i < 6; ++i) EXPECT_NEAR(back[i], c.eop()[i], 1e-12) << c.name();
  }
}

TEST(Median, OddEvenAndEmpty) {
  EXPECT_EQ(Median({3.0, 1.0, 2.0}), 2.0);
  EXPECT_EQ(Median({4.0, 1.0, 3.0, 2.0}), 2.5);
  EXPECT_TRUE(std::isnan(Median({})));
}

Observation Obs(int64_t frame, int camera, const std::string& point, int line) {
  Observation o;
  o.frame = frame;
  o.camera = camera;
  o.point = point;
  o.line = line;
  o.sigma_mm = 0.001;
  return o;
}

TEST(GroupByFramePoint, FramesAscendingPointsInFileOrder) {
  const std::vector<Observation> obs = {Obs(2, 0, "B", 2), Obs(1, 0, "A", 3), Obs(2, 1, "B", 4),
                                        Obs(2, 0, "A", 5), Obs(1, 1, "A", 6), Obs(2, 1, "A", 7)};
  const std::vector<ObservationGroup> g = GroupByFramePoint(obs);
  ASSERT_EQ(g.size(), 3u);
  EXPECT_EQ(g[0].frame, 1);
  EXPECT_EQ(g[0].point, "A");
  EXPECT_EQ(g[0].indices, (std::vector<int>{1, 4}));
  EXPECT_EQ(g[1].frame, 2);
  EXPECT_EQ(g[1].point, "B");
  EXPECT_EQ(g[1].indices, (std::vector<int>{0, 2}));
  EXPECT_EQ(g[2].point, "A");
  EXPECT_EQ(g[2].indices, (std::vector<int>{3, 5}));
}

TEST(CheckPartners, NamesTheLineOfTheLonelyObservation) {
  Rig rig;
  rig.cameras.resize(2);
  rig.cameras[0].set_name("CAM0");
  rig.cameras[1].set_name("CAM1");
  const std::vector<Observation> obs = {Obs(0, 0, "A", 2), Obs(0, 1, "A", 3), Obs(1, 1, "A", 4)};
  try {
    CheckPartners(GroupByFramePoint(obs), obs, rig, "obs.csv");
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), "obs.csv");
    EXPECT_EQ(e.line(), 4);
    EXPECT_EQ(e.field(), "point");
    EXPECT_NE(std::string(e.what()).find("CAM1 only"), std::string::npos) << e.what();
  }
  const std::vector<Observation> ok = {Obs(0, 0, "A", 2), Obs(0, 1, "A", 3)};
  EXPECT_NO_THROW(CheckPartners(GroupByFramePoint(ok), ok, rig, "obs.csv"));
}

TEST(FlagsToOptions, RefuseBadValuesNamingTheFlag) {
  EXPECT_EQ(SolverFromName("less"), Solver::kLess);
  EXPECT_THROW(SolverFromName("ceres"), InputError);  // not available until the builder lands
  FLAGS_sigma_px = -1.0;
  EXPECT_THROW(ObservationOptionsFromFlags(), InputError);
  FLAGS_sigma_px = 0.25;
  EXPECT_EQ(ObservationOptionsFromFlags().default_sigma_px, 0.25);
  FLAGS_weight_model = "isotropic";
  EXPECT_EQ(IntersectionOptionsFromFlags().weight_model, WeightModel::kIsotropic);
  FLAGS_weight_model = "bogus";
  try {
    ResectionOptionsFromFlags();
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_EQ(e.field(), "--weight_model");
  }
  EXPECT_THROW(RequiredFlag("rig", ""), InputError);
  EXPECT_EQ(RequiredFlag("rig", "r.yaml"), "r.yaml");
}

}  // namespace
}  // namespace apps
}  // namespace collinear
