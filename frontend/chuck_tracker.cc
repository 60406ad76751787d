#include "frontend/chuck_tracker.h"

#include <ceres/ceres.h>
#include <ceres/rotation.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <chrono>
#include <cmath>

#include "estimation/errors.h"
#include "estimation/photometric_motion.h"
#include "estimation/skew.h"

namespace collinear {

bool ChuckTrackerOptions::Check(std::string* error) const {
  auto fail = [&](const std::string& what) {
    if (error != nullptr) *error = what;
    return false;
  };
  if (window < 2 || window > 50) return fail("window must be in 2..50 frames");
  if (!(radius_m > 0.0)) return fail("radius_m must be > 0");
  if (!(stripe_width_m > 0.0)) return fail("stripe_width_m must be > 0");
  if (!(nose_length_m >= 0.0)) return fail("nose_length_m must be >= 0");
  if (!(body_radius_m > 0.0)) return fail("body_radius_m must be > 0");
  if (!(body_crop_m >= 0.0)) return fail("body_crop_m must be >= 0");
  if (pyramid_levels < 1 || pyramid_levels > 6) return fail("pyramid_levels must be in 1..6");
  if (sample_step_px < 1) return fail("sample_step_px must be >= 1");
  if (min_samples < 1) return fail("min_samples must be >= 1");
  if (loss != "none" && loss != "huber" && loss != "cauchy") {
    return fail("loss must be none, huber or cauchy, not '" + loss + "'");
  }
  if (!(loss_scale > 0.0)) return fail("loss_scale must be > 0 grey levels");
  if (!(rekey_rms_ratio > 0.0)) return fail("rekey_rms_ratio must be > 0");
  if (!(rekey_angle_deg > 0.0)) return fail("rekey_angle_deg must be > 0 deg");
  if (!(accel_sigma_m_per_s2 > 0.0)) return fail("accel_sigma_m_per_s2 must be > 0");
  if (!(angular_accel_sigma_rad_per_s2 > 0.0)) {
    return fail("angular_accel_sigma_rad_per_s2 must be > 0");
  }
  if (!(roll_sigma_rad > 0.0)) return fail("roll_sigma_rad must be > 0");
  if (max_iterations < 1) return fail("max_iterations must be >= 1");
  return true;
}

namespace {

using FrameState = ChuckTracker::FrameState;
using Sample = ChuckTracker::Sample;

Eigen::Matrix3d Exp(const Eigen::Vector3d& w) {
  const double t = w.norm();
  if (t < 1e-12) return Eigen::Matrix3d::Identity() + Skew(w);
  return Eigen::AngleAxisd(t, w / t).toRotationMatrix();
}

Eigen::Vector3d Log(const Eigen::Matrix3d& R) {
  const Eigen::AngleAxisd aa(R);
  return aa.angle() * aa.axis();
}

// Left Jacobian of SO(3): d(Exp(w) v)/dw = -[Exp(w) v]_x Jl(w).
Eigen::Matrix3d LeftJacobian(const Eigen::Vector3d& w) {
  const double t = w.norm();
  const Eigen::Matrix3d K = Skew(w);
  if (t < 1e-6) return Eigen::Matrix3d::Identity() + 0.5 * K;
  return Eigen::Matrix3d::Identity() + (1.0 - std::cos(t)) / (t * t) * K +
         (t - std::sin(t)) / (t * t * t) * K * K;
}

Eigen::Matrix3d Rotation(const FrameState& f) {
  return Exp(Eigen::Map<const Eigen::Vector3d>(f.delta)) * f.R0;
}

void Fold(FrameState* f) {
  f->R0 = Rotation(*f);
  for (double& d : f->delta) d = 0.0;
}

// The model: coaxial capped cylinders along body z.
struct Part {
  double z0, z1, radius;
  double sample_z0, sample_z1;  // the sampled range of z on this part
};

std::vector<Part> ModelParts(const ChuckTrackerOptions& o) {
  const double h = 1.5 * o.stripe_width_m;
  const double body_length = 0.22;  // scene.h DrillParams::body_length_m; only the crop is sampled
  return {{-h, h, o.radius_m, -h, h},
          {h, h + o.nose_length_m, 0.7 * o.radius_m, h, h + o.nose_length_m},
          {-h - body_length, -h, o.body_radius_m, -h - o.body_crop_m, -h}};
}

// First hit of the body-frame ray o + t d (t > 0) with the model; false when it misses.
// *sampled: the hit lies on a sampled range.
bool FirstHit(const std::vector<Part>& parts, const Eigen::Vector3d& o, const Eigen::Vector3d& d,
              Eigen::Vector3d* hit, bool* sampled) {
  double best = INFINITY;
  bool best_sampled = false;
  for (const Part& p : parts) {
    // Side: (ox + t dx)^2 + (oy + t dy)^2 = r^2.
    const double a = d.x() * d.x() + d.y() * d.y();
    const double b = 2.0 * (o.x() * d.x() + o.y() * d.y());
    const double c = o.x() * o.x() + o.y() * o.y() - p.radius * p.radius;
    if (a > 1e-15) {
      const double disc = b * b - 4.0 * a * c;
      if (disc >= 0.0) {
        const double sq = std::sqrt(disc);
        for (double t : {(-b - sq) / (2.0 * a), (-b + sq) / (2.0 * a)}) {
          if (t <= 0.0 || t >= best) continue;
          const double z = o.z() + t * d.z();
          if (z < p.z0 || z > p.z1) continue;
          best = t;
          best_sampled = z >= p.sample_z0 && z <= p.sample_z1;
        }
      }
    }
    // Caps.
    if (std::abs(d.z()) > 1e-15) {
      for (double zc : {p.z0, p.z1}) {
        const double t = (zc - o.z()) / d.z();
        if (t <= 0.0 || t >= best) continue;
        const Eigen::Vector3d q = o + t * d;
        if (q.x() * q.x() + q.y() * q.y() > p.radius * p.radius) continue;
        best = t;
        best_sampled = zc >= p.sample_z0 && zc <= p.sample_z1;
      }
    }
  }
  if (!std::isfinite(best)) return false;
  *hit = o + best * d;
  *sampled = best_sampled;
  return true;
}

// True when `world` (a body point at its pose) is the first hit of camera's ray through it.
bool VisibleAt(const Camera& cam, const std::vector<Part>& parts, const Eigen::Vector3d& C,
               const Eigen::Matrix3d& R, const Eigen::Vector3d& world) {
  const Eigen::Vector3d o = R.transpose() * (cam.center() - C);
  const Eigen::Vector3d d = R.transpose() * (world - cam.center()).normalized();
  Eigen::Vector3d hit;
  bool sampled = false;
  if (!FirstHit(parts, o, d, &hit, &sampled)) return false;
  return (hit - R.transpose() * (world - C)).norm() < 1e-3;  // m
}

double Robust(const std::string& loss, double scale, double e, double* de) {
  // residual sign(e) sqrt(rho(e^2)) and its derivative (photometric_window.h).
  const double s = e * e;
  double rho = s, drho = 1.0;
  const double c2 = scale * scale;
  if (loss == "cauchy") {
    rho = c2 * std::log1p(s / c2);
    drho = 1.0 / (1.0 + s / c2);
  } else if (loss == "huber" && s > c2) {
    const double r = std::sqrt(s);
    rho = 2.0 * scale * r - c2;
    drho = scale / r;
  }
  if (std::abs(e) < 1e-12) {
    *de = 1.0;
    return e;
  }
  const double r = std::copysign(std::sqrt(rho), e);
  *de = drho * e / r;
  return r;
}

// The samples of one frame (ref) in one camera, evaluated in another frame (next):
// e = I_next(p(C_n + R_n b)) - (a I_ref(p(C_r + R_r b)) + b0). Blocks: C_r, delta_r, C_n,
// delta_n, (a, b0).
class PairCost : public ceres::CostFunction {
 public:
  PairCost(const Camera* cam, int camera, const FrameState* ref, const FrameState* next,
           std::vector<Eigen::Vector3d> body, int level, const ChuckTrackerOptions* options)
      : cam_(cam), camera_(camera), ref_image_(&ref->images[camera]->levels[level]),
        next_image_(&next->images[camera]->levels[level]),
        body_(std::move(body)), scale_(std::ldexp(1.0, -level)), options_(options),
        ref_R0_(ref->R0), next_R0_(next->R0),
        ref_sampler_(ref->images[camera]->levels[level]),
        next_sampler_(next->images[camera]->levels[level]) {
    set_num_residuals(static_cast<int>(body_.size()));
    for (int s : {3, 3, 3, 3, 2}) mutable_parameter_block_sizes()->push_back(s);
  }
  int camera() const { return camera_; }
  // false: the raw residuals (for the rms), no robust loss.
  void set_robust(bool robust) { robust_ = robust; }

