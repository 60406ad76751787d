#include "estimation/photometric_motion.h"

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>

#include "estimation/errors.h"

namespace collinear {

ProjectionStatus ProjectPixelWithJacobian(const Camera& camera,
                                          const Eigen::Vector3d& point,
                                          PixelPoint* pixel,
                                          Eigen::Matrix<double, 2, 3>* jacobian) {
  PhotoPoint measured;
  const ProjectionStatus status = camera.ProjectToPhoto(point, &measured);
  if (status != ProjectionStatus::kOk) return status;
  *pixel = camera.PhotoToPixel(measured);
  if (jacobian == nullptr) return status;
  // d(ideal)/dX: the b-coefficients b14..b26 (Eq. 2.12).
  double b[6] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0};
  if (!CollinearityJacobian(camera.iop().data(), camera.eop().data(), camera.rotation(),
                            point.data(), static_cast<double*>(nullptr), b)) {
    return ProjectionStatus::kBehindCamera;  // cannot happen after ProjectToPhoto succeeded
  }
  const Eigen::Map<const Eigen::Matrix<double, 2, 3, Eigen::RowMajor>> d_ideal(b);
  // ideal = CorrectPhoto(measured) (Eq. 2.18), so d(measured)/dX = (d ideal/d measured)^-1 d_ideal.
  const Eigen::Matrix2d c = camera.CorrectPhotoJacobian(measured);
  const Eigen::Matrix<double, 2, 3> d_measured = c.inverse() * d_ideal;
  const double ps = camera.pixel_size_mm();
  jacobian->row(0) = d_measured.row(0) / ps;   // c = x/PS + nCols/2
  jacobian->row(1) = -d_measured.row(1) / ps;  // r = nRows/2 - y/PS
  return status;
}

double PxEquivalent(const Rig& rig,
                    const Eigen::Vector3d& point,
                    const Eigen::Vector3d& displacement) {
  double worst = 0.0;
  for (const Camera& c : rig.cameras) {
    PixelPoint p;
    Eigen::Matrix<double, 2, 3> j;
    if (ProjectPixelWithJacobian(c, point, &p, &j) != ProjectionStatus::kOk) continue;
    worst = std::max(worst, (j * displacement).norm());
  }
  return worst;
}

std::vector<Eigen::Vector2d> PatchOffsets(int half_px) {
  std::vector<Eigen::Vector2d> offsets;
  offsets.reserve(static_cast<size_t>(2 * half_px + 1) * (2 * half_px + 1));
  for (int dr = -half_px; dr <= half_px; ++dr) {
    for (int dc = -half_px; dc <= half_px; ++dc) offsets.emplace_back(dc, dr);
  }
  return offsets;
}

bool PhotometricLessOptions::Check(std::string* error) const {
  auto fail = [&](const char* what) {
    if (error != nullptr) *error = what;
    return false;
  };
  if (patch_half_px < 1) return fail("patch_half_px must be >= 1");
  if (pyramid_levels < 1) return fail("pyramid_levels must be >= 1");
  if (max_iterations < 1) return fail("max_iterations must be >= 1");
  if (!(tolerance_px >= 0.0)) return fail("tolerance_px must be >= 0");
  if (!(min_condition > 0.0)) return fail("min_condition must be > 0");
  if (!(sigma0 > 0.0)) return fail("sigma0 must be > 0");
  return true;
}

namespace {

struct LevelView {
  int camera = -1;
  const PhotometricImage* next = nullptr;
  std::vector<double> reference;  // prev patch at p(X), grey levels
  bool active = false;
};

}  // namespace

