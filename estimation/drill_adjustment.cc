#include "estimation/drill_adjustment.h"

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include <ceres/jet.h>

#include "estimation/camera_model.h"
#include "estimation/errors.h"
#include "estimation/less.h"
#include "estimation/skew.h"

namespace collinear {

namespace {

constexpr int kNumUnknowns = 5;  // dX, dY, dZ, u1, u2
using Matrix5d = Eigen::Matrix<double, 5, 5>;
using Vector5d = Eigen::Matrix<double, 5, 1>;

// One prepared sample: its corrected (ideal) photo point and the data its weight needs.
struct Sample {
  bool edge = false;
  bool width = false;            // a silhouette half-width (at `ideal`, on the imaged axis)
  Eigen::Vector2d ideal = Eigen::Vector2d::Zero();         // mm
  Eigen::Matrix2d correction = Eigen::Matrix2d::Identity();  // d ideal / d measured
  double sigma_mm = 0.0;         // axis: across the axis; edge: along it (measured photo mm)
  double across_sigma_mm = 0.0;  // edge: across the axis
  double s_m = 0.0;              // edge: offset along the axis
  double radius_m = 0.0;         // edge: radius of its circle (a BWB centre: the model offset)
  double half_width_mm = 0.0;    // width: measured, in the ideal photo plane
  double huber = 1.0;            // robust weight factor (on the weight, not the sigma)
  double normalized = 0.0;       // |whitened residual| at the last evaluation (before huber)
};

struct CameraData {
  int camera = -1;
  std::vector<Sample> samples;
  int num_axis = 0;
  int num_edges = 0;
  int num_centres = 0;  // a BWB centre observation (DrillCentreObservation)
  int num_widths = 0;   // silhouette half-widths
  bool active = true;
  std::string why;
  Eigen::Vector3d plane_normal = Eigen::Vector3d::Zero();  // of the measured axis plane
  bool has_plane = false;
};

std::string Names(const Rig& rig, const std::vector<CameraData>& cams, bool active_only) {
  std::string s;
  for (const CameraData& c : cams) {
    if (active_only && !c.active) continue;
    s += (s.empty() ? "" : ", ") + rig.cameras[c.camera].name();
  }
  return s;
}

// The axis residual with everything the solver needs: h, its gradients, and the unit normal of
// the imaged axis in the ideal photo plane (= dh / d ideal).
bool AxisResidual(const Camera& camera,
                  const Eigen::Vector3d& centre,
                  const Eigen::Vector3d& axis,
                  const Eigen::Vector2d& ideal,
                  double* h,
                  Eigen::RowVector3d* d_centre,
                  Eigen::RowVector3d* d_axis,
                  Eigen::Vector2d* normal) {
  const Eigen::Matrix3d& m = camera.rotation();
  const Iop& iop = camera.iop();
  const Eigen::Vector3d w = centre - camera.center();
  const Eigen::Vector3d mp = m * w.cross(axis);
  const double s2 = mp.x() * mp.x() + mp.y() * mp.y();
  if (!(s2 > 1e-30)) return false;
  const double s = std::sqrt(s2);
  const Eigen::Vector3d d(ideal.x() - iop.xo(), ideal.y() - iop.yo(), -iop.f());
  const double g = mp.dot(d);
  *h = g / s;
  if (normal) *normal = Eigen::Vector2d(mp.x(), mp.y()) / s;
  if (d_centre || d_axis) {
    // dh/dm' = d / s - g / s^3 (m'_1, m'_2, 0); m = w x a: dm/dC = -[a]x, dm/da = [w]x.
    Eigen::RowVector3d dh_dmp = d.transpose() / s;
    dh_dmp.x() -= g * mp.x() / (s2 * s);
    dh_dmp.y() -= g * mp.y() / (s2 * s);
    const Eigen::RowVector3d dh_dm = dh_dmp * m;
    if (d_centre) *d_centre = -dh_dm * Skew(axis);
    if (d_axis) *d_axis = dh_dm * Skew(w);
  }
  return true;
}

// The square-root information (upper W, W^T W = cov^-1) of a 2D covariance.
Eigen::Matrix2d SqrtInformation(const Eigen::Matrix2d& cov) {
  return Eigen::LLT<Eigen::Matrix2d>(cov.inverse()).matrixU();
}

struct SolveState {
  Eigen::Vector3d centre;
  Eigen::Vector3d axis;
  Matrix5d normal = Matrix5d::Zero();  // N at the solution
  double ssr = 0.0;                    // whitened, robustly weighted
  int num_obs = 0;
  int iterations = 0;
};

// One whitened scalar residual's row of a measured camera's axis or edge sample at an estimate, for
// the covariance of the errors shared by all samples of one image (DrillCommonErrors).
struct ImageRow {
  int cam = -1;                                  // index into the adjustment's cameras
  Eigen::Matrix<double, 1, 5> a = Eigen::Matrix<double, 1, 5>::Zero();  // whitened, robust
  // d y / d (axis offset px, axis tilt rad, edge shift px, edge scale): the change of y for a
  // unit common error of its image (DrillCommonErrors' four components).
  Eigen::Vector4d p = Eigen::Vector4d::Zero();
};

class DrillSolver {
 public:
  DrillSolver(const Rig& rig,
              std::vector<CameraData>* cams,
              const DrillAdjustmentOptions& options,
              const DrillPrior& prior)
      : rig_(rig), cams_(*cams), options_(options), prior_(prior) {}
  // Step halving on a growing ssr (a single camera's weak depth).
  void set_damped(bool damped) { damped_ = damped; }
  // Linearize's N for the reported covariance (DrillAdjustmentOptions::image_covariance_scale):
  // the measured cameras' axis and edge samples weighted by 1 / scale^2; the silhouette
  // half-widths, the BWB centres and the priors as given. Only N changes (not rhs, ssr or the
  // normalised residuals).
  void set_image_covariance_scale(double scale) { image_scale_ = scale; }
  // Linearize appends one ImageRow per scalar residual of the measured cameras' axis and edge
  // samples here (nullptr: none).
  void set_image_rows(std::vector<ImageRow>* rows) { rows_ = rows; }