  bool Evaluate(double const* const* p, double* residuals, double** jac) const override {
    const Eigen::Map<const Eigen::Vector3d> Cr(p[0]), dr(p[1]), Cn(p[2]), dn(p[3]);
    const double a = p[4][0], b0 = p[4][1];
    const Eigen::Matrix3d Rr = Exp(dr) * ref_R0_, Rn = Exp(dn) * next_R0_;
    const Eigen::Matrix3d Jlr = LeftJacobian(dr), Jln = LeftJacobian(dn);
    const int n = static_cast<int>(body_.size());
    for (int i = 0; i < n; ++i) {
      const Eigen::Vector3d vr = Rr * body_[i], vn = Rn * body_[i];
      PixelPoint pr, pn;
      Eigen::Matrix<double, 2, 3> Jr, Jn;
      const bool ok =
          ProjectPixelWithJacobian(*cam_, Cr + vr, &pr, &Jr) == ProjectionStatus::kOk &&
          ProjectPixelWithJacobian(*cam_, Cn + vn, &pn, &Jn) == ProjectionStatus::kOk &&
          next_image_->Contains(scale_ * pn.c, scale_ * pn.r, 0.0) &&
          ref_image_->Contains(scale_ * pr.c, scale_ * pr.r, 0.0);
      if (!ok) {
        // Left the image during the iterations: no contribution (the selection of the samples
        // is redone at every solve).
        residuals[i] = 0.0;
        if (jac != nullptr) {
          for (int b = 0; b < 5; ++b) {
            if (jac[b] == nullptr) continue;
            const int m = parameter_block_sizes()[b];
            std::fill(jac[b] + i * m, jac[b] + (i + 1) * m, 0.0);
          }
        }
        continue;
      }
      double fr, gcr, grr, fn, gcn, grn;
      ref_sampler_.ValueAndGradient(scale_ * pr.c, scale_ * pr.r, &fr, &gcr, &grr);
      next_sampler_.ValueAndGradient(scale_ * pn.c, scale_ * pn.r, &fn, &gcn, &grn);
      const double e = fn - (a * fr + b0);
      double de = 1.0;
      residuals[i] = robust_ ? Robust(options_->loss, options_->loss_scale, e, &de) : e;
      if (jac == nullptr) continue;
      const Eigen::RowVector3d dn_dX = scale_ * (Eigen::RowVector2d(gcn, grn) * Jn);
      const Eigen::RowVector3d dr_dX = -a * scale_ * (Eigen::RowVector2d(gcr, grr) * Jr);
      if (jac[0]) Eigen::Map<Eigen::RowVector3d>(jac[0] + 3 * i) = de * dr_dX;
      if (jac[1]) {
        Eigen::Map<Eigen::RowVector3d>(jac[1] + 3 * i) = de * dr_dX * (-Skew(vr) * Jlr);
      }
      if (jac[2]) Eigen::Map<Eigen::RowVector3d>(jac[2] + 3 * i) = de * dn_dX;
      if (jac[3]) {
        Eigen::Map<Eigen::RowVector3d>(jac[3] + 3 * i) = de * dn_dX * (-Skew(vn) * Jln);
      }
      if (jac[4]) {
        jac[4][2 * i] = -de * fr;
        jac[4][2 * i + 1] = -de;
      }
    }
    return true;
  }

