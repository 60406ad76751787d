#include "estimation/network.h"

#include <Eigen/Cholesky>
#include <Eigen/LU>

#include "estimation/errors.h"

namespace collinear {

const char* WeightModelName(WeightModel model) {
  switch (model) {
    case WeightModel::kPropagated:
      return "propagated";
    case WeightModel::kIsotropic:
      return "isotropic";
  }
  return "?";
}

WeightModel WeightModelFromName(const std::string& name) {
  if (name == "propagated") return WeightModel::kPropagated;
  if (name == "isotropic") return WeightModel::kIsotropic;
  throw InputError("unknown weight model '" + name + "' (propagated or isotropic)");
}

Eigen::Matrix2d ObservationSqrtInformation(const Camera& camera,
                                           const PhotoPoint& measured,
                                           double sigma_mm,
                                           WeightModel model) {
  if (!(sigma_mm > 0.0)) {
    throw InputError("observation sigma must be positive, got " + std::to_string(sigma_mm) +
                     " mm (camera " + camera.name() + ")");
  }
  if (model == WeightModel::kIsotropic) return Eigen::Matrix2d::Identity() / sigma_mm;
  // Covariance of the corrected coordinates C = sigma^2 J J^T; W = chol(C^-1)^T so that
  // W^T W = C^-1. With J invertible, C^-1 = J^-T J^-1 / sigma^2 and W = J^-1 / sigma works too,
  // but the upper-triangular Cholesky factor keeps W unique and well conditioned.
  const Eigen::Matrix2d j = camera.CorrectPhotoJacobian(measured);
  const Eigen::Matrix2d info = (j * j.transpose()).inverse() / (sigma_mm * sigma_mm);
  const Eigen::LLT<Eigen::Matrix2d> llt(info);
  return llt.matrixU();
}

}  // namespace collinear
