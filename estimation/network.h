// Scene data for adjustments: photos, object points, image observations. Knows nothing of Ceres
// or of the LESS solvers; both solve the same Network with the same residual and weights, so that
// their estimates and sigmas agree.
//
// The residual of one observation (Eq. 2.18), in mm of the photo plane:
//   e = CorrectPhoto(measured; iop) - (xo - f r/q, yo - f s/q)
// weighted by a constant 2x2 square-root information W (see ObservationSqrtInformation):
//   whitened residual = W e.
#ifndef COLLINEAR_ESTIMATION_NETWORK_H_
#define COLLINEAR_ESTIMATION_NETWORK_H_

#include <string>
#include <vector>

#include <Eigen/Core>

#include "estimation/camera.h"

namespace collinear {

// How the a priori sigma of a measured photo coordinate becomes the weight of the corrected
// coordinate that enters the residual.
enum class WeightModel {
  // W = (J sigma^2 J^T)^(-1/2) with J = d(ideal)/d(measured) at the measured point: the sigma
  // applies to the measured (distorted) coordinates, rigorously to first order. Default.
  kPropagated,
  // W = I / sigma: the sigma applies to the corrected coordinates directly (the convention of
  // PhotoModeler and DBAT).
  kIsotropic,
};
const char* WeightModelName(WeightModel model);  // "propagated", "isotropic"
// Throws InputError for an unknown name.
WeightModel WeightModelFromName(const std::string& name);

// The constant square-root information of one observation under the camera's current IOP.
Eigen::Matrix2d ObservationSqrtInformation(const Camera& camera,
                                           const PhotoPoint& measured,
                                           double sigma_mm,
                                           WeightModel model);

struct NetworkPoint {
  enum class Kind {
    kUnknown,          // tie/object point, estimated freely
    kFixedControl,     // control point held at xyz
    kWeightedControl,  // control point with a prior xyz +- sigma_m
  };
  std::string name;
  Eigen::Vector3d xyz = Eigen::Vector3d::Zero();      // m (initial value for kUnknown)
  Kind kind = Kind::kUnknown;
  Eigen::Vector3d sigma_m = Eigen::Vector3d::Zero();  // a priori sigmas of X, Y, Z for kWeightedControl
};

struct NetworkObservation {
  int photo = -1;           // index into Network::photos
  int point = -1;           // index into Network::points
  PhotoPoint measured;      // measured photo coordinates, mm
  double sigma_mm = 0.0;    // a priori sigma of x and of y, mm
  int64_t frame = -1;       // frame of a time series, -1 when none
  int source_line = 0;      // line of the observations file, for messages (0 when synthetic)
};

struct Network {
  // One Camera per photo: its IOP, EOP (initial values) and image geometry.
  std::vector<Camera> photos;
  // For each photo, the physical camera it was taken with: photos with the same group share one
  // set of IOP in a self-calibration. Empty means every photo is its own group.
  std::vector<int> photo_camera_group;
  std::vector<NetworkPoint> points;
  std::vector<NetworkObservation> observations;
  WeightModel weight_model = WeightModel::kPropagated;

  int CameraGroup(int photo) const {
    return photo_camera_group.empty() ? photo : photo_camera_group[photo];
  }
};

}  // namespace collinear

#endif  // COLLINEAR_ESTIMATION_NETWORK_H_