 private:
  const Camera* cam_;
  int camera_;
  const PhotometricImage* ref_image_;
  const PhotometricImage* next_image_;
  std::vector<Eigen::Vector3d> body_;
  double scale_;
  const ChuckTrackerOptions* options_;
  // R0 of both frames at construction: the problem's rotations are Exp(delta) R0 with R0 held
  // during one solve (folded after it).
  Eigen::Matrix3d ref_R0_, next_R0_;
  bool robust_ = true;
  PhotometricSampler ref_sampler_;
  PhotometricSampler next_sampler_;
};

// Constant velocity of C and of the rotation over frames 1, 2, 3 (dt1 = t2 - t1, dt2 = t3 - t2).
struct ConstantVelocityPrior {
  ConstantVelocityPrior(const Eigen::Matrix3d& R1, const Eigen::Matrix3d& R2,
                        const Eigen::Matrix3d& R3, double dt1, double dt2, double sigma_a,
                        double sigma_alpha)
      : R1_(R1), R2_(R2), R3_(R3), dt1_(dt1), dt2_(dt2), sa_(sigma_a), sw_(sigma_alpha) {}

  template <typename T>
  static Eigen::Matrix<T, 3, 3> Rot(const T* delta, const Eigen::Matrix3d& R0) {
    Eigen::Matrix<T, 3, 3> E;
    ceres::AngleAxisToRotationMatrix(delta, E.data());  // column-major, as Eigen's default
    return E * R0.cast<T>();
  }
  template <typename T>
  static Eigen::Matrix<T, 3, 1> LogT(const Eigen::Matrix<T, 3, 3>& R) {
    Eigen::Matrix<T, 3, 1> w;
    ceres::RotationMatrixToAngleAxis(R.data(), w.data());
    return w;
  }
  template <typename T>
  bool operator()(const T* C1, const T* d1, const T* C2, const T* d2, const T* C3, const T* d3,
                  T* r) const {
    const T k = T(2.0 / (dt1_ + dt2_));
    for (int i = 0; i < 3; ++i) {
      r[i] = k * ((C3[i] - C2[i]) / T(dt2_) - (C2[i] - C1[i]) / T(dt1_)) / T(sa_);
    }
    const Eigen::Matrix<T, 3, 3> A = Rot(d1, R1_), B = Rot(d2, R2_), Cm = Rot(d3, R3_);
    const Eigen::Matrix<T, 3, 3> q1 = B * A.transpose(), q2 = Cm * B.transpose();
    const Eigen::Matrix<T, 3, 1> w1 = LogT(q1), w2 = LogT(q2);
    for (int i = 0; i < 3; ++i) r[3 + i] = k * (w2[i] / T(dt2_) - w1[i] / T(dt1_)) / T(sw_);
    return true;
  }
  Eigen::Matrix3d R1_, R2_, R3_;
  double dt1_, dt2_, sa_, sw_;
};

// The roll (rotation about the bit axis) of one solve's update, which the images cannot see.
struct RollPrior {
  RollPrior(const Eigen::Vector3d& axis, double sigma) : axis_(axis), sigma_(sigma) {}
  template <typename T>
  bool operator()(const T* d, T* r) const {
    r[0] = (T(axis_.x()) * d[0] + T(axis_.y()) * d[1] + T(axis_.z()) * d[2]) / T(sigma_);
    return true;
  }
  Eigen::Vector3d axis_;
  double sigma_;
};

}  // namespace

std::vector<ChuckTracker::Sample> ChuckModelSamples(const Rig& rig,
                                                    const ChuckTrackerOptions& options,
                                                    int camera,
                                                    const ChuckTracker::FrameState& frame) {
  std::vector<Sample> out;
  if (camera < 0 || camera >= static_cast<int>(rig.cameras.size()) ||
      camera >= static_cast<int>(frame.images.size()) || frame.images[camera] == nullptr) {
    return out;
  }
  const std::vector<Part> parts = ModelParts(options);
  const Eigen::Vector3d C(frame.C[0], frame.C[1], frame.C[2]);
  const Eigen::Matrix3d R = Rotation(frame);
  double zmin = INFINITY, zmax = -INFINITY, rmax = 0.0;
  for (const Part& p : parts) {
    zmin = std::min(zmin, p.sample_z0);
    zmax = std::max(zmax, p.sample_z1);
    if (p.sample_z1 > p.sample_z0) rmax = std::max(rmax, p.radius);
  }
  const Camera& cam = rig.cameras[camera];
  const PhotometricImage& im = frame.images[camera]->levels[0];
  // The box around the image of the sampled range.
  double c0 = INFINITY, c1 = -INFINITY, r0 = INFINITY, r1 = -INFINITY;
  bool any = false;
  for (double z : {zmin, zmax}) {
    for (int k = 0; k < 8; ++k) {
      const double a = k * M_PI / 4.0;
      const Eigen::Vector3d q = C + R * Eigen::Vector3d(rmax * std::cos(a), rmax * std::sin(a), z);
      PixelPoint px;
      if (cam.ProjectToPixel(q, &px) != ProjectionStatus::kOk) continue;
      any = true;
      c0 = std::min(c0, px.c);
      c1 = std::max(c1, px.c);
      r0 = std::min(r0, px.r);
      r1 = std::max(r1, px.r);
    }
  }
  if (!any) return out;
  const int m = 4;  // bicubic support and motion margin, px
  const int cb = std::max(m, static_cast<int>(std::floor(c0)));
  const int ce = std::min(im.cols - 1 - m, static_cast<int>(std::ceil(c1)));
  const int rb = std::max(m, static_cast<int>(std::floor(r0)));
  const int re = std::min(im.rows - 1 - m, static_cast<int>(std::ceil(r1)));
  if (ce - cb > 400 || re - rb > 400) return out;  // implausibly near: not sampled
  const Eigen::Vector3d o = R.transpose() * (cam.center() - C);
  auto hits = [&](double pc, double pr, Eigen::Vector3d* hit) {
    const Eigen::Vector3d d = R.transpose() * cam.RayDirection(PixelPoint{pc, pr});
    bool sampled = false;
    return FirstHit(parts, o, d, hit, &sampled) && sampled;
  };
  for (int r = rb; r <= re; r += options.sample_step_px) {
    for (int cc = cb; cc <= ce; cc += options.sample_step_px) {
      Eigen::Vector3d hit, tmp;
      if (!hits(cc, r, &hit)) continue;
      // Not on the silhouette: the four neighbours at half a pixel hit the model too.
      if (!hits(cc - 0.5, r, &tmp) || !hits(cc + 0.5, r, &tmp) || !hits(cc, r - 0.5, &tmp) ||
          !hits(cc, r + 0.5, &tmp)) {
        continue;
      }
      out.push_back(Sample{hit, im.at(r, cc)});
    }
  }
  return out;
}

void ChuckPairResiduals(const Rig& rig, const ChuckTrackerOptions& options, int camera, int level,
                        const ChuckTracker::FrameState& ref, const ChuckTracker::FrameState& next,
                        const std::vector<Eigen::Vector3d>& body, bool robust,
                        Eigen::VectorXd* residuals, Eigen::MatrixXd* jacobian) {
  PairCost cost(&rig.cameras.at(camera), camera, &ref, &next, body, level, &options);
  cost.set_robust(robust);
  const int n = static_cast<int>(body.size());
  residuals->resize(n);
  std::vector<std::vector<double>> j(5);
  double* jp[5];
  const int sizes[5] = {3, 3, 3, 3, 2};
  for (int b = 0; b < 5; ++b) {
    j[b].assign(static_cast<size_t>(n) * sizes[b], 0.0);
    jp[b] = j[b].data();
  }
  const double* params[5] = {ref.C, ref.delta, next.C, next.delta,
                             next.brightness.at(camera).data()};
  cost.Evaluate(params, residuals->data(), jacobian != nullptr ? jp : nullptr);
  if (jacobian == nullptr) return;
  jacobian->resize(n, 14);
  for (int i = 0; i < n; ++i) {
    int col = 0;
    for (int b = 0; b < 5; ++b) {
      for (int k = 0; k < sizes[b]; ++k) (*jacobian)(i, col++) = j[b][i * sizes[b] + k];
    }
  }
}

ChuckTracker::ChuckTracker(const Rig& rig, const ChuckTrackerOptions& options)
    : rig_(rig), options_(options) {
  std::string error;
  if (!options_.Check(&error)) throw InputError("", 0, "chuck tracker options", error);
  for (const Camera& c : rig_.cameras) {
    if (!c.has_image_geometry()) {
      throw InputError("", 0, "rig", "camera " + c.name() + " has no image geometry");
    }
  }
}

Eigen::Vector3d ChuckTracker::axis() const {
  if (frames_.empty()) return Eigen::Vector3d::UnitZ();
  return Rotation(*frames_.back()).col(2);
}

void ChuckTracker::MakeSamples(FrameState* f) const {
  f->samples.assign(rig_.cameras.size(), {});
  for (size_t c = 0; c < rig_.cameras.size(); ++c) {
    f->samples[c] = ChuckModelSamples(rig_, options_, static_cast<int>(c), *f);
  }
}

void ChuckTracker::Start(const std::vector<cv::Mat>& grey, const Eigen::Vector3d& centre,
                         const Eigen::Vector3d& axis, int64_t t_ns) {
  if (!axis.allFinite() || axis.norm() < 1e-9 || !centre.allFinite()) {
    throw InputError("", 0, "axis", "chuck tracker needs a finite centre and a non-zero axis");
  }
  frames_.clear();
  dropped_.reset();
  rekeys_ = 0;
  auto f = std::make_shared<FrameState>();
  f->images.assign(rig_.cameras.size(), nullptr);
  for (size_t c = 0; c < rig_.cameras.size() && c < grey.size(); ++c) {
    if (!grey[c].empty()) f->images[c] = BuildPhotometricPyramid(grey[c], options_.pyramid_levels);
  }
  f->t_ns = t_ns;
  for (int i = 0; i < 3; ++i) f->C[i] = centre[i];
  // Any rotation with body z on the axis (the roll is not observable).
  const Eigen::Vector3d z = axis.normalized();
  f->R0 = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), z).toRotationMatrix();
  f->brightness.assign(rig_.cameras.size(), {1.0, 0.0});
  f->key_brightness.assign(rig_.cameras.size(), {1.0, 0.0});
  f->fixed = true;
  MakeSamples(f.get());
  frames_.push_back(f);
  key_ = f;
}

