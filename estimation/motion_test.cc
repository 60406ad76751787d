// Tests of the collinearity equations of motion (Eq. 4.9, 4.12, 4.13) against independent
// computations: the photo motion equals the difference of two collinearity projections; the
// h-coefficients equal Jet and numeric derivatives; exact image motions give the 3D motion at
// machine precision; Table 4.3's 553-frame line on the stereo rig accumulates < 1e-6 m.
#include "estimation/motion.h"

#include <ceres/jet.h>
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "estimation/errors.h"
#include "tests/test_support.h"

namespace collinear {
namespace {

using testing::NumericJacobian;
using testing::RoomRig;
using testing::StereoRig;

// A point in the working volume and a motion of a few centimetres in a random direction.
struct Case {
  Eigen::Vector3d point;
  Eigen::Vector3d motion;
};
std::vector<Case> Cases(int n, unsigned seed) {
  std::mt19937 rng(seed);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::vector<Case> cases;
  for (int i = 0; i < n; ++i) {
    cases.push_back(
        {Eigen::Vector3d(149.85 + 0.6 * u(rng), 246.75 + 0.6 * u(rng), 351.4 + 0.4 * u(rng)),
         Eigen::Vector3d(0.05 * u(rng), 0.05 * u(rng), 0.05 * u(rng))});
  }
  return cases;
}

TEST(MotionTest, PhotoMotionIsTheDifferenceOfTwoProjectionsForDoubleAndJet) {
  using J = ceres::Jet<double, 3>;
  for (const Camera& cam : testing::AllRigCameras()) {
    for (const Case& c : Cases(50, 1)) {
      Eigen::Vector3d point = c.point;
      if (cam.name() == "CAM4" || cam.name() == "CAM5") point += Eigen::Vector3d(-3.0, -0.5, 0.0);
      const Eigen::Vector3d moved = point + c.motion;
      double x0[2], x1[2], dot[2];
      ASSERT_TRUE(ProjectIdeal(cam.iop().data(), cam.eop().data(), point.data(), x0)) << cam.name();
      ASSERT_TRUE(ProjectIdeal(cam.iop().data(), cam.eop().data(), moved.data(), x1));
      ASSERT_TRUE(PhotoMotion(cam.iop().data(), cam.eop().data(), cam.rotation(), point.data(),
                              c.motion.data(), dot));
      EXPECT_NEAR(dot[0], x1[0] - x0[0], 1e-13) << cam.name();
      EXPECT_NEAR(dot[1], x1[1] - x0[1], 1e-13) << cam.name();
      // Jet instantiation: same value, and its derivative in the motion is the h-coefficients.
      J iop[kNumIop], eop[kNumEop], p[3], mo[3], dj[2];
      for (int i = 0; i < kNumIop; ++i) iop[i] = J(cam.iop()[i]);
      for (int i = 0; i < kNumEop; ++i) eop[i] = J(cam.eop()[i]);
      for (int i = 0; i < 3; ++i) {
        p[i] = J(point[i]);
        mo[i] = J(c.motion[i], i);
      }
      const Eigen::Matrix<J, 3, 3> m = RotationMatrix(eop[0], eop[1], eop[2]);
      ASSERT_TRUE(PhotoMotion(iop, eop, m, p, mo, dj));
      EXPECT_NEAR(dj[0].a, dot[0], 1e-15);
      double h[6];
      ASSERT_TRUE(MotionJacobian(cam.iop().data(), cam.eop().data(), cam.rotation(), point.data(),
                                 c.motion.data(), h));
      for (int r = 0; r < 2; ++r) {
        for (int k = 0; k < 3; ++k) {
          EXPECT_NEAR(h[3 * r + k], dj[r].v[k], 1e-12 * std::max(1.0, std::abs(h[3 * r + k])))
              << cam.name();
        }
      }
      J hj[6];
      ASSERT_TRUE(MotionJacobian(iop, eop, m, p, mo, hj));
      for (int k = 0; k < 6; ++k) EXPECT_NEAR(hj[k].a, h[k], 1e-15 * std::max(1.0, std::abs(h[k])));
    }
  }
}

TEST(MotionTest, HCoefficientsMatchCentralDifferences) {
  for (const Camera& cam : RoomRig().cameras) {
    for (const Case& c : Cases(30, 2)) {
      double h[6];
      ASSERT_TRUE(MotionJacobian(cam.iop().data(), cam.eop().data(), cam.rotation(), c.point.data(),
                                 c.motion.data(), h));
      const Eigen::MatrixXd numeric = NumericJacobian(
          [&](const Eigen::VectorXd& motion) {
            double dot[2] = {0.0, 0.0};
            EXPECT_TRUE(PhotoMotion(cam.iop().data(), cam.eop().data(), cam.rotation(),
                                    c.point.data(), motion.data(), dot));
            return Eigen::Vector2d(dot[0], dot[1]).eval();
          },
          Eigen::Vector3d(c.motion), 1e-7);
      for (int r = 0; r < 2; ++r) {
        for (int k = 0; k < 3; ++k) EXPECT_NEAR(h[3 * r + k], numeric(r, k), 1e-7) << cam.name();
      }
      // At zero motion the h-coefficients are the b-coefficients of the object point (Eq. 2.12).
      const double zero[3] = {0, 0, 0};
      double b[6];
      ASSERT_TRUE(MotionJacobian(cam.iop().data(), cam.eop().data(), cam.rotation(), c.point.data(),
                                 zero, h));
      ASSERT_TRUE(CollinearityJacobian(cam.iop().data(), cam.eop().data(), cam.rotation(),
                                       c.point.data(), static_cast<double*>(nullptr), b));
      for (int k = 0; k < 6; ++k) EXPECT_NEAR(h[k], b[k], 1e-13);
    }
  }
}

TEST(MotionTest, BehindTheCameraIsRejected) {
  const Camera cam = RoomRig().cameras[0];
  const Eigen::Vector3d axis = cam.rotation().transpose() * Eigen::Vector3d(0, 0, -1);
  const Eigen::Vector3d point = cam.center() + 0.5 * axis;
  const Eigen::Vector3d motion = -1.0 * axis;  // ends behind the camera
  double dot[2], h[6];
  EXPECT_FALSE(PhotoMotion(cam.iop().data(), cam.eop().data(), cam.rotation(), point.data(),
                           motion.data(), dot));
  EXPECT_FALSE(MotionJacobian(cam.iop().data(), cam.eop().data(), cam.rotation(), point.data(),
                              motion.data(), h));
}

// Exact ideal photo motions from the projections of the two positions.
std::vector<MotionObservation> ExactObservations(const Rig& rig,
                                                 const Eigen::Vector3d& point,
                                                 const Eigen::Vector3d& motion) {
  std::vector<MotionObservation> obs;
  for (size_t c = 0; c < rig.cameras.size(); ++c) {
    const Camera& cam = rig.cameras[c];
    PixelPoint p0, p1;
    EXPECT_EQ(cam.ProjectToPixel(point, &p0), ProjectionStatus::kOk);
    EXPECT_EQ(cam.ProjectToPixel(point + motion, &p1), ProjectionStatus::kOk);
    MotionObservation o;
    o.camera = static_cast<int>(c);
    o.xy_dot_mm = IdealPhotoMotion(cam, p0, p1);
    o.sigma_mm = 0.0035;
    obs.push_back(o);
  }
  return obs;
}

TEST(MotionTest, ExactImageMotionsRecoverTheMotionAtMachinePrecision) {
  for (const Rig& rig : {RoomRig(), StereoRig()}) {
    for (const Case& c : Cases(40, 3)) {
      Eigen::Vector3d point = c.point;
      if (rig.cameras.size() == 2) point += Eigen::Vector3d(-3.0, -0.5, 0.0);
      // With 2, 3 and 4 cameras.
      for (size_t n = 2; n <= rig.cameras.size(); ++n) {
        std::vector<MotionObservation> obs = ExactObservations(rig, point, c.motion);
        obs.resize(n);
        const MotionIntersectionResult r = IntersectMotion(rig, point, obs);
        EXPECT_TRUE(r.converged);
        EXPECT_LT((r.motion_m - c.motion).norm(), 1e-12) << n << " cameras";
        EXPECT_EQ(r.redundancy, 2 * static_cast<int>(n) - 3);
        EXPECT_LT(r.sigma0_hat, 1e-8);  // residuals at rounding level, in units of 1 px
        EXPECT_LE(r.iterations, 6);
        for (const Eigen::Vector2d& e : r.residuals_mm) EXPECT_LT(e.norm(), 1e-12);
      }
    }
  }
}

TEST(MotionTest, DispersionMatchesTheScatterOfNoisySolutions) {
  const Rig rig = RoomRig();
  const Eigen::Vector3d point(149.85, 246.75, 351.4), motion(0.01, -0.02, 0.005);
  const std::vector<MotionObservation> exact = ExactObservations(rig, point, motion);
  std::mt19937 rng(9);
  const double sigma_mm = 0.2 * 0.0035;  // 0.2 px
  std::normal_distribution<double> noise(0.0, sigma_mm);
  const int kTrials = 2000;
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  Eigen::Matrix3d reported = Eigen::Matrix3d::Zero();
  double sigma0_sq = 0.0;
  for (int t = 0; t < kTrials; ++t) {
    std::vector<MotionObservation> obs = exact;
    for (MotionObservation& o : obs) {
      o.xy_dot_mm.x += noise(rng);
      o.xy_dot_mm.y += noise(rng);
      o.sigma_mm = sigma_mm;
    }
    const MotionIntersectionResult r = IntersectMotion(rig, point, obs);
    const Eigen::Vector3d e = r.motion_m - motion;
    scatter += e * e.transpose() / kTrials;
    reported = r.covariance_m2;
    sigma0_sq += r.sigma0_hat * r.sigma0_hat / kTrials;
  }
  for (int k = 0; k < 3; ++k) {
    EXPECT_NEAR(std::sqrt(scatter(k, k) / reported(k, k)), 1.0, 0.06) << k;
  }
  EXPECT_NEAR(std::sqrt(sigma0_sq), 1.0, 0.05);
}

TEST(MotionTest, DegenerateInputIsReported) {
  const Rig rig = StereoRig();
  const Eigen::Vector3d point(146.7, 246.2, 351.5), motion(0.01, 0.0, 0.0);
  std::vector<MotionObservation> obs = ExactObservations(rig, point, motion);
  // One camera: two equations for three unknowns.
  EXPECT_THROW(IntersectMotion(rig, point, {obs[0]}), GeometryError);
  // The same camera twice is still one camera.
  EXPECT_THROW(IntersectMotion(rig, point, {obs[0], obs[0]}), GeometryError);
  std::vector<MotionObservation> bad = obs;
  bad[1].camera = 7;
  EXPECT_THROW(IntersectMotion(rig, point, bad), InputError);
  bad = obs;
  bad[0].sigma_mm = 0.0;
  EXPECT_THROW(IntersectMotion(rig, point, bad), InputError);
  bad = obs;
  bad[0].xy_dot_mm.x = std::nan("");
  EXPECT_THROW(IntersectMotion(rig, point, bad), InputError);
  // Two coincident cameras: their rows are identical, the normal matrix is singular.
  Rig twins;
  twins.cameras = {rig.cameras[0], rig.cameras[0]};
  twins.cameras[1].set_name("CAM4b");
  EXPECT_THROW(IntersectMotion(twins, point, ExactObservations(twins, point, motion)),
               GeometryError);
  // Behind a camera.
  EXPECT_THROW(IntersectMotion(rig, Eigen::Vector3d(152.0, 246.0, 351.0), obs), GeometryError);
  MotionIntersectionOptions options;
  options.max_iterations = 0;
  std::string error;
  EXPECT_FALSE(options.Check(&error));
  EXPECT_NE(error.find("max_iterations"), std::string::npos);
  EXPECT_THROW(IntersectMotion(rig, point, obs, options), InputError);
}

// Table 4.3: 553 frames on the stereo rig from (140.0, 249.0, 352.0) to (144.0, 245.5, 350.5).
TEST(MotionTest, Table43LineAccumulatesLessThanOneMicrometre) {
  MotionSimOptions options;
  const std::vector<MotionSimFrame> frames = SimulateLineMotion(StereoRig(), options);
  ASSERT_EQ(frames.size(), 553u);
  EXPECT_EQ(frames.front().position_error_m, 0.0);
  double travelled = 0.0, max_motion_error = 0.0;
  for (size_t k = 1; k < frames.size(); ++k) {
    EXPECT_EQ(frames[k].frame, static_cast<int>(k));
    EXPECT_EQ(frames[k].n_cameras, 2);
    travelled += frames[k].motion_true_m.norm();
    max_motion_error = std::max(max_motion_error, frames[k].motion_error_m);
  }
  EXPECT_NEAR(travelled, 5.523, 5e-4);
  EXPECT_NEAR((frames.back().position_true_m - Eigen::Vector3d(144.0, 245.5, 350.5)).norm(), 0.0,
              1e-12);
  EXPECT_LT(max_motion_error, 1e-12);
  EXPECT_LT(frames.back().position_error_m, 1e-6);
  std::printf("Table 4.3, exact: max motion error %.3g m, final position error %.3g m\n",
              max_motion_error, frames.back().position_error_m);
}

TEST(MotionTest, NoisyImageMotionsGiveGrowingPositionError) {
  MotionSimOptions options;
  options.noise_px = 0.05;
  options.seed = 4;
  const std::vector<MotionSimFrame> frames = SimulateLineMotion(StereoRig(), options);
  ASSERT_EQ(frames.size(), 553u);
  // The per-frame motion errors scatter as the reported dispersion says (0.05 px is about
  // 0.3 mm across the line of sight at 5-9 m, and 13 times that in depth with a 0.71 m base).
  double mean_sq = 0.0, mean_trace = 0.0;
  for (size_t k = 1; k < frames.size(); ++k) {
    mean_sq += std::pow(frames[k].motion_error_m, 2) / 552;
    mean_trace += frames[k].motion_covariance_m2.trace() / 552;
  }
  EXPECT_NEAR(std::sqrt(mean_sq / mean_trace), 1.0, 0.1);
  EXPECT_GT(std::sqrt(mean_sq), 1e-3);
  EXPECT_LT(std::sqrt(mean_sq), 1e-2);
  // Accumulated like a random walk: about sqrt(k) times the per-frame error.
  EXPECT_GT(frames[100].position_error_m, 0.0);
  EXPECT_LT(frames.back().position_error_m, 4 * std::sqrt(552 * mean_sq));
  // Same seed, same run.
  const std::vector<MotionSimFrame> again = SimulateLineMotion(StereoRig(), options);
  EXPECT_EQ(again.back().position_est_m, frames.back().position_est_m);
  std::printf("Table 4.3, 0.05 px: rms motion error %.3g m, final position error %.3g m\n",
              std::sqrt(mean_sq), frames.back().position_error_m);
}

}  // namespace
}  // namespace collinear
