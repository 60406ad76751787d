#include "estimation/motion.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <cmath>
#include <random>
#include <sstream>

#include "estimation/errors.h"

namespace collinear {

PhotoPoint IdealPhotoMotion(const Camera& camera, const PixelPoint& prev, const PixelPoint& next) {
  const PhotoPoint a = camera.CorrectPhoto(camera.PixelToPhoto(prev));
  const PhotoPoint b = camera.CorrectPhoto(camera.PixelToPhoto(next));
  return {b.x - a.x, b.y - a.y};
}

bool MotionIntersectionOptions::Check(std::string* error) const {
  std::ostringstream why;
  if (max_iterations < 1) {
    why << "max_iterations must be at least 1 (is " << max_iterations << ")";
  } else if (!(tolerance_m >= 0.0)) {
    why << "tolerance_m must be non-negative (is " << tolerance_m << ")";
  } else if (!(sigma0 > 0.0) || !std::isfinite(sigma0)) {
    why << "sigma0 must be positive and finite (is " << sigma0 << ")";
  } else if (!(min_condition > 0.0)) {
    why << "min_condition must be positive (is " << min_condition << ")";
  }
  if (why.str().empty()) return true;
  if (error != nullptr) *error = why.str();
  return false;
}

Eigen::Matrix3d MotionIntersectionResult::EstimatedCovariance(double sigma0) const {
  return covariance_m2 * (sigma0_hat * sigma0_hat) / (sigma0 * sigma0);
}

MotionIntersectionResult IntersectMotion(const Rig& rig,
                                         const Eigen::Vector3d& point,
                                         const std::vector<MotionObservation>& observations,
                                         const MotionIntersectionOptions& options,
                                         const Eigen::Vector3d& initial_motion) {
  std::string error;
  if (!options.Check(&error)) throw InputError("", 0, "motion intersection options", error);
  std::vector<bool> used(rig.cameras.size(), false);
  int n_cameras = 0;
  for (const MotionObservation& o : observations) {
    if (o.camera < 0 || o.camera >= static_cast<int>(rig.cameras.size())) {
      throw InputError("", 0, "camera",
                       "motion observation of camera index " + std::to_string(o.camera) +
                           " outside the rig of " + std::to_string(rig.cameras.size()));
    }
    if (!(o.sigma_mm > 0.0) || !std::isfinite(o.sigma_mm) || !std::isfinite(o.xy_dot_mm.x) ||
        !std::isfinite(o.xy_dot_mm.y)) {
      throw InputError("", 0, "sigma_mm",
                       "motion observation of camera " + rig.cameras[o.camera].name() +
                           " has a non-finite value or a non-positive sigma");
    }
    if (!used[o.camera]) ++n_cameras;
    used[o.camera] = true;
  }
  if (n_cameras < 2) {
    throw GeometryError(
        "space intersection of motion needs image motions in at least two "
        "cameras, got " +
        std::to_string(n_cameras));
  }

  MotionIntersectionResult result;
  result.motion_m = initial_motion;
  result.redundancy = 2 * static_cast<int>(observations.size()) - 3;
  Eigen::Matrix3d n_matrix = Eigen::Matrix3d::Zero();
  for (int it = 0; it < options.max_iterations; ++it) {
    // Gauss-Markov on Eq. 4.9 linearised at the current motion (Eq. 4.12, 4.13):
    // y = observed - computed, A = h, P = 1/sigma^2.
    n_matrix.setZero();
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (const MotionObservation& o : observations) {
      const Camera& cam = rig.cameras[o.camera];
      double xy_dot[2], h[6];
      if (!PhotoMotion(cam.iop().data(), cam.eop().data(), cam.rotation(), point.data(),
                       result.motion_m.data(), xy_dot) ||
          !MotionJacobian(cam.iop().data(), cam.eop().data(), cam.rotation(), point.data(),
                          result.motion_m.data(), h)) {
        throw GeometryError("space intersection of motion: the point is behind camera " +
                            cam.name() + " before or after the motion");
      }
      const Eigen::Matrix<double, 2, 3> a =
          Eigen::Map<Eigen::Matrix<double, 2, 3, Eigen::RowMajor>>(h);
      const Eigen::Vector2d y(o.xy_dot_mm.x - xy_dot[0], o.xy_dot_mm.y - xy_dot[1]);
      const double p = 1.0 / (o.sigma_mm * o.sigma_mm);
      n_matrix += p * a.transpose() * a;
      c += p * a.transpose() * y;
    }
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(n_matrix, Eigen::EigenvaluesOnly);
    const Eigen::Vector3d ev = eig.eigenvalues();
    if (!(ev[0] > options.min_condition * ev[2])) {
      throw GeometryError(
          "space intersection of motion: the normal matrix is singular or too "
          "ill-conditioned (eigenvalue ratio " +
          std::to_string(ev[0] / ev[2]) +
          "); the cameras cannot separate the "
          "three components of the motion");
    }
    const Eigen::Vector3d update = n_matrix.ldlt().solve(c);
    if (!update.allFinite()) {
      throw GeometryError("space intersection of motion: non-finite update");
    }
    result.motion_m += update;
    result.iterations = it + 1;
    if (update.cwiseAbs().maxCoeff() <= options.tolerance_m) {
      result.converged = true;
      break;
    }
  }
  // Residuals and statistics at the solution.
  double etpe = 0.0;
  result.residuals_mm.clear();
  for (const MotionObservation& o : observations) {
    const Camera& cam = rig.cameras[o.camera];
    double xy_dot[2];
    if (!PhotoMotion(cam.iop().data(), cam.eop().data(), cam.rotation(), point.data(),
                     result.motion_m.data(), xy_dot)) {
      throw GeometryError("space intersection of motion: the point moved behind camera " +
                          cam.name());
    }
    const Eigen::Vector2d e(o.xy_dot_mm.x - xy_dot[0], o.xy_dot_mm.y - xy_dot[1]);
    result.residuals_mm.push_back(e);
    etpe += e.squaredNorm() / (o.sigma_mm * o.sigma_mm);
  }
  result.sigma0_hat = result.redundancy > 0 ? std::sqrt(etpe / result.redundancy) : 0.0;
  result.covariance_m2 = options.sigma0 * options.sigma0 * n_matrix.inverse();
  return result;
}

MotionChain::MotionChain(const Rig& rig,
                         const Eigen::Vector3d& start,
                         const MotionIntersectionOptions& options)
    : rig_(rig), options_(options), position_(start) {}

const MotionIntersectionResult& MotionChain::Advance(
    const std::vector<MotionObservation>& observations) {
  last_ = IntersectMotion(rig_, position_, observations, options_, last_.motion_m);
  position_ += last_.motion_m;
  ++frames_;
  return last_;
}

bool MotionSimOptions::Check(std::string* error) const {
  std::ostringstream why;
  if (!from_m.allFinite()) {
    why << "from must be finite";
  } else if (!to_m.allFinite()) {
    why << "to must be finite";
  } else if (frames < 2) {
    why << "frames must be at least 2 (is " << frames << ")";
  } else if (!(noise_px >= 0.0) || !std::isfinite(noise_px)) {
    why << "noise_px must be non-negative and finite (is " << noise_px << ")";
  } else if (!intersection.Check(error)) {
    return false;
  }
  if (why.str().empty()) return true;
  if (error != nullptr) *error = why.str();
  return false;
}

std::vector<MotionSimFrame> SimulateLineMotion(const Rig& rig, const MotionSimOptions& options) {
  std::string error;
  if (!options.Check(&error)) throw InputError("", 0, "motion-sim options", error);
  std::mt19937 rng(options.seed);
  std::normal_distribution<double> noise(0.0, 1.0);
  const auto truth = [&](int k) {
    return (options.from_m +
            (static_cast<double>(k) / (options.frames - 1)) * (options.to_m - options.from_m))
        .eval();
  };
  MotionChain chain(rig, options.from_m, options.intersection);
  std::vector<MotionSimFrame> frames;
  MotionSimFrame first;
  first.position_true_m = first.position_est_m = options.from_m;
  frames.push_back(first);
  for (int k = 1; k < options.frames; ++k) {
    const Eigen::Vector3d prev = truth(k - 1), next = truth(k);
    std::vector<MotionObservation> observations;
    for (size_t c = 0; c < rig.cameras.size(); ++c) {
      const Camera& cam = rig.cameras[c];
      PixelPoint p_prev, p_next, p_est;
      if (cam.ProjectToPixel(prev, &p_prev) != ProjectionStatus::kOk || !cam.InImage(p_prev) ||
          cam.ProjectToPixel(next, &p_next) != ProjectionStatus::kOk || !cam.InImage(p_next) ||
          cam.ProjectToPixel(chain.position(), &p_est) != ProjectionStatus::kOk) {
        continue;
      }
      // The observed image motion (true, plus noise), applied where the tracker believes the
      // point is: the projection of the chain's current position.
      const double du = p_next.c - p_prev.c + options.noise_px * noise(rng);
      const double dv = p_next.r - p_prev.r + options.noise_px * noise(rng);
      MotionObservation o;
      o.camera = static_cast<int>(c);
      o.xy_dot_mm = IdealPhotoMotion(cam, p_est, {p_est.c + du, p_est.r + dv});
      o.sigma_mm = cam.pixel_size_mm() * (options.noise_px > 0.0 ? options.noise_px : 1.0);
      observations.push_back(o);
    }
    if (observations.size() < 2) {
      throw GeometryError("motion-sim: frame " + std::to_string(k) + " is seen by " +
                          std::to_string(observations.size()) +
                          " camera(s); the intersection of motion needs two");
    }
    const MotionIntersectionResult& r = chain.Advance(observations);
    MotionSimFrame f;
    f.frame = k;
    f.position_true_m = next;
    f.position_est_m = chain.position();
    f.motion_true_m = next - prev;
    f.motion_est_m = r.motion_m;
    f.motion_error_m = (f.motion_est_m - f.motion_true_m).norm();
    f.position_error_m = (f.position_est_m - f.position_true_m).norm();
    f.motion_covariance_m2 = r.covariance_m2;
    f.n_cameras = static_cast<int>(observations.size());
    f.iterations = r.iterations;
    f.sigma0_hat = r.sigma0_hat;
    frames.push_back(f);
  }
  return frames;
}

}  // namespace collinear
