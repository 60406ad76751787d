// The shared observation weights: W^T W must be the inverse covariance of the corrected
// coordinates, sigma^2 J J^T, with J computed independently here by central differences.
#include <gtest/gtest.h>

#include <Eigen/LU>

#include "estimation/errors.h"
#include "estimation/network.h"
#include "estimation/rig_io.h"
#include "tests/test_support.h"

namespace collinear {
namespace {

TEST(ObservationSqrtInformation, IsASquareRootOfTheCorrectedCoordinatesInformation) {
  for (const char* rig_name : {"room_rig.yaml", "stereo_rig.yaml"}) {
    const Rig rig = ReadRig(testing::ConfigPath(rig_name));
    for (const Camera& cam : rig.cameras) {
      for (const PhotoPoint m : {PhotoPoint{0.0, 0.0}, PhotoPoint{2.1, -1.5}, PhotoPoint{-1.9, 1.2}}) {
        const double sigma = 0.0035;
        const auto f = [&](const Eigen::VectorXd& x) {
          const PhotoPoint ideal = cam.CorrectPhoto({x[0], x[1]});
          return Eigen::VectorXd(Eigen::Vector2d(ideal.x, ideal.y));
        };
        const Eigen::Matrix2d j = testing::NumericJacobian(f, Eigen::Vector2d(m.x, m.y), 1e-6);
        const Eigen::Matrix2d info = (sigma * sigma * j * j.transpose()).inverse();
        const Eigen::Matrix2d w =
            ObservationSqrtInformation(cam, m, sigma, WeightModel::kPropagated);
        EXPECT_LT(((w.transpose() * w - info).norm()) / info.norm(), 1e-8) << cam.name();
        const Eigen::Matrix2d iso = ObservationSqrtInformation(cam, m, sigma, WeightModel::kIsotropic);
        EXPECT_NEAR((iso - Eigen::Matrix2d::Identity() / sigma).norm(), 0.0, 1e-9);
      }
    }
  }
  const Rig rig = ReadRig(testing::ConfigPath("room_rig.yaml"));
  EXPECT_THROW(ObservationSqrtInformation(rig.cameras[0], {0, 0}, 0.0, WeightModel::kPropagated),
               InputError);
  EXPECT_EQ(WeightModelFromName("isotropic"), WeightModel::kIsotropic);
  EXPECT_STREQ(WeightModelName(WeightModel::kPropagated), "propagated");
  EXPECT_THROW(WeightModelFromName("nope"), InputError);
}

}  // namespace
}  // namespace collinear
