#include "estimation/track_smoother.h"

#include <chrono>
#include <cmath>
#include <utility>

#include <ceres/sized_cost_function.h>

#include "estimation/errors.h"
#include "estimation/intersection.h"
#include "estimation/residuals.h"

namespace collinear {

namespace track_smoother_internal {
namespace {

constexpr int kStateDim = 6;  // (X_t, X_{t-1}), m

// Eq. 2.18 on X_t + offset with IOP and EOP held: the fixed-camera collinearity (residuals.h)
// evaluated at the shifted state; the offset is a constant, so the Jacobian is that of X_t.
class ObservationCost final : public ceres::SizedCostFunction<2, kStateDim> {
 public:
  ObservationCost(const Camera& camera, const PhotoPoint& measured, const Eigen::Matrix2d& w,
                  const Eigen::Vector3d& offset_m)
      : collinearity_(camera.iop(), camera.eop(), measured, w), offset_(offset_m) {}

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    double shifted[kStateDim];
    for (int i = 0; i < kStateDim; ++i) shifted[i] = parameters[0][i] + (i < 3 ? offset_[i] : 0.0);
    const double* blocks[1] = {shifted};
    return collinearity_.Evaluate(blocks, residuals, jacobians);
  }

 private:
  CollinearityFixedCameraCost<kStateDim> collinearity_;
  Eigen::Vector3d offset_;
};

// A linear residual r = A s_prev + B s (+ nothing: the terms are zero-mean), analytic Jacobians.
class LinkCost final : public ceres::SizedCostFunction<6, kStateDim, kStateDim> {
 public:
  LinkCost(const Eigen::Matrix<double, 6, 6>& a, const Eigen::Matrix<double, 6, 6>& b)
      : a_(a), b_(b) {}

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    const Eigen::Map<const Eigen::Matrix<double, 6, 1>> prev(parameters[0]);
    const Eigen::Map<const Eigen::Matrix<double, 6, 1>> cur(parameters[1]);
    Eigen::Map<Eigen::Matrix<double, 6, 1>> r(residuals);
    r = a_ * prev + b_ * cur;
    if (jacobians != nullptr) {
      if (jacobians[0] != nullptr) {
        Eigen::Map<Eigen::Matrix<double, 6, 6, Eigen::RowMajor>> j(jacobians[0]);
        j = a_;
      }
      if (jacobians[1] != nullptr) {
        Eigen::Map<Eigen::Matrix<double, 6, 6, Eigen::RowMajor>> j(jacobians[1]);
        j = b_;
      }
    }
    return true;
  }

 private:
  Eigen::Matrix<double, 6, 6> a_;
  Eigen::Matrix<double, 6, 6> b_;
};

class FirstStateCost final : public ceres::SizedCostFunction<3, kStateDim> {
 public:
  explicit FirstStateCost(double link_sigma_m) : inv_(1.0 / link_sigma_m) {}

  bool Evaluate(double const* const* parameters, double* residuals,
                double** jacobians) const override {
    for (int i = 0; i < 3; ++i) residuals[i] = (parameters[0][3 + i] - parameters[0][i]) * inv_;
    if (jacobians != nullptr && jacobians[0] != nullptr) {
      Eigen::Map<Eigen::Matrix<double, 3, 6, Eigen::RowMajor>> j(jacobians[0]);
      j.setZero();
      j.leftCols<3>() = -inv_ * Eigen::Matrix3d::Identity();
      j.rightCols<3>() = inv_ * Eigen::Matrix3d::Identity();
    }
    return true;
  }

 private:
  double inv_;
};

}  // namespace

ceres::CostFunction* NewObservationCost(const Camera& camera, const SmootherObservation& obs,
                                        WeightModel weight_model) {
  const PhotoPoint measured = camera.PixelToPhoto(obs.pixel);
  const Eigen::Matrix2d w = ObservationSqrtInformation(
      camera, measured, obs.sigma_px * camera.pixel_size_mm(), weight_model);
  return new ObservationCost(camera, measured, w, obs.offset_m);
}

ceres::CostFunction* NewLinkCost(double dt1_s, double dt2_s, bool first_link,
                                 const TrackSmootherOptions& options) {
  // prev = (X_{t-1}, X_{t-2}), cur = (X_t, X_{t-1}').
  Eigen::Matrix<double, 6, 6> a = Eigen::Matrix<double, 6, 6>::Zero();
  Eigen::Matrix<double, 6, 6> b = Eigen::Matrix<double, 6, 6>::Zero();
  const Eigen::Matrix3d i3 = Eigen::Matrix3d::Identity();
  const double inv_link = 1.0 / options.link_sigma_m;
  a.topLeftCorner<3, 3>() = -inv_link * i3;  // - X_{t-1}
  b.topRightCorner<3, 3>() = inv_link * i3;  // + X_{t-1}'
  if (first_link) {
    // (X_t - X_{t-1}) / (sigma_v0 dt2).
    const double s = 1.0 / (options.initial_velocity_sigma_mps * dt2_s);
    a.bottomLeftCorner<3, 3>() = -s * i3;
    b.bottomLeftCorner<3, 3>() = s * i3;
  } else {
    // [(X_t - X_{t-1}) / dt2 - (X_{t-1} - X_{t-2}) / dt1] / (sigma_a (dt1 + dt2) / 2).
    const double s = 1.0 / (options.accel_sigma_mps2 * 0.5 * (dt1_s + dt2_s));
    b.bottomLeftCorner<3, 3>() = (s / dt2_s) * i3;                               // X_t
    a.bottomLeftCorner<3, 3>() = -(s / dt2_s + s / dt1_s) * i3;                  // X_{t-1}
    a.bottomRightCorner<3, 3>() = (s / dt1_s) * i3;                              // X_{t-2}
  }
  return new LinkCost(a, b);
}

