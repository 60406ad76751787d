#include <ceres/version.h>
#include <opencv2/core/version.hpp>

#include <Eigen/Core>
#include <iostream>

#include "apps/mains.h"

namespace collinear {
namespace apps {

int VersionMain() {
  std::cout << "collinear 0.1.0\n"
            << "  Ceres " << CERES_VERSION_STRING << "\n"
            << "  Eigen " << EIGEN_WORLD_VERSION << "." << EIGEN_MAJOR_VERSION << "."
            << EIGEN_MINOR_VERSION << "\n"
            << "  OpenCV " << CV_VERSION << "\n";
  return 0;
}

}  // namespace apps
}  // namespace collinear