  // Linearises at (c, a); fills N and rhs, the robustly weighted ssr and every sample's
  // normalised residual. Throws GeometryError when the model is behind a camera.
  void Linearize(const Eigen::Vector3d& c,
                 const Eigen::Vector3d& a,
                 const Eigen::Vector3d& prior_axis,
                 Matrix5d* n,
                 Vector5d* rhs,
                 double* ssr,
                 int* num_obs) {
    n->setZero();
    rhs->setZero();
    *ssr = 0.0;
    *num_obs = 0;
    const Eigen::Matrix<double, 3, 2> b = TangentBasis(a);
    const bool propagated = options_.weight_model == WeightModel::kPropagated;
    for (CameraData& cd : cams_) {
      if (!cd.active) continue;
      const Camera& cam = rig_.cameras[cd.camera];
      // The imaged axis' unit normal in the ideal photo plane at this estimate, for the edges'
      // along/across split (one per camera: the axis' image is nearly straight over the chuck).
      double h0;
      Eigen::Vector2d axis_normal;
      if (!AxisResidual(cam, c, a, Eigen::Vector2d(cam.iop().xo(), cam.iop().yo()), &h0, nullptr,
                        nullptr, &axis_normal)) {
        throw GeometryError("drill adjustment: camera " + cam.name() +
                            " sees the drill axis end-on");
      }
      // The information of this camera's image samples in N (set_image_covariance_scale).
      const double image_info = cd.num_centres > 0 ? 1.0 : 1.0 / (image_scale_ * image_scale_);
      // The common errors' patterns (ImageRow::p): across / along the imaged axis by one pixel,
      // the along-axis coordinate t (px) of a sample from the tilt's pivot (axis samples) or
      // from the edges' mean (edge samples).
      const int cam_index = static_cast<int>(&cd - cams_.data());
      const bool record = rows_ != nullptr && cd.num_centres == 0;
      const double ps = cam.pixel_size_mm();
      const Eigen::Vector2d along_axis(-axis_normal.y(), axis_normal.x());
      Eigen::Vector2d mean_axis = Eigen::Vector2d::Zero(), mean_edge = Eigen::Vector2d::Zero();
      if (record) {
        int na = 0, ne = 0;
        for (const Sample& sm : cd.samples) {
          if (sm.width) continue;
          (sm.edge ? mean_edge : mean_axis) += sm.ideal;
          ++(sm.edge ? ne : na);
        }
        if (na > 0) mean_axis /= na;
        if (ne > 0) mean_edge /= ne;
      }
      // The tilt turns the imaged axis about the stripes (the chuck, the BWB centre's image)
      // when the camera has edge samples: the measured slopes' errors do not move the line there.
      const Eigen::Vector2d tilt_pivot = mean_edge.isZero() ? mean_axis : mean_edge;
      for (Sample& sm : cd.samples) {
        if (sm.width) {
          // Measured minus modelled half-width; derivatives by automatic differentiation.
          using Jet = ceres::Jet<double, 6>;
          Eigen::Matrix<Jet, 3, 1> cj, aj;
          for (int i = 0; i < 3; ++i) {
            cj[i] = Jet(c[i], i);
            aj[i] = Jet(a[i], 3 + i);
          }
          Jet iop[kNumIop], eop[kNumEop], xy[2] = {Jet(sm.ideal.x()), Jet(sm.ideal.y())};
          for (int i = 0; i < kNumIop; ++i) iop[i] = Jet(cam.iop().data()[i]);
          for (int i = 0; i < kNumEop; ++i) eop[i] = Jet(cam.eop().data()[i]);
          Jet w;
          if (!DrillHalfWidth(iop, eop, cj, aj, sm.radius_m, xy, &w)) {
            throw GeometryError("drill adjustment: camera " + cam.name() +
                                " is inside a drill part's cylinder or sees it edge-on");
          }
          const double wgt = std::sqrt(sm.huber) / sm.sigma_mm;
          Eigen::Matrix<double, 1, 5> row;
          row << w.v.head<3>().transpose(), w.v.tail<3>().transpose() * b;
          row *= wgt;
          const double y = (sm.half_width_mm - w.a) * wgt;
          n->noalias() += row.transpose() * row;
          *rhs += row.transpose() * y;
          *ssr += y * y;
          sm.normalized = std::abs(sm.half_width_mm - w.a) / sm.sigma_mm;
          *num_obs += 1;
        } else if (!sm.edge) {
          double h;
          Eigen::RowVector3d dc, da;
          Eigen::Vector2d nrm;
          AxisResidual(cam, c, a, sm.ideal, &h, &dc, &da, &nrm);
          const double sigma =
              propagated ? sm.sigma_mm * (sm.correction.transpose() * nrm).norm() : sm.sigma_mm;
          const double wgt = std::sqrt(sm.huber) / sigma;
          Eigen::Matrix<double, 1, 5> row;
          row << dc, da * b;
          row *= wgt;
          const double y = -h * wgt;
          if (record) {
            // A measured point moved by d raises h by nrm . d: y = -h wgt falls by wgt nrm . d.
            const double t_px = along_axis.dot(sm.ideal - tilt_pivot) / ps;
            const double across = -wgt * nrm.dot(axis_normal) * ps;
            ImageRow r;
            r.cam = cam_index;
            r.a = row;
            r.p << across, across * t_px, 0.0, 0.0;
            rows_->push_back(r);
          }
          n->noalias() += image_info * row.transpose() * row;
          *rhs += row.transpose() * y;
          *ssr += y * y;
          sm.normalized = std::abs(h) / sigma;
          *num_obs += 1;
        } else {
          Eigen::Vector2d model;
          Eigen::Matrix<double, 2, 3> dc, da;
          if (!DrillEdgeIdealPhoto(cam, c, a, sm.s_m, sm.radius_m, &model, &dc, &da)) {
            throw GeometryError("drill adjustment: a stripe edge is behind camera " + cam.name());
          }
          // Along/across the imaged axis in measured coordinates, propagated to the ideal ones.
          const Eigen::Vector2d along_ideal(-axis_normal.y(), axis_normal.x());
          Eigen::Matrix2d jc = propagated ? sm.correction : Eigen::Matrix2d::Identity();
          Eigen::Vector2d u = jc.inverse() * along_ideal;
          u.normalize();
          const Eigen::Vector2d v(-u.y(), u.x());
          const Eigen::Matrix2d cov =
              jc *
              (sm.sigma_mm * sm.sigma_mm * u * u.transpose() +
               sm.across_sigma_mm * sm.across_sigma_mm * v * v.transpose()) *
              jc.transpose();
          const Eigen::Matrix2d w = SqrtInformation(cov);
          const Eigen::Vector2d e = w * (sm.ideal - model);
          sm.normalized = e.norm();
          const double sw = std::sqrt(sm.huber);
          Eigen::Matrix<double, 2, 5> rows;
          rows << w * dc, w * da * b;
          rows *= sw;
          const Eigen::Vector2d y = e * sw;
          if (record) {
            // A measured point moved by d changes e = W (ideal - model) by W d.
            const double t_px = along_axis.dot(sm.ideal - mean_edge) / ps;
            const Eigen::Vector2d shift = sw * w * along_axis * ps;
            for (int i = 0; i < 2; ++i) {
              ImageRow r;
              r.cam = cam_index;
              r.a = rows.row(i);
              r.p << 0.0, 0.0, shift[i], shift[i] * t_px;
              rows_->push_back(r);
            }
          }
          n->noalias() += image_info * rows.transpose() * rows;
          *rhs += rows.transpose() * y;
          *ssr += y.squaredNorm();
          *num_obs += 2;
        }
      }
    }
    if (prior_.centre) {
      const Eigen::Matrix3d w =
          Eigen::LLT<Eigen::Matrix3d>(prior_.centre_covariance.inverse()).matrixU();
      const Eigen::Vector3d y = w * (*prior_.centre - c);
      n->topLeftCorner<3, 3>() += w.transpose() * w;
      rhs->head<3>() += w.transpose() * y;
      *ssr += y.squaredNorm();
      *num_obs += 3;
    }
    if (prior_.axis) {
      const Eigen::Matrix<double, 3, 2> b0 = TangentBasis(prior_axis);
      const Eigen::Matrix2d rows = b0.transpose() * b / prior_.axis_sigma_rad;
      const Eigen::Vector2d y = b0.transpose() * (prior_axis - a) / prior_.axis_sigma_rad;
      n->bottomRightCorner<2, 2>() += rows.transpose() * rows;
      rhs->tail<2>() += rows.transpose() * y;
      *ssr += y.squaredNorm();
      *num_obs += 2;
    }
  }

