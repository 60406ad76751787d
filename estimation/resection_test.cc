#include "estimation/resection.h"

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

std::vector<ResectionObservation> Observe(const Camera& cam,
                                          const std::vector<Eigen::Vector3d>& points,
                                          double sigma_mm,
                                          std::mt19937* rng = nullptr) {
  std::normal_distribution<double> noise(0.0, sigma_mm);
  std::vector<ResectionObservation> obs;
  for (size_t i = 0; i < points.size(); ++i) {
    PhotoPoint m;
    if (cam.ProjectToPhoto(points[i], &m) != ProjectionStatus::kOk) continue;
    if (rng != nullptr) {
      m.x += noise(*rng);
      m.y += noise(*rng);
    }
    obs.push_back({points[i], m, sigma_mm, "P" + std::to_string(i)});
  }
  return obs;
}

Eigen::Matrix3d RotationOf(const Eop& e) { return RotationMatrix(e.omega(), e.phi(), e.kappa()); }

TEST(OpkFromRotationTest, RoundTripsAndNormalises) {
  std::mt19937 rng(5);
  std::uniform_real_distribution<double> u(-7.0, 7.0);
  for (int k = 0; k < 1000; ++k) {
    const Eigen::Matrix3d m = RotationMatrix(u(rng), u(rng), u(rng));
    const Eigen::Vector3d opk = OpkFromRotation(m);
    EXPECT_LT((RotationMatrix(opk[0], opk[1], opk[2]) - m).norm(), 1e-12);
    EXPECT_LE(std::abs(opk[1]), M_PI / 2 + 1e-15);
    EXPECT_LE(std::abs(opk[0]), M_PI);
    EXPECT_LE(std::abs(opk[2]), M_PI);
  }
  // An independent route: Eigen's Euler angles of M^T (fixture), for the room cameras.
  const Rig rig = LessRigWithCameras(4);
  for (const Camera& cam : rig.cameras) {
    const Eigen::Vector3d opk = OpkFromRotation(cam.rotation());
    const Eop other = testing::EopFromRotation(cam.rotation(), cam.center());
    EXPECT_LT((RotationMatrix(other.omega(), other.phi(), other.kappa()) - cam.rotation()).norm(),
              1e-12);
    EXPECT_LT((RotationMatrix(opk[0], opk[1], opk[2]) - cam.rotation()).norm(), 1e-12);
  }
}

std::vector<Eigen::Vector3d> RoomPoints(int n, std::mt19937* rng) {
  std::vector<Eigen::Vector3d> pts;
  for (int i = 0; i < n; ++i) pts.push_back(RandomRoomPoint(rng, 0.0));
  return pts;
}

void ExpectRecovers(const Camera& truth, const ResectionResult& r, double tol_rot, double tol_m) {
  EXPECT_LT((RotationOf(r.eop) - truth.rotation()).norm(), tol_rot) << truth.name();
  const Eigen::Vector3d c(r.eop[kEopXL], r.eop[kEopYL], r.eop[kEopZL]);
  EXPECT_LT((c - truth.center()).norm(), tol_m) << truth.name();
  EXPECT_LT((c - truth.center()).norm() / truth.center().norm(), 1e-9) << truth.name();
}

class NoiseFreeResection : public ::testing::TestWithParam<int> {};

TEST_P(NoiseFreeResection, RecoversEveryRoomCamera) {
  const int n = GetParam();
  const Rig rig = LessRigWithCameras(8);
  std::mt19937 rng(11 + n);
  for (const Camera& cam : rig.cameras) {
    for (int trial = 0; trial < 5; ++trial) {
      const auto obs = Observe(cam, RoomPoints(n, &rng), 0.0035 / 2);
      ASSERT_EQ(static_cast<int>(obs.size()), n);
      Camera blind = cam;
      blind.set_eop(Eop{});  // the EOP must not be used
      const ResectionResult r = ResectCamera(blind, obs);
      ExpectRecovers(cam, r, 1e-9, 1e-7);
      EXPECT_EQ(r.redundancy, 2 * n - 6);
      ASSERT_EQ(r.residuals_mm.size(), obs.size());
      for (const auto& e : r.residuals_mm) EXPECT_LT(e.norm(), 1e-9);
      if (r.redundancy == 0) {
        EXPECT_TRUE(std::isnan(r.sigma0_hat));
      } else {
        EXPECT_LT(r.sigma0_hat, 1e-5);
      }
    }
  }
}

