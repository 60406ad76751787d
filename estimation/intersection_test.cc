#include "estimation/intersection.h"

#include <cmath>
#include <cstdio>
#include <random>

#include <gtest/gtest.h>

#include "estimation/errors.h"
#include "estimation/rig_io.h"
#include "tests/error_fixtures.h"
#include "tests/less_fixtures.h"
#include "tests/test_support.h"

namespace collinear {
namespace {

using testing::LessRigWithCameras;
using testing::RandomRoomPoint;

std::vector<IntersectionObservation> Observe(const Rig& rig,
                                             const Eigen::Vector3d& point,
                                             double sigma_mm,
                                             std::mt19937* rng = nullptr) {
  std::normal_distribution<double> noise(0.0, sigma_mm);
  std::vector<IntersectionObservation> obs;
  for (size_t c = 0; c < rig.cameras.size(); ++c) {
    PhotoPoint m;
    if (rig.cameras[c].ProjectToPhoto(point, &m) != ProjectionStatus::kOk) continue;
    if (rng != nullptr) {
      m.x += noise(*rng);
      m.y += noise(*rng);
    }
    obs.push_back({static_cast<int>(c), m, sigma_mm});
  }
  return obs;
}

TEST(IntersectionTest, ExtraCamerasLookAtTheRoom) {
  // The fixture's synthetic cameras: the rotation from their angles is the look-at rotation.
  const Rig rig = LessRigWithCameras(8);
  const Eigen::Vector3d target(149.85, 246.75, 351.4);
  for (int c = 4; c < 8; ++c) {
    const Eigen::Matrix3d m =
        testing::LookAtRotation(rig.cameras[c].center(), target);
    EXPECT_LT((rig.cameras[c].rotation() - m).norm(), 1e-12) << rig.cameras[c].name();
    PhotoPoint p;
    ASSERT_EQ(rig.cameras[c].ProjectToPhoto(target, &p), ProjectionStatus::kOk);
    // The target is on the optical axis: it projects to the principal point.
    EXPECT_LT(std::hypot(p.x - rig.cameras[c].iop().xo(), p.y - rig.cameras[c].iop().yo()), 1e-9);
  }
}

TEST(IntersectionTest, FixtureRoomRigIsTheConfig) {
  // The fixture copies configs/room_rig.yaml (so that benchmarks need no file): keep them equal.
  const Rig file = ReadRig(testing::ConfigPath("room_rig.yaml"));
  const Rig copy = testing::LessRoomRig();
  ASSERT_EQ(file.cameras.size(), copy.cameras.size());
  for (size_t c = 0; c < copy.cameras.size(); ++c) {
    EXPECT_EQ(file.cameras[c].name(), copy.cameras[c].name());
    for (int k = 0; k < kNumIop; ++k) EXPECT_EQ(file.cameras[c].iop()[k], copy.cameras[c].iop()[k]);
    for (int k = 0; k < kNumEop; ++k) EXPECT_EQ(file.cameras[c].eop()[k], copy.cameras[c].eop()[k]);
    EXPECT_EQ(file.cameras[c].pixel_size_mm(), copy.cameras[c].pixel_size_mm());
  }
}

TEST(IntersectionTest, StereoRigFromConfig) {
  // CAM4/CAM5 (Table 4.2, phi near 90 degrees, baseline 0.71 m), targets 1.5-3 m in front (-X).
  const Rig rig = ReadRig(testing::ConfigPath("stereo_rig.yaml"));
  ASSERT_EQ(rig.cameras.size(), 2u);
  std::mt19937 rng(8);
  std::uniform_real_distribution<double> ux(146.0, 147.5), uy(245.6, 246.6), uz(351.0, 351.6);
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::Vector3d truth(ux(rng), uy(rng), uz(rng));
    std::vector<IntersectionObservation> obs;
    for (int c = 0; c < 2; ++c) {
      PixelPoint px;
      ASSERT_EQ(rig.cameras[c].ProjectToPixel(truth, &px), ProjectionStatus::kOk);
      obs.push_back({c, rig.cameras[c].PixelToPhoto(px), 0.0035});
    }
    const IntersectionResult r = IntersectPoint(rig, obs);
    EXPECT_LT((r.point - truth).norm() / truth.norm(), 1e-9) << truth.transpose();
  }
}

class NoiseFreeIntersection : public ::testing::TestWithParam<int> {};

TEST_P(NoiseFreeIntersection, RecoversTruth) {
  const int n = GetParam();
  const Rig rig = LessRigWithCameras(n);
  std::mt19937 rng(42 + n);
  for (int trial = 0; trial < 50; ++trial) {
    const Eigen::Vector3d truth = RandomRoomPoint(&rng);
    const auto obs = Observe(rig, truth, 0.0035 / 2);
    ASSERT_EQ(static_cast<int>(obs.size()), n);
    const IntersectionResult r = IntersectPoint(rig, obs);
    EXPECT_LT((r.point - truth).norm() / truth.norm(), 1e-9) << r.point.transpose();
    EXPECT_LT((r.point - truth).norm(), 1e-8);
    EXPECT_EQ(r.redundancy, 2 * n - 3);
    ASSERT_EQ(r.residuals_mm.size(), obs.size());
    for (const auto& e : r.residuals_mm) EXPECT_LT(e.norm(), 1e-10);
    EXPECT_GE(r.iterations, 1);
    EXPECT_LE(r.iterations, 6);
    // Covariance: symmetric positive definite.
    EXPECT_LT((r.covariance - r.covariance.transpose()).norm(), 1e-15);
    EXPECT_GT(r.covariance.determinant(), 0.0);
    if (r.redundancy > 0) {
      EXPECT_LT(r.sigma0_hat, 1e-5);
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Cameras, NoiseFreeIntersection, ::testing::Values(2, 3, 4, 8));

TEST(IntersectionTest, CovarianceMatchesIndependentNormalMatrix) {
  // N = sum B^T P B from numeric derivatives of the projection, with P = (J sigma^2 J^T)^-1.
  const Rig rig = LessRigWithCameras(4);
  const Eigen::Vector3d truth(149.6, 246.9, 351.2);
  const double sigma = 0.002;
  const auto obs = Observe(rig, truth, sigma);
  const IntersectionResult r = IntersectPoint(rig, obs);
  Eigen::Matrix3d n = Eigen::Matrix3d::Zero();
  for (const auto& o : obs) {
    const Camera& cam = rig.cameras[o.camera];
    Eigen::Matrix<double, 2, 3> b;
    for (int k = 0; k < 3; ++k) {
      const double h = 1e-6;
      Eigen::Vector3d xp = truth, xm = truth;
      xp[k] += h;
      xm[k] -= h;
      double ip[2], im[2];
      ASSERT_TRUE(ProjectIdeal(cam.iop().data(), cam.eop().data(), xp.data(), ip));
      ASSERT_TRUE(ProjectIdeal(cam.iop().data(), cam.eop().data(), xm.data(), im));
      b(0, k) = (ip[0] - im[0]) / (2 * h);
      b(1, k) = (ip[1] - im[1]) / (2 * h);
    }
    const Eigen::Matrix2d j = cam.CorrectPhotoJacobian(o.measured);
    const Eigen::Matrix2d p = (sigma * sigma * j * j.transpose()).inverse();
    n += b.transpose() * p * b;
  }
  const Eigen::Matrix3d expected = n.inverse();
  EXPECT_LT((r.covariance - expected).norm() / expected.norm(), 1e-6);
}

// Monte Carlo: the reported sigmas match the scatter, and the RMS of sigma0_hat is 1.
void MonteCarlo(int num_cameras, WeightModel model) {
  const Rig rig = LessRigWithCameras(num_cameras);
  const Eigen::Vector3d truth(149.7, 246.6, 351.3);
  const double sigma = 0.5 * 0.0035;  // half a pixel, mm
  std::mt19937 rng(7);
  const int kReps = 4000;
  Eigen::Vector3d sum = Eigen::Vector3d::Zero(), sum2 = Eigen::Vector3d::Zero();
  Eigen::Vector3d reported_var = Eigen::Vector3d::Zero();
  double sum_s02 = 0.0;
  IntersectionOptions options;
  options.weight_model = model;
  IntersectionResult r;
  for (int k = 0; k < kReps; ++k) {
    const auto obs = Observe(rig, truth, sigma, &rng);
    ASSERT_EQ(static_cast<int>(obs.size()), num_cameras);
    IntersectPoint(rig, obs.data(), static_cast<int>(obs.size()), options, &r);
    const Eigen::Vector3d d = r.point - truth;
    sum += d;
    sum2 += d.cwiseAbs2();
    reported_var += r.covariance.diagonal();
    sum_s02 += r.sigma0_hat * r.sigma0_hat;
  }
  const Eigen::Vector3d mean = sum / kReps;
  const Eigen::Vector3d emp_std = (sum2 / kReps - mean.cwiseAbs2()).cwiseSqrt();
  const Eigen::Vector3d rep_std = (reported_var / kReps).cwiseSqrt();
  for (int k = 0; k < 3; ++k) {
    const double ratio = emp_std[k] / rep_std[k];
    EXPECT_GT(ratio, 0.9) << "coordinate " << k;
    EXPECT_LT(ratio, 1.1) << "coordinate " << k;
  }
  const double rms_s0 = std::sqrt(sum_s02 / kReps);
  printf("intersection MC %d cameras (%s): empirical/reported std X %.3f Y %.3f Z %.3f, "
         "RMS sigma0_hat %.3f\n",
         num_cameras, WeightModelName(model), emp_std[0] / rep_std[0], emp_std[1] / rep_std[1],
         emp_std[2] / rep_std[2], rms_s0);
  // With the isotropic model the sigma applies to the corrected coordinates while the noise is
  // on the measured ones: the lens correction near the centre is close to identity, so the
  // sigma0 is still near 1; the propagated model is exact to first order.
  EXPECT_NEAR(rms_s0, 1.0, 0.05);
}

TEST(IntersectionTest, MonteCarloFourCameras) { MonteCarlo(4, WeightModel::kPropagated); }
TEST(IntersectionTest, MonteCarloTwoCameras) { MonteCarlo(2, WeightModel::kPropagated); }
TEST(IntersectionTest, MonteCarloEightCamerasIsotropic) {
  MonteCarlo(8, WeightModel::kIsotropic);
}

TEST(IntersectionTest, BatchMatchesSingle) {
  const Rig rig = LessRigWithCameras(4);
  std::mt19937 rng(3);
  std::vector<IntersectionObservation> all;
  std::vector<int> offsets = {0};
  std::vector<Eigen::Vector3d> truths;
  for (int i = 0; i < 20; ++i) {
    truths.push_back(RandomRoomPoint(&rng));
    auto obs = Observe(rig, truths.back(), 0.002, &rng);
    if (i % 3 == 0) obs.resize(2);
    all.insert(all.end(), obs.begin(), obs.end());
    offsets.push_back(static_cast<int>(all.size()));
  }
  std::vector<IntersectionResult> results;
  IntersectPoints(rig, all, offsets, {}, &results);
  ASSERT_EQ(results.size(), 20u);
  for (int i = 0; i < 20; ++i) {
    const std::vector<IntersectionObservation> one(all.begin() + offsets[i],
                                                   all.begin() + offsets[i + 1]);
    const IntersectionResult single = IntersectPoint(rig, one);
    EXPECT_EQ(results[i].point, single.point);
    EXPECT_LT((results[i].point - truths[i]).norm(), 0.05);
    EXPECT_EQ(results[i].redundancy, 2 * static_cast<int>(one.size()) - 3);
  }
}

TEST(IntersectionTest, TwoCamerasHaveRedundancyOne) {
  const Rig rig = LessRigWithCameras(2);
  const auto obs = Observe(rig, {149.7, 246.6, 351.3}, 0.002);
  const IntersectionResult r = IntersectPoint(rig, obs);
  EXPECT_EQ(r.redundancy, 1);
  EXPECT_TRUE(std::isfinite(r.sigma0_hat));
}

std::string ThrowMessage(const Rig& rig, const std::vector<IntersectionObservation>& obs) {
  return testing::ErrorMessage<GeometryError>([&] { IntersectPoint(rig, obs); }, "GeometryError");
}

TEST(IntersectionDegenerate, OneCamera) {
  const Rig rig = LessRigWithCameras(4);
  auto obs = Observe(rig, {149.7, 246.6, 351.3}, 0.002);
  obs.resize(1);
  EXPECT_NE(ThrowMessage(rig, obs).find("at least two cameras"), std::string::npos);
  EXPECT_NE(ThrowMessage(rig, {}).find("at least two cameras"), std::string::npos);
}

TEST(IntersectionDegenerate, CoincidentCameras) {
  Rig rig = LessRigWithCameras(2);
  // Both cameras at CAM0's centre, CAM1 keeps its orientation.
  Eop e1 = rig.cameras[1].eop();
  for (int k = 3; k < 6; ++k) e1[k] = rig.cameras[0].eop()[k];
  rig.cameras[1].set_eop(e1);
  const auto obs = Observe(rig, {149.7, 246.6, 351.3}, 0.002);
  ASSERT_EQ(obs.size(), 2u);
  const std::string msg = ThrowMessage(rig, obs);
  EXPECT_NE(msg.find("coincident"), std::string::npos) << msg;
  EXPECT_NE(msg.find("CAM0"), std::string::npos) << msg;
  EXPECT_NE(msg.find("CAM1"), std::string::npos) << msg;
  // Same camera twice.
  auto twice = obs;
  twice[1] = twice[0];
  EXPECT_NE(ThrowMessage(rig, twice).find("coincident"), std::string::npos);
}

TEST(IntersectionDegenerate, NearParallelRays) {
  Rig rig = LessRigWithCameras(2);
  // CAM1 0.05 mm beside CAM0, same orientation: rays to a point 3 m away differ by ~2e-5 rad.
  Eop e1 = rig.cameras[0].eop();
  e1[kEopXL] += 5e-5;
  rig.cameras[1] = Camera("CAM1", rig.cameras[0].iop(), e1, {1292, 964}, 0.0035);
  const auto obs = Observe(rig, {149.7, 246.6, 351.3}, 0.002);
  ASSERT_EQ(obs.size(), 2u);
  const std::string msg = ThrowMessage(rig, obs);
  EXPECT_NE(msg.find("near-parallel"), std::string::npos) << msg;
  EXPECT_NE(msg.find("CAM0, CAM1"), std::string::npos) << msg;
}

TEST(IntersectionDegenerate, RaysMeetBehindCameras) {
  // Two cameras 1 m apart looking outwards, each observing its principal point: the lines meet
  // 3 m behind them.
  const Rig room = LessRigWithCameras(1);
  Rig rig;
  const Eigen::Vector3d c0(150, 246, 351), c1(151, 246, 351);
  rig.cameras.emplace_back("LEFT", room.cameras[0].iop(),
                           testing::EopFromRotation(testing::LookAtRotation(c0, c0 + Eigen::Vector3d(-0.5, 3, 0)), c0),
                           ImageSize{1292, 964}, 0.0035);
  rig.cameras.emplace_back("RIGHT", room.cameras[0].iop(),
                           testing::EopFromRotation(testing::LookAtRotation(c1, c1 + Eigen::Vector3d(0.5, 3, 0)), c1),
                           ImageSize{1292, 964}, 0.0035);
  const PhotoPoint pp{room.cameras[0].iop().xo(), room.cameras[0].iop().yo()};
  const std::vector<IntersectionObservation> obs = {{0, pp, 0.002}, {1, pp, 0.002}};
  const std::string msg = ThrowMessage(rig, obs);
  EXPECT_NE(msg.find("behind camera"), std::string::npos) << msg;
}

TEST(IntersectionDegenerate, BadInput) {
  const Rig rig = LessRigWithCameras(2);
  auto obs = Observe(rig, {149.7, 246.6, 351.3}, 0.002);
  auto bad_index = obs;
  bad_index[1].camera = 7;
  EXPECT_THROW(IntersectPoint(rig, bad_index), InputError);
  auto bad_sigma = obs;
  bad_sigma[0].sigma_mm = 0.0;
  EXPECT_THROW(IntersectPoint(rig, bad_sigma), InputError);
  IntersectionOptions options;
  options.tolerance_m = -1;
  std::string error;
  EXPECT_FALSE(options.Check(&error));
  EXPECT_NE(error.find("tolerance_m"), std::string::npos);
  EXPECT_THROW(IntersectPoint(rig, obs, options), InputError);
}

TEST(IntersectionDegenerate, MaxIterations) {
  const Rig rig = LessRigWithCameras(4);
  std::mt19937 rng(1);
  const auto obs = Observe(rig, {149.7, 246.6, 351.3}, 0.002, &rng);
  IntersectionOptions options;
  options.max_iterations = 1;
  options.tolerance_m = 1e-300;
  try {
    IntersectPoint(rig, obs, options);
    FAIL() << "no GeometryError";
  } catch (const GeometryError& e) {
    EXPECT_NE(std::string(e.what()).find("did not converge"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace collinear
