// Space intersection by LESS (Eq. 2.19-2.21, Table 2.2): the object point seen by two or more
// oriented, calibrated cameras. Unknowns dXA, dYA, dZA; two rows per camera from the b-coefficients
// (CollinearityJacobian), weighted by the shared observation convention of network.h:
//   e = CorrectPhoto(measured) - (xo - f r/q, yo - f s/q),  whitened W e.
// No initial guess is needed: the start is the least-squares intersection of the corrected rays.
//
// The hot path is allocation-free (fixed-size Eigen): pass a result whose residuals_mm already has
// the capacity, or use the batch API.
#ifndef COLLINEAR_ESTIMATION_INTERSECTION_H_
#define COLLINEAR_ESTIMATION_INTERSECTION_H_

#include <string>
#include <vector>

#include <Eigen/Core>

#include "estimation/camera.h"
#include "estimation/network.h"
#include "estimation/types.h"

namespace collinear {

struct IntersectionObservation {
  int camera = -1;        // index into rig.cameras
  PhotoPoint measured;    // measured (distorted) photo coordinates, mm
  double sigma_mm = 0.0;  // a priori sigma of x and of y, mm (> 0)
};

struct IntersectionOptions {
  // Upper bound on LESS iterations after the linear start; reaching it is a GeometryError.
  int max_iterations = 20;
  // Converged when every component of the update is below this, m.
  double tolerance_m = 1e-9;
  // How sigma_mm becomes the weight of the corrected coordinates (network.h).
  WeightModel weight_model = WeightModel::kPropagated;
  // Near-parallel rays: when the largest angle between any two rays is below this, the depth is
  // not determined and the intersection is a GeometryError, rad.
  double min_ray_angle_rad = 1e-4;
  // Coincident cameras: perspective centres closer than this fraction of the distance to the
  // point are one station, dimensionless.
  double min_baseline_ratio = 1e-6;
  // Rank check of the 3x3 normal matrix (Jacobi-scaled pivots), dimensionless.
  double rank_tolerance = 1e-10;
  // Divergence: this many consecutive growing updates is a GeometryError.
  int max_growing_updates = 3;

  bool Check(std::string* error) const;
};

struct IntersectionResult {
  Eigen::Vector3d point = Eigen::Vector3d::Zero();  // m
  // D = sigma0^2 N^-1 with the a priori sigma0 = 1, m^2.
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
  // Estimated sqrt of the reference variance (NaN when redundancy == 0).
  double sigma0_hat = 0.0;
  int redundancy = 0;  // 2n - 3
  int iterations = 0;  // LESS iterations after the linear start
  // Per observation, in input order: corrected measured - model at the estimate, mm.
  std::vector<Eigen::Vector2d> residuals_mm;

  // D with the estimated reference variance sigma0_hat^2 N^-1 (NaN when redundancy == 0), m^2.
  Eigen::Matrix3d EstimatedCovariance() const { return sigma0_hat * sigma0_hat * covariance; }
};

// Throws GeometryError on degenerate geometry (fewer than two cameras, coincident cameras,
// near-parallel rays, a point behind a camera, divergence), naming the cameras; InputError for a
// bad camera index or sigma.
IntersectionResult IntersectPoint(const Rig& rig,
                                  const std::vector<IntersectionObservation>& obs,
                                  const IntersectionOptions& options = {});

// The same into a caller-owned result: allocation-free when result->residuals_mm has capacity for
// num_obs entries (it is resized to num_obs).
void IntersectPoint(const Rig& rig,
                    const IntersectionObservation* obs,
                    int num_obs,
                    const IntersectionOptions& options,
                    IntersectionResult* result);

// Batch: point i is observed by obs[offsets[i] .. offsets[i + 1]); offsets has one entry more than
// there are points. results is resized to the number of points and reused across calls. The first
// degenerate point throws (its index is in the message).
void IntersectPoints(const Rig& rig,
                     const std::vector<IntersectionObservation>& obs,
                     const std::vector<int>& offsets,
                     const IntersectionOptions& options,
                     std::vector<IntersectionResult>* results);

}  // namespace collinear

#endif  // COLLINEAR_ESTIMATION_INTERSECTION_H_