  // Gauss-Markov iterations to convergence from state->centre, axis; then N and the residuals
  // at the solution.
  void Solve(SolveState* state) {
    const std::string what = "drill adjustment (cameras " + Names(rig_, cams_, true) + ")";
    LessOptions less;
    less.max_iterations = options_.max_iterations;
    less.tolerance_sigma = options_.tolerance_sigma;
    IterationControl control(less, what);
    const ParameterNamer namer = [](int i) {
      static const char* kNames[] = {"centre X", "centre Y", "centre Z", "axis u1", "axis u2"};
      return std::string(kNames[i]);
    };
    Eigen::Vector3d prior_axis = Eigen::Vector3d::UnitZ();
    if (prior_.axis) {
      prior_axis = prior_.axis->normalized();
      if (prior_axis.dot(state->axis) < 0.0) prior_axis = -prior_axis;
    }
    Matrix5d n;
    Vector5d rhs;
    while (true) {
      Linearize(state->centre, state->axis, prior_axis, &n, &rhs, &state->ssr, &state->num_obs);
      if (state->num_obs < kNumUnknowns) {
        throw GeometryError(what + ": " + std::to_string(state->num_obs) +
                            " observations for 5 unknowns");
      }
      const NormalFactor factor(n, less.rank_tolerance, namer, what);
      Vector5d dx = factor.Solve(rhs);
      const Eigen::Matrix<double, 3, 2> b = TangentBasis(state->axis);
      const double step_norm = std::sqrt(std::max(0.0, dx.dot(rhs)));
      if (damped_ && step_norm > 0.1) {
        // One camera's depth is weak and the model bends along it: a full Gauss-Newton step can
        // overshoot and oscillate. Halve it while the (robustly weighted) ssr grows (not near
        // the solution, where rounding would stall the convergence).
        const double ssr0 = state->ssr;
        for (int halving = 0; halving < 6; ++halving) {
          const Eigen::Vector3d c1 = state->centre + dx.head<3>();
          const Eigen::Vector3d a1 = (state->axis + b * dx.tail<2>()).normalized();
          Matrix5d n1;
          Vector5d rhs1;
          double ssr1;
          int num1;
          try {
            Linearize(c1, a1, prior_axis, &n1, &rhs1, &ssr1, &num1);
          } catch (const GeometryError&) {
            ssr1 = std::numeric_limits<double>::infinity();
          }
          if (ssr1 <= ssr0 * (1.0 + 1e-12) + 1e-12) break;
          dx *= 0.5;
        }
      }
      state->centre += dx.head<3>();
      state->axis = (state->axis + b * dx.tail<2>()).normalized();
      ++state->iterations;
      if (control.Step(step_norm)) break;
    }
    // N, the residuals and the normalised residuals at the solution itself.
    Linearize(state->centre, state->axis, prior_axis, &n, &rhs, &state->ssr, &state->num_obs);
    state->normal = n;
  }

