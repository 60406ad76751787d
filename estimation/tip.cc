#include "estimation/tip.h"

#include <cmath>

#include <Eigen/Geometry>
#include <Eigen/SVD>

#include "estimation/errors.h"

namespace collinear {

bool TipOptions::Check(std::string* error) const {
  if (!(bit_length_m > 0.0)) {
    *error = "bit_length_m must be > 0";
    return false;
  }
  if (!(min_plane_angle_ratio > 0.0 && min_plane_angle_ratio < 1.0)) {
    *error = "min_plane_angle_ratio must be in (0, 1)";
    return false;
  }
  if (!(min_image_length_px > 0.0)) {
    *error = "min_image_length_px must be > 0";
    return false;
  }
  return true;
}

namespace {

struct Plane {
  Eigen::Vector3d normal;  // unit
  int camera;
};

// The direction from the stacked plane normals (least-squares null vector) and the
// middle/largest singular value ratio that says how well it is determined.
Eigen::Vector3d NullDirection(const std::vector<Plane>& planes, double* ratio) {
  Eigen::MatrixXd a(planes.size(), 3);
  for (size_t i = 0; i < planes.size(); ++i) a.row(i) = planes[i].normal.transpose();
  Eigen::JacobiSVD<Eigen::MatrixXd> svd(a, Eigen::ComputeFullV);
  const Eigen::VectorXd s = svd.singularValues();
  *ratio = s.size() >= 2 && s[0] > 0.0 ? s[1] / s[0] : 0.0;
  return svd.matrixV().col(2);
}

std::vector<Plane> Planes(const Rig& rig,
                          const std::vector<BitObservation>& obs,
                          double min_length_px) {
  std::vector<Plane> planes;
  for (const BitObservation& o : obs) {
    const double len = std::hypot(o.along.c - o.bwb.c, o.along.r - o.bwb.r);
    if (len < min_length_px) continue;
    const Camera& cam = rig.cameras.at(o.camera);
    const Eigen::Vector3d n = cam.RayDirection(o.bwb).cross(cam.RayDirection(o.along));
    if (n.norm() < 1e-12) continue;
    planes.push_back({n.normalized(), o.camera});
  }
  return planes;
}

// Orients d to point the way the bit points in the images: the projection of X + L d must lie on
// the side of `along` in the majority (weighted by image length) of the cameras.
Eigen::Vector3d Orient(const Rig& rig,
                       const Eigen::Vector3d& x,
                       Eigen::Vector3d d,
                       double length_m,
                       const std::vector<BitObservation>& obs) {
  double vote = 0.0;
  for (const BitObservation& o : obs) {
    PixelPoint p;
    if (rig.cameras.at(o.camera).ProjectToPixel(x + length_m * d, &p) != ProjectionStatus::kOk) {
      continue;
    }
    vote += (p.c - o.bwb.c) * (o.along.c - o.bwb.c) + (p.r - o.bwb.r) * (o.along.r - o.bwb.r);
  }
  return vote < 0.0 ? Eigen::Vector3d(-d) : d;
}

}  // namespace

Eigen::Vector3d EstimateBitDirection(const Rig& rig,
                                     const Eigen::Vector3d& bwb_center,
                                     const std::vector<BitObservation>& observations,
                                     const TipOptions& options) {
  std::string error;
  if (!options.Check(&error)) throw InputError("", 0, "tip options", error);
  const std::vector<Plane> planes = Planes(rig, observations, options.min_image_length_px);
  if (planes.size() < 2) {
    throw GeometryError("the drill-bit tip needs the bit's direction in at least two cameras; " +
                        std::to_string(planes.size()) + " usable");
  }
  double ratio;
  const Eigen::Vector3d d0 = Orient(rig, bwb_center, NullDirection(planes, &ratio),
                                    options.bit_length_m, observations);
  if (ratio < options.min_plane_angle_ratio) {
    std::string names;
    for (const Plane& p : planes) names += (names.empty() ? "" : ", ") + rig.cameras[p.camera].name();
    throw GeometryError("the bit's back-projected planes from " + names +
                        " are nearly parallel (the bit lies in an epipolar plane): its direction "
                        "is not determined");
  }
  return d0;
}

TipResult EstimateTip(const Rig& rig,
                      const Eigen::Vector3d& bwb_center,
                      const Eigen::Matrix3d& bwb_covariance,
                      const std::vector<BitObservation>& observations,
                      const TipOptions& options) {
  const Eigen::Vector3d d0 = EstimateBitDirection(rig, bwb_center, observations, options);
  TipResult result;
  result.direction = d0;
  result.tip = bwb_center + options.bit_length_m * d0;
  result.num_cameras =
      static_cast<int>(Planes(rig, observations, options.min_image_length_px).size());
  // Covariance of d by central differences over every pixel coordinate, each perturbed by its
  // sigma: C_d = sum_k (dd/du_k sigma_k)(dd/du_k sigma_k)^T.
  Eigen::Matrix3d cov_d = Eigen::Matrix3d::Zero();
  std::vector<BitObservation> perturbed = observations;
  for (size_t i = 0; i < observations.size(); ++i) {
    for (int k = 0; k < 4; ++k) {
      const double h = 1e-3 * observations[i].sigma_px;
      Eigen::Vector3d dpm[2];
      for (int sgn = 0; sgn < 2; ++sgn) {
        perturbed[i] = observations[i];
        double* coord = k == 0   ? &perturbed[i].bwb.c
                        : k == 1 ? &perturbed[i].bwb.r
                        : k == 2 ? &perturbed[i].along.c
                                 : &perturbed[i].along.r;
        *coord += sgn == 0 ? h : -h;
        double unused;
        const std::vector<Plane> p = Planes(rig, perturbed, options.min_image_length_px);
        Eigen::Vector3d d = p.size() >= 2 ? NullDirection(p, &unused) : d0;
        if (d.dot(d0) < 0.0) d = -d;
        dpm[sgn] = d;
      }
      perturbed[i] = observations[i];
      const Eigen::Vector3d col = (dpm[0] - dpm[1]) / (2.0 * h) * observations[i].sigma_px;
      cov_d += col * col.transpose();
    }
  }
  result.covariance = bwb_covariance + options.bit_length_m * options.bit_length_m * cov_d;
  return result;
}

}  // namespace collinear
