#include "estimation/resection.h"

#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <Eigen/LU>
#include <Eigen/SVD>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <sstream>

#include "estimation/camera_model.h"
#include "estimation/errors.h"

namespace collinear {

Eigen::Vector3d OpkFromRotation(const Eigen::Matrix3d& m) {
  // m31 = sin(phi), m32 = -sin(omega) cos(phi), m33 = cos(omega) cos(phi),
  // m21 = -cos(phi) sin(kappa), m11 = cos(phi) cos(kappa) (camera_model.h).
  const double phi = std::asin(std::clamp(m(2, 0), -1.0, 1.0));
  const double omega = std::atan2(-m(2, 1), m(2, 2));
  const double kappa = std::atan2(-m(1, 0), m(0, 0));
  return {omega, phi, kappa};
}

bool ResectionOptions::Check(std::string* error) const {
  if (!less.Check(error)) {
    *error = "less." + *error;
    return false;
  }
  if (!(min_spread_ratio > 0.0 && min_spread_ratio < 1.0)) {
    *error = "min_spread_ratio must be in (0, 1)";
    return false;
  }
  return true;
}

namespace {

double WrapAngle(double a) {
  a = std::remainder(a, 2.0 * M_PI);  // [-pi, pi]
  return a <= -M_PI ? a + 2.0 * M_PI : a;
}

std::string PointLabel(const std::vector<ResectionObservation>& obs, int i) {
  return obs[i].name.empty() ? "#" + std::to_string(i) : obs[i].name;
}

std::string PointList(const std::vector<ResectionObservation>& obs) {
  std::string s;
  for (size_t i = 0; i < obs.size() && i < 10; ++i) {
    if (i) s += ", ";
    s += PointLabel(obs, static_cast<int>(i));
  }
  if (obs.size() > 10) s += ", ... (" + std::to_string(obs.size()) + " points)";
  return s;
}

struct Pose {
  Eigen::Matrix3d m;  // object -> photo frame
  Eigen::Vector3d center;
};

// The rotation and translation with y_i = m x_i + t for three or more point pairs (Kabsch).
Pose AbsoluteOrientation(const Eigen::Matrix3d& x, const Eigen::Matrix3d& y) {
  const Eigen::Vector3d cx = x.rowwise().mean(), cy = y.rowwise().mean();
  const Eigen::Matrix3d h = (y.colwise() - cy) * (x.colwise() - cx).transpose();
  const Eigen::JacobiSVD<Eigen::Matrix3d> svd(h, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Eigen::Matrix3d d = Eigen::Matrix3d::Identity();
  d(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0.0 ? -1.0 : 1.0;
  Pose pose;
  pose.m = svd.matrixU() * d * svd.matrixV().transpose();
  const Eigen::Vector3d t = cy - pose.m * cx;
  pose.center = -pose.m.transpose() * t;
  return pose;
}

// P3P by a scan of the first depth: with s1 given, s2 and s3 follow from the distances to point 1
// (two roots each), and the distance between points 2 and 3 is the equation left. Roots are
// bracketed on a fine grid and refined by bisection; this needs no quartic and finds every
// well-separated solution, which the caller ranks on all points.
void P3P(const Eigen::Vector3d* world, const Eigen::Vector3d* bearing, std::vector<Pose>* poses) {
  const double c = (world[0] - world[1]).norm();  // |P1 P2|
  const double b = (world[0] - world[2]).norm();  // |P1 P3|
  const double a = (world[1] - world[2]).norm();  // |P2 P3|
  const double cos_g = bearing[0].dot(bearing[1]);
  const double cos_b = bearing[0].dot(bearing[2]);
  const double sin_g = std::sqrt(std::max(0.0, 1.0 - cos_g * cos_g));
  const double sin_b = std::sqrt(std::max(0.0, 1.0 - cos_b * cos_b));
  const double s1_max = std::min(sin_g > 0.0 ? c / sin_g : 1e12, sin_b > 0.0 ? b / sin_b : 1e12);
  // Branch k: s2 = s1 cos_g +- sqrt(c^2 - s1^2 sin_g^2), likewise s3.
  auto depths = [&](double s1, int k, double* s2, double* s3) {
    const double d2 = std::sqrt(std::max(0.0, c * c - s1 * s1 * sin_g * sin_g));
    const double d3 = std::sqrt(std::max(0.0, b * b - s1 * s1 * sin_b * sin_b));
    *s2 = s1 * cos_g + ((k & 1) ? -d2 : d2);
    *s3 = s1 * cos_b + ((k & 2) ? -d3 : d3);
  };
  auto residual = [&](double s1, int k) {
    double s2, s3;
    depths(s1, k, &s2, &s3);
    return (s2 * bearing[1] - s3 * bearing[2]).norm() - a;
  };
  const int kSteps = 2000;
  for (int k = 0; k < 4; ++k) {
    double prev_s = 0.0, prev_f = residual(0.0, k);
    for (int i = 1; i <= kSteps; ++i) {
      const double s = s1_max * i / kSteps;
      const double f = residual(s, k);
      if (std::isfinite(f) && std::isfinite(prev_f) && (f == 0.0 || (f > 0.0) != (prev_f > 0.0))) {
        double lo = prev_s, hi = s, flo = prev_f;
        for (int it = 0; it < 100 && hi - lo > 1e-15 * s1_max; ++it) {
          const double mid = 0.5 * (lo + hi);
          const double fm = residual(mid, k);
          if ((fm > 0.0) == (flo > 0.0)) {
            lo = mid;
            flo = fm;
          } else {
            hi = mid;
          }
        }
        const double s1 = 0.5 * (lo + hi);
        double s2, s3;
        depths(s1, k, &s2, &s3);
        if (s1 > 0.0 && s2 > 0.0 && s3 > 0.0) {
          Eigen::Matrix3d x, y;
          for (int j = 0; j < 3; ++j) x.col(j) = world[j];
          y.col(0) = s1 * bearing[0];
          y.col(1) = s2 * bearing[1];
          y.col(2) = s3 * bearing[2];
          poses->push_back(AbsoluteOrientation(x, y));
        }
      }
      prev_s = s;
      prev_f = f;
    }
  }
}

// DLT on the bearings: [u v 1]^T ~ P [X 1]^T, P = mu [M | -M C], for six or more non-coplanar
// points. Object points are centred and scaled for conditioning.
bool Dlt(const std::vector<Eigen::Vector3d>& world,
         const std::vector<Eigen::Vector3d>& bearing,
         Pose* pose) {
  const int n = static_cast<int>(world.size());
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (const auto& x : world) centroid += x;
  centroid /= n;
  double mean_dist = 0.0;
  for (const auto& x : world) mean_dist += (x - centroid).norm();
  mean_dist /= n;
  const double scale = std::sqrt(3.0) / mean_dist;
  Eigen::MatrixXd a = Eigen::MatrixXd::Zero(2 * n, 12);
  for (int i = 0; i < n; ++i) {
    if (!(std::abs(bearing[i][2]) > 1e-12)) return false;
    const double u = bearing[i][0] / bearing[i][2], v = bearing[i][1] / bearing[i][2];
    Eigen::Vector4d xh;
    xh << scale * (world[i] - centroid), 1.0;
    a.block<1, 4>(2 * i, 0) = -xh.transpose();
    a.block<1, 4>(2 * i, 8) = u * xh.transpose();
    a.block<1, 4>(2 * i + 1, 4) = -xh.transpose();
    a.block<1, 4>(2 * i + 1, 8) = v * xh.transpose();
  }
  const Eigen::JacobiSVD<Eigen::MatrixXd> svd(a, Eigen::ComputeFullV);
  const Eigen::VectorXd p = svd.matrixV().col(11);
  Eigen::Matrix<double, 3, 4> pn;
  for (int r = 0; r < 3; ++r) pn.row(r) = p.segment<4>(4 * r).transpose();
  // Undo the normalisation: P = Pn T, T = [s I | -s centroid; 0 1].
  const Eigen::Matrix3d am = pn.leftCols<3>() * scale;
  const Eigen::Vector3d av = pn.col(3) - am * centroid;
  const double det = am.determinant();
  if (!(std::abs(det) > 0.0) || !std::isfinite(det)) return false;
  const double mu = std::cbrt(det);
  const Eigen::JacobiSVD<Eigen::Matrix3d> rs(am / mu, Eigen::ComputeFullU | Eigen::ComputeFullV);
  pose->m = rs.matrixU() * rs.matrixV().transpose();
  pose->center = -am.inverse() * av;
  return pose->m.determinant() > 0.0 && pose->center.allFinite();
}

// Sum of squared angles between observed bearings and the pose's bearings, rad^2 (infinite when a
// point is behind the camera).
double BearingError(const Pose& pose,
                    const std::vector<Eigen::Vector3d>& world,
                    const std::vector<Eigen::Vector3d>& bearing) {
  double sum = 0.0;
  for (size_t i = 0; i < world.size(); ++i) {
    const Eigen::Vector3d d = pose.m * (world[i] - pose.center);
    if (!(d.dot(bearing[i]) > 0.0)) return std::numeric_limits<double>::infinity();
    sum += d.normalized().cross(bearing[i]).squaredNorm();
  }
  return sum;
}

class ResectionProblem : public GaussMarkovProblem {
 public:
  ResectionProblem(const Camera& camera,
                   const std::vector<ResectionObservation>& obs,
                   const std::vector<Eigen::Vector2d>& ideal,
                   const std::vector<Eigen::Matrix2d>& w,
                   const Eop& start)
      : camera_(camera), obs_(obs), ideal_(ideal), w_(w), eop_(start) {}

  int NumParameters() const override { return kNumEop; }
  int NumObservations() const override { return 2 * static_cast<int>(obs_.size()); }
  std::string ParameterName(int i) const override { return camera_.name() + " " + EopName(i); }

  void Linearize(Eigen::VectorXd* y, Eigen::MatrixXd* a) override {
    const Eigen::Matrix3d m = RotationMatrix(eop_.omega(), eop_.phi(), eop_.kappa());
    for (size_t i = 0; i < obs_.size(); ++i) {
      Eigen::Matrix<double, 2, 6, Eigen::RowMajor> b;
      if (!CollinearityJacobian(camera_.iop().data(), eop_.data(), m, obs_[i].point.data(),
                                b.data(), static_cast<double*>(nullptr))) {
        throw GeometryError("resection of " + camera_.name() + ": control point " +
                            PointLabel(obs_, static_cast<int>(i)) +
                            " fell behind the camera during the iteration");
      }
      const Eigen::Vector3d rsq = PointInPhotoFrame(m, eop_.data(), obs_[i].point.data());
      double model[2];
      CollinearityPhoto(camera_.iop().data(), rsq, model);
      const Eigen::Vector2d e = ideal_[i] - Eigen::Vector2d(model[0], model[1]);
      y->segment<2>(2 * i) = w_[i] * e;
      a->block<2, 6>(2 * i, 0) = w_[i] * b;
    }
  }

  void Update(const Eigen::VectorXd& dx) override {
    for (int k = 0; k < kNumEop; ++k) eop_[k] += dx[k];
  }

  const Eop& eop() const { return eop_; }

 private:
  const Camera& camera_;
  const std::vector<ResectionObservation>& obs_;
  const std::vector<Eigen::Vector2d>& ideal_;
  const std::vector<Eigen::Matrix2d>& w_;
  Eop eop_;
};

}  // namespace

ResectionResult ResectCamera(const Camera& camera,
                             const std::vector<ResectionObservation>& obs,
                             const ResectionOptions& options) {
  std::string error;
  if (!options.Check(&error)) throw InputError("resection options: " + error);
  const std::string what = "resection of " + camera.name();
  const int n = static_cast<int>(obs.size());
  if (n < 3) {
    throw GeometryError(what + ": " + std::to_string(n) +
                        " control point(s), at least three are needed");
  }
  // Spread of the control: collinear (or coincident) control does not fix the rotation about
  // the line.
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (const auto& o : obs) {
    if (!o.point.allFinite()) {
      throw InputError(what + ": control point " + o.name + " has a non-finite coordinate");
    }
    centroid += o.point;
  }
  centroid /= n;
  Eigen::MatrixXd centred(3, n);
  for (int i = 0; i < n; ++i) centred.col(i) = obs[i].point - centroid;
  const Eigen::JacobiSVD<Eigen::MatrixXd> spread(centred);
  const Eigen::Vector3d sv = spread.singularValues();
  if (!(sv[1] > options.min_spread_ratio * sv[0])) {
    throw GeometryError(what + ": the control points " + PointList(obs) +
                        " are collinear (or coincident)");
  }

  std::vector<Eigen::Vector2d> ideal(n);
  std::vector<Eigen::Matrix2d> w(n);
  std::vector<Eigen::Vector3d> world(n), bearing(n);
  const Iop& iop = camera.iop();
  for (int i = 0; i < n; ++i) {
    const PhotoPoint p = camera.CorrectPhoto(obs[i].measured);
    ideal[i] = {p.x, p.y};
    w[i] = ObservationSqrtInformation(camera, obs[i].measured, obs[i].sigma_mm,
                                      options.weight_model);
    world[i] = obs[i].point;
    bearing[i] = Eigen::Vector3d(p.x - iop.xo(), p.y - iop.yo(), -iop.f()).normalized();
  }

  // Closed-form start: candidates from the DLT (non-coplanar, n >= 6) and from P3P on a few
  // well-spread triples, ranked by their bearing error on all points.
  std::vector<Pose> candidates;
  Pose dlt;
  bool dlt_good = false;
  if (n >= 6 && sv[2] > 0.05 * sv[0] && Dlt(world, bearing, &dlt)) {
    candidates.push_back(dlt);
    // A DLT within 0.01 rad RMS of every bearing is well inside LESS's convergence basin.
    dlt_good = BearingError(dlt, world, bearing) < 1e-4 * n;
  }
  if (!dlt_good) {
    // Triple 1: the point farthest from the centroid, the farthest from it, and the one making
    // the largest triangle; then a few more spread by index.
    int i0 = 0;
    for (int i = 1; i < n; ++i) {
      if (centred.col(i).norm() > centred.col(i0).norm()) i0 = i;
    }
    int i1 = i0 == 0 ? 1 : 0;
    for (int i = 0; i < n; ++i) {
      if ((world[i] - world[i0]).norm() > (world[i1] - world[i0]).norm()) i1 = i;
    }
    int i2 = -1;
    double best_area = 0.0;
    for (int i = 0; i < n; ++i) {
      const double area = (world[i1] - world[i0]).cross(world[i] - world[i0]).norm();
      if (area > best_area) {
        best_area = area;
        i2 = i;
      }
    }
    std::vector<std::array<int, 3>> triples;
    if (i2 >= 0) triples.push_back({i0, i1, i2});
    for (int k = 0; k < 4 && n > 3; ++k) {
      triples.push_back({k % n, (k + n / 3) % n, (k + 2 * n / 3) % n});
    }
    for (const auto& t : triples) {
      if (t[0] == t[1] || t[1] == t[2] || t[0] == t[2]) continue;
      const Eigen::Vector3d wp[3] = {world[t[0]], world[t[1]], world[t[2]]};
      const Eigen::Vector3d bp[3] = {bearing[t[0]], bearing[t[1]], bearing[t[2]]};
      if ((wp[1] - wp[0]).cross(wp[2] - wp[0]).norm() <=
          options.min_spread_ratio * sv[0] * sv[0]) {
        continue;
      }
      P3P(wp, bp, &candidates);
    }
  }
  double best = std::numeric_limits<double>::infinity();
  Pose start;
  for (const Pose& p : candidates) {
    const double e = BearingError(p, world, bearing);
    if (e < best) {
      best = e;
      start = p;
    }
  }
  if (!std::isfinite(best)) {
    throw GeometryError(what + ": no closed-form start (DLT / P3P) puts the control points " +
                        PointList(obs) + " in front of the camera");
  }
  const Eigen::Vector3d opk = OpkFromRotation(start.m);
  Eop eop0;
  eop0.omega() = opk[0];
  eop0.phi() = opk[1];
  eop0.kappa() = opk[2];
  for (int k = 0; k < 3; ++k) eop0[kEopXL + k] = start.center[k];

  // LESS refinement (Eq. 2.22-2.23).
  ResectionProblem problem(camera, obs, ideal, w, eop0);
  const LessSolution sol = SolveLess(&problem, options.less, what);

  ResectionResult result;
  result.eop = problem.eop();
  for (int k = 0; k < 3; ++k) result.eop[k] = WrapAngle(result.eop[k]);
  result.covariance = sol.cofactor;
  result.sigma0_hat = sol.sigma0_hat;
  result.redundancy = sol.redundancy;
  result.iterations = sol.iterations;
  result.residuals_mm.resize(n);
  const Eigen::Matrix3d m = RotationMatrix(result.eop.omega(), result.eop.phi(), result.eop.kappa());
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector3d rsq = PointInPhotoFrame(m, result.eop.data(), obs[i].point.data());
    double model[2];
    CollinearityPhoto(iop.data(), rsq, model);
    result.residuals_mm[i] = ideal[i] - Eigen::Vector2d(model[0], model[1]);
  }
  return result;
}

}  // namespace collinear