 private:
  const Rig& rig_;
  std::vector<CameraData>& cams_;
  const DrillAdjustmentOptions& options_;
  const DrillPrior& prior_;
  bool damped_ = false;
  double image_scale_ = 1.0;
  std::vector<ImageRow>* rows_ = nullptr;
};

// Per camera: rms of the normalised residuals over its scalar residuals, each clipped at `clip`
// when clip > 0 (so that one gross sample, which Huber already down-weights, does not condemn
// the camera: only a camera most of whose samples do not fit reaches the clip).
double CameraRms(const CameraData& cd, double clip = 0.0) {
  double ss = 0.0;
  int count = 0;
  for (const Sample& s : cd.samples) {
    const double v = clip > 0.0 ? std::min(s.normalized, clip) : s.normalized;
    ss += v * v;
    count += s.edge ? 2 : 1;
  }
  return count > 0 ? std::sqrt(ss / count) : 0.0;
}

// The geometry checks for the active cameras; throws GeometryError when the solve is not
// determined. Returns the axis from the planes when they determine it (sign arbitrary).
// The largest angle between the measured axis planes of the active cameras, rad (0 for fewer
// than two planes).
double LargestPlaneAngle(const std::vector<CameraData>& cams) {
  double best = 0.0;
  for (size_t i = 0; i < cams.size(); ++i) {
    if (!cams[i].active || !cams[i].has_plane) continue;
    for (size_t j = i + 1; j < cams.size(); ++j) {
      if (!cams[j].active || !cams[j].has_plane) continue;
      best = std::max(best, cams[i].plane_normal.cross(cams[j].plane_normal).norm());
    }
  }
  return std::asin(std::min(1.0, best));
}

std::optional<Eigen::Vector3d> CheckGeometry(const Rig& rig,
                                             const std::vector<CameraData>& cams,
                                             const DrillAdjustmentOptions& options,
                                             const DrillPrior& prior) {
  std::vector<const CameraData*> planes;
  int edges = 0;
  for (const CameraData& cd : cams) {
    if (!cd.active) continue;
    if (cd.has_plane) planes.push_back(&cd);
    edges += cd.num_edges + cd.num_centres;
  }
  if (planes.empty()) {
    throw GeometryError("drill adjustment: no camera with at least two axis samples (cameras " +
                        Names(rig, cams, true) + ")");
  }
  if (edges == 0 && !prior.centre) {
    throw GeometryError("drill adjustment: no stripe-edge samples (cameras " +
                        Names(rig, cams, true) +
                        ") and no centre prior: the centre along the axis is not determined");
  }
  if (planes.size() == 1) {
    if (!prior.axis && planes[0]->num_widths < options.min_monocular_widths) {
      throw GeometryError("drill adjustment: a single camera (" +
                          rig.cameras[planes[0]->camera].name() +
                          ") sees the axis, with " + std::to_string(planes[0]->num_widths) +
                          " silhouette half-widths (" +
                          std::to_string(options.min_monocular_widths) +
                          " needed), and there is no axis prior");
    }
    return std::nullopt;
  }
  const double angle = LargestPlaneAngle(cams);
  if (angle < options.min_plane_angle_rad) {
    if (!prior.axis) {
      std::ostringstream msg;
      msg << "drill adjustment: the axis planes of cameras " << Names(rig, cams, true)
          << " are nearly parallel (largest angle " << angle * 180.0 / M_PI
          << " deg) and there is no axis prior: the axis is not determined";
      throw GeometryError(msg.str());
    }
    return std::nullopt;
  }
  Eigen::Matrix3d s = Eigen::Matrix3d::Zero();
  for (const CameraData* cd : planes) s += cd->plane_normal * cd->plane_normal.transpose();
  Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(s);
  return eig.eigenvectors().col(0);  // smallest eigenvalue: the direction in every plane
}

bool CanDrop(const Rig& rig,
             std::vector<CameraData>* cams,
             int which,
             const DrillAdjustmentOptions& options,
             const DrillPrior& prior) {
  CameraData& cd = (*cams)[which];
  cd.active = false;
  bool ok = true;
  try {
    CheckGeometry(rig, *cams, options, prior);
    // Without an axis prior the rest must determine the axis well: with nearly parallel
    // planes a wrong camera among them would fit as well as a right one.
    if (!prior.axis && LargestPlaneAngle(*cams) < options.min_drop_plane_angle_rad) ok = false;
  } catch (const GeometryError&) {
    ok = false;
  }
  cd.active = true;
  return ok;
}

// The sandwich covariance of (C, u1, u2) at the solution (DrillCommonErrors): the estimate's
// N^-1 A^T W with W the samples' own weights (Huber included), applied to the image samples'
// independent errors at their sigmas times independent_scale, to the widths', centres' and
// priors' at theirs, and to each measured camera's common errors (the ImageRow patterns).
Matrix5d CommonErrorCovariance(const Rig& rig,
                               std::vector<CameraData>* cams,
                               const DrillAdjustmentOptions& options,
                               const DrillPrior& prior,
                               const SolveState& state) {
  Eigen::Vector3d prior_axis = Eigen::Vector3d::UnitZ();
  if (prior.axis) {
    prior_axis = prior.axis->normalized();
    if (prior_axis.dot(state.axis) < 0.0) prior_axis = -prior_axis;
  }
  std::vector<ImageRow> rows;
  DrillSolver solver(rig, cams, options, prior);
  solver.set_image_rows(&rows);
  Matrix5d n;
  Vector5d rhs;
  double ssr;
  int num;
  solver.Linearize(state.centre, state.axis, prior_axis, &n, &rhs, &ssr, &num);
  const NormalFactor factor(n, LessOptions().rank_tolerance,
                            [](int i) { return "parameter " + std::to_string(i); },
                            "drill adjustment");
  const Matrix5d ninv = factor.Inverse();
  Matrix5d image = Matrix5d::Zero();
  for (const ImageRow& r : rows) image.noalias() += r.a.transpose() * r.a;
  const DrillCommonErrors& c = options.common;
  const double s2 = c.independent_scale * c.independent_scale;
  Matrix5d middle = n + (s2 - 1.0) * image;
  const Eigen::Vector4d var(c.across_px * c.across_px, c.tilt_rad * c.tilt_rad,
                            c.along_px * c.along_px, c.scale * c.scale);
  for (size_t k = 0; k < cams->size(); ++k) {
    // A^T W p per component: the normal equations' right-hand side of a unit common error.
    Eigen::Matrix<double, 5, 4> g = Eigen::Matrix<double, 5, 4>::Zero();
    for (const ImageRow& r : rows) {
      if (r.cam == static_cast<int>(k)) g.noalias() += r.a.transpose() * r.p.transpose();
    }
    middle.noalias() += g * var.asDiagonal() * g.transpose();
  }
  return ninv * middle * ninv;
}

}  // namespace

bool DrillGeometry::Check(std::string* error) const {
  if (!(radius_m > 0.0)) {
    *error = "radius_m must be > 0";
    return false;
  }
  if (!(stripe_width_m > 0.0)) {
    *error = "stripe_width_m must be > 0";
    return false;
  }
  if (!(bit_length_m > 0.0)) {
    *error = "bit_length_m must be > 0";
    return false;
  }
  return true;
}

const char* DrillCovarianceName(DrillCovariance c) {
  switch (c) {
    case DrillCovariance::kAPriori:
      return "a_priori";
    case DrillCovariance::kEstimated:
      return "estimated";
    case DrillCovariance::kLarger:
      return "larger";
  }
  return "?";
}

DrillCovariance DrillCovarianceFromName(const std::string& name) {
  for (DrillCovariance c :
       {DrillCovariance::kAPriori, DrillCovariance::kEstimated, DrillCovariance::kLarger}) {
    if (name == DrillCovarianceName(c)) return c;
  }
  throw InputError("", 0, "drill covariance",
                   "unknown '" + name + "' (a_priori, estimated or larger)");
}

bool DrillCommonErrors::Check(std::string* error) const {
  for (double v : {across_px, tilt_rad, along_px, scale}) {
    if (!(v >= 0.0) || !std::isfinite(v)) {
      *error = "common: across_px, tilt_rad, along_px and scale must be finite and >= 0";
      return false;
    }
  }
  if (!(independent_scale > 0.0) || !std::isfinite(independent_scale)) {
    *error = "common: independent_scale must be finite and > 0";
    return false;
  }
  if (min_cameras < 1) {
    *error = "common: min_cameras must be >= 1";
    return false;
  }
  return true;
}

double ChiSquareQuantile(int r, double p) {
  // The standard normal's (1 - p) quantile by bisection on erfc, then Wilson-Hilferty.
  double lo = 0.0, hi = 40.0;
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    (0.5 * std::erfc(mid / std::sqrt(2.0)) > p ? lo : hi) = mid;
  }
  const double z = 0.5 * (lo + hi);
  const double k = 2.0 / (9.0 * r);
  const double c = 1.0 - k + z * std::sqrt(k);
  return r * c * c * c;
}