PhotometricLessResult SolvePhotometricMotionLess(const Rig& rig,
                                                 const Eigen::Vector3d& point,
                                                 const std::vector<PhotometricView>& views,
                                                 const PhotometricLessOptions& options,
                                                 const Eigen::Vector3d& initial_motion) {
  std::string error;
  if (!options.Check(&error)) throw InputError("", 0, "photometric LESS options", error);
  const int n_cams = static_cast<int>(rig.cameras.size());
  int levels = options.pyramid_levels;
  for (const PhotometricView& v : views) {
    if (v.camera < 0 || v.camera >= n_cams) {
      throw InputError("", 0, "camera", "index " + std::to_string(v.camera) + " outside the rig");
    }
    if (v.prev == nullptr || v.next == nullptr) continue;
    levels = std::min({levels, v.prev->num_levels(), v.next->num_levels()});
  }
  PhotometricLessResult result;
  result.motion_m = initial_motion;
  result.photometric_rms.assign(n_cams, 0.0);
  if (levels < 1) levels = 1;
  const std::vector<Eigen::Vector2d> offsets = PatchOffsets(options.patch_half_px);
  const double half = options.patch_half_px;

  Eigen::Matrix3d n_final = Eigen::Matrix3d::Zero();
  double sum_e2 = 0.0;
  int rows = 0;
  std::vector<double> sum_e2_camera(n_cams, 0.0);
  std::vector<int> rows_camera(n_cams, 0);
  std::vector<int> used_final;

  for (int level = levels - 1; level >= 0; --level) {
    const double scale = std::ldexp(1.0, -level);  // level px per level-0 px
    // The reference patches around p(X) in the previous images, once per level.
    std::vector<LevelView> lv;
    for (const PhotometricView& v : views) {
      if (v.prev == nullptr || v.next == nullptr) continue;
      if (v.prev->levels[level].empty() || v.next->levels[level].empty()) continue;
      PixelPoint p0;
      if (ProjectPixelWithJacobian(rig.cameras[v.camera], point, &p0, nullptr) !=
          ProjectionStatus::kOk) {
        continue;
      }
      const PhotometricImage& prev = v.prev->levels[level];
      const double c0 = p0.c * scale, r0 = p0.r * scale;
      if (!prev.Contains(c0, r0, half)) continue;
      LevelView l;
      l.camera = v.camera;
      l.next = &v.next->levels[level];
      const PhotometricSampler sampler(prev);
      l.reference.reserve(offsets.size());
      for (const Eigen::Vector2d& o : offsets) l.reference.push_back(sampler.Value(c0 + o.x(), r0 + o.y()));
      lv.push_back(std::move(l));
    }
    if (lv.empty()) {
      result.why = "no camera sees the point with a full patch in the previous image";
      return result;
    }
    for (int it = 0; it < options.max_iterations; ++it) {
      const Eigen::Vector3d moved = point + result.motion_m;
      Eigen::Matrix3d n = Eigen::Matrix3d::Zero();
      Eigen::Vector3d c = Eigen::Vector3d::Zero();
      std::vector<Eigen::Matrix<double, 2, 3>> jac(lv.size());
      sum_e2 = 0.0;
      rows = 0;
      std::fill(sum_e2_camera.begin(), sum_e2_camera.end(), 0.0);
      std::fill(rows_camera.begin(), rows_camera.end(), 0);
      used_final.clear();
      for (size_t k = 0; k < lv.size(); ++k) {
        LevelView& l = lv[k];
        l.active = false;
        PixelPoint p1;
        Eigen::Matrix<double, 2, 3> j;
        if (ProjectPixelWithJacobian(rig.cameras[l.camera], moved, &p1, &j) !=
            ProjectionStatus::kOk) {
          continue;
        }
        const double c1 = p1.c * scale, r1 = p1.r * scale;
        if (!l.next->Contains(c1, r1, half)) continue;
        l.active = true;
        jac[k] = j * scale;
        const PhotometricSampler sampler(*l.next);
        for (size_t i = 0; i < offsets.size(); ++i) {
          double f, fc, fr;
          sampler.ValueAndGradient(c1 + offsets[i].x(), r1 + offsets[i].y(), &f, &fc, &fr);
          const double e = f - l.reference[i];
          // Eq. 4.26: one row per pixel, gradient times the projection Jacobian.
          const Eigen::RowVector3d a = fc * jac[k].row(0) + fr * jac[k].row(1);
          n.noalias() += a.transpose() * a;
          c.noalias() -= a.transpose() * e;
          sum_e2 += e * e;
          sum_e2_camera[l.camera] += e * e;
        }
        rows += static_cast<int>(offsets.size());
        rows_camera[l.camera] += static_cast<int>(offsets.size());
        used_final.push_back(l.camera);
      }
      if (used_final.empty()) {
        result.why = "the moved point leaves every camera's image";
        return result;
      }
      ++result.iterations;
      n_final = n;
      // Eq. 4.27 through the eigen-decomposition, so that a rank-2 N (one camera) gives the
      // minimum-norm step instead of garbage.
      const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(n);
      const Eigen::Vector3d ev = eig.eigenvalues();
      const double largest = std::max(ev(2), 0.0);
      result.condition = largest > 0.0 ? std::max(ev(0), 0.0) / largest : 0.0;
      Eigen::Vector3d delta = Eigen::Vector3d::Zero();
      for (int i = 0; i < 3; ++i) {
        if (largest > 0.0 && ev(i) > options.min_condition * largest) {
          delta += eig.eigenvectors().col(i) * (eig.eigenvectors().col(i).dot(c) / ev(i));
        }
      }
      if (!delta.allFinite()) {
        result.why = "non-finite update";
        return result;
      }
      result.motion_m += delta;
      double step_px = 0.0;
      for (size_t k = 0; k < lv.size(); ++k) {
        if (lv[k].active) step_px = std::max(step_px, (jac[k] * delta).cwiseAbs().maxCoeff());
      }
      if (step_px <= options.tolerance_px) break;
    }
  }
  // Residuals at the final estimate are those of the last iteration's linearisation point; the
  // last step is below tolerance_px, so the difference is negligible for the statistics.
  result.cameras_used = used_final;
  for (int k : used_final) {
    result.photometric_rms[k] = std::sqrt(sum_e2_camera[k] / std::max(rows_camera[k], 1));
  }
  result.rank_deficient = !(result.condition > options.min_condition);
  if (result.rank_deficient) {
    result.why = used_final.size() == 1
                     ? "one camera: the motion along its ray is not observable (N has rank 2)"
                     : "the cameras' rays are nearly parallel: N is singular";
    return result;
  }
  const int redundancy = rows - 3;
  result.sigma0_hat = redundancy > 0 ? std::sqrt(sum_e2 / redundancy) : 0.0;
  const Eigen::Matrix3d n_inv = n_final.inverse();
  result.covariance_apriori_m2 = options.sigma0 * options.sigma0 * n_inv;
  result.covariance_m2 = result.sigma0_hat * result.sigma0_hat * n_inv;
  result.ok = true;
  return result;
}

}  // namespace collinear