// 4 and 5 points: P3P start; 6 and 20: DLT start.
INSTANTIATE_TEST_SUITE_P(Points, NoiseFreeResection, ::testing::Values(4, 5, 6, 20));

TEST(ResectionTest, StereoRigFromConfig) {
  // CAM4/CAM5 of Table 4.2: phi = 1.83 and 1.65 rad lie beyond 90 degrees, so the estimate is the
  // same rotation on the other branch of omega-phi-kappa.
  const Rig rig = ReadRig(testing::ConfigPath("stereo_rig.yaml"));
  std::mt19937 rng(12);
  std::uniform_real_distribution<double> ux(146.0, 147.8), uy(245.2, 246.9), uz(350.7, 351.8);
  for (const Camera& cam : rig.cameras) {
    std::vector<Eigen::Vector3d> pts;
    for (int i = 0; i < 12; ++i) pts.push_back({ux(rng), uy(rng), uz(rng)});
    const auto obs = Observe(cam, pts, 0.0035);
    ASSERT_EQ(obs.size(), 12u);
    const ResectionResult r = ResectCamera(cam, obs);
    ExpectRecovers(cam, r, 1e-9, 1e-7);
    EXPECT_LE(std::abs(r.eop.phi()), M_PI / 2);
  }
}

TEST(ResectionTest, ThreePointsReproduceTheObservations) {
  // Three points: up to four exact solutions (P3P); any one reproduces the data.
  const Rig rig = LessRigWithCameras(4);
  std::mt19937 rng(2);
  for (const Camera& cam : rig.cameras) {
    const auto obs = Observe(cam, RoomPoints(3, &rng), 0.002);
    const ResectionResult r = ResectCamera(cam, obs);
    EXPECT_EQ(r.redundancy, 0);
    EXPECT_TRUE(std::isnan(r.sigma0_hat));
    for (const auto& e : r.residuals_mm) EXPECT_LT(e.norm(), 1e-9);
  }
}

TEST(ResectionTest, PlanarControlField) {
  // Control on the floor plane Z = 350.5 and on a wall plane X = 148.4: P3P start, no DLT.
  const Rig rig = LessRigWithCameras(4);
  std::mt19937 rng(9);
  std::uniform_real_distribution<double> ux(148.6, 151.1), uy(245.4, 248.1), uz(350.6, 352.1);
  for (int plane = 0; plane < 2; ++plane) {
    std::vector<Eigen::Vector3d> pts;
    for (int i = 0; i < 12; ++i) {
      pts.push_back(plane == 0 ? Eigen::Vector3d(ux(rng), uy(rng), 350.5)
                               : Eigen::Vector3d(149.0, uy(rng), uz(rng)));
    }
    for (const Camera& cam : rig.cameras) {
      const auto obs = Observe(cam, pts, 0.002);
      ASSERT_GE(obs.size(), 6u);
      const ResectionResult r = ResectCamera(cam, obs);
      ExpectRecovers(cam, r, 1e-9, 1e-7);
    }
  }
}