bool DrillAdjustmentOptions::Check(std::string* error) const {
  if (!geometry.Check(error)) {
    *error = "geometry: " + *error;
    return false;
  }
  if (!common.Check(error)) return false;
  if (!(two_camera_gate_probability == 0.0 ||
        (two_camera_gate_probability > 0.0 && two_camera_gate_probability < 0.5))) {
    *error = "two_camera_gate_probability must be 0 (no gate) or in (0, 0.5)";
    return false;
  }
  if (max_iterations < 1) {
    *error = "max_iterations must be >= 1";
    return false;
  }
  if (!(tolerance_sigma > 0.0)) {
    *error = "tolerance_sigma must be > 0";
    return false;
  }
  if (!(huber_k >= 0.0)) {
    *error = "huber_k must be >= 0 (0: no down-weighting)";
    return false;
  }
  if (max_reweightings < 0) {
    *error = "max_reweightings must be >= 0";
    return false;
  }
  if (!(max_camera_rms >= 0.0)) {
    *error = "max_camera_rms must be >= 0 (0: never drop a camera)";
    return false;
  }
  if (!(image_covariance_scale > 0.0) || !std::isfinite(image_covariance_scale)) {
    *error = "image_covariance_scale must be finite and > 0";
    return false;
  }
  if (!(min_plane_angle_rad > 0.0 && min_plane_angle_rad < M_PI / 2)) {
    *error = "min_plane_angle_rad must be in (0, pi/2)";
    return false;
  }
  if (!(min_drop_plane_angle_rad >= 0.0 && min_drop_plane_angle_rad < M_PI / 2)) {
    *error = "min_drop_plane_angle_rad must be in [0, pi/2)";
    return false;
  }
  if (min_monocular_widths < 1) {
    *error = "min_monocular_widths must be >= 1";
    return false;
  }
  return true;
}

int DrillAdjustmentResult::num_cameras_used() const {
  return static_cast<int>(
      std::count_if(cameras.begin(), cameras.end(), [](const DrillCameraFit& f) { return f.used; }));
}

Eigen::Matrix<double, 3, 2> TangentBasis(const Eigen::Vector3d& a) {
  // The coordinate axis least aligned with a, crossed with a.
  Eigen::Index k;
  a.cwiseAbs().minCoeff(&k);
  const Eigen::Vector3d e = Eigen::Vector3d::Unit(k);
  const Eigen::Vector3d b1 = a.cross(e).normalized();
  Eigen::Matrix<double, 3, 2> b;
  b.col(0) = b1;
  b.col(1) = a.cross(b1);
  return b;
}

Eigen::Matrix<double, 3, 5> DrillTipJacobian(const Eigen::Matrix<double, 3, 2>& tangent,
                                             double bit_length_m) {
  Eigen::Matrix<double, 3, 5> j;
  j << Eigen::Matrix3d::Identity(), bit_length_m * tangent;
  return j;
}

bool DrillAxisDistance(const Camera& camera,
                       const Eigen::Vector3d& centre,
                       const Eigen::Vector3d& axis,
                       const Eigen::Vector2d& ideal_mm,
                       double* h_mm,
                       Eigen::RowVector3d* d_centre,
                       Eigen::RowVector3d* d_axis) {
  return AxisResidual(camera, centre, axis, ideal_mm, h_mm, d_centre, d_axis, nullptr);
}

bool DrillEdgeIdealPhoto(const Camera& camera,
                         const Eigen::Vector3d& centre,
                         const Eigen::Vector3d& axis,
                         double s_m,
                         double radius_m,
                         Eigen::Vector2d* ideal_mm,
                         Eigen::Matrix<double, 2, 3>* d_centre,
                         Eigen::Matrix<double, 2, 3>* d_axis) {
  const Eigen::Vector3d v = camera.center() - centre;
  const double av = axis.dot(v);
  const Eigen::Vector3d p = v - axis * av;
  const double len = p.norm();
  Eigen::Vector3d e = centre + s_m * axis;
  Eigen::Matrix3d de_dc = Eigen::Matrix3d::Identity();
  Eigen::Matrix3d de_da = s_m * Eigen::Matrix3d::Identity();
  if (len * len > 1e-18) {
    const Eigen::Vector3d n = p / len;
    e += radius_m * n;
    // n = p / |p|, dn/dp = (I - n n^T) / |p|; p = v - a (a.v): dp/dC = -(I - a a^T),
    // dp/da = -(a v^T + (a.v) I). (I - n n^T)(I - a a^T) = I - n n^T - a a^T as n is
    // perpendicular to a.
    const Eigen::Matrix3d k = (Eigen::Matrix3d::Identity() - n * n.transpose()) / len;
    de_dc -= (radius_m / len) *
             (Eigen::Matrix3d::Identity() - n * n.transpose() - axis * axis.transpose());
    de_da -= radius_m * k * (axis * v.transpose() + av * Eigen::Matrix3d::Identity());
  }
  const Eigen::Matrix3d& m = camera.rotation();
  Eigen::Matrix<double, 2, 3, Eigen::RowMajor> bcoef;
  if (!CollinearityJacobian(camera.iop().data(), camera.eop().data(), m, e.data(),
                            static_cast<double*>(nullptr), bcoef.data())) {
    return false;
  }
  const Eigen::Vector3d rsq = PointInPhotoFrame(m, camera.eop().data(), e.data());
  CollinearityPhoto(camera.iop().data(), rsq, ideal_mm->data());
  if (d_centre) *d_centre = bcoef * de_dc;
  if (d_axis) *d_axis = bcoef * de_da;
  return true;
}

