#include "estimation/bwb_model.h"

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <sstream>

#include "estimation/camera_model.h"
#include "estimation/errors.h"
#include "estimation/less.h"
#include "estimation/network.h"

namespace collinear {

bool BwbModelOptions::Check(std::string* error) const {
  if (!(radius_m > 0.0)) {
    *error = "radius_m must be > 0";
    return false;
  }
  if (!(k >= 0.0 && k <= 2.0)) {
    *error = "k must be in [0, 2] chuck radii";
    return false;
  }
  if (!(along_sigma_scale > 0.0) || !(across_sigma_scale > 0.0)) {
    *error = "along_sigma_scale and across_sigma_scale must be > 0";
    return false;
  }
  if (max_iterations < 1) {
    *error = "max_iterations must be >= 1";
    return false;
  }
  if (!(tolerance_m > 0.0)) {
    *error = "tolerance_m must be > 0";
    return false;
  }
  return true;
}

Eigen::Vector3d ApparentBwbCentre(const Eigen::Vector3d& centre,
                                  const Eigen::Vector3d& axis,
                                  const Eigen::Vector3d& camera_centre,
                                  double offset_m,
                                  Eigen::Matrix3d* d_centre) {
  const Eigen::Vector3d v = camera_centre - centre;
  const Eigen::Vector3d p = v - axis * axis.dot(v);
  const double len = p.norm();
  if (!(len * len > 1e-18)) {
    if (d_centre) d_centre->setIdentity();
    return centre;
  }
  const Eigen::Vector3d n = p / len;
  if (d_centre) {
    // n = P v / |P v|, dv/dC = -I: dn/dC = -(I - n n^T) P / |P v| = -(P - n n^T) / |P v|
    // (P n = n because n is perpendicular to the axis).
    const Eigen::Matrix3d proj = Eigen::Matrix3d::Identity() - axis * axis.transpose();
    *d_centre = Eigen::Matrix3d::Identity() - (offset_m / len) * (proj - n * n.transpose());
  }
  return centre + offset_m * n;
}

bool PredictBwbIdealPhoto(const Camera& camera,
                          const Eigen::Vector3d& centre,
                          const Eigen::Vector3d& axis,
                          const BwbModelOptions& options,
                          Eigen::Vector2d* ideal_mm,
                          Eigen::Matrix<double, 2, 3>* d_centre) {
  Eigen::Matrix3d dx_dc;
  const Eigen::Vector3d x =
      ApparentBwbCentre(centre, axis, camera.center(), options.offset_m(), &dx_dc);
  const Eigen::Matrix3d& m = camera.rotation();
  Eigen::Matrix<double, 2, 3, Eigen::RowMajor> b;
  if (!CollinearityJacobian(camera.iop().data(), camera.eop().data(), m, x.data(),
                            static_cast<double*>(nullptr), b.data())) {
    return false;
  }
  const Eigen::Vector3d rsq = PointInPhotoFrame(m, camera.eop().data(), x.data());
  CollinearityPhoto(camera.iop().data(), rsq, ideal_mm->data());
  if (d_centre) *d_centre = b * dx_dc;
  return true;
}

ProjectionStatus PredictBwbPixel(const Camera& camera,
                                 const Eigen::Vector3d& centre,
                                 const Eigen::Vector3d& axis,
                                 const BwbModelOptions& options,
                                 PixelPoint* pixel) {
  return camera.ProjectToPixel(
      ApparentBwbCentre(centre, axis, camera.center(), options.offset_m(), nullptr), pixel);
}

IntersectionResult IntersectBwbCentre(const Rig& rig,
                                      const std::vector<IntersectionObservation>& obs,
                                      const Eigen::Vector3d& axis,
                                      const BwbModelOptions& options,
                                      const IntersectionOptions& intersection) {
  std::string error;
  if (!options.Check(&error)) throw InputError("", 0, "bwb model options", error);
  if (!axis.allFinite() || std::abs(axis.norm() - 1.0) > 1e-6) {
    throw InputError("", 0, "axis", "the BWB axis must be a unit vector");
  }
  // The plain intersection: the start, and every degenerate-geometry check (camera indices,
  // sigmas, baselines, ray angles, points behind cameras).
  IntersectionResult result = IntersectPoint(rig, obs, intersection);
  const int num_obs = static_cast<int>(obs.size());
  std::vector<Eigen::Vector2d> ideal(num_obs);
  std::vector<Eigen::Matrix2d> w(num_obs);
  for (int i = 0; i < num_obs; ++i) {
    const Camera& cam = rig.cameras[obs[i].camera];
    const PhotoPoint p = cam.CorrectPhoto(obs[i].measured);
    ideal[i] = {p.x, p.y};
    w[i] = ObservationSqrtInformation(cam, obs[i].measured, obs[i].sigma_mm,
                                      intersection.weight_model);
    // The along/across split: the projected axis' direction at the apparent centre of the start,
    // in measured photo coordinates; covariance sa^2 u u^T + sc^2 v v^T, propagated through the
    // lens correction as ObservationSqrtInformation does.
    PhotoPoint p0, p1;
    const Eigen::Vector3d x =
        ApparentBwbCentre(result.point, axis, cam.center(), options.offset_m(), nullptr);
    if ((options.along_sigma_scale != 1.0 || options.across_sigma_scale != 1.0) &&
        cam.ProjectToPhoto(x, &p0) == ProjectionStatus::kOk &&
        cam.ProjectToPhoto(x + 0.01 * axis, &p1) == ProjectionStatus::kOk) {
      Eigen::Vector2d u(p1.x - p0.x, p1.y - p0.y);
      if (u.norm() > 1e-9) {
        u.normalize();
        const Eigen::Vector2d v(-u.y(), u.x());
        const double sa = obs[i].sigma_mm * options.along_sigma_scale;
        const double sc = obs[i].sigma_mm * options.across_sigma_scale;
        const Eigen::Matrix2d j = intersection.weight_model == WeightModel::kPropagated
                                      ? cam.CorrectPhotoJacobian(obs[i].measured)
                                      : Eigen::Matrix2d::Identity();
        const Eigen::Matrix2d cov =
            j * (sa * sa * u * u.transpose() + sc * sc * v * v.transpose()) * j.transpose();
        w[i] = Eigen::LLT<Eigen::Matrix2d>(cov.inverse()).matrixU();
      }
    }
  }
  auto camera_list = [&] {
    std::string s;
    for (int i = 0; i < num_obs; ++i) s += (i ? ", " : "") + rig.cameras[obs[i].camera].name();
    return s;
  };

  // Gauss-Markov iterations (Eq. 2.19-2.21) on e_i = ideal_i - collinearity(X_i(C)).
  Eigen::Vector3d c = result.point;
  Eigen::Matrix3d cofactor = result.covariance;
  Eigen::Vector3d dx = Eigen::Vector3d::Zero();
  std::vector<Eigen::Vector2d> y(num_obs);
  std::vector<Eigen::Matrix<double, 2, 3>> b(num_obs);
  int it = 0;
  while (true) {
    ++it;
    Eigen::Matrix3d n = Eigen::Matrix3d::Zero();
    Eigen::Vector3d rhs = Eigen::Vector3d::Zero();
    for (int i = 0; i < num_obs; ++i) {
      const Camera& cam = rig.cameras[obs[i].camera];
      Eigen::Vector2d model;
      if (!PredictBwbIdealPhoto(cam, c, axis, options, &model, &b[i])) {
        std::ostringstream msg;
        msg << "BWB intersection: the apparent centre is behind camera " << cam.name()
            << " at iteration " << it << " (centre " << c.transpose() << ")";
        throw GeometryError(msg.str());
      }
      y[i] = ideal[i] - model;
      const Eigen::Matrix<double, 2, 3> wb = w[i] * b[i];
      n.noalias() += wb.transpose() * wb;
      rhs.noalias() += wb.transpose() * (w[i] * y[i]);
    }
    Eigen::FullPivLU<Eigen::Matrix3d> lu(n);
    if (lu.rank() < 3) {
      throw GeometryError("BWB intersection (cameras " + camera_list() +
                          "): the normal matrix is singular");
    }
    cofactor = n.inverse();
    dx = cofactor * rhs;
    c += dx;
    const double step = dx.cwiseAbs().maxCoeff();
    if (!std::isfinite(step)) {
      throw GeometryError("BWB intersection (cameras " + camera_list() +
                          "): the update is not finite");
    }
    if (step <= options.tolerance_m) break;
    if (it >= options.max_iterations) {
      std::ostringstream msg;
      msg << "BWB intersection (cameras " << camera_list() << "): did not converge in " << it
          << " iterations (last update " << step << " m)";
      throw GeometryError(msg.str());
    }
  }
  double ssr = 0.0;
  for (int i = 0; i < num_obs; ++i) {
    result.residuals_mm[i] = y[i] - b[i] * dx;  // Eq. 2.5, predicted to the final estimate
    ssr += (w[i] * result.residuals_mm[i]).squaredNorm();
  }
  result.point = c;
  result.covariance = cofactor;
  result.redundancy = 2 * num_obs - 3;
  result.sigma0_hat = EstimatedSigma0(ssr, result.redundancy);
  result.iterations = it;
  return result;
}

bool ApplyBwbModel(const Rig& rig,
                   const Eigen::Vector3d& axis,
                   const BwbModelOptions& options,
                   RefinementResult* ref) {
  if (!ref->has_fix) return false;
  std::vector<IntersectionObservation> obs;
  std::vector<int> cameras;
  std::vector<double> sigmas_px;
  for (int c = 0; c < static_cast<int>(ref->cameras.size()); ++c) {
    const CameraRefinement& cr = ref->cameras[c];
    if (!cr.used || !cr.pixel) continue;
    const Camera& cam = rig.cameras.at(c);
    const double sigma_px = cr.sigma_px > 0.0 ? cr.sigma_px : 1.0;
    obs.push_back({c, cam.PixelToPhoto(*cr.pixel), sigma_px * cam.pixel_size_mm()});
    cameras.push_back(c);
    sigmas_px.push_back(sigma_px);
  }
  if (obs.size() < 2) return false;
  try {
    const IntersectionResult weighted = IntersectBwbCentre(rig, obs, axis, options);
    double sigma0_px = 0.0;
    if (weighted.redundancy > 0) {
      if (std::all_of(sigmas_px.begin(), sigmas_px.end(),
                      [&](double s) { return s == sigmas_px.front(); })) {
        // Equal sigmas: the unit-weight sigma0 is the weighted one times that sigma.
        sigma0_px = weighted.sigma0_hat * sigmas_px.front();
      } else {
        std::vector<IntersectionObservation> unit_obs = obs;
        for (size_t i = 0; i < obs.size(); ++i) {
          unit_obs[i].sigma_mm = rig.cameras[cameras[i]].pixel_size_mm();
        }
        sigma0_px = IntersectBwbCentre(rig, unit_obs, axis, options).sigma0_hat;
      }
    }
    ref->point = weighted.point;
    ref->covariance = weighted.covariance;
    ref->sigma0_px = sigma0_px;
    ref->redundancy = weighted.redundancy;
    for (size_t i = 0; i < obs.size(); ++i) {
      ref->cameras[cameras[i]].residual_px =
          weighted.residuals_mm[i].norm() / rig.cameras[cameras[i]].pixel_size_mm();
    }
    ++ref->num_adjustments;
    return true;
  } catch (const GeometryError&) {
    return false;
  }
}

std::optional<Eigen::Vector3d> EstimateBwbAxis(const Rig& rig,
                                               const std::vector<BwbAxisObservation>& obs,
                                               const TipOptions& options,
                                               std::string* why) {
  // A second point on each 2D axis, far enough for the plane to be well defined: the axis has no
  // sign, so the bit planes' orientation step is irrelevant here.
  constexpr double kAlongPx = 50.0;
  std::vector<BitObservation> bits;
  for (const BwbAxisObservation& o : obs) {
    const double a = o.angle_deg * M_PI / 180.0;
    BitObservation b;
    b.camera = o.camera;
    b.bwb = o.point;
    b.along = {o.point.c + kAlongPx * std::cos(a), o.point.r + kAlongPx * std::sin(a)};
    bits.push_back(b);
  }
  if (bits.empty()) {
    if (why) *why = "no 2D axis observations";
    return std::nullopt;
  }
  // The orientation step projects a point 1 bit length along the direction from a centre on the
  // first camera's ray; any point in front of the cameras serves.
  const Camera& first = rig.cameras.at(obs.front().camera);
  const Eigen::Vector3d somewhere = first.center() + first.RayDirection(obs.front().point);
  try {
    return EstimateBitDirection(rig, somewhere, bits, options).normalized();
  } catch (const GeometryError& e) {
    if (why) *why = e.what();
    return std::nullopt;
  }
}

}  // namespace collinear