ceres::CostFunction* NewFirstStateCost(double link_sigma_m) {
  return new FirstStateCost(link_sigma_m);
}

}  // namespace track_smoother_internal

namespace {
using Clock = std::chrono::steady_clock;
constexpr double kNsToS = 1e-9;
}  // namespace

const char* SmootherKindName(SmootherKind kind) {
  return kind == SmootherKind::kWindow ? "window" : "none";
}

SmootherKind SmootherKindFromName(const std::string& name) {
  if (name == "none") return SmootherKind::kNone;
  if (name == "window") return SmootherKind::kWindow;
  throw InputError("", 0, "smoother", "unknown smoother '" + name + "' (none, window)");
}

bool TrackSmootherOptions::Check(std::string* error) const {
  auto fail = [error](const std::string& what) {
    if (error != nullptr) *error = what;
    return false;
  };
  if (window < 2) return fail("window must be >= 2 frames");
  if (!(accel_sigma_mps2 > 0.0)) return fail("accel_sigma_mps2 must be > 0");
  if (!(initial_velocity_sigma_mps > 0.0)) return fail("initial_velocity_sigma_mps must be > 0");
  if (!(max_gap_s > 0.0)) return fail("max_gap_s must be > 0");
  if (!(link_sigma_m > 0.0)) return fail("link_sigma_m must be > 0");
  if (max_iterations < 1) return fail("max_iterations must be >= 1");
  if (!(function_tolerance >= 0.0)) return fail("function_tolerance must be >= 0");
  if (!(gradient_tolerance >= 0.0)) return fail("gradient_tolerance must be >= 0");
  if (!(parameter_tolerance >= 0.0)) return fail("parameter_tolerance must be >= 0");
  return true;
}

TrackSmoother::TrackSmoother(const Rig& rig, const TrackSmootherOptions& options)
    : rig_(rig), options_(options) {
  std::string error;
  if (!options_.Check(&error)) throw InputError("", 0, "smoother options", error);
}

TrackSmoother::~TrackSmoother() = default;

void TrackSmoother::Reset() {
  window_.reset();
  frames_in_track_ = 0;
  previous_dt_ns_ = 0;
  restart_pending_ = false;
}

namespace {

void CheckObservations(const Rig& rig, const std::vector<SmootherObservation>& observations) {
  for (const SmootherObservation& o : observations) {
    if (o.camera < 0 || o.camera >= static_cast<int>(rig.cameras.size())) {
      throw InputError("", 0, "camera",
                       "smoother observation of camera index " + std::to_string(o.camera) +
                           ", the rig has " + std::to_string(rig.cameras.size()));
    }
    if (!(o.sigma_px > 0.0) || !std::isfinite(o.pixel.c) || !std::isfinite(o.pixel.r)) {
      throw InputError("", 0, "sigma_px",
                       "smoother observation in camera " + rig.cameras[o.camera].name() +
                           " needs a finite pixel and sigma_px > 0");
    }
  }
}

// The multi-camera intersection of a frame's observations (plain rays), when they determine it.
std::optional<Eigen::Vector3d> Intersect(const Rig& rig,
                                         const std::vector<SmootherObservation>& observations) {
  if (observations.size() < 2) return std::nullopt;
  std::vector<IntersectionObservation> obs(observations.size());
  for (size_t i = 0; i < observations.size(); ++i) {
    const Camera& cam = rig.cameras[observations[i].camera];
    obs[i].camera = observations[i].camera;
    obs[i].measured = cam.PixelToPhoto(observations[i].pixel);
    obs[i].sigma_mm = observations[i].sigma_px * cam.pixel_size_mm();
  }
  try {
    return IntersectPoint(rig, obs).point;
  } catch (const GeometryError&) {
    return std::nullopt;
  }
}

}  // namespace

