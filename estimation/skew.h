// The cross-product (skew-symmetric) matrix, shared by every Jacobian that differentiates a
// rotation or a cross product: Skew(v) * w == v.cross(w).
#ifndef COLLINEAR_ESTIMATION_SKEW_H_
#define COLLINEAR_ESTIMATION_SKEW_H_

#include <Eigen/Core>

namespace collinear {

inline Eigen::Matrix3d Skew(const Eigen::Vector3d& v) {
  Eigen::Matrix3d s;
  s << 0.0, -v.z(), v.y(),  //
      v.z(), 0.0, -v.x(),   //
      -v.y(), v.x(), 0.0;
  return s;
}

}  // namespace collinear

#endif  // COLLINEAR_ESTIMATION_SKEW_H_
