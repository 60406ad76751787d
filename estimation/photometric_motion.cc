#include "estimation/photometric_motion.h"

#include <Eigen/Eigenvalues>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>

#include "estimation/errors.h"
#include "estimation/photometric_sampling.h"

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

const char* PhotometricWarpName(PhotometricWarp warp) {
  return warp == PhotometricWarp::kAffine ? "affine" : "translation";
}

PhotometricWarp PhotometricWarpFromName(const std::string& name) {
  if (name == "translation") return PhotometricWarp::kTranslation;
  if (name == "affine") return PhotometricWarp::kAffine;
  throw InputError("", 0, "warp", "unknown warp '" + name + "' (translation|affine)");
}

bool MakePatchPlane(const Camera& camera,
                    const Eigen::Vector3d& centre,
                    const Eigen::Vector3d& normal_m,
                    double half_px0,
                    PhotometricWarp warp,
                    PatchPlane* plane) {
  *plane = PatchPlane();
  plane->half_px0 = half_px0;
  if (warp == PhotometricWarp::kTranslation) return true;
  PixelPoint p;
  if (ProjectPixelWithJacobian(camera, centre, &p, nullptr) != ProjectionStatus::kOk) return false;
  const Eigen::Vector3d o = camera.center();
  const Eigen::Vector3d n = normal_m.squaredNorm() > 0.0 ? normal_m : Eigen::Vector3d(o - centre);
  // The ray through the pixel p + (dc, dr) meets the plane n.(X - centre) = 0 at o + lambda u.
  const double dc[4] = {half_px0, -half_px0, 0.0, 0.0};
  const double dr[4] = {0.0, 0.0, half_px0, -half_px0};
  for (int i = 0; i < 4; ++i) {
    const Eigen::Vector3d u = camera.RayDirection(PixelPoint{p.c + dc[i], p.r + dr[i]});
    const double nu = n.dot(u);
    // Seen within ~0.6 degrees of edge-on: no usable plane.
    if (!(std::abs(nu) > 1e-2 * n.norm())) return false;
    const double lambda = n.dot(centre - o) / nu;
    if (!(lambda > 0.0)) return false;
    plane->offsets_m[i] = o + lambda * u - centre;
  }
  plane->affine = true;
  return true;
}

ProjectionStatus WarpPatch(const Camera& camera,
                           const Eigen::Vector3d& centre,
                           const PatchPlane& plane,
                           PatchWarp* warp) {
  const ProjectionStatus status =
      ProjectPixelWithJacobian(camera, centre, &warp->centre, &warp->d_centre);
  warp->a.setIdentity();
  warp->d_a[0].setZero();
  warp->d_a[1].setZero();
  if (status != ProjectionStatus::kOk || !plane.affine) return status;
  PixelPoint q[4];
  Eigen::Matrix<double, 2, 3> j[4];
  for (int i = 0; i < 4; ++i) {
    const ProjectionStatus s = ProjectPixelWithJacobian(camera, centre + plane.offsets_m[i], &q[i], &j[i]);
    if (s != ProjectionStatus::kOk) return s;
  }
  const double w = 0.5 / plane.half_px0;
  warp->a << (q[0].c - q[1].c) * w, (q[2].c - q[3].c) * w,  //
      (q[0].r - q[1].r) * w, (q[2].r - q[3].r) * w;
  warp->d_a[0] = (j[0] - j[1]) * w;
  warp->d_a[1] = (j[2] - j[3]) * w;
  return status;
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
  if (!surface_normal.allFinite()) return fail("surface_normal must be finite");
  return true;
}

namespace {

struct LevelView {
  int camera = -1;
  const PhotometricImage* next = nullptr;
  std::vector<double> reference;  // prev patch at p(X), grey levels
  PatchPlane plane;               // the patch's local plane in the previous frame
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
      MakePatchPlane(rig.cameras[v.camera], point, options.surface_normal, half / scale,
                     options.warp, &l.plane);  // a plane seen edge-on falls back to translation
      l.next = &v.next->levels[level];
      // The reference patch: the square grid around p0 (SamplePatch, PatchOffsets' order).
      std::vector<double> fc(offsets.size()), fr(offsets.size());
      l.reference.resize(offsets.size());
      SamplePatch(prev, c0, r0, Eigen::Matrix2d::Identity(), options.patch_half_px,
                  l.reference.data(), fc.data(), fr.data());
      lv.push_back(std::move(l));
    }
    if (lv.empty()) {
      result.why = "no camera sees the point with a full patch in the previous image";
      return result;
    }
    // The next image's patch samples (SamplePatch, PatchOffsets' order): value and gradient.
    std::vector<double> f_next(offsets.size()), fc_next(offsets.size()), fr_next(offsets.size());
    for (int it = 0; it < options.max_iterations; ++it) {
      const Eigen::Vector3d moved = point + result.motion_m;
      Eigen::Matrix3d n = Eigen::Matrix3d::Zero();
      Eigen::Vector3d c = Eigen::Vector3d::Zero();
      std::vector<Eigen::Matrix<double, 2, 3>> jac(lv.size());  // level px per m, centre
      sum_e2 = 0.0;
      rows = 0;
      std::fill(sum_e2_camera.begin(), sum_e2_camera.end(), 0.0);
      std::fill(rows_camera.begin(), rows_camera.end(), 0);
      used_final.clear();
      for (size_t k = 0; k < lv.size(); ++k) {
        LevelView& l = lv[k];
        l.active = false;
        PatchWarp w;
        if (WarpPatch(rig.cameras[l.camera], moved, l.plane, &w) != ProjectionStatus::kOk) {
          continue;
        }
        const double c1 = w.centre.c * scale, r1 = w.centre.r * scale;
        if (!l.next->Contains(c1, r1, w.Extent(half))) continue;
        l.active = true;
        jac[k] = w.d_centre * scale;
        SamplePatch(*l.next, c1, r1, w.a, options.patch_half_px, f_next.data(), fc_next.data(),
                    fr_next.data());
        for (size_t i = 0; i < offsets.size(); ++i) {
          const double fc = fc_next[i], fr = fr_next[i];
          const double e = f_next[i] - l.reference[i];
          // Eq. 4.26: one row per pixel, gradient times the Jacobian of the warped position
          // (the projection Jacobian, plus the change of the affine map for kAffine).
          const Eigen::Matrix<double, 2, 3> d =
              jac[k] + offsets[i].x() * w.d_a[0] + offsets[i].y() * w.d_a[1];
          const Eigen::RowVector3d a = fc * d.row(0) + fr * d.row(1);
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
      // One camera: the affine warp constrains the motion along its ray through the patch's
      // change of scale only, (h / f)^2 ~ 1e-5 weaker than across it; that direction is left out
      // (minimum norm) as with the translation warp, where N has rank 2.
      const bool one_camera = used_final.size() == 1;
      Eigen::Vector3d delta = Eigen::Vector3d::Zero();
      for (int i = one_camera ? 1 : 0; i < 3; ++i) {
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
  result.rank_deficient = used_final.size() == 1 || !(result.condition > options.min_condition);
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
