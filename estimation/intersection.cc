#include "estimation/intersection.h"

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <sstream>

#include "estimation/camera_model.h"
#include "estimation/errors.h"
#include "estimation/less.h"

namespace collinear {

bool IntersectionOptions::Check(std::string* error) const {
  if (max_iterations < 1) {
    *error = "max_iterations must be >= 1";
    return false;
  }
  if (!(tolerance_m > 0.0)) {
    *error = "tolerance_m must be > 0";
    return false;
  }
  if (!(min_ray_angle_rad >= 0.0)) {
    *error = "min_ray_angle_rad must be >= 0";
    return false;
  }
  if (!(min_baseline_ratio >= 0.0)) {
    *error = "min_baseline_ratio must be >= 0";
    return false;
  }
  if (!(rank_tolerance > 0.0 && rank_tolerance < 1.0)) {
    *error = "rank_tolerance must be in (0, 1)";
    return false;
  }
  if (max_growing_updates < 1) {
    *error = "max_growing_updates must be >= 1";
    return false;
  }
  return true;
}

namespace {

// One observation, prepared once per point: the corrected (ideal) photo point, its square-root
// weight, the ray direction, and the last linearisation (kept for the final residuals).
struct Prepared {
  const Camera* camera;
  Eigen::Vector2d ideal;               // mm
  Eigen::Matrix2d w;                   // 1/mm
  Eigen::Vector3d direction;           // unit, object frame
  Eigen::Vector2d y;                   // ideal - model at the last linearisation, mm
  Eigen::Matrix<double, 2, 3> b;       // d model / d point there, mm/m
};

std::string CameraList(const Prepared* p, int n) {
  std::string s;
  for (int i = 0; i < n; ++i) {
    if (i) s += ", ";
    s += p[i].camera->name();
  }
  return s;
}

void CheckOptions(const IntersectionOptions& options) {
  std::string error;
  if (!options.Check(&error)) throw InputError("intersection options: " + error);
}

// The allocation-free core: options already checked.
void IntersectCore(const Rig& rig,
                   const IntersectionObservation* obs,
                   int num_obs,
                   const IntersectionOptions& options,
                   IntersectionResult* result) {
  if (num_obs < 2) {
    throw GeometryError("intersection: " + std::to_string(num_obs) +
                        " observation(s), at least two cameras are needed");
  }
  thread_local std::vector<Prepared> buffer;
  if (static_cast<int>(buffer.size()) < num_obs) buffer.resize(num_obs);
  Prepared* p = buffer.data();
  const int num_cameras = static_cast<int>(rig.cameras.size());

  // Linear start: the point nearest to all corrected rays in the least-squares sense,
  // sum (I - d d^T) X = sum (I - d d^T) C.
  Eigen::Matrix3d a_lin = Eigen::Matrix3d::Zero();
  Eigen::Vector3d b_lin = Eigen::Vector3d::Zero();
  for (int i = 0; i < num_obs; ++i) {
    const int c = obs[i].camera;
    if (c < 0 || c >= num_cameras) {
      std::ostringstream msg;
      msg << "intersection: observation " << i << " has camera index " << c << ", the rig has "
          << num_cameras << " cameras";
      throw InputError(msg.str());
    }
    const Camera& cam = rig.cameras[c];
    p[i].camera = &cam;
    const PhotoPoint ideal = cam.CorrectPhoto(obs[i].measured);
    p[i].ideal = {ideal.x, ideal.y};
    p[i].w = ObservationSqrtInformation(cam, obs[i].measured, obs[i].sigma_mm,
                                        options.weight_model);
    const Eigen::Vector3d in_photo(ideal.x - cam.iop().xo(), ideal.y - cam.iop().yo(),
                                   -cam.iop().f());
    p[i].direction = (cam.rotation().transpose() * in_photo).normalized();
    const Eigen::Matrix3d proj =
        Eigen::Matrix3d::Identity() - p[i].direction * p[i].direction.transpose();
    a_lin += proj;
    b_lin += proj * cam.center();
  }

  // Near-parallel rays: the largest angle between two rays bounds how well depth is determined.
  double max_sin = 0.0;
  double max_baseline_m = 0.0;
  for (int i = 0; i < num_obs; ++i) {
    for (int j = i + 1; j < num_obs; ++j) {
      max_sin = std::max(max_sin, p[i].direction.cross(p[j].direction).norm());
      max_baseline_m =
          std::max(max_baseline_m, (p[i].camera->center() - p[j].camera->center()).norm());
    }
  }
  if (max_baseline_m == 0.0) {
    throw GeometryError("intersection: cameras " + CameraList(p, num_obs) +
                        " have coincident perspective centres (no baseline)");
  }
  if (std::asin(std::min(1.0, max_sin)) < options.min_ray_angle_rad) {
    std::ostringstream msg;
    msg << "intersection: the rays of cameras " << CameraList(p, num_obs)
        << " are near-parallel (largest angle " << std::asin(std::min(1.0, max_sin))
        << " rad, minimum " << options.min_ray_angle_rad << " rad)";
    throw GeometryError(msg.str());
  }
  Eigen::Vector3d x = a_lin.ldlt().solve(b_lin);
  double mean_distance_m = 0.0;
  for (int i = 0; i < num_obs; ++i) mean_distance_m += (x - p[i].camera->center()).norm();
  mean_distance_m /= num_obs;
  if (!x.allFinite() || max_baseline_m < options.min_baseline_ratio * mean_distance_m) {
    std::ostringstream msg;
    msg << "intersection: cameras " << CameraList(p, num_obs)
        << " are (nearly) coincident: largest baseline " << max_baseline_m << " m at "
        << mean_distance_m << " m distance";
    throw GeometryError(msg.str());
  }

  for (int i = 0; i < num_obs; ++i) {
    if (!((x - p[i].camera->center()).dot(p[i].direction) > 0.0)) {
      std::ostringstream msg;
      msg << "intersection: the rays of cameras " << CameraList(p, num_obs)
          << " meet behind camera " << p[i].camera->name() << " (at " << x.transpose() << ")";
      throw GeometryError(msg.str());
    }
  }

  // LESS iterations (Eq. 2.19-2.21).
  Eigen::Matrix3d cofactor;
  Eigen::Vector3d dx;
  double last_step = 0.0;
  int growing = 0;
  int it = 0;
  while (true) {
    ++it;
    Eigen::Matrix3d n = Eigen::Matrix3d::Zero();
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (int i = 0; i < num_obs; ++i) {
      const Camera& cam = *p[i].camera;
      const Eigen::Matrix3d& m = cam.rotation();
      const Eigen::Vector3d rsq = PointInPhotoFrame(m, cam.eop().data(), x.data());
      Eigen::Matrix<double, 2, 3, Eigen::RowMajor> b;
      if (!CollinearityJacobian(cam.iop().data(), cam.eop().data(), m, x.data(),
                                static_cast<double*>(nullptr), b.data())) {
        std::ostringstream msg;
        msg << "intersection: the point (" << x.transpose() << ") is behind camera "
            << cam.name() << " at iteration " << it
            << "; the rays do not meet in front of the cameras";
        throw GeometryError(msg.str());
      }
      double model[2];
      CollinearityPhoto(cam.iop().data(), rsq, model);
      p[i].y = p[i].ideal - Eigen::Vector2d(model[0], model[1]);
      p[i].b = b;
      const Eigen::Matrix<double, 2, 3> wb = p[i].w * p[i].b;
      n.noalias() += wb.transpose() * wb;
      c.noalias() += wb.transpose() * (p[i].w * p[i].y);
    }
    // Rank check on the Jacobi-scaled normal matrix (unit diagonal).
    const Eigen::Vector3d s = n.diagonal().cwiseMax(0.0).cwiseSqrt().cwiseInverse();
    const Eigen::Matrix3d scaled = s.asDiagonal() * n * s.asDiagonal();
    const Eigen::LLT<Eigen::Matrix3d> llt(scaled);
    const Eigen::Vector3d pivots = llt.matrixLLT().diagonal().cwiseAbs2();
    if (llt.info() != Eigen::Success || !s.allFinite() ||
        !(pivots.minCoeff() > options.rank_tolerance)) {
      static const char* kNames[3] = {"X", "Y", "Z"};
      ThrowRankDefect(
          n, options.rank_tolerance, [](int k) { return std::string(kNames[k]); },
          "intersection (cameras " + CameraList(p, num_obs) + ")");
    }
    cofactor = s.asDiagonal() * llt.solve(Eigen::Matrix3d::Identity()) * s.asDiagonal();
    dx = cofactor * c;
    x += dx;
    const double step = dx.cwiseAbs().maxCoeff();
    if (!std::isfinite(step)) {
      throw GeometryError("intersection (cameras " + CameraList(p, num_obs) +
                          "): the update is not finite");
    }
    if (step <= options.tolerance_m) break;
    if (it > 1 && step > last_step) {
      if (++growing >= options.max_growing_updates) {
        std::ostringstream msg;
        msg << "intersection (cameras " << CameraList(p, num_obs) << "): diverged (" << growing
            << " growing updates in a row, the last " << step << " m)";
        throw GeometryError(msg.str());
      }
    } else {
      growing = 0;
    }
    last_step = step;
    if (it >= options.max_iterations) {
      std::ostringstream msg;
      msg << "intersection (cameras " << CameraList(p, num_obs) << "): did not converge in "
          << it << " iterations (last update " << step << " m, tolerance " << options.tolerance_m
          << " m)";
      throw GeometryError(msg.str());
    }
    last_step = step;
  }

  // Residuals predicted to the final estimate, e~ = y - B dx (Eq. 2.5).
  result->residuals_mm.resize(num_obs);
  double ssr = 0.0;
  for (int i = 0; i < num_obs; ++i) {
    const Eigen::Vector2d e = p[i].y - p[i].b * dx;
    result->residuals_mm[i] = e;
    ssr += (p[i].w * e).squaredNorm();
  }
  result->point = x;
  result->covariance = cofactor;
  result->redundancy = 2 * num_obs - 3;
  result->sigma0_hat = EstimatedSigma0(ssr, result->redundancy);
  result->iterations = it;
}

}  // namespace

IntersectionResult IntersectPoint(const Rig& rig,
                                  const std::vector<IntersectionObservation>& obs,
                                  const IntersectionOptions& options) {
  CheckOptions(options);
  IntersectionResult result;
  IntersectCore(rig, obs.data(), static_cast<int>(obs.size()), options, &result);
  return result;
}

void IntersectPoint(const Rig& rig,
                    const IntersectionObservation* obs,
                    int num_obs,
                    const IntersectionOptions& options,
                    IntersectionResult* result) {
  CheckOptions(options);
  IntersectCore(rig, obs, num_obs, options, result);
}

void IntersectPoints(const Rig& rig,
                     const std::vector<IntersectionObservation>& obs,
                     const std::vector<int>& offsets,
                     const IntersectionOptions& options,
                     std::vector<IntersectionResult>* results) {
  CheckOptions(options);
  if (offsets.empty() || offsets.front() != 0 || offsets.back() != static_cast<int>(obs.size()) ||
      !std::is_sorted(offsets.begin(), offsets.end())) {
    throw InputError("intersection: offsets must rise from 0 to the number of observations");
  }
  const int num_points = static_cast<int>(offsets.size()) - 1;
  results->resize(num_points);
  for (int i = 0; i < num_points; ++i) {
    try {
      IntersectCore(rig, obs.data() + offsets[i], offsets[i + 1] - offsets[i], options,
                    &(*results)[i]);
    } catch (const GeometryError& e) {
      throw GeometryError("point " + std::to_string(i) + ": " + e.what());
    }
  }
}

}  // namespace collinear