bool TrackSmoother::Start(int64_t t_ns, const std::vector<SmootherObservation>& observations) {
  const std::optional<Eigen::Vector3d> x0 = Intersect(rig_, observations);
  if (!x0) return false;
  SlidingWindowOptions wo;
  wo.window_size = options_.window;
  wo.oldest = options_.oldest;
  wo.max_iterations = options_.max_iterations;
  wo.function_tolerance = options_.function_tolerance;
  wo.gradient_tolerance = options_.gradient_tolerance;
  wo.parameter_tolerance = options_.parameter_tolerance;
  wo.num_threads = 1;
  // The copy identity is ~1e7 times stiffer than the rest: start with Gauss-Newton steps (the
  // problem is nearly linear near the intersection), else LM needs ~8 iterations to open up.
  wo.initial_trust_region_radius = 1e16;
  window_ = std::make_unique<SlidingWindow>(6, wo);
  FrameTerms terms;
  terms.t_ns = t_ns;
  Eigen::VectorXd s(6);
  s << *x0, *x0;
  terms.initial_state = s;
  for (const SmootherObservation& o : observations) {
    SmootherObservation with_offset = o;
    if (options_.offset) with_offset.offset_m = options_.offset(rig_.cameras[o.camera], o.camera, *x0);
    terms.unary.push_back({track_smoother_internal::NewObservationCost(
                               rig_.cameras[o.camera], with_offset, options_.weight_model),
                           nullptr});
  }
  terms.unary.push_back({track_smoother_internal::NewFirstStateCost(options_.link_sigma_m), nullptr});
  if (!window_->AddFrame(std::move(terms))) {
    window_.reset();
    return false;
  }
  frames_in_track_ = 1;
  previous_dt_ns_ = 0;
  return true;
}

SmootherEstimate TrackSmoother::AddFrame(int64_t t_ns,
                                         const std::vector<SmootherObservation>& observations) {
  const Clock::time_point t0 = Clock::now();
  CheckObservations(rig_, observations);
  SmootherEstimate est;
  est.t_ns = t_ns;
  est.num_observations = static_cast<int>(observations.size());
  if (window_ && t_ns <= last_t_ns_) {
    throw InputError("", 0, "t_ns",
                     "smoother frame at t_ns " + std::to_string(t_ns) +
                         " is not after the previous frame's " + std::to_string(last_t_ns_));
  }
  if (window_ && (t_ns - last_observed_t_ns_) * kNsToS > options_.max_gap_s) {
    Reset();
    restart_pending_ = true;
  }
  bool ok = false;
  if (!window_) {
    if (!Start(t_ns, observations)) {
      est.status = "waiting";
      est.solve_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
      return est;
    }
    ok = true;
    est.status = restart_pending_ ? "restarted" : "ok";
    restart_pending_ = false;
  } else {
    const int k = window_->size();
    const Eigen::VectorXd newest = window_->Newest();
    const Eigen::Vector3d x1 = newest.head<3>();
    const int64_t dt2_ns = t_ns - last_t_ns_;
    // Initial value: this frame's intersection, else the constant-velocity prediction.
    Eigen::Vector3d x_init = x1;
    if (k >= 2 && previous_dt_ns_ > 0) {
      const Eigen::Vector3d x2 = newest.tail<3>();
      x_init = x1 + (x1 - x2) * (static_cast<double>(dt2_ns) / previous_dt_ns_);
    }
    if (const std::optional<Eigen::Vector3d> xi = Intersect(rig_, observations)) x_init = *xi;
    FrameTerms terms;
    terms.t_ns = t_ns;
    Eigen::VectorXd s(6);
    s << x_init, x1;
    terms.initial_state = s;
    for (const SmootherObservation& o : observations) {
      SmootherObservation with_offset = o;
      if (options_.offset) {
        with_offset.offset_m = options_.offset(rig_.cameras[o.camera], o.camera, x_init);
      }
      terms.unary.push_back({track_smoother_internal::NewObservationCost(
                                 rig_.cameras[o.camera], with_offset, options_.weight_model),
                             nullptr});
    }
    terms.to_previous = {track_smoother_internal::NewLinkCost(previous_dt_ns_ * kNsToS,
                                                              dt2_ns * kNsToS,
                                                              frames_in_track_ == 1, options_),
                         nullptr};
    ok = window_->AddFrame(std::move(terms));
    ++frames_in_track_;
    previous_dt_ns_ = dt2_ns;
    est.status = ok ? "ok" : "failed";
  }
  last_t_ns_ = t_ns;
  if (!observations.empty()) last_observed_t_ns_ = t_ns;
  est.window_size = window_->size();
  est.iterations = window_->last_iterations();
  if (ok) {
    try {
      const Eigen::MatrixXd cov = window_->NewestCovariance();
      const Eigen::VectorXd newest = window_->Newest();
      est.xyz = newest.head<3>();
      est.covariance = cov.topLeftCorner<3, 3>();
      est.has_estimate = true;
      if (window_->size() >= 2) {
        est.has_lag1 = true;
        est.lag1_t_ns = window_->StateTime(window_->size() - 2);
        est.lag1_xyz = newest.tail<3>();
        est.lag1_covariance = cov.bottomRightCorner<3, 3>();
      }
      if (options_.output_smoothed) {
        for (int i = 0; i < window_->size(); ++i) {
          est.smoothed_t_ns.push_back(window_->StateTime(i));
          est.smoothed_xyz.push_back(window_->State(i).head<3>());
        }
      }
    } catch (const GeometryError&) {
      est.status = "failed";
    }
  }
  est.solve_ms = std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
  return est;
}

}  // namespace collinear