TEST(ResectionTest, MonteCarloSigmasMatchScatter) {
  const Rig rig = LessRigWithCameras(4);
  const Camera& cam = rig.cameras[1];
  std::mt19937 rng(21);
  const std::vector<Eigen::Vector3d> pts = RoomPoints(12, &rng);
  const double sigma = 0.5 * 0.0035;
  const Eigen::Vector3d opk_true = OpkFromRotation(cam.rotation());
  Eigen::Matrix<double, 6, 1> truth;
  truth << opk_true, cam.center();
  const int kReps = 2000;
  Eigen::Matrix<double, 6, 1> sum = Eigen::Matrix<double, 6, 1>::Zero(), sum2 = sum, var = sum;
  double sum_s02 = 0.0;
  for (int k = 0; k < kReps; ++k) {
    const auto obs = Observe(cam, pts, sigma, &rng);
    ASSERT_EQ(obs.size(), 12u);
    const ResectionResult r = ResectCamera(cam, obs);
    Eigen::Matrix<double, 6, 1> d;
    for (int j = 0; j < 6; ++j) d[j] = r.eop[j] - truth[j];
    for (int j = 0; j < 3; ++j) d[j] = std::remainder(d[j], 2 * M_PI);
    sum += d;
    sum2 += d.cwiseAbs2();
    var += r.covariance.diagonal();
    sum_s02 += r.sigma0_hat * r.sigma0_hat;
  }
  const Eigen::Matrix<double, 6, 1> mean = sum / kReps;
  const Eigen::Matrix<double, 6, 1> ratio =
      (sum2 / kReps - mean.cwiseAbs2()).cwiseSqrt().cwiseQuotient((var / kReps).cwiseSqrt());
  const double rms_s0 = std::sqrt(sum_s02 / kReps);
  printf("resection MC: empirical/reported std omega %.3f phi %.3f kappa %.3f XL %.3f YL %.3f "
         "ZL %.3f, RMS sigma0_hat %.3f\n",
         ratio[0], ratio[1], ratio[2], ratio[3], ratio[4], ratio[5], rms_s0);
  for (int j = 0; j < 6; ++j) {
    EXPECT_GT(ratio[j], 0.9) << EopName(j);
    EXPECT_LT(ratio[j], 1.1) << EopName(j);
  }
  EXPECT_NEAR(rms_s0, 1.0, 0.05);
}

std::string ThrowMessage(const Camera& cam, const std::vector<ResectionObservation>& obs) {
  return testing::ErrorMessage<GeometryError>([&] { ResectCamera(cam, obs); }, "GeometryError");
}

TEST(ResectionDegenerate, TooFewPoints) {
  const Rig rig = LessRigWithCameras(1);
  std::mt19937 rng(1);
  const auto obs = Observe(rig.cameras[0], RoomPoints(2, &rng), 0.002);
  const std::string msg = ThrowMessage(rig.cameras[0], obs);
  EXPECT_NE(msg.find("at least three"), std::string::npos) << msg;
  EXPECT_NE(msg.find("CAM0"), std::string::npos) << msg;
}

TEST(ResectionDegenerate, CollinearControl) {
  const Rig rig = LessRigWithCameras(1);
  std::vector<Eigen::Vector3d> pts;
  for (int i = 0; i < 8; ++i) pts.push_back({149.0 + 0.2 * i, 246.0 + 0.1 * i, 351.0 + 0.05 * i});
  const auto obs = Observe(rig.cameras[0], pts, 0.002);
  ASSERT_EQ(obs.size(), 8u);
  const std::string msg = ThrowMessage(rig.cameras[0], obs);
  EXPECT_NE(msg.find("collinear"), std::string::npos) << msg;
  EXPECT_NE(msg.find("P0, P1"), std::string::npos) << msg;
}

TEST(ResectionDegenerate, BadSigma) {
  const Rig rig = LessRigWithCameras(1);
  std::mt19937 rng(1);
  auto obs = Observe(rig.cameras[0], RoomPoints(6, &rng), 0.002);
  obs[2].sigma_mm = -1;
  EXPECT_THROW(ResectCamera(rig.cameras[0], obs), InputError);
  ResectionOptions options;
  options.less.max_iterations = 0;
  std::string error;
  EXPECT_FALSE(options.Check(&error));
  EXPECT_NE(error.find("less.max_iterations"), std::string::npos) << error;
}

TEST(ResectionDegenerate, NonConvergence) {
  const Rig rig = LessRigWithCameras(1);
  std::mt19937 rng(1);
  const auto obs = Observe(rig.cameras[0], RoomPoints(8, &rng), 0.002, &rng);
  ResectionOptions options;
  options.less.max_iterations = 1;
  options.less.tolerance_sigma = 1e-300;
  try {
    ResectCamera(rig.cameras[0], obs, options);
    FAIL() << "no GeometryError";
  } catch (const GeometryError& e) {
    EXPECT_NE(std::string(e.what()).find("did not converge"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace collinear
