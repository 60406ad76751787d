#include "estimation/network.h"

#include <cmath>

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
  // The corrected coordinates have covariance C = sigma^2 J J^T (J = d(ideal)/d(measured)), so
  // W = J^-1 / sigma satisfies W^T W = C^-1: whitening with it is whitening the measured
  // coordinates. Any square root of C^-1 gives the same objective, estimates and sigmas; this one
  // costs a closed-form 2x2 inverse (it is on the hot path of every intersection).
  double j[4];
  collinear::CorrectPhotoJacobian(camera.iop().data(), measured.x, measured.y, j);
  const double det = j[0] * j[3] - j[1] * j[2];
  if (!(std::abs(det) > 1e-12)) {
    throw GeometryError("the lens correction of camera " + camera.name() +
                        " is singular at the observation (" + std::to_string(measured.x) + ", " +
                        std::to_string(measured.y) + ") mm: outside its distortion domain");
  }
  const double s = 1.0 / (det * sigma_mm);
  Eigen::Matrix2d w;
  w << j[3] * s, -j[1] * s, -j[2] * s, j[0] * s;
  return w;
}

}  // namespace collinear