int ChuckTracker::Solve(int level, bool newest_only, std::vector<double>* rms_pair,
                        std::vector<double>* rms_key, std::vector<int>* used) {
  const std::vector<Part> parts = ModelParts(options_);
  ceres::Problem::Options po;
  po.cost_function_ownership = ceres::TAKE_OWNERSHIP;
  ceres::Problem problem(po);
  const size_t ncam = rig_.cameras.size();
  FrameState& newest = *frames_.back();
  if (rms_pair) rms_pair->assign(ncam, 0.0);
  if (rms_key) rms_key->assign(ncam, 0.0);
  if (used) used->assign(ncam, 0);
  auto is_free = [&](const FrameState* f) {
    if (f->fixed) return false;
    return !newest_only || f == &newest;
  };
  std::vector<std::pair<PairCost*, std::array<double*, 5>>> newest_costs[2];  // pair, key
  auto add_pair = [&](FrameState* ref, FrameState* next, std::array<double, 2>* ab, int kind) {
    const Eigen::Vector3d Cn(next->C[0], next->C[1], next->C[2]);
    const Eigen::Vector3d Cr(ref->C[0], ref->C[1], ref->C[2]);
    const Eigen::Matrix3d Rn = Rotation(*next), Rr = Rotation(*ref);
    for (size_t c = 0; c < ncam; ++c) {
      if (ref->images[c] == nullptr || next->images[c] == nullptr) continue;
      if (level >= ref->images[c]->num_levels() || level >= next->images[c]->num_levels()) continue;
      const Camera& cam = rig_.cameras[c];
      std::vector<Eigen::Vector3d> body;
      for (const Sample& s : ref->samples[c]) {
        const Eigen::Vector3d Xn = Cn + Rn * s.body;
        if (!VisibleAt(cam, parts, Cn, Rn, Xn)) continue;
        if (!VisibleAt(cam, parts, Cr, Rr, Cr + Rr * s.body)) continue;
        body.push_back(s.body);
      }
      if (static_cast<int>(body.size()) < options_.min_samples) continue;
      auto* cost =
          new PairCost(&cam, static_cast<int>(c), ref, next, std::move(body), level, &options_);
      std::array<double*, 5> blocks = {ref->C, ref->delta, next->C, next->delta, ab[c].data()};
      problem.AddResidualBlock(cost, nullptr, blocks.data(), 5);
      if (!options_.affine_brightness) problem.SetParameterBlockConstant(ab[c].data());
      if (next == &newest) {
        newest_costs[kind].push_back({cost, blocks});
        if (used) (*used)[c] |= 1 << kind;
      }
    }
  };
  for (size_t i = 1; i < frames_.size(); ++i) {
    if (newest_only && i + 1 != frames_.size()) continue;
    FrameState* ref = frames_[i - 1].get();
    FrameState* next = frames_[i].get();
    add_pair(ref, next, next->brightness.data(), 0);
    if (options_.key_frame && key_.get() != ref && key_.get() != next) {
      add_pair(key_.get(), next, next->key_brightness.data(), 1);
    }
  }
  // Hold what is not free.
  std::vector<FrameState*> all;
  for (auto& f : frames_) all.push_back(f.get());
  if (std::find(all.begin(), all.end(), key_.get()) == all.end()) all.push_back(key_.get());
  int free_blocks = 0;
  for (FrameState* f : all) {
    for (double* b : {f->C, f->delta}) {
      if (!problem.HasParameterBlock(b)) continue;
      if (is_free(f)) {
        ++free_blocks;
      } else {
        problem.SetParameterBlockConstant(b);
      }
    }
    if (!is_free(f)) {
      for (auto* v : {&f->brightness, &f->key_brightness}) {
        for (auto& ab : *v) {
          if (problem.HasParameterBlock(ab.data())) problem.SetParameterBlockConstant(ab.data());
        }
      }
    }
  }
  if (free_blocks == 0) return 0;
  // Priors.
  // Over the window and the frame that left it last (held: the prior still ties the oldest
  // motion to the one before, so that K = 2 has a constant-velocity prior too).
  std::vector<FrameState*> seq;
  if (dropped_ != nullptr) seq.push_back(dropped_.get());
  for (auto& f : frames_) seq.push_back(f.get());
  for (size_t i = 2; i < seq.size(); ++i) {
    FrameState *a = seq[i - 2], *b = seq[i - 1], *c = seq[i];
    if (!is_free(a) && !is_free(b) && !is_free(c)) continue;
    const double dt1 = 1e-9 * (b->t_ns - a->t_ns), dt2 = 1e-9 * (c->t_ns - b->t_ns);
    if (!(dt1 > 0.0) || !(dt2 > 0.0)) continue;
    auto* cost = new ceres::AutoDiffCostFunction<ConstantVelocityPrior, 6, 3, 3, 3, 3, 3, 3>(
        new ConstantVelocityPrior(a->R0, b->R0, c->R0, dt1, dt2, options_.accel_sigma_m_per_s2,
                                  options_.angular_accel_sigma_rad_per_s2));
    problem.AddResidualBlock(cost, nullptr, a->C, a->delta, b->C, b->delta, c->C, c->delta);
    for (FrameState* f : {a, b, c}) {
      if (!is_free(f)) {
        problem.SetParameterBlockConstant(f->C);
        problem.SetParameterBlockConstant(f->delta);
      }
    }
  }
  for (FrameState* f : all) {
    if (!is_free(f) || !problem.HasParameterBlock(f->delta)) continue;
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<RollPrior, 1, 3>(
                                 new RollPrior(f->R0.col(2), options_.roll_sigma_rad)),
                             nullptr, f->delta);
  }
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::SPARSE_NORMAL_CHOLESKY;  // 2x faster than dense at K = 10
  so.max_num_iterations = options_.max_iterations;
  so.num_threads = 1;
  so.logging_type = ceres::SILENT;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  // Raw rms per camera of the newest frame's pair and key residuals.
  for (int kind = 0; kind < 2; ++kind) {
    std::vector<double>* out = kind == 0 ? rms_pair : rms_key;
    if (out == nullptr) continue;
    for (auto& [cost, blocks] : newest_costs[kind]) {
      std::vector<double> r(cost->num_residuals());
      const double* params[5] = {blocks[0], blocks[1], blocks[2], blocks[3], blocks[4]};
      cost->set_robust(false);
      cost->Evaluate(params, r.data(), nullptr);
      cost->set_robust(true);
      double ss = 0.0;
      for (double v : r) ss += v * v;
      (*out)[cost->camera()] = std::sqrt(ss / std::max<size_t>(1, r.size()));
    }
  }
  for (FrameState* f : all) {
    if (is_free(f)) Fold(f);
  }
  return static_cast<int>(summary.iterations.size());
}