DrillAdjustmentResult AdjustDrill(const Rig& rig,
                                  const std::vector<DrillImageObservation>& obs,
                                  const Eigen::Vector3d& centre_guess,
                                  const Eigen::Vector3d& axis_guess,
                                  const DrillAdjustmentOptions& options,
                                  const DrillPrior& prior,
                                  const std::vector<DrillCentreObservation>& centres) {
  std::string error;
  if (!options.Check(&error)) throw InputError("", 0, "drill adjustment options", error);
  if (!centre_guess.allFinite() || !axis_guess.allFinite() || !(axis_guess.norm() > 0.0)) {
    throw InputError("", 0, "drill guess", "the centre and axis guesses must be finite, the axis "
                                           "non-zero");
  }
  if (prior.centre && (!prior.centre->allFinite() || !prior.centre_covariance.allFinite() ||
                       Eigen::LLT<Eigen::Matrix3d>(prior.centre_covariance).info() !=
                           Eigen::Success)) {
    throw InputError("", 0, "drill prior", "the centre prior must be finite with a positive "
                                           "definite covariance");
  }
  if (prior.axis && (!prior.axis->allFinite() || !(prior.axis->norm() > 0.0) ||
                     !(prior.axis_sigma_rad > 0.0))) {
    throw InputError("", 0, "drill prior", "the axis prior must be finite and non-zero with "
                                           "axis_sigma_rad > 0");
  }
  // Prepare: corrected samples and the measured axis planes.
  std::vector<CameraData> cams(obs.size() + centres.size());
  for (size_t i = 0; i < obs.size(); ++i) {
    const DrillImageObservation& o = obs[i];
    if (o.camera < 0 || o.camera >= static_cast<int>(rig.cameras.size())) {
      throw InputError("", 0, "camera", "drill observation " + std::to_string(i) +
                                            ": camera index " + std::to_string(o.camera) +
                                            " is not in the rig");
    }
    const Camera& cam = rig.cameras[o.camera];
    if (!cam.has_image_geometry()) {
      throw InputError("", 0, "camera", "camera " + cam.name() + " has no image geometry");
    }
    for (size_t j = 0; j < i; ++j) {
      if (obs[j].camera == o.camera) {
        throw InputError("", 0, "camera", "camera " + cam.name() + " is observed twice");
      }
    }
    CameraData& cd = cams[i];
    cd.camera = o.camera;
    const double ps = cam.pixel_size_mm();
    auto prepare = [&](const PixelPoint& px, Sample* s) {
      if (!std::isfinite(px.c) || !std::isfinite(px.r)) {
        throw InputError("", 0, "pixel", "camera " + cam.name() + ": a drill sample is not finite");
      }
      const PhotoPoint meas = cam.PixelToPhoto(px);
      const PhotoPoint ideal = cam.CorrectPhoto(meas);
      s->ideal = {ideal.x, ideal.y};
      s->correction = cam.CorrectPhotoJacobian(meas);
    };
    Eigen::Matrix3d rays = Eigen::Matrix3d::Zero();
    for (const DrillAxisSample& a : o.axis) {
      if (!(a.sigma_px > 0.0) || !std::isfinite(a.sigma_px)) {
        throw InputError("", 0, "sigma_px", "camera " + cam.name() + ": an axis sample's sigma "
                                                                     "must be finite and > 0");
      }
      Sample s;
      prepare(a.pixel, &s);
      s.sigma_mm = a.sigma_px * ps;
      cd.samples.push_back(s);
      const Eigen::Vector3d ray = cam.RayDirection(a.pixel);
      rays += ray * ray.transpose();
      ++cd.num_axis;
      if (a.half_width_px > 0.0) {
        if (!std::isfinite(a.half_width_px) || !(a.half_width_sigma_px > 0.0) ||
            !std::isfinite(a.half_width_sigma_px) || !(a.radius_m > 0.0) ||
            !std::isfinite(a.radius_m)) {
          throw InputError("", 0, "half_width_px",
                           "camera " + cam.name() +
                               ": a silhouette half-width needs a finite sigma > 0 and the "
                               "part's radius_m > 0");
        }
        // The two silhouette points across the measured image direction, corrected: the
        // half-width in the ideal photo plane (the lens correction scales it locally).
        Eigen::Vector2d across(-o.axis_dr, o.axis_dc);
        if (!(across.norm() > 0.0)) {
          throw InputError("", 0, "axis_dc", "camera " + cam.name() +
                                                 ": silhouette half-widths need the measured "
                                                 "image direction");
        }
        across.normalize();
        const double hw = a.half_width_px;
        const PhotoPoint l = cam.CorrectPhoto(cam.PixelToPhoto(
            {a.pixel.c - hw * across.x(), a.pixel.r - hw * across.y()}));
        const PhotoPoint r = cam.CorrectPhoto(cam.PixelToPhoto(
            {a.pixel.c + hw * across.x(), a.pixel.r + hw * across.y()}));
        Sample w = s;
        w.width = true;
        w.half_width_mm = 0.5 * std::hypot(r.x - l.x, r.y - l.y);
        w.sigma_mm = a.half_width_sigma_px * w.half_width_mm / hw;
        w.radius_m = a.radius_m;
        cd.samples.push_back(w);
        ++cd.num_widths;
      }
    }
    for (const DrillEdgeSample& e : o.edges) {
      if (e.edge < 0 || e.edge > 3) {
        throw InputError("", 0, "edge", "camera " + cam.name() + ": stripe edge index " +
                                            std::to_string(e.edge) + " is not 0..3");
      }
      if (!(e.sigma_px > 0.0) || !std::isfinite(e.sigma_px) || !(e.across_sigma_px > 0.0) ||
          !std::isfinite(e.across_sigma_px)) {
        throw InputError("", 0, "sigma_px", "camera " + cam.name() + ": an edge sample's sigmas "
                                                                     "must be finite and > 0");
      }
      Sample s;
      s.edge = true;
      prepare(e.pixel, &s);
      s.sigma_mm = e.sigma_px * ps;
      s.across_sigma_mm = e.across_sigma_px * ps;
      s.s_m = options.geometry.EdgeOffset(e.edge);
      s.radius_m = options.geometry.radius_m;
      cd.samples.push_back(s);
      ++cd.num_edges;
    }
    if (cd.num_axis >= 2) {
      // The plane through O containing every axis ray: its normal is the smallest eigenvector.
      Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(rays);
      cd.plane_normal = eig.eigenvectors().col(0);
      // Two axis samples must be apart for a plane (a spread below 1e-12 rad^2 is one ray).
      cd.has_plane = eig.eigenvalues()(1) > 1e-12;
    }
  }
  for (size_t i = 0; i < centres.size(); ++i) {
    const DrillCentreObservation& o = centres[i];
    if (o.camera < 0 || o.camera >= static_cast<int>(rig.cameras.size())) {
      throw InputError("", 0, "camera", "BWB centre observation " + std::to_string(i) +
                                            ": camera index " + std::to_string(o.camera) +
                                            " is not in the rig");
    }
    const Camera& cam = rig.cameras[o.camera];
    for (size_t j = 0; j < obs.size() + i; ++j) {
      if (cams[j].camera == o.camera) {
        throw InputError("", 0, "camera", "camera " + cam.name() + " is observed twice");
      }
    }
    if (!cam.has_image_geometry() || !std::isfinite(o.pixel.c) || !std::isfinite(o.pixel.r) ||
        !(o.along_sigma_px > 0.0) || !(o.across_sigma_px > 0.0) || !(o.offset_m >= 0.0) ||
        !std::isfinite(o.along_sigma_px + o.across_sigma_px + o.offset_m)) {
      throw InputError("", 0, "BWB centre", "camera " + cam.name() +
                                                ": the BWB centre observation needs image "
                                                "geometry, a finite pixel, sigmas > 0 and an "
                                                "offset >= 0");
    }
    CameraData& cd = cams[obs.size() + i];
    cd.camera = o.camera;
    Sample s;
    s.edge = true;
    const PhotoPoint meas = cam.PixelToPhoto(o.pixel);
    const PhotoPoint ideal = cam.CorrectPhoto(meas);
    s.ideal = {ideal.x, ideal.y};
    s.correction = cam.CorrectPhotoJacobian(meas);
    s.sigma_mm = o.along_sigma_px * cam.pixel_size_mm();
    s.across_sigma_mm = o.across_sigma_px * cam.pixel_size_mm();
    s.s_m = 0.0;  // the apparent centre C + k r n is the edge construction at s = 0
    s.radius_m = o.offset_m;
    cd.samples.push_back(s);
    cd.num_centres = 1;
  }
  const std::optional<Eigen::Vector3d> plane_axis = CheckGeometry(rig, cams, options, prior);

  // Start: the planes' axis when they determine it, else the prior's, else the guess; the sign
  // from the measured image directions (their majority), else the guess.
  Eigen::Vector3d a = axis_guess.normalized();
  if (plane_axis) {
    a = plane_axis->dot(a) < 0.0 ? Eigen::Vector3d(-*plane_axis) : *plane_axis;
  } else if (prior.axis) {
    a = prior.axis->dot(a) < 0.0 ? Eigen::Vector3d(-prior.axis->normalized())
                                 : prior.axis->normalized();
  }
  // One camera's axis lies in its measured plane: start there.
  {
    int num_planes = 0;
    Eigen::Vector3d normal = Eigen::Vector3d::Zero();
    for (const CameraData& cd : cams) {
      if (cd.has_plane) ++num_planes, normal = cd.plane_normal;
    }
    const Eigen::Vector3d in_plane = a - normal * normal.dot(a);
    if (num_planes == 1 && in_plane.norm() > 0.1) a = in_plane.normalized();
  }
  double vote = 0.0;
  for (size_t i = 0; i < obs.size(); ++i) {
    const Eigen::Vector2d measured(obs[i].axis_dc, obs[i].axis_dr);
    if (!(measured.norm() > 0.0)) continue;
    const Camera& cam = rig.cameras[obs[i].camera];
    PixelPoint p0, p1;
    if (cam.ProjectToPixel(centre_guess, &p0) != ProjectionStatus::kOk ||
        cam.ProjectToPixel(centre_guess + 0.05 * a, &p1) != ProjectionStatus::kOk) {
      continue;
    }
    const Eigen::Vector2d predicted(p1.c - p0.c, p1.r - p0.r);
    if (predicted.norm() > 1e-9) vote += predicted.normalized().dot(measured.normalized());
  }
  if (vote < 0.0) a = -a;

  DrillSolver solver(rig, &cams, options, prior);
  solver.set_damped(std::count_if(cams.begin(), cams.end(),
                                  [](const CameraData& c) { return c.has_plane; }) == 1 &&
                    std::any_of(cams.begin(), cams.end(),
                                [](const CameraData& c) { return c.num_widths > 0; }));
  int total_iterations = 0;
  // A robust solve of the active cameras from `start`: least squares, then Huber reweighting on
  // the normalised residuals.
  auto robust_solve = [&](const SolveState& from) {
    for (CameraData& cd : cams) {
      for (Sample& s : cd.samples) s.huber = 1.0;
    }
    SolveState st = from;
    st.iterations = 0;
    solver.Solve(&st);
    for (int pass = 0; pass < options.max_reweightings && options.huber_k > 0.0; ++pass) {
      double change = 0.0;
      for (CameraData& cd : cams) {
        if (!cd.active) continue;
        for (Sample& s : cd.samples) {
          const double w = s.normalized > options.huber_k ? options.huber_k / s.normalized : 1.0;
          change = std::max(change, std::abs(w - s.huber));
          s.huber = w;
        }
      }
      if (change < 1e-3) break;
      solver.Solve(&st);
    }
    total_iterations += st.iterations;
    return st;
  };
  // Every camera's clipped rms at an estimate, active or not (empty when the model cannot be
  // evaluated in some camera).
  auto rms_at = [&](const SolveState& st, std::vector<CameraData>* all) {
    *all = cams;
    for (CameraData& c : *all) c.active = true;
    DrillSolver eval(rig, all, options, prior);
    Matrix5d n;
    Vector5d rhs;
    double ssr;
    int num;
    std::vector<double> rms;
    try {
      eval.Linearize(st.centre, st.axis, st.axis, &n, &rhs, &ssr, &num);
    } catch (const GeometryError&) {
      return rms;
    }
    for (const CameraData& c : *all) rms.push_back(CameraRms(c, options.huber_k));
    return rms;
  };
  SolveState start;
  start.centre = centre_guess;
  start.axis = a;
  // One camera without a centre prior: its depth along the ray of the first silhouette
  // half-width from the apparent size (w = f R / distance, the photo distance |(x, y, f)| for
  // the ray's obliquity), so that the weak depth direction starts within its few per cent.
  if (!prior.centre && cams.size() == 1 && cams[0].has_plane) {
    const Camera& cam = rig.cameras[cams[0].camera];
    for (const Sample& sm : cams[0].samples) {
      if (!sm.width || !(sm.half_width_mm > 0.0)) continue;
      const Eigen::Vector3d d(sm.ideal.x() - cam.iop().xo(), sm.ideal.y() - cam.iop().yo(),
                              -cam.iop().f());
      const Eigen::Vector3d ray = (cam.rotation().transpose() * d).normalized();
      const double distance = sm.radius_m * d.norm() / sm.half_width_mm;
      start.centre = cam.center() + distance * ray;
      break;
    }
  }
  SolveState state = robust_solve(start);
  while (options.max_camera_rms > 0.0) {
    double worst = 0.0;
    for (const CameraData& cd : cams) {
      if (cd.active) worst = std::max(worst, CameraRms(cd, options.huber_k));
    }
    if (worst <= options.max_camera_rms) break;
    // Leave one out: the camera without which the others fit best, when it does not fit them.
    // (The misfit of a wrong camera spreads over the others in a joint solve, so the worst
    // camera of that solve need not be the wrong one.)
    int best = -1;
    double best_score = std::numeric_limits<double>::infinity();
    double best_own = 0.0;
    SolveState best_state;
    std::vector<CameraData> all;
    for (size_t i = 0; i < cams.size(); ++i) {
      if (!cams[i].active || !CanDrop(rig, &cams, static_cast<int>(i), options, prior)) continue;
      cams[i].active = false;
      try {
        const SolveState st = robust_solve(state);
        const std::vector<double> rms = rms_at(st, &all);
        if (!rms.empty() && rms[i] > options.max_camera_rms) {
          double score = 0.0;
          for (size_t j = 0; j < cams.size(); ++j) {
            if (cams[j].active) score = std::max(score, rms[j]);
          }
          if (score < best_score) {
            best = static_cast<int>(i);
            best_score = score;
            best_own = rms[i];
            best_state = st;
          }
        }
      } catch (const GeometryError&) {
        // Not solvable without it: keep it.
      }
      cams[i].active = true;
    }
    if (best < 0) {
      state = robust_solve(state);  // the weights of the full set again
      break;
    }
    char why[128];
    std::snprintf(why, sizeof(why),
                  "its samples do not fit the other cameras' fix (clipped normalised rms %.2f > "
                  "%.2f)",
                  best_own, options.max_camera_rms);
    cams[best].active = false;
    cams[best].why = why;
    state = robust_solve(best_state);
  }

  DrillAdjustmentResult result;
  result.centre = state.centre;
  result.axis = state.axis;
  result.tip = state.centre + options.geometry.bit_length_m * state.axis;
  result.num_observations = state.num_obs;
  result.redundancy = state.num_obs - kNumUnknowns;
  result.sigma0_hat = EstimatedSigma0(state.ssr, result.redundancy);
  result.iterations = total_iterations;
  const ParameterNamer namer = [](int i) { return "parameter " + std::to_string(i); };
  Matrix5d report_normal = state.normal;
  if (options.image_covariance_scale != 1.0) {
    // N again at the solution, the measured cameras' image samples with their sigmas times the
    // scale (the widths, BWB centres and priors with theirs), the Huber weights of the solve.
    DrillSolver report(rig, &cams, options, prior);
    report.set_image_covariance_scale(options.image_covariance_scale);
    Eigen::Vector3d prior_axis = Eigen::Vector3d::UnitZ();
    if (prior.axis) {
      prior_axis = prior.axis->normalized();
      if (prior_axis.dot(state.axis) < 0.0) prior_axis = -prior_axis;
    }
    Vector5d rhs;
    double ssr;
    int num;
    report.Linearize(state.centre, state.axis, prior_axis, &report_normal, &rhs, &ssr, &num);
  }
  int planes_used = 0;
  bool centres_used = false;
  for (const CameraData& cd : cams) {
    if (!cd.active) continue;
    planes_used += cd.has_plane;
    centres_used |= cd.num_centres > 0;
  }
  if (options.two_camera_gate_probability > 0.0 && planes_used == 2 && result.redundancy > 0 &&
      state.ssr > ChiSquareQuantile(result.redundancy, options.two_camera_gate_probability)) {
    std::ostringstream msg;
    msg << "drill adjustment: the two cameras " << Names(rig, cams, true)
        << " do not fit each other (sigma0_hat " << result.sigma0_hat << ", redundancy "
        << result.redundancy << ": chi-square beyond its "
        << 1.0 - options.two_camera_gate_probability << " quantile) and neither can be left out";
    throw GeometryError(msg.str());
  }
  const NormalFactor factor(report_normal, LessOptions().rank_tolerance, namer, "drill adjustment");
  result.cofactor = factor.Inverse();
  if (options.common.enabled() && planes_used >= options.common.min_cameras) {
    result.cofactor = CommonErrorCovariance(rig, &cams, options, prior, state);
    result.common_errors = true;
  }
  result.tangent = TangentBasis(state.axis);
  const double s0 = result.sigma0_hat;
  switch (options.covariance) {
    case DrillCovariance::kAPriori:
      result.covariance_scale = 1.0;
      break;
    case DrillCovariance::kEstimated:
      result.covariance_scale = std::isfinite(s0) ? s0 * s0 : 1.0;
      break;
    case DrillCovariance::kLarger:
      result.covariance_scale = std::isfinite(s0) ? std::max(1.0, s0 * s0) : 1.0;
      break;
  }
  const Eigen::Matrix<double, 3, 2>& b = result.tangent;
  const double k = result.covariance_scale;
  result.centre_covariance = k * result.cofactor.topLeftCorner<3, 3>();
  result.axis_covariance = k * b * result.cofactor.bottomRightCorner<2, 2>() * b.transpose();
  const Eigen::Matrix<double, 3, 5> jt = DrillTipJacobian(b, options.geometry.bit_length_m);
  result.tip_covariance = k * jt * result.cofactor * jt.transpose();
  for (const CameraData& cd : cams) {
    for (const Sample& s : cd.samples) {
      if (cd.active && s.huber < 1.0) ++result.num_downweighted;
    }
    if (cd.active) result.num_widths += cd.num_widths;
  }
  result.monocular = planes_used == 1 && !centres_used;
  // A dropped camera's residuals at the final estimate (without it).
  if (std::any_of(cams.begin(), cams.end(), [](const CameraData& c) { return !c.active; })) {
    std::vector<CameraData> all;
    if (!rms_at(state, &all).empty()) {
      for (size_t i = 0; i < cams.size(); ++i) {
        if (!cams[i].active) cams[i].samples = all[i].samples;
      }
    }
  }
  for (const CameraData& cd : cams) {
    DrillCameraFit f;
    f.camera = cd.camera;
    f.num_axis = cd.num_axis;
    f.num_edges = cd.num_edges;
    f.centre_only = cd.num_centres > 0;
    f.used = cd.active;
    f.rms = CameraRms(cd);
    f.why = cd.why;
    result.cameras.push_back(f);
  }
  return result;
}

}  // namespace collinear
