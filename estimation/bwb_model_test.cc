// The BWB centre model (bwb_model.h) on the room rig: Jacobians against ceres::Jet and central
// differences, exact recovery of the centre from pixels made by an independent construction of
// the apparent point, the covariance against Monte Carlo scatter, and the axis from 2D angles.
#include "estimation/bwb_model.h"

#include <ceres/jet.h>
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <random>

#include "estimation/errors.h"
#include "estimation/rig_io.h"
#include "tests/test_support.h"

namespace collinear {
namespace {

const Eigen::Vector3d kCentre(149.8, 246.7, 351.3);

Eigen::Vector3d Axis() { return Eigen::Vector3d(-0.8, -0.5, 0.3).normalized(); }

Rig RoomRig() { return ReadRig(testing::ConfigPath("room_rig.yaml")); }

// The apparent point built independently of ApparentBwbCentre: from the angle theta between
// the axis and the viewing ray, the point off the centre by k r towards the camera inside the
// plane of the axis and the camera, perpendicular to the axis.
Eigen::Vector3d ApparentByAngles(const Eigen::Vector3d& c, const Eigen::Vector3d& a,
                                 const Eigen::Vector3d& o, double offset_m) {
  const Eigen::Vector3d v = (o - c).normalized();
  const double theta = std::acos(v.dot(a));
  // v = cos(theta) a + sin(theta) n
  const Eigen::Vector3d n = (v - std::cos(theta) * a) / std::sin(theta);
  return c + offset_m * n;
}

TEST(BwbModelTest, ApparentCentreIsPerpendicularToTheAxisTowardsTheCamera) {
  const Rig rig = RoomRig();
  for (const Camera& cam : rig.cameras) {
    const Eigen::Vector3d x = ApparentBwbCentre(kCentre, Axis(), cam.center(), 0.02, nullptr);
    EXPECT_NEAR((x - kCentre).norm(), 0.02, 1e-12);
    EXPECT_NEAR((x - kCentre).dot(Axis()), 0.0, 1e-12);
    EXPECT_GT((x - kCentre).dot(cam.center() - kCentre), 0.0);
    EXPECT_LT((x - ApparentByAngles(kCentre, Axis(), cam.center(), 0.02)).norm(), 1e-12);
    // The axis' sign does not matter.
    EXPECT_LT((x - ApparentBwbCentre(kCentre, Eigen::Vector3d(-Axis()), cam.center(), 0.02,
                                     nullptr))
                  .norm(),
              1e-12);
  }
}

TEST(BwbModelTest, AnalyticJacobianMatchesJetAndNumeric) {
  const Rig rig = RoomRig();
  using Jet3 = ceres::Jet<double, 3>;
  for (const Camera& cam : rig.cameras) {
    Eigen::Matrix3d analytic;
    ApparentBwbCentre(kCentre, Axis(), cam.center(), 0.0196, &analytic);
    Eigen::Matrix<Jet3, 3, 1> cj;
    for (int i = 0; i < 3; ++i) cj[i] = Jet3(kCentre[i], i);
    const Eigen::Matrix<Jet3, 3, 1> aj = Axis().cast<Jet3>();
    const Eigen::Matrix<Jet3, 3, 1> xj = ApparentBwbCentre<Jet3>(cj, aj, cam.center(), 0.0196);
    const Eigen::Vector3d xd = ApparentBwbCentre<double>(kCentre, Axis(), cam.center(), 0.0196);
    for (int r = 0; r < 3; ++r) {
      EXPECT_NEAR(xj[r].a, xd[r], 1e-12);
      for (int c = 0; c < 3; ++c) EXPECT_NEAR(xj[r].v[c], analytic(r, c), 1e-12) << cam.name();
    }
    const Eigen::MatrixXd numeric = testing::NumericJacobian(
        [&](const Eigen::VectorXd& c) -> Eigen::VectorXd {
          return ApparentBwbCentre(Eigen::Vector3d(c), Axis(), cam.center(), 0.0196, nullptr);
        },
        kCentre);
    EXPECT_LT((numeric - analytic).cwiseAbs().maxCoeff(), 1e-6) << cam.name();
    // The 2x3 photo Jacobian of the observation model.
    BwbModelOptions opt;
    Eigen::Vector2d ideal;
    Eigen::Matrix<double, 2, 3> j;
    ASSERT_TRUE(PredictBwbIdealPhoto(cam, kCentre, Axis(), opt, &ideal, &j));
    const Eigen::MatrixXd nj = testing::NumericJacobian(
        [&](const Eigen::VectorXd& c) -> Eigen::VectorXd {
          Eigen::Vector2d p;
          EXPECT_TRUE(PredictBwbIdealPhoto(cam, Eigen::Vector3d(c), Axis(), opt, &p));
          return p;
        },
        kCentre);
    EXPECT_LT((nj - j).cwiseAbs().maxCoeff(), 1e-5 * j.cwiseAbs().maxCoeff()) << cam.name();
  }
}

std::vector<IntersectionObservation> ModelObservations(const Rig& rig, const Eigen::Vector3d& c,
                                                       const Eigen::Vector3d& a, double offset_m,
                                                       double sigma_px) {
  std::vector<IntersectionObservation> obs;
  for (int k = 0; k < static_cast<int>(rig.cameras.size()); ++k) {
    const Camera& cam = rig.cameras[k];
    PixelPoint px;
    EXPECT_EQ(cam.ProjectToPixel(ApparentByAngles(c, a, cam.center(), offset_m), &px),
              ProjectionStatus::kOk);
    obs.push_back({k, cam.PixelToPhoto(px), sigma_px * cam.pixel_size_mm()});
  }
  return obs;
}

TEST(BwbModelTest, RecoversTheCentreExactlyWhereThePlainIntersectionIsOff) {
  const Rig rig = RoomRig();
  BwbModelOptions opt;
  opt.k = 0.8;
  for (const Eigen::Vector3d& c : {kCentre, Eigen::Vector3d(150.3, 247.5, 351.9)}) {
    const auto obs = ModelObservations(rig, c, Axis(), opt.offset_m(), 0.3);
    const IntersectionResult plain = IntersectPoint(rig, obs);
    const IntersectionResult model = IntersectBwbCentre(rig, obs, Axis(), opt);
    EXPECT_LT((model.point - c).norm(), 1e-9);
    EXPECT_LT(model.sigma0_hat, 1e-5);
    EXPECT_EQ(model.redundancy, 5);
    // Without the model the centre is off by millimetres (k r = 20 mm towards each camera; the
    // part along the viewing rays does not move the images).
    EXPECT_GT((plain.point - c).norm(), 2e-3);
    // Two cameras (redundancy 1) also recover it.
    const std::vector<IntersectionObservation> two = {obs[0], obs[2]};
    EXPECT_LT((IntersectBwbCentre(rig, two, Axis(), opt).point - c).norm(), 1e-9);
  }
}

// Noise along and across each camera's projected axis with the model's sigmas: the scatter of
// the estimates matches the reported covariance, and sigma0 is 1.
TEST(BwbModelTest, CovarianceMatchesMonteCarloScatter) {
  const Rig rig = RoomRig();
  BwbModelOptions opt;  // along 0.37, across 1.37 of sigma_px
  const double sigma_px = 0.3;
  const auto clean = ModelObservations(rig, kCentre, Axis(), opt.offset_m(), sigma_px);
  const Eigen::Matrix3d predicted = IntersectBwbCentre(rig, clean, Axis(), opt).covariance;
  std::mt19937 rng(7);
  std::normal_distribution<double> noise(0.0, sigma_px);
  const int trials = 2000;
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  double sum_s0 = 0.0;
  for (int t = 0; t < trials; ++t) {
    auto obs = clean;
    for (IntersectionObservation& o : obs) {
      const Camera& cam = rig.cameras[o.camera];
      PixelPoint p0, p1;
      const Eigen::Vector3d x = ApparentByAngles(kCentre, Axis(), cam.center(), opt.offset_m());
      cam.ProjectToPixel(x, &p0);
      cam.ProjectToPixel(x + 0.01 * Axis(), &p1);
      const Eigen::Vector2d u = Eigen::Vector2d(p1.c - p0.c, p1.r - p0.r).normalized();
      const Eigen::Vector2d d = opt.along_sigma_scale * noise(rng) * u +
                                opt.across_sigma_scale * noise(rng) * Eigen::Vector2d(-u.y(), u.x());
      PixelPoint px = cam.PhotoToPixel(o.measured);
      px.c += d.x();
      px.r += d.y();
      o.measured = cam.PixelToPhoto(px);
    }
    const IntersectionResult r = IntersectBwbCentre(rig, obs, Axis(), opt);
    const Eigen::Vector3d e = r.point - kCentre;
    scatter += e * e.transpose() / trials;
    sum_s0 += r.sigma0_hat * r.sigma0_hat;
  }
  for (int i = 0; i < 3; ++i) {
    const double ratio = std::sqrt(scatter(i, i) / predicted(i, i));
    EXPECT_NEAR(ratio, 1.0, 0.06) << "axis " << i;
  }
  EXPECT_NEAR(std::sqrt(sum_s0 / trials), 1.0, 0.05);
}

TEST(BwbModelTest, AxisFromTwoDimensionalAngles) {
  const Rig rig = RoomRig();
  std::vector<BwbAxisObservation> obs;
  for (int k = 0; k < static_cast<int>(rig.cameras.size()); ++k) {
    const Camera& cam = rig.cameras[k];
    PixelPoint p0, p1;
    ASSERT_EQ(cam.ProjectToPixel(kCentre, &p0), ProjectionStatus::kOk);
    ASSERT_EQ(cam.ProjectToPixel(kCentre + 0.01 * Axis(), &p1), ProjectionStatus::kOk);
    // Angle of the axis in [0, 180), as the template bank reports it.
    double deg = std::atan2(p1.r - p0.r, p1.c - p0.c) * 180.0 / M_PI;
    deg = std::fmod(deg + 360.0, 180.0);
    obs.push_back({k, p0, deg});
  }
  std::string why;
  const std::optional<Eigen::Vector3d> a = EstimateBwbAxis(rig, obs, TipOptions(), &why);
  ASSERT_TRUE(a.has_value()) << why;
  // The 2D line is extended 50 px along the 10 mm chord's direction, which the lens bends a
  // little: 2.3e-4 rad measured.
  EXPECT_LT(std::acos(std::min(1.0, std::abs(a->dot(Axis())))), 1e-3);
  // One camera does not define it.
  EXPECT_FALSE(EstimateBwbAxis(rig, {obs[0]}, TipOptions(), &why).has_value());
  EXPECT_NE(why.find("at least two"), std::string::npos) << why;
}

TEST(BwbModelTest, BadInput) {
  const Rig rig = RoomRig();
  BwbModelOptions opt;
  const auto obs = ModelObservations(rig, kCentre, Axis(), opt.offset_m(), 0.3);
  EXPECT_THROW(IntersectBwbCentre(rig, obs, 2.0 * Axis(), opt), InputError);
  EXPECT_THROW(IntersectBwbCentre(rig, {obs[1]}, Axis(), opt), GeometryError);
  BwbModelOptions bad;
  bad.radius_m = 0.0;
  std::string error;
  EXPECT_FALSE(bad.Check(&error));
  EXPECT_NE(error.find("radius_m"), std::string::npos);
  EXPECT_THROW(IntersectBwbCentre(rig, obs, Axis(), bad), InputError);
}

}  // namespace
}  // namespace collinear