GeometryStep ChuckTracker::Track(const std::vector<cv::Mat>& grey, int64_t t_ns) {
  const auto t0 = std::chrono::steady_clock::now();
  GeometryStep step;
  if (frames_.empty()) {
    step.why = "not started";
    return step;
  }
  auto f = std::make_shared<FrameState>();
  f->images.assign(rig_.cameras.size(), nullptr);
  for (size_t c = 0; c < rig_.cameras.size() && c < grey.size(); ++c) {
    if (!grey[c].empty()) f->images[c] = BuildPhotometricPyramid(grey[c], options_.pyramid_levels);
  }
  f->t_ns = t_ns;
  f->brightness.assign(rig_.cameras.size(), {1.0, 0.0});
  f->key_brightness.assign(rig_.cameras.size(), {1.0, 0.0});
  // Constant-velocity prediction.
  const FrameState& last = *frames_.back();
  Eigen::Vector3d C(last.C[0], last.C[1], last.C[2]);
  Eigen::Matrix3d R = Rotation(last);
  // The frame before the newest: in the window, or (K = 2) the one that just left it.
  const FrameState* before = frames_.size() >= 2 ? frames_[frames_.size() - 2].get()
                                                 : dropped_.get();
  if (before != nullptr) {
    const FrameState& prev = *before;
    const double dt_prev = 1e-9 * (last.t_ns - prev.t_ns), dt = 1e-9 * (t_ns - last.t_ns);
    if (dt_prev > 0.0 && dt > 0.0) {
      const double k = dt / dt_prev;
      C += k * (C - Eigen::Vector3d(prev.C[0], prev.C[1], prev.C[2]));
      R = Exp(k * Log(R * Rotation(prev).transpose())) * R;
    }
  }
  for (int i = 0; i < 3; ++i) f->C[i] = C[i];
  f->R0 = R;
  frames_.push_back(f);
  for (int level = options_.pyramid_levels - 1; level >= 1; --level) {
    step.iterations += Solve(level, true, nullptr, nullptr, nullptr);
  }
  std::vector<double> rms_pair, rms_key;
  std::vector<int> used;
  step.iterations += Solve(0, false, &rms_pair, &rms_key, &used);
  int cameras = 0;
  for (int u : used) cameras += u != 0;
  step.X = Eigen::Vector3d(f->C[0], f->C[1], f->C[2]);
  step.photometric_rms = rms_pair;
  step.ok = cameras >= 2;
  if (!step.ok) step.why = "fewer than two cameras see the chuck model";
  MakeSamples(f.get());
  // Re-key.
  if (options_.key_frame) {
    bool rekey = std::acos(std::clamp(Rotation(*key_).col(2).dot(Rotation(*f).col(2)), -1.0, 1.0)) >
                 options_.rekey_angle_deg * M_PI / 180.0;
    for (size_t c = 0; c < used.size(); ++c) {
      if ((used[c] & 1) && !(used[c] & 2) && key_.get() != frames_[frames_.size() - 2].get()) {
        rekey = true;  // the key no longer sees what this camera sees
      }
      if ((used[c] & 3) == 3 && rms_key[c] > options_.rekey_rms_ratio * rms_pair[c]) rekey = true;
    }
    if (rekey && step.ok) {
      key_ = f;
      f->fixed = true;
      ++rekeys_;
    }
  }
  if (static_cast<int>(frames_.size()) >= options_.window) {
    dropped_ = frames_.front();
    dropped_->fixed = true;
    frames_.pop_front();
    frames_.front()->fixed = true;
  }
  step.pixels.assign(rig_.cameras.size(), std::nullopt);
  for (size_t c = 0; c < rig_.cameras.size(); ++c) {
    PixelPoint p;
    if (f->images[c] != nullptr &&
        rig_.cameras[c].ProjectToPixel(step.X, &p) == ProjectionStatus::kOk &&
        rig_.cameras[c].InImage(p)) {
      step.pixels[c] = p;
    }
  }
  step.solve_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return step;
}

}  // namespace collinear
