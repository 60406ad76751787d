#include "estimation/photometric_window.h"

#include <ceres/ceres.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <map>
#include <tuple>

#include "estimation/errors.h"
#include "estimation/photometric_motion.h"
#include "estimation/photometric_sampling.h"

namespace collinear {

const char* PhotometricLossName(PhotometricLoss loss) {
  switch (loss) {
    case PhotometricLoss::kNone:
      return "none";
    case PhotometricLoss::kHuber:
      return "huber";
    case PhotometricLoss::kCauchy:
      return "cauchy";
  }
  return "?";
}

PhotometricLoss PhotometricLossFromName(const std::string& name) {
  if (name == "none") return PhotometricLoss::kNone;
  if (name == "huber") return PhotometricLoss::kHuber;
  if (name == "cauchy") return PhotometricLoss::kCauchy;
  throw InputError("", 0, "loss", "unknown loss '" + name + "' (none|huber|cauchy)");
}

const char* PhotometricSolverName(PhotometricSolver solver) {
  return solver == PhotometricSolver::kReducedLm ? "reduced-lm" : "ceres";
}

PhotometricSolver PhotometricSolverFromName(const std::string& name) {
  if (name == "ceres") return PhotometricSolver::kCeres;
  if (name == "reduced-lm") return PhotometricSolver::kReducedLm;
  throw InputError("", 0, "solver", "unknown solver '" + name + "' (ceres|reduced-lm)");
}

bool PhotometricWindowOptions::Check(std::string* error) const {
  auto fail = [&](const char* what) {
    if (error != nullptr) *error = what;
    return false;
  };
  if (window < 2 || window > 50) return fail("window must be in 2..50 frames");
  if (patch_half_px < 1) return fail("patch_half_px must be >= 1");
  if (pyramid_levels < 1) return fail("pyramid_levels must be >= 1");
  if (!(loss_scale > 0.0)) return fail("loss_scale must be > 0 grey levels");
  if (!(accel_sigma_m_per_s2 > 0.0)) return fail("accel_sigma_m_per_s2 must be > 0");
  if (max_iterations < 1) return fail("max_iterations must be >= 1");
  if (!(rekey_rms_ratio > 0.0)) return fail("rekey_rms_ratio must be > 0");
  if (!surface_normal.allFinite()) return fail("surface_normal must be finite");
  if (!(relinearize_px >= 0.0)) return fail("relinearize_px must be >= 0 px");
  return true;
}

namespace {

// Per-pixel robust loss through the residual: e' = sign(e) sqrt(rho(e^2)), de'/de =
// rho'(e^2) |e| / sqrt(rho(e^2)) (-> 1 at e = 0), so that sum e'^2 = sum rho(e^2).
struct RobustPixel {
  PhotometricLoss kind = PhotometricLoss::kNone;
  double a2 = 100.0;  // loss_scale^2

  void Apply(double e, double* e_out, double* factor) const {
    const double s = e * e;
    if (kind == PhotometricLoss::kNone || s == 0.0) {
      *e_out = e;
      *factor = 1.0;
      return;
    }
    double rho, rho1;
    if (kind == PhotometricLoss::kHuber) {
      if (s <= a2) {
        *e_out = e;
        *factor = 1.0;
        return;
      }
      const double a = std::sqrt(a2), r = std::sqrt(s);
      rho = 2.0 * a * r - a2;
      rho1 = a / r;
    } else {
      rho = a2 * std::log1p(s / a2);
      rho1 = 1.0 / (1.0 + s / a2);
    }
    const double root = std::sqrt(rho);
    *e_out = e < 0.0 ? -root : root;
    *factor = rho1 * std::abs(e) / root;
  }
};

RobustPixel MakeRobust(const PhotometricWindowOptions& o) {
  RobustPixel r;
  r.kind = o.loss;
  r.a2 = o.loss_scale * o.loss_scale;
  return r;
}

// The photometric residuals of one camera between two frames at one pyramid level (see the
// header). Parameter blocks: prev position [3], next position [3], and with affine brightness the
// pair's (a, b) [2].
class PairCost : public ceres::CostFunction {
 public:
  PairCost(const Camera* camera,
           const PhotometricImage* prev,
           const PhotometricImage* next,
           std::vector<Eigen::Vector3d> offsets_m,
           std::vector<PatchPlane> planes,
           const std::vector<Eigen::Vector2d>* pixels,
           double scale,
           double half_px,
           RobustPixel robust,
           bool affine)
      : camera_(camera),
        prev_(prev),
        next_(next),
        offsets_m_(std::move(offsets_m)),
        planes_(std::move(planes)),
        pixels_(pixels),
        scale_(scale),
        half_px_(half_px),
        patch_half_px_(static_cast<int>(half_px)),
        robust_(robust),
        affine_(affine) {
    set_num_residuals(static_cast<int>(offsets_m_.size() * pixels_->size()));
    mutable_parameter_block_sizes()->push_back(3);
    mutable_parameter_block_sizes()->push_back(3);
    if (affine_) mutable_parameter_block_sizes()->push_back(2);
  }

  bool Evaluate(double const* const* parameters,
                double* residuals,
                double** jacobians) const override {
    return Compute(parameters, residuals, jacobians, true);
  }

  // The target patches inside both images when the factor was built (offsets from the point, m).
  const std::vector<Eigen::Vector3d>& offsets() const { return offsets_m_; }

  // Raw (not robustified) residuals, for the rms.
  bool Raw(double const* const* parameters, double* residuals) const {
    return Compute(parameters, residuals, nullptr, false);
  }

 private:
  // The samples of one side of the pair at one position: per pixel row (patch j, pixel i) the
  // value and the derivative of the value with respect to that side's position (grey levels per
  // m: the bicubic gradient times the Jacobian of the sampled position).
  struct Side {
    bool valid = false;  // filled for `x`
    bool ok = false;     // every patch projects and lies inside the image
    std::array<double, 3> x{};
    std::vector<double> f;
    std::vector<double> g_c, g_r;  // the image gradient, grey levels per level pixel
    std::vector<Eigen::RowVector3d> d;
  };

  // Samples the earlier frame (square grid) or the later one (warped grid) at x, unless cached:
  // Ceres evaluates a point's residuals, then its Jacobians; the key frame's and, on the coarse
  // levels, the held frames' positions do not change at all. Not thread-safe: the solvers run
  // Ceres with one thread.
  const Side& Sample(const double* x, bool later) const {
    Side& side = later ? next_cache_ : prev_cache_;
    if (side.valid && side.x[0] == x[0] && side.x[1] == x[1] && side.x[2] == x[2]) return side;
    side.valid = true;
    side.ok = false;
    for (int k = 0; k < 3; ++k) side.x[k] = x[k];
    const size_t np = pixels_->size();
    side.f.resize(offsets_m_.size() * np);
    side.g_c.resize(offsets_m_.size() * np);
    side.g_r.resize(offsets_m_.size() * np);
    side.d.resize(offsets_m_.size() * np);
    const Eigen::Map<const Eigen::Vector3d> xm(x);
    const PhotometricImage& image = later ? *next_ : *prev_;
    for (size_t j = 0; j < offsets_m_.size(); ++j) {
      PatchWarp w;
      if (later) {
        if (WarpPatch(*camera_, xm + offsets_m_[j], planes_[j], &w) != ProjectionStatus::kOk) {
          return side;
        }
      } else if (ProjectPixelWithJacobian(*camera_, xm + offsets_m_[j], &w.centre, &w.d_centre) !=
                 ProjectionStatus::kOk) {
        return side;
      }
      const double c0 = w.centre.c * scale_, r0 = w.centre.r * scale_;
      if (!image.Contains(c0, r0, w.Extent(half_px_))) return side;
      const Eigen::Matrix<double, 2, 3> jc = w.d_centre * scale_;
      SamplePatch(image, c0, r0, w.a, patch_half_px_, &side.f[j * np], &side.g_c[j * np],
                  &side.g_r[j * np]);
      for (size_t i = 0; i < np; ++i) {
        const Eigen::Vector2d& o = (*pixels_)[i];
        const size_t row = j * np + i;
        const Eigen::Matrix<double, 2, 3> jo = jc + o.x() * w.d_a[0] + o.y() * w.d_a[1];
        side.d[row] = side.g_c[row] * jo.row(0) + side.g_r[row] * jo.row(1);
      }
    }
    side.ok = true;
    return side;
  }

  bool Compute(double const* const* parameters,
               double* residuals,
               double** jacobians,
               bool robust) const {
    const double a = affine_ ? parameters[2][0] : 1.0;
    const double b = affine_ ? parameters[2][1] : 0.0;
    const bool want_jp = jacobians != nullptr && jacobians[0] != nullptr;
    const bool want_jn = jacobians != nullptr && jacobians[1] != nullptr;
    const bool want_jab = jacobians != nullptr && affine_ && jacobians[2] != nullptr;
    // The earlier frame's patch is the square grid around its centre's projection; the later
    // frame's is that grid warped (PhotometricWarp) by the plane fixed at construction.
    const Side& sp = Sample(parameters[0], false);
    if (!sp.ok) return false;
    const Side& sn = Sample(parameters[1], true);
    if (!sn.ok) return false;
    const int m = num_residuals();
    for (int row = 0; row < m; ++row) {
      const double fp = sp.f[row];
      const double e = sn.f[row] - (a * fp + b);
      double e_out = e, rw = 1.0;
      if (robust) robust_.Apply(e, &e_out, &rw);
      residuals[row] = e_out;
      if (want_jp) {
        const Eigen::RowVector3d& d = sp.d[row];
        for (int k = 0; k < 3; ++k) jacobians[0][row * 3 + k] = -a * rw * d[k];
      }
      if (want_jn) {
        const Eigen::RowVector3d& d = sn.d[row];
        for (int k = 0; k < 3; ++k) jacobians[1][row * 3 + k] = rw * d[k];
      }
      if (want_jab) {
        jacobians[2][row * 2 + 0] = -rw * fp;
        jacobians[2][row * 2 + 1] = -rw;
      }
    }
    return true;
  }

  const Camera* camera_;
  const PhotometricImage* prev_;
  const PhotometricImage* next_;
  std::vector<Eigen::Vector3d> offsets_m_;
  std::vector<PatchPlane> planes_;  // per target patch, from the earlier frame's position
  const std::vector<Eigen::Vector2d>* pixels_;
  double scale_, half_px_;
  int patch_half_px_;  // pixels_ is PatchOffsets(patch_half_px_) (SamplePatch's order)
  RobustPixel robust_;
  bool affine_;
  mutable Side prev_cache_, next_cache_;
};

// Constant-velocity prior over three consecutive positions (see the header).
class ConstantVelocityCost : public ceres::SizedCostFunction<3, 3, 3, 3> {
 public:
  ConstantVelocityCost(double dt1_s, double dt2_s, double sigma)
      : w1_(2.0 / ((dt1_s + dt2_s) * dt1_s * sigma)), w2_(2.0 / ((dt1_s + dt2_s) * dt2_s * sigma)) {}
  bool Evaluate(double const* const* p, double* r, double** j) const override {
    for (int k = 0; k < 3; ++k) {
      r[k] = w2_ * (p[2][k] - p[1][k]) - w1_ * (p[1][k] - p[0][k]);
    }
    if (j != nullptr) {
      const double d[3] = {w1_, -(w1_ + w2_), w2_};
      for (int b = 0; b < 3; ++b) {
        if (j[b] == nullptr) continue;
        for (int i = 0; i < 9; ++i) j[b][i] = 0.0;
        for (int k = 0; k < 3; ++k) j[b][k * 3 + k] = d[b];
      }
    }
    return true;
  }

 private:
  double w1_, w2_;
};

}  // namespace

// The Gaussian left by marginalising the dropped frames: r = S (x - lin) + r0 on the positions
// of frames_[0 .. frames-1], cost 0.5 |r|^2.
// The same form carries the linearised older factors of the Ceres window solve (see
// SolveCeresLinearizedOlder), whose cost keeps its constant part as one more residual.
struct PhotometricWindow::MarginalPrior {
  int frames = 0;
  Eigen::MatrixXd s;
  Eigen::VectorXd r0;
  Eigen::VectorXd lin;
  double constant_residual = -1.0;  // >= 0: one more residual of this value (zero Jacobian)
};

namespace {

// The Gaussian 0.5 dx^T H dx + g^T dx (+ const), dx = x - lin over `frames` positions, as
// residuals r = S dx + r0 with H = S^T S and r0 = S^-T g on the range of H (eigenvalues above
// 1e-12 of the largest); null when H is zero.
std::shared_ptr<PhotometricWindow::MarginalPrior> GaussianPrior(const Eigen::MatrixXd& h,
                                                                const Eigen::VectorXd& g,
                                                                const Eigen::VectorXd& lin) {
  const int n = static_cast<int>(h.rows());
  const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(h);
  const double top = std::max(eig.eigenvalues().maxCoeff(), 0.0);
  int rank = 0;
  for (int i = 0; i < n; ++i) rank += eig.eigenvalues()[i] > 1e-12 * top ? 1 : 0;
  if (rank == 0) return nullptr;
  auto prior = std::make_shared<PhotometricWindow::MarginalPrior>();
  prior->frames = n / 3;
  prior->s.resize(rank, n);
  prior->r0.resize(rank);
  prior->lin = lin;
  for (int i = n - rank, row = 0; i < n; ++i, ++row) {
    const double l = eig.eigenvalues()[i];
    prior->s.row(row) = std::sqrt(l) * eig.eigenvectors().col(i).transpose();
    prior->r0[row] = eig.eigenvectors().col(i).dot(g) / std::sqrt(l);
  }
  return prior;
}

class MarginalPriorCost : public ceres::CostFunction {
 public:
  explicit MarginalPriorCost(const PhotometricWindow::MarginalPrior* prior) : prior_(prior) {
    rows_ = static_cast<int>(prior->s.rows());
    set_num_residuals(rows_ + (prior->constant_residual >= 0.0 ? 1 : 0));
    for (int f = 0; f < prior->frames; ++f) mutable_parameter_block_sizes()->push_back(3);
  }
  bool Evaluate(double const* const* p, double* r, double** j) const override {
    const int n = prior_->frames * 3;
    Eigen::VectorXd dx(n);
    for (int f = 0; f < prior_->frames; ++f) {
      for (int k = 0; k < 3; ++k) dx[f * 3 + k] = p[f][k] - prior_->lin[f * 3 + k];
    }
    Eigen::Map<Eigen::VectorXd>(r, rows_) = prior_->s * dx + prior_->r0;
    if (num_residuals() > rows_) r[rows_] = prior_->constant_residual;
    if (j != nullptr) {
      for (int f = 0; f < prior_->frames; ++f) {
        if (j[f] == nullptr) continue;
        Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>> jf(
            j[f], num_residuals(), 3);
        jf.topRows(rows_) = prior_->s.middleCols(f * 3, 3);
        if (num_residuals() > rows_) jf.row(rows_).setZero();
      }
    }
    return true;
  }

 private:
  const PhotometricWindow::MarginalPrior* prior_;
  int rows_ = 0;
};

// A factor with its parameter blocks, for the problem and for the marginalisation.
// (blocks is set by move-assigning a new vector, not from a braced list: GCC 12 warns -Wnonnull
// inside std::vector::_M_assign_aux for a list assigned to the empty vector, on its branch that
// copies into existing elements, which an empty vector never takes: a false positive.)
struct Factor {
  std::unique_ptr<ceres::CostFunction> cost;
  std::vector<double*> blocks;
  int camera = -1;  // pair factors: the camera; -1 otherwise
  int pair = -1;    // pair factors: index of the later frame of the pair
  int key = -1;     // key factors: index of the frame tied to the key frame
  // Pair and key factors: PhotometricFrameState::id of the earlier (key) and the later frame.
  std::array<int64_t, 2> ids{{-1, -1}};
};

struct Builder {
  const Rig& rig;
  const PhotometricWindowOptions& options;
  const std::vector<Eigen::Vector3d>& offsets;
  std::vector<Eigen::Vector2d> pixels;
  RobustPixel robust;

  Builder(const Rig& r, const PhotometricWindowOptions& o, const std::vector<Eigen::Vector3d>& off)
      : rig(r), options(o), offsets(off), pixels(PatchOffsets(o.patch_half_px)), robust(MakeRobust(o)) {}

  // The pair factor of camera c between prev and next at a level, with the target patches that
  // are inside both images at the current positions; null when there is none.
  std::unique_ptr<PairCost> Pair(int c,
                                 const PhotometricFrameState& prev,
                                 PhotometricFrameState& next,
                                 int level) const {
    const PhotometricPyramid* pi = prev.images.size() > static_cast<size_t>(c) ? prev.images[c].get() : nullptr;
    const PhotometricPyramid* ni = next.images.size() > static_cast<size_t>(c) ? next.images[c].get() : nullptr;
    if (pi == nullptr || ni == nullptr || pi->num_levels() <= level || ni->num_levels() <= level) {
      return nullptr;
    }
    const PhotometricImage& ip = pi->levels[level];
    const PhotometricImage& in = ni->levels[level];
    const double scale = std::ldexp(1.0, -level);
    const Camera& camera = rig.cameras[c];
    const Eigen::Map<const Eigen::Vector3d> xp(prev.position.data()), xn(next.position.data());
    std::vector<Eigen::Vector3d> visible;
    std::vector<PatchPlane> planes;
    for (const Eigen::Vector3d& d : offsets) {
      PixelPoint pp, pn;
      if (ProjectPixelWithJacobian(camera, xp + d, &pp, nullptr) != ProjectionStatus::kOk ||
          ProjectPixelWithJacobian(camera, xn + d, &pn, nullptr) != ProjectionStatus::kOk) {
        continue;
      }
      // A margin of one patch for the motion during the solve.
      const double margin = 2.0 * options.patch_half_px;
      if (ip.Contains(pp.c * scale, pp.r * scale, margin) &&
          in.Contains(pn.c * scale, pn.r * scale, margin)) {
        visible.push_back(d);
        planes.emplace_back();
        // A plane seen edge-on falls back to the translation warp for this patch.
        MakePatchPlane(camera, xp + d, options.surface_normal, options.patch_half_px / scale,
                       options.warp, &planes.back());
      }
    }
    if (visible.empty()) return nullptr;
    return std::make_unique<PairCost>(&camera, &ip, &in, std::move(visible), std::move(planes),
                                      &pixels, scale, options.patch_half_px, robust,
                                      options.affine_brightness);
  }

  // Pair factors for frames[k-1] -> frames[k], k in [first, size).
  void Pairs(std::vector<PhotometricFrameState*>& frames,
             size_t first,
             int level,
             std::vector<Factor>* out) const {
    for (size_t k = std::max<size_t>(first, 1); k < frames.size(); ++k) {
      PhotometricFrameState& next = *frames[k];
      if (next.brightness.size() != rig.cameras.size()) {
        next.brightness.assign(rig.cameras.size(), {1.0, 0.0});
      }
      for (int c = 0; c < static_cast<int>(rig.cameras.size()); ++c) {
        std::unique_ptr<PairCost> cost = Pair(c, *frames[k - 1], next, level);
        if (cost == nullptr) continue;
        Factor f;
        f.blocks = std::vector<double*>{frames[k - 1]->position.data(), next.position.data()};
        if (options.affine_brightness) f.blocks.push_back(next.brightness[c].data());
        f.cost = std::move(cost);
        f.camera = c;
        f.pair = static_cast<int>(k);
        f.ids = {frames[k - 1]->id, next.id};
        out->push_back(std::move(f));
      }
    }
  }

  // Key factors key -> frames[k], k in [first, size), except the key frame itself (key_frame).
  void Keys(PhotometricFrameState& key,
            std::vector<PhotometricFrameState*>& frames,
            size_t first,
            int level,
            std::vector<Factor>* out) const {
    if (!options.key_frame || key.images.empty()) return;
    for (size_t k = first; k < frames.size(); ++k) {
      PhotometricFrameState& next = *frames[k];
      if (next.is_key) continue;
      if (next.key_brightness.size() != rig.cameras.size()) {
        next.key_brightness.assign(rig.cameras.size(), {1.0, 0.0});
      }
      for (int c = 0; c < static_cast<int>(rig.cameras.size()); ++c) {
        std::unique_ptr<PairCost> cost = Pair(c, key, next, level);
        if (cost == nullptr) continue;
        Factor f;
        f.blocks = std::vector<double*>{key.position.data(), next.position.data()};
        if (options.affine_brightness) f.blocks.push_back(next.key_brightness[c].data());
        f.cost = std::move(cost);
        f.camera = c;
        f.key = static_cast<int>(k);
        f.ids = {key.id, next.id};
        out->push_back(std::move(f));
      }
    }
  }

  // Constant-velocity factors for the triples ending at frames[k], k in [first, size).
  void Velocity(std::vector<PhotometricFrameState*>& frames, size_t first, std::vector<Factor>* out) const {
    for (size_t k = std::max<size_t>(first, 2); k < frames.size(); ++k) {
      const double dt1 = 1e-9 * static_cast<double>(frames[k - 1]->t_ns - frames[k - 2]->t_ns);
      const double dt2 = 1e-9 * static_cast<double>(frames[k]->t_ns - frames[k - 1]->t_ns);
      if (!(dt1 > 0.0) || !(dt2 > 0.0)) continue;
      Factor f;
      f.cost = std::make_unique<ConstantVelocityCost>(dt1, dt2, options.accel_sigma_m_per_s2);
      f.blocks = std::vector<double*>{frames[k - 2]->position.data(),
                                      frames[k - 1]->position.data(), frames[k]->position.data()};
      out->push_back(std::move(f));
    }
  }
};

// Level 0 with relinearize_px > 0: Ceres stops when a step moves no position by more than this
// (px-equivalent, PxStepCallback), besides its relative cost decrease of 1e-6.
constexpr double kStopStepPx = 1e-3;

// Iterations on each coarse level: they only need to bring the newest position within the
// convergence basin of the next finer level.
constexpr int kCoarseIterations = 4;

// The solver's tolerances (Ceres' defaults where they apply). Positions are ~500 m in norm: a
// relative step of 1e-9 is 0.5 um, 3e-4 px at 2.3 m, far below the accuracy; tighter
// tolerances only spend iterations.
struct SolverOptionsLite {
  double function_tolerance = 1e-6;   // relative cost decrease
  double parameter_tolerance = 1e-9;  // step relative to the parameters' norm
  double initial_lambda = 1e-4;       // Levenberg-Marquardt damping (Ceres: 1 / radius 1e4)
};

ceres::Solver::Options SolverOptions(int max_iterations) {
  const SolverOptionsLite tol;
  ceres::Solver::Options o;
  // The brightness blocks are private to their factors: eliminated first (Schur), leaving the
  // small dense system of the positions (the ordering is set per problem in SolveCeres).
  o.linear_solver_type = ceres::DENSE_SCHUR;
  o.max_num_iterations = max_iterations;
  o.function_tolerance = tol.function_tolerance;
  o.parameter_tolerance = tol.parameter_tolerance;
  o.gradient_tolerance = 1e-12;
  o.initial_trust_region_radius = 1.0 / tol.initial_lambda;
  o.num_threads = 1;
  o.logging_type = ceres::SILENT;
  o.minimizer_progress_to_stdout = false;
  return o;
}

// Stops Ceres when an accepted step moves no free position by more than tolerance_px
// (px-equivalent, the largest image motion over the cameras seeing it): the photometric cost on
// noisy images converges linearly (Gauss-Newton leaves out the residual times the image's second
// derivatives; ~0.3 per iteration on the benchmark's images), so the relative cost decrease is
// a poor measure of how far the positions still are from the minimum. The remaining error is
// about 0.4 times the last step.
class PxStepCallback : public ceres::IterationCallback {
 public:
  PxStepCallback(const Rig& rig, const std::vector<double*>& positions, double tolerance_px)
      : positions_(positions), tolerance_px_(tolerance_px) {
    for (double* p : positions_) {
      const Eigen::Map<const Eigen::Vector3d> x(p);
      last_.push_back(x);
      jacobians_.emplace_back();
      for (const Camera& camera : rig.cameras) {
        PixelPoint q;
        Eigen::Matrix<double, 2, 3> j;
        if (ProjectPixelWithJacobian(camera, x, &q, &j) == ProjectionStatus::kOk) {
          jacobians_.back().push_back(j);
        }
      }
    }
  }
  ceres::CallbackReturnType operator()(const ceres::IterationSummary& summary) override {
    if (summary.iteration == 0 || !summary.step_is_successful) return ceres::SOLVER_CONTINUE;
    double moved = 0.0;
    for (size_t k = 0; k < positions_.size(); ++k) {
      const Eigen::Map<const Eigen::Vector3d> x(positions_[k]);
      for (const auto& j : jacobians_[k]) moved = std::max(moved, (j * (x - last_[k])).norm());
      last_[k] = x;
    }
    return moved < tolerance_px_ ? ceres::SOLVER_TERMINATE_SUCCESSFULLY : ceres::SOLVER_CONTINUE;
  }

 private:
  std::vector<double*> positions_;
  double tolerance_px_;
  std::vector<Eigen::Vector3d> last_;
  std::vector<std::vector<Eigen::Matrix<double, 2, 3>>> jacobians_;
};

// Sets the px step stop on o (tolerance_px > 0); the callback must outlive the solve.
void AddPxStepStop(const Rig* rig,
                   const std::vector<double*>& positions,
                   double tolerance_px,
                   ceres::Solver::Options* o,
                   std::unique_ptr<PxStepCallback>* callback) {
  if (rig == nullptr || !(tolerance_px > 0.0)) return;
  *callback = std::make_unique<PxStepCallback>(*rig, positions, tolerance_px);
  o->update_state_every_iteration = true;
  o->callbacks.push_back(callback->get());
}

// The dense normal equations H = J^T J, g = J^T r of the factors over the given blocks (3 or 2
// columns each, in order); factors' other blocks are held.
void DenseNormal(const std::vector<Factor*>& factors,
                 const std::vector<double*>& blocks,
                 const std::vector<int>& sizes,
                 Eigen::MatrixXd* h,
                 Eigen::VectorXd* g) {
  std::vector<int> start(blocks.size() + 1, 0);
  for (size_t i = 0; i < blocks.size(); ++i) start[i + 1] = start[i] + sizes[i];
  const int n = start.back();
  h->setZero(n, n);
  g->setZero(n);
  for (Factor* f : factors) {
    const int m = f->cost->num_residuals();
    Eigen::VectorXd r(m);
    std::vector<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> j(f->blocks.size());
    std::vector<double*> jp(f->blocks.size(), nullptr);
    std::vector<int> column(f->blocks.size(), -1);
    for (size_t b = 0; b < f->blocks.size(); ++b) {
      for (size_t i = 0; i < blocks.size(); ++i) {
        if (blocks[i] == f->blocks[b]) column[b] = static_cast<int>(i);
      }
      if (column[b] < 0) continue;
      j[b].resize(m, f->cost->parameter_block_sizes()[b]);
      jp[b] = j[b].data();
    }
    if (!f->cost->Evaluate(f->blocks.data(), r.data(), jp.data())) continue;
    Eigen::MatrixXd jd = Eigen::MatrixXd::Zero(m, n);
    for (size_t b = 0; b < f->blocks.size(); ++b) {
      if (column[b] >= 0) jd.middleCols(start[column[b]], sizes[column[b]]) = j[b];
    }
    h->noalias() += jd.transpose() * jd;
    g->noalias() += jd.transpose() * r;
  }
}

}  // namespace

PhotometricWindow::PhotometricWindow(const Rig& rig,
                                     const PhotometricWindowOptions& options,
                                     std::vector<Eigen::Vector3d> patch_offsets_m)
    : rig_(rig), options_(options), offsets_(std::move(patch_offsets_m)) {
  std::string error;
  if (!options_.Check(&error)) throw InputError("", 0, "photometric window options", error);
  if (offsets_.empty()) offsets_.push_back(Eigen::Vector3d::Zero());
}

void PhotometricWindow::Start(const PhotometricFrame& frame,
                              const Eigen::Vector3d& position,
                              int64_t t_ns) {
  frames_.clear();
  prior_.reset();
  cache_.reset();
  PhotometricFrameState s;
  s.images = frame;
  s.t_ns = t_ns;
  s.id = next_id_++;
  for (int k = 0; k < 3; ++k) s.position[k] = position[k];
  s.brightness.assign(rig_.cameras.size(), {1.0, 0.0});
  s.fixed = true;
  s.is_key = true;
  key_ = s;
  rekeys_ = 0;
  frames_.push_back(std::move(s));
}

std::vector<Eigen::Vector3d> PhotometricWindow::positions() const {
  std::vector<Eigen::Vector3d> out;
  for (const PhotometricFrameState& f : frames_) {
    out.emplace_back(f.position[0], f.position[1], f.position[2]);
  }
  return out;
}

namespace {

// The window's least-squares solve. The problem is tiny and has one structure: position blocks
// (3) shared by the factors, and a brightness block (2) private to each pair or key factor. So
// instead of a general sparse solver (Ceres, measured: its per-evaluation overhead of zeroing,
// validating and scaling the block-sparse Jacobian cost as much as the residuals), each
// iteration forms every factor's small normal block once, eliminates its brightness block
// locally (Schur complement) and solves the dense 3K x 3K system of the positions:
// Levenberg-Marquardt with Marquardt's diagonal scaling, accepting a step when the cost
// decreases. Stops like Ceres with its tolerances (SolverOptions): relative cost decrease below
// 1e-6, step below 1e-9 of the parameters' norm, or max_iterations steps tried.
struct FactorNormal {
  std::vector<int> columns;  // per position block of the factor: its first global column, or -1
  double* brightness = nullptr;  // the factor's free brightness block (2), or null
  Eigen::MatrixXd h;         // J^T J over [free positions..., brightness]
  Eigen::VectorXd g;         // J^T r
  double cost = 0.0;         // 0.5 |r|^2
  int rows = 0;
};

struct Linearization {
  bool ok = false;
  double cost = 0.0;  // 0.5 sum r^2
  int rows = 0;
  // Shared, so that an iteration reuses the blocks of factors whose parameters did not move.
  std::vector<std::shared_ptr<const FactorNormal>> normals;
};

struct SolveResult {
  int iterations = 0;
  double cost = 0.0;  // at the solution
  int rows = 0;       // residuals
  int unknowns = 0;   // free parameters, positions and brightness
  std::vector<double*> positions;  // the free position blocks, in the order of s's columns
  Eigen::MatrixXd s;  // J^T J of the positions with the brightness eliminated, at the solution
  bool linearized = false;
  int kept = 0;  // older factors that started from a model kept from the previous Add()
};

}  // namespace

// The pair and key factors' Gauss-Newton models kept from one Add() to the next
// (keep_linearization): each with the factor it belongs to (kind, camera, the two frames' ids,
// which of its positions were free, its patches) and the point it was formed at.
struct PhotometricWindow::LinearizationCache {
  struct Entry {
    bool key = false;  // a key factor (else a consecutive pair)
    int camera = -1;
    std::array<int64_t, 2> ids{{-1, -1}};
    std::array<bool, 2> free{{false, false}};
    std::vector<Eigen::Vector3d> offsets;
    std::shared_ptr<const FactorNormal> normal;  // h, g, cost, rows (columns: not used)
    Eigen::VectorXd at;  // free positions then brightness, where normal was formed
  };
  using Name = std::tuple<int64_t, int64_t, int, bool>;  // ids, camera, key
  std::vector<Entry> entries;
  std::map<Name, size_t> index;  // into entries

  void Add(Entry e) {
    index[Name(e.ids[0], e.ids[1], e.camera, e.key)] = entries.size();
    entries.push_back(std::move(e));
  }
};

namespace {

using LinearizationCache = PhotometricWindow::LinearizationCache;

bool IsConstant(const std::vector<double*>& constant, const double* block) {
  return std::find(constant.begin(), constant.end(), block) != constant.end();
}

// The kept model of a pair or key factor, or null (not kept, or its patches or free blocks
// changed since).
const LinearizationCache::Entry* FindKept(const LinearizationCache& cache,
                                          const Factor& f,
                                          const std::vector<double*>& constant) {
  if (f.camera < 0 || f.ids[0] < 0 || f.ids[1] < 0) return nullptr;
  const std::array<bool, 2> free = {!IsConstant(constant, f.blocks[0]), !IsConstant(constant, f.blocks[1])};
  const auto it = cache.index.find(LinearizationCache::Name(f.ids[0], f.ids[1], f.camera, f.key >= 0));
  if (it == cache.index.end()) return nullptr;
  const LinearizationCache::Entry& e = cache.entries[it->second];
  const PairCost& cost = static_cast<const PairCost&>(*f.cost);
  if (e.free != free || e.normal->rows != cost.num_residuals() || e.offsets != cost.offsets()) {
    return nullptr;
  }
  return &e;
}

// The entry keeping normal (formed at `at`) of the pair or key factor f.
LinearizationCache::Entry KeptEntry(const Factor& f,
                                    const std::vector<double*>& constant,
                                    std::shared_ptr<const FactorNormal> normal,
                                    Eigen::VectorXd at) {
  LinearizationCache::Entry e;
  e.key = f.key >= 0;
  e.camera = f.camera;
  e.ids = f.ids;
  e.free = {!IsConstant(constant, f.blocks[0]), !IsConstant(constant, f.blocks[1])};
  e.offsets = static_cast<const PairCost&>(*f.cost).offsets();
  e.normal = std::move(normal);
  e.at = std::move(at);
  return e;
}

// Adds the kept model of the pair or key factor f, re-expanded at the current point (exact for
// the quadratic: g' = g + H d), to the dense normal equations over `blocks` (first columns
// `start`; the factor's other blocks held), as DenseNormal would add its fresh linearisation.
// False (nothing added) when f's model is not kept.
bool AddKeptNormal(const LinearizationCache& cache,
                   const Factor& f,
                   const std::vector<double*>& constant,
                   const std::vector<double*>& blocks,
                   const std::vector<int>& start,
                   Eigen::MatrixXd* h,
                   Eigen::VectorXd* g) {
  const LinearizationCache::Entry* e = FindKept(cache, f, constant);
  if (e == nullptr) return false;
  std::vector<const double*> local;  // the model's blocks: free positions, then brightness
  std::vector<int> size;
  for (size_t b = 0; b < 2; ++b) {
    if (!e->free[b]) continue;
    local.push_back(f.blocks[b]);
    size.push_back(3);
  }
  if (f.blocks.size() > 2) {
    local.push_back(f.blocks[2]);
    size.push_back(2);
  }
  int width = 0;
  for (int w : size) width += w;
  if (e->normal->h.rows() != width || e->at.size() != width) return false;
  Eigen::VectorXd d(width);
  std::vector<int> from(local.size()), to(local.size(), -1);
  for (size_t i = 0, col = 0; i < local.size(); col += size[i], ++i) {
    from[i] = static_cast<int>(col);
    for (int k = 0; k < size[i]; ++k) d[col + k] = local[i][k] - e->at[col + k];
    const auto at = std::find(blocks.begin(), blocks.end(), local[i]);
    if (at != blocks.end()) to[i] = start[at - blocks.begin()];
  }
  const Eigen::VectorXd gl = e->normal->g + e->normal->h * d;
  for (size_t i = 0; i < local.size(); ++i) {
    if (to[i] < 0) continue;
    g->segment(to[i], size[i]) += gl.segment(from[i], size[i]);
    for (size_t j = 0; j < local.size(); ++j) {
      if (to[j] < 0) continue;
      h->block(to[i], to[j], size[i], size[j]) += e->normal->h.block(from[i], from[j], size[i], size[j]);
    }
  }
  return true;
}

std::vector<Factor*> Pointers(std::vector<Factor>& factors) {
  std::vector<Factor*> out;
  for (Factor& f : factors) out.push_back(&f);
  return out;
}

// unchanged (optional): per factor, true when none of its parameters moved since `previous`,
// whose normal block is then reused.
Linearization Linearize(const std::vector<Factor*>& factors,
                        const std::vector<double*>& positions,
                        const std::vector<double*>& constant,
                        const Linearization* previous = nullptr,
                        const std::vector<char>* unchanged = nullptr) {
  Linearization lin;
  lin.normals.resize(factors.size());
  auto is_constant = [&](const double* b) {
    return std::find(constant.begin(), constant.end(), b) != constant.end();
  };
  for (size_t fi = 0; fi < factors.size(); ++fi) {
    Factor& f = *factors[fi];
    if (previous != nullptr && (*unchanged)[fi]) {
      lin.normals[fi] = previous->normals[fi];
      lin.cost += lin.normals[fi]->cost;
      lin.rows += lin.normals[fi]->rows;
      continue;
    }
    auto normal = std::make_shared<FactorNormal>();
    FactorNormal& fn = *normal;
    lin.normals[fi] = normal;
    const std::vector<int32_t>& sizes = f.cost->parameter_block_sizes();
    const int m = f.cost->num_residuals();
    int width = 0;
    std::vector<int> local(f.blocks.size(), -1);  // first local column of each free block
    for (size_t b = 0; b < f.blocks.size(); ++b) {
      if (is_constant(f.blocks[b])) continue;
      local[b] = width;
      width += sizes[b];
    }
    Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> j(m, width);
    std::vector<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> jb(f.blocks.size());
    std::vector<double*> jp(f.blocks.size(), nullptr);
    for (size_t b = 0; b < f.blocks.size(); ++b) {
      if (local[b] < 0) continue;
      jb[b].resize(m, sizes[b]);
      jp[b] = jb[b].data();
    }
    Eigen::VectorXd r(m);
    if (!f.cost->Evaluate(f.blocks.data(), r.data(), jp.data())) return lin;
    // Columns: free positions first (in block order), then the brightness block.
    int col = 0;
    for (size_t b = 0; b < f.blocks.size(); ++b) {
      if (local[b] < 0 || sizes[b] != 3) continue;
      j.middleCols(col, 3) = jb[b];
      col += 3;
      const auto it = std::find(positions.begin(), positions.end(), f.blocks[b]);
      fn.columns.push_back(static_cast<int>(it - positions.begin()) * 3);
    }
    for (size_t b = 0; b < f.blocks.size(); ++b) {
      if (local[b] < 0 || sizes[b] != 2) continue;
      j.middleCols(col, 2) = jb[b];
      col += 2;
      fn.brightness = f.blocks[b];
    }
    fn.h.noalias() = j.transpose() * j;
    fn.g.noalias() = j.transpose() * r;
    fn.cost = 0.5 * r.squaredNorm();
    fn.rows = m;
    lin.cost += fn.cost;
    lin.rows += m;
  }
  lin.ok = true;
  return lin;
}

// The reduced system of the positions with damping lambda (Marquardt: lambda diag(H)); fills
// the per-factor pieces needed to recover the brightness steps.
void Reduce(const Linearization& lin, int n, double lambda, Eigen::MatrixXd* s, Eigen::VectorXd* g,
            std::vector<Eigen::Matrix2d>* hbb_inv) {
  s->setZero(n, n);
  g->setZero(n);
  hbb_inv->assign(lin.normals.size(), Eigen::Matrix2d::Zero());
  for (size_t fi = 0; fi < lin.normals.size(); ++fi) {
    const FactorNormal& fn = *lin.normals[fi];
    const int np = static_cast<int>(fn.columns.size()) * 3;
    // At most three positions per factor (the constant-velocity triple): no heap allocation.
    using Small = Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, 0, 9, 9>;
    Small hxx = fn.h.topLeftCorner(np, np);
    Eigen::Matrix<double, Eigen::Dynamic, 1, 0, 9, 1> gx = fn.g.head(np);
    if (fn.brightness != nullptr) {
      Eigen::Matrix2d hbb = fn.h.bottomRightCorner<2, 2>();
      hbb.diagonal() *= 1.0 + lambda;
      // A flat patch makes (a, b) degenerate: a tiny ridge keeps the elimination finite.
      hbb.diagonal().array() += 1e-12 * (1.0 + hbb.diagonal().cwiseAbs().maxCoeff());
      const Eigen::Matrix2d inv = hbb.inverse();
      (*hbb_inv)[fi] = inv;
      const Eigen::Matrix<double, Eigen::Dynamic, 2, 0, 9, 2> hxb = fn.h.topRightCorner(np, 2);
      hxx.noalias() -= hxb * inv * hxb.transpose();
      gx.noalias() -= hxb * (inv * fn.g.tail<2>());
    }
    for (size_t a = 0; a < fn.columns.size(); ++a) {
      g->segment<3>(fn.columns[a]) += gx.segment<3>(3 * a);
      for (size_t b = 0; b < fn.columns.size(); ++b) {
        s->block<3, 3>(fn.columns[a], fn.columns[b]) += hxx.block<3, 3>(3 * a, 3 * b);
      }
    }
  }
}

Eigen::VectorXd PositionDiagonal(const Linearization& lin, int n) {
  Eigen::VectorXd d = Eigen::VectorXd::Zero(n);
  for (const auto& fn : lin.normals) {
    for (size_t a = 0; a < fn->columns.size(); ++a) {
      d.segment<3>(fn->columns[a]) += fn->h.diagonal().segment<3>(3 * a);
    }
  }
  return d;
}

// The free position and brightness blocks of the factors.
void FreeBlocks(const std::vector<Factor>& factors,
                const std::vector<double*>& constant,
                std::vector<double*>* positions,
                std::vector<double*>* brightness) {
  for (const Factor& f : factors) {
    const std::vector<int32_t>& sizes = f.cost->parameter_block_sizes();
    for (size_t b = 0; b < f.blocks.size(); ++b) {
      double* p = f.blocks[b];
      if (std::find(constant.begin(), constant.end(), p) != constant.end()) continue;
      std::vector<double*>& list = sizes[b] == 3 ? *positions : *brightness;
      if (std::find(list.begin(), list.end(), p) == list.end()) list.push_back(p);
    }
  }
}

SolveResult SolveReducedLm(std::vector<Factor>& factors,
                           const std::vector<double*>& constant,
                           int max_iterations) {
  SolveResult out;
  std::vector<double*> brightness;
  FreeBlocks(factors, constant, &out.positions, &brightness);
  const int n = static_cast<int>(out.positions.size()) * 3;
  out.unknowns = n + 2 * static_cast<int>(brightness.size());
  const std::vector<Factor*> all = Pointers(factors);
  Linearization lin = Linearize(all, out.positions, constant);
  if (!lin.ok || n == 0) return out;
  const SolverOptionsLite tol;
  double lambda = tol.initial_lambda;
  Eigen::MatrixXd s;
  Eigen::VectorXd g;
  std::vector<Eigen::Matrix2d> hbb_inv;
  // Warm start: the older frames of a window come converged from the previous solve, so after a
  // step a position that moved less than kSettleM is held for the rest of this solve (with the
  // brightness of factors that touch only held positions): its factors are not re-sampled.
  constexpr double kSettleM = 1e-6;  // 1 um, ~5e-4 px at 2.3 m
  std::vector<char> active(out.positions.size(), 1);
  for (int it = 0; it < max_iterations; ++it) {
    ++out.iterations;
    Reduce(lin, n, lambda, &s, &g, &hbb_inv);
    const Eigen::VectorXd diag = PositionDiagonal(lin, n);
    s.diagonal() += lambda * diag;
    // Held positions: their rows and columns become the identity with a zero right-hand side.
    for (size_t k = 0; k < active.size(); ++k) {
      if (active[k]) continue;
      s.middleRows(3 * k, 3).setZero();
      s.middleCols(3 * k, 3).setZero();
      s.block<3, 3>(3 * k, 3 * k).setIdentity();
      g.segment<3>(3 * k).setZero();
    }
    const Eigen::VectorXd dx = s.ldlt().solve(-g);
    if (!dx.allFinite()) {
      lambda *= 10.0;
      continue;
    }
    // Factors whose positions are all held keep their parameters and their normal block.
    std::vector<char> unchanged(lin.normals.size(), 0);
    for (size_t fi = 0; fi < lin.normals.size(); ++fi) {
      bool moving = false;
      for (int c : lin.normals[fi]->columns) moving = moving || (c >= 0 && active[c / 3]);
      unchanged[fi] = moving ? 0 : 1;
    }
    // Save, step, evaluate.
    std::vector<std::array<double, 3>> saved_x(out.positions.size());
    double x_norm2 = 0.0;
    for (size_t k = 0; k < out.positions.size(); ++k) {
      for (int d = 0; d < 3; ++d) {
        saved_x[k][d] = out.positions[k][d];
        x_norm2 += out.positions[k][d] * out.positions[k][d];
        out.positions[k][d] += dx[3 * k + d];
      }
    }
    std::vector<std::pair<double*, std::array<double, 2>>> saved_b;
    double step_norm2 = dx.squaredNorm();
    for (size_t fi = 0; fi < lin.normals.size(); ++fi) {
      const FactorNormal& fn = *lin.normals[fi];
      if (fn.brightness == nullptr || unchanged[fi]) continue;
      const int np = static_cast<int>(fn.columns.size()) * 3;
      Eigen::VectorXd dxf(np);
      for (size_t a = 0; a < fn.columns.size(); ++a) dxf.segment<3>(3 * a) = dx.segment<3>(fn.columns[a]);
      const Eigen::Vector2d db =
          -hbb_inv[fi] * (fn.g.tail<2>() + fn.h.bottomLeftCorner(2, np) * dxf);
      saved_b.push_back({fn.brightness, {fn.brightness[0], fn.brightness[1]}});
      x_norm2 += fn.brightness[0] * fn.brightness[0] + fn.brightness[1] * fn.brightness[1];
      fn.brightness[0] += db[0];
      fn.brightness[1] += db[1];
      step_norm2 += db.squaredNorm();
    }
    Linearization trial = Linearize(all, out.positions, constant, &lin, &unchanged);
    if (trial.ok && trial.cost < lin.cost) {
      const double decrease = (lin.cost - trial.cost) / std::max(lin.cost, 1e-300);
      lin = std::move(trial);
      bool any_active = false;
      for (size_t k = 0; k < active.size(); ++k) {
        if (dx.segment<3>(3 * k).norm() < kSettleM) active[k] = 0;
        any_active = any_active || active[k];
      }
      if (!any_active) break;  // every position settled
      lambda = std::max(lambda / 3.0, 1e-12);
      if (decrease < tol.function_tolerance ||
          std::sqrt(step_norm2) <= tol.parameter_tolerance * (std::sqrt(x_norm2) + tol.parameter_tolerance)) {
        break;
      }
      continue;
    }
    // Rejected: restore and damp more.
    for (size_t k = 0; k < out.positions.size(); ++k) {
      for (int d = 0; d < 3; ++d) out.positions[k][d] = saved_x[k][d];
    }
    for (auto& [p, v] : saved_b) {
      p[0] = v[0];
      p[1] = v[1];
    }
    if (std::sqrt(step_norm2) <= tol.parameter_tolerance * (std::sqrt(x_norm2) + tol.parameter_tolerance)) {
      break;  // no smaller step can help
    }
    lambda *= 10.0;
  }
  // The undamped reduced system at the solution, for the covariance.
  Reduce(lin, n, 0.0, &out.s, &g, &hbb_inv);
  out.cost = lin.cost;
  out.rows = lin.rows;
  out.linearized = true;
  return out;
}

// The same problem solved by Ceres; the reduced system at its solution for the covariance
// (when `covariance`).
SolveResult SolveCeres(std::vector<Factor>& factors,
                       const std::vector<double*>& constant,
                       int max_iterations,
                       bool covariance,
                       const Rig* rig = nullptr,
                       double stop_step_px = 0.0) {
  SolveResult out;
  std::vector<double*> brightness;
  FreeBlocks(factors, constant, &out.positions, &brightness);
  const int n = static_cast<int>(out.positions.size()) * 3;
  out.unknowns = n + 2 * static_cast<int>(brightness.size());
  if (n == 0) return out;
  ceres::Problem::Options po;
  po.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
  ceres::Problem problem(po);
  for (Factor& f : factors) problem.AddResidualBlock(f.cost.get(), nullptr, f.blocks);
  for (double* c : constant) {
    if (problem.HasParameterBlock(c)) problem.SetParameterBlockConstant(c);
  }
  ceres::Solver::Options o = SolverOptions(max_iterations);
  auto ordering = std::make_shared<ceres::ParameterBlockOrdering>();
  for (double* b : brightness) ordering->AddElementToGroup(b, 0);
  for (double* p : out.positions) ordering->AddElementToGroup(p, 1);
  for (double* c : constant) {
    if (problem.HasParameterBlock(c)) ordering->AddElementToGroup(c, 1);
  }
  if (brightness.empty()) {
    o.linear_solver_type = ceres::DENSE_QR;  // nothing to eliminate
  } else {
    o.linear_solver_ordering = ordering;
  }
  std::unique_ptr<PxStepCallback> stop;
  AddPxStepStop(rig, out.positions, stop_step_px, &o, &stop);
  ceres::Solver::Summary summary;
  ceres::Solve(o, &problem, &summary);
  out.iterations = static_cast<int>(summary.iterations.size()) - 1;
  if (covariance) {
    std::vector<Eigen::Matrix2d> hbb_inv;
    Eigen::VectorXd g;
    const Linearization lin = Linearize(Pointers(factors), out.positions, constant);
    if (lin.ok) {
      Reduce(lin, n, 0.0, &out.s, &g, &hbb_inv);
      out.cost = lin.cost;
      out.rows = lin.rows;
      out.linearized = true;
    }
  }
  return out;
}

// The level-0 window solve by Ceres with the factors that do not touch the newest frame
// linearised (relinearize_px > 0). Those are the pairs, key residuals and velocity triples of the
// older frames and the marginal prior: they were solved with the previous frame, and the new
// frame moves their positions by a small fraction of a pixel. Their Gauss-Newton model at the
// current positions x0, brightness eliminated (Schur complement, exact for the model), enters
// Ceres as one dense Gaussian factor on the older positions (MarginalPriorCost with the model's
// constant as one more residual, so Ceres' cost is the model's cost); Ceres then iterates only
// the newest frame's pair, key and velocity factors, over all free positions. After the solve the
// older brightness blocks follow by the same elimination, and when an older position moved more
// than relinearize_px (px-equivalent, PxEquivalent) from x0 the older factors are re-linearised there and Ceres re-solves (warm,
// at most kRelinearizeRounds rounds). A window of K frames thus costs one linearisation of its
// older factors (our own loop, no per-iteration Ceres overhead) plus a Ceres solve of the size of
// K = 2. The reduced system for the covariance is formed from the same pieces. Falls back to the
// full Ceres solve when an older factor cannot be linearised (a patch left the image).
constexpr int kRelinearizeRounds = 2;

SolveResult SolveCeresLinearizedOlder(const Rig& rig,
                                      std::vector<Factor>& factors,
                                      const std::vector<double*>& constant,
                                      double* newest,
                                      int max_iterations,
                                      double relinearize_px,
                                      double stop_step_px,
                                      const LinearizationCache* kept,
                                      std::shared_ptr<const LinearizationCache>* keep) {
  SolveResult out;
  if (keep != nullptr) keep->reset();
  std::vector<double*> brightness;
  FreeBlocks(factors, constant, &out.positions, &brightness);
  const auto it = std::find(out.positions.begin(), out.positions.end(), newest);
  if (it == out.positions.end() || out.positions.size() < 2) {
    return SolveCeres(factors, constant, max_iterations, true, &rig, stop_step_px);
  }
  // A small window (K = 2: the older part is the previous frame's key residuals) has fewer older
  // residuals than newest ones: linearising them saves less than the extra rounds cost.
  int older_rows = 0, active_rows = 0;
  for (const Factor& f : factors) {
    const bool touches = std::find(f.blocks.begin(), f.blocks.end(), newest) != f.blocks.end();
    (touches ? active_rows : older_rows) += f.cost->num_residuals();
  }
  if (older_rows < active_rows) return SolveCeres(factors, constant, max_iterations, true, &rig, stop_step_px);
  // The newest position last: the older ones are then the first columns of the reduced system.
  std::rotate(it, it + 1, out.positions.end());
  const int n = static_cast<int>(out.positions.size()) * 3;
  const int n_old = n - 3;
  out.unknowns = n + 2 * static_cast<int>(brightness.size());
  const std::vector<double*> older_positions(out.positions.begin(), out.positions.end() - 1);
  std::vector<Factor*> older, active;
  for (Factor& f : factors) {
    const bool touches = std::find(f.blocks.begin(), f.blocks.end(), newest) != f.blocks.end();
    (touches ? active : older).push_back(&f);
  }
  std::vector<double*> active_brightness;
  for (Factor* f : active) {
    const std::vector<int32_t>& sizes = f->cost->parameter_block_sizes();
    for (size_t b = 0; b < f->blocks.size(); ++b) {
      if (sizes[b] == 2) active_brightness.push_back(f->blocks[b]);
    }
  }
  // Per older factor: its Gauss-Newton model (normal block) and the point it was formed at, its
  // free positions then its brightness. A factor whose positions all stayed within
  // relinearize_px of that point keeps its model, re-expanded at the current point (exact for
  // the quadratic: g' = g + H d, cost' = cost + g^T d + d^T H d / 2); the others are
  // re-linearised. After the first round these are the few frames next to the newest.
  std::vector<std::shared_ptr<const FactorNormal>> base(older.size());
  std::vector<Eigen::VectorXd> base_at(older.size());
  auto point_of = [&](const FactorNormal& fn) {
    const int np = static_cast<int>(fn.columns.size()) * 3;
    Eigen::VectorXd v(np + (fn.brightness != nullptr ? 2 : 0));
    for (size_t a = 0; a < fn.columns.size(); ++a) {
      for (int d = 0; d < 3; ++d) v[3 * a + d] = out.positions[fn.columns[a] / 3][d];
    }
    if (fn.brightness != nullptr) v.tail<2>() = Eigen::Vector2d(fn.brightness[0], fn.brightness[1]);
    return v;
  };
  // Per older position and camera seeing it: d pixel / d X, for the px-equivalent of a move.
  std::vector<std::vector<Eigen::Matrix<double, 2, 3>>> px_jacobians(older_positions.size());
  for (size_t k = 0; k < older_positions.size(); ++k) {
    const Eigen::Map<const Eigen::Vector3d> x(older_positions[k]);
    for (const Camera& camera : rig.cameras) {
      PixelPoint p;
      Eigen::Matrix<double, 2, 3> j;
      if (ProjectPixelWithJacobian(camera, x, &p, &j) == ProjectionStatus::kOk) px_jacobians[k].push_back(j);
    }
  }
  auto px_moved = [&](size_t k, const Eigen::Vector3d& d) {
    double m = 0.0;
    for (const auto& j : px_jacobians[k]) m = std::max(m, (j * d).norm());
    return m;
  };
  std::vector<char> stale(older.size(), 1);
  // The models kept from the previous Add() (keep_linearization): a factor whose positions are
  // still within relinearize_px of its model's point starts from that model instead of being
  // re-sampled; this is the rule below between the rounds, carried across frames.
  if (kept != nullptr) {
    for (size_t fi = 0; fi < older.size(); ++fi) {
      const Factor& f = *older[fi];
      const LinearizationCache::Entry* e = FindKept(*kept, f, constant);
      if (e == nullptr) continue;
      auto normal = std::make_shared<FactorNormal>(*e->normal);
      normal->columns.clear();
      for (size_t b = 0; b < 2; ++b) {
        if (!e->free[b]) continue;
        const auto at = std::find(older_positions.begin(), older_positions.end(), f.blocks[b]);
        if (at == older_positions.end()) break;
        normal->columns.push_back(static_cast<int>(at - older_positions.begin()) * 3);
      }
      normal->brightness = f.blocks.size() > 2 ? f.blocks[2] : nullptr;
      const int width = static_cast<int>(normal->columns.size()) * 3 + (normal->brightness != nullptr ? 2 : 0);
      if (normal->h.rows() != width || e->at.size() != width) continue;
      const Eigen::VectorXd now = point_of(*normal);
      bool moved = false;
      for (size_t a = 0; a < normal->columns.size(); ++a) {
        const Eigen::Vector3d d = now.segment<3>(3 * a) - e->at.segment<3>(3 * a);
        if (px_moved(normal->columns[a] / 3, d) >= relinearize_px) moved = true;
      }
      if (moved) continue;
      base[fi] = std::move(normal);
      base_at[fi] = e->at;
      stale[fi] = 0;
      ++out.kept;
    }
  }
  Linearization lin_old;
  double final_cost = 0.0;
  for (int round = 0; round < kRelinearizeRounds; ++round) {
    std::vector<Factor*> redo;
    for (size_t fi = 0; fi < older.size(); ++fi) {
      if (stale[fi]) redo.push_back(older[fi]);
    }
    const Linearization fresh = Linearize(redo, older_positions, constant);
    if (!fresh.ok) return SolveCeres(factors, constant, max_iterations, true, &rig, stop_step_px);
    lin_old = Linearization();
    lin_old.ok = true;
    for (size_t fi = 0, ri = 0; fi < older.size(); ++fi) {
      if (stale[fi]) {
        base[fi] = fresh.normals[ri++];
        base_at[fi] = point_of(*base[fi]);
        lin_old.normals.push_back(base[fi]);
      } else {
        auto shifted = std::make_shared<FactorNormal>(*base[fi]);
        const Eigen::VectorXd d = point_of(*base[fi]) - base_at[fi];
        shifted->cost += base[fi]->g.dot(d) + 0.5 * d.dot(base[fi]->h * d);
        shifted->g += base[fi]->h * d;
        lin_old.normals.push_back(shifted);
      }
      lin_old.cost += lin_old.normals.back()->cost;
      lin_old.rows += lin_old.normals.back()->rows;
    }
    Eigen::MatrixXd h;
    Eigen::VectorXd g;
    std::vector<Eigen::Matrix2d> hbb_inv;
    Reduce(lin_old, n_old, 0.0, &h, &g, &hbb_inv);
    // The model's constant: the cost at x0 with the brightness at its conditional minimum.
    double constant_cost = lin_old.cost;
    for (size_t fi = 0; fi < lin_old.normals.size(); ++fi) {
      const FactorNormal& fn = *lin_old.normals[fi];
      if (fn.brightness == nullptr) continue;
      const Eigen::Vector2d gb = fn.g.tail<2>();
      constant_cost -= 0.5 * gb.dot(hbb_inv[fi] * gb);
    }
    Eigen::VectorXd x0(n_old);
    for (int k = 0; k < n_old / 3; ++k) {
      for (int d = 0; d < 3; ++d) x0[3 * k + d] = older_positions[k][d];
    }
    std::shared_ptr<PhotometricWindow::MarginalPrior> model = GaussianPrior(h, g, x0);
    ceres::Problem::Options po;
    po.cost_function_ownership = ceres::DO_NOT_TAKE_OWNERSHIP;
    ceres::Problem problem(po);
    for (Factor* f : active) problem.AddResidualBlock(f->cost.get(), nullptr, f->blocks);
    std::unique_ptr<MarginalPriorCost> model_cost;
    if (model != nullptr) {
      model->constant_residual = std::sqrt(std::max(0.0, 2.0 * constant_cost - model->r0.squaredNorm()));
      model_cost = std::make_unique<MarginalPriorCost>(model.get());
      problem.AddResidualBlock(model_cost.get(), nullptr, older_positions);
    }
    for (double* c : constant) {
      if (problem.HasParameterBlock(c)) problem.SetParameterBlockConstant(c);
    }
    ceres::Solver::Options o = SolverOptions(max_iterations);
    if (active_brightness.empty()) {
      o.linear_solver_type = ceres::DENSE_QR;
    } else {
      auto ordering = std::make_shared<ceres::ParameterBlockOrdering>();
      for (double* b : active_brightness) ordering->AddElementToGroup(b, 0);
      for (double* p : out.positions) {
        if (problem.HasParameterBlock(p)) ordering->AddElementToGroup(p, 1);
      }
      for (double* c : constant) {
        if (problem.HasParameterBlock(c)) ordering->AddElementToGroup(c, 1);
      }
      o.linear_solver_ordering = ordering;
    }
    std::unique_ptr<PxStepCallback> stop;
    AddPxStepStop(&rig, out.positions, stop_step_px, &o, &stop);
    ceres::Solver::Summary summary;
    ceres::Solve(o, &problem, &summary);
    out.iterations += static_cast<int>(summary.iterations.size()) - 1;
    final_cost = summary.final_cost;
    // The older brightness at its conditional minimum given the position step (as the reduced
    // LM), and how far the older positions moved from the linearisation point.
    double moved = 0.0;
    for (int k = 0; k < n_old / 3; ++k) {
      const Eigen::Map<const Eigen::Vector3d> x(older_positions[k]);
      moved = std::max(moved, px_moved(k, x - x0.segment<3>(3 * k)));
    }
    for (size_t fi = 0; fi < lin_old.normals.size(); ++fi) {
      const FactorNormal& fn = *lin_old.normals[fi];
      if (fn.brightness == nullptr) continue;
      const int np = static_cast<int>(fn.columns.size()) * 3;
      Eigen::VectorXd dxf(np);
      for (size_t a = 0; a < fn.columns.size(); ++a) {
        for (int d = 0; d < 3; ++d) {
          dxf[3 * a + d] = out.positions[fn.columns[a] / 3][d] - x0[fn.columns[a] + d];
        }
      }
      const Eigen::Vector2d db = -hbb_inv[fi] * (fn.g.tail<2>() + fn.h.bottomLeftCorner(2, np) * dxf);
      fn.brightness[0] += db[0];
      fn.brightness[1] += db[1];
    }
    // Which factors left their linearisation point by more than relinearize_px.
    bool any = false;
    for (size_t fi = 0; fi < older.size(); ++fi) {
      const FactorNormal& fn = *base[fi];
      const Eigen::VectorXd at = point_of(fn);
      stale[fi] = 0;
      for (size_t a = 0; a < fn.columns.size(); ++a) {
        const Eigen::Vector3d d = at.segment<3>(3 * a) - base_at[fi].segment<3>(3 * a);
        if (px_moved(fn.columns[a] / 3, d) >= relinearize_px) stale[fi] = 1;
      }
      any = any || stale[fi];
    }
    if (!any) break;
  }
  // The reduced system at the solution for the covariance: the newest factors linearised there,
  // the older ones at their last linearisation point (within relinearize_px of the solution).
  const Linearization lin_active = Linearize(active, out.positions, constant);
  if (lin_active.ok) {
    Linearization all = lin_old;
    all.normals.insert(all.normals.end(), lin_active.normals.begin(), lin_active.normals.end());
    all.rows += lin_active.rows;
    std::vector<Eigen::Matrix2d> hbb_inv;
    Eigen::VectorXd g;
    Reduce(all, n, 0.0, &out.s, &g, &hbb_inv);
    out.cost = final_cost;
    out.rows = all.rows;
    out.linearized = true;
    // Keep the pair and key factors' models for the next Add(): the older ones where they were
    // last formed, the newest ones at this solution.
    if (keep != nullptr) {
      auto cache = std::make_shared<LinearizationCache>();
      for (size_t fi = 0; fi < older.size(); ++fi) {
        if (older[fi]->camera < 0) continue;
        cache->Add(KeptEntry(*older[fi], constant, base[fi], base_at[fi]));
      }
      for (size_t fi = 0; fi < active.size(); ++fi) {
        if (active[fi]->camera < 0) continue;
        cache->Add(KeptEntry(*active[fi], constant, lin_active.normals[fi],
                             point_of(*lin_active.normals[fi])));
      }
      *keep = std::move(cache);
    }
  }
  return out;
}

SolveResult Solve(PhotometricSolver solver,
                  std::vector<Factor>& factors,
                  const std::vector<double*>& constant,
                  int max_iterations,
                  bool covariance = false) {
  return solver == PhotometricSolver::kReducedLm
             ? SolveReducedLm(factors, constant, max_iterations)
             : SolveCeres(factors, constant, max_iterations, covariance);
}

}  // namespace

PhotometricWindowStep PhotometricWindow::Add(const PhotometricFrame& frame, int64_t t_ns) {
  const auto t0 = std::chrono::steady_clock::now();
  PhotometricWindowStep step;
  const int n_cams = static_cast<int>(rig_.cameras.size());
  step.camera_used.assign(n_cams, false);
  step.photometric_rms.assign(n_cams, 0.0);
  if (frames_.empty()) {
    step.why = "not started";
    return step;
  }
  // Warm start: constant velocity from the last two frames.
  PhotometricFrameState s;
  s.images = frame;
  s.t_ns = t_ns;
  s.id = next_id_++;
  s.brightness.assign(n_cams, {1.0, 0.0});
  {
    const PhotometricFrameState& last = frames_.back();
    Eigen::Vector3d x(last.position[0], last.position[1], last.position[2]);
    if (frames_.size() >= 2) {
      const PhotometricFrameState& before = frames_[frames_.size() - 2];
      const double dt_prev = static_cast<double>(last.t_ns - before.t_ns);
      const double dt_next = static_cast<double>(t_ns - last.t_ns);
      if (dt_prev > 0.0) {
        x += (x - Eigen::Vector3d(before.position[0], before.position[1], before.position[2])) *
             (dt_next / dt_prev);
      }
    }
    for (int k = 0; k < 3; ++k) s.position[k] = x[k];
  }
  frames_.push_back(std::move(s));
  std::vector<PhotometricFrameState*> all;
  for (PhotometricFrameState& f : frames_) all.push_back(&f);
  const size_t newest = all.size() - 1;
  Builder builder(rig_, options_, offsets_);

  int levels = options_.pyramid_levels;
  for (int c = 0; c < n_cams; ++c) {
    if (c < static_cast<int>(frame.size()) && frame[c] != nullptr) {
      levels = std::min(levels, frame[c]->num_levels());
    }
  }
  levels = std::max(levels, 1);
  // Coarse levels: the newest position (and brightness) from the newest pair.
  for (int level = levels - 1; level >= 1; --level) {
    std::vector<Factor> factors;
    builder.Pairs(all, newest, level, &factors);
    if (factors.empty()) continue;
    builder.Keys(key_, all, newest, level, &factors);
    builder.Velocity(all, newest, &factors);
    std::vector<double*> constant = {key_.position.data()};
    for (size_t k = 0; k < newest; ++k) constant.push_back(all[k]->position.data());
    step.iterations += Solve(options_.coarse_solver, factors, constant,
                             std::min(options_.max_iterations, kCoarseIterations))
                           .iterations;
  }
  // Level 0: the whole window.
  std::vector<Factor> factors;
  builder.Pairs(all, 1, 0, &factors);
  builder.Keys(key_, all, 0, 0, &factors);
  builder.Velocity(all, 2, &factors);
  if (prior_ != nullptr) {
    Factor f;
    f.cost = std::make_unique<MarginalPriorCost>(prior_.get());
    for (int k = 0; k < prior_->frames; ++k) f.blocks.push_back(all[k]->position.data());
    factors.push_back(std::move(f));
  }
  int newest_cameras = 0;
  for (const Factor& f : factors) {
    if (f.pair == static_cast<int>(newest)) ++newest_cameras;
  }
  std::vector<double*> constant = {key_.position.data()};
  for (PhotometricFrameState* f : all) {
    if (f->fixed) constant.push_back(f->position.data());
  }
  SolveResult solved;
  std::shared_ptr<const LinearizationCache> kept = std::move(cache_);
  if (newest_cameras > 0 && options_.solver == PhotometricSolver::kCeres &&
      options_.relinearize_px > 0.0) {
    solved = SolveCeresLinearizedOlder(rig_, factors, constant, all[newest]->position.data(),
                                       options_.max_iterations, options_.relinearize_px,
                                       kStopStepPx, kept.get(),
                                       options_.keep_linearization ? &cache_ : nullptr);
    step.iterations += solved.iterations;
    step.kept_factors += solved.kept;
  } else if (newest_cameras > 0) {
    solved = Solve(options_.solver, factors, constant, options_.max_iterations, true);
    step.iterations += solved.iterations;
  }
  PhotometricFrameState& last = *all[newest];
  step.position = Eigen::Vector3d(last.position[0], last.position[1], last.position[2]);
  // Per-camera raw rms of the newest pair.
  for (const Factor& f : factors) {
    if (f.pair != static_cast<int>(newest)) continue;
    const PairCost* cost = static_cast<const PairCost*>(f.cost.get());
    Eigen::VectorXd r(cost->num_residuals());
    if (cost->Raw(f.blocks.data(), r.data())) {
      step.camera_used[f.camera] = true;
      step.photometric_rms[f.camera] = std::sqrt(r.squaredNorm() / r.size());
    }
  }
  // Covariance of the newest position: sigma0_hat^2 (J^T J)^-1 over the free blocks, whose
  // positions' block is the inverse of the brightness-reduced system (Schur complement).
  if (newest_cameras > 0 && solved.linearized) {
    const auto it = std::find(solved.positions.begin(), solved.positions.end(), last.position.data());
    if (it != solved.positions.end()) {
      const int newest_column = static_cast<int>(it - solved.positions.begin()) * 3;
      const int redundancy = solved.rows - solved.unknowns;
      step.sigma0 = redundancy > 0 ? std::sqrt(2.0 * solved.cost / redundancy) : 0.0;
      const int n = static_cast<int>(solved.s.rows());
      Eigen::MatrixXd e = Eigen::MatrixXd::Zero(n, 3);
      for (int k = 0; k < 3; ++k) e(newest_column + k, k) = 1.0;
      const Eigen::MatrixXd inv = solved.s.ldlt().solve(e);
      step.covariance = step.sigma0 * step.sigma0 * inv.middleRows(newest_column, 3);
    }
  }
  // Re-key: a camera of the newest pair without a key residual, or with a raw key rms over the
  // threshold, means the key patch no longer describes the target; the newest frame becomes the
  // key, its position held at this estimate.
  if (options_.key_frame && newest_cameras > 0 && step.position.allFinite()) {
    std::vector<bool> keyed(n_cams, false);
    bool rekey = false;
    for (const Factor& f : factors) {
      if (f.key != static_cast<int>(newest)) continue;
      keyed[f.camera] = true;
      const PairCost* cost = static_cast<const PairCost*>(f.cost.get());
      Eigen::VectorXd r(cost->num_residuals());
      if (!cost->Raw(f.blocks.data(), r.data()) ||
          std::sqrt(r.squaredNorm() / r.size()) >
              options_.rekey_rms_ratio * step.photometric_rms[f.camera]) {
        rekey = true;
      }
    }
    for (int c = 0; c < n_cams; ++c) rekey = rekey || (step.camera_used[c] && !keyed[c]);
    if (rekey) {
      for (PhotometricFrameState* f : all) f->is_key = false;
      last.is_key = true;
      key_.images = last.images;
      key_.t_ns = last.t_ns;
      key_.id = last.id;
      key_.position = last.position;
      ++rekeys_;
    }
  }
  int used = 0;
  for (bool u : step.camera_used) used += u ? 1 : 0;
  if (used == 0) {
    step.why = "no camera sees the target with a full patch in both frames";
  } else if (used == 1) {
    step.why = "one camera: the motion along its ray rests on the motion prior only";
  } else if (!step.position.allFinite() || !step.covariance.allFinite()) {
    step.why = "non-finite solution";
  } else {
    step.ok = true;
  }
  if (static_cast<int>(frames_.size()) >= options_.window) {
    if (options_.marginalize_oldest) {
      step.kept_factors += Marginalize();
    } else {
      prior_.reset();
      frames_.pop_front();
      frames_.front().fixed = true;
    }
  }
  step.solve_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return step;
}

int PhotometricWindow::Marginalize() {
  std::vector<PhotometricFrameState*> all;
  for (PhotometricFrameState& f : frames_) all.push_back(&f);
  if (all.size() < 2) return 0;
  Builder builder(rig_, options_, offsets_);
  // The factors touching the oldest position: its pair, its velocity triple, the old prior.
  std::vector<PhotometricFrameState*> head(all.begin(), all.begin() + std::min<size_t>(3, all.size()));
  std::vector<Factor> factors;
  std::vector<PhotometricFrameState*> pair2(head.begin(), head.begin() + 2);
  builder.Pairs(pair2, 1, 0, &factors);
  std::vector<PhotometricFrameState*> oldest(head.begin(), head.begin() + 1);
  builder.Keys(key_, oldest, 0, 0, &factors);  // the oldest frame's key factors (key = 0)
  builder.Velocity(head, 2, &factors);
  if (prior_ != nullptr) {
    Factor f;
    f.cost = std::make_unique<MarginalPriorCost>(prior_.get());
    for (int k = 0; k < prior_->frames; ++k) f.blocks.push_back(all[k]->position.data());
    factors.push_back(std::move(f));
  }
  // Columns: [oldest position unless fixed, the pair's brightness] marginalised, then kept.
  std::vector<double*> blocks;
  std::vector<int> sizes;
  if (!all[0]->fixed) {
    blocks.push_back(all[0]->position.data());
    sizes.push_back(3);
  }
  if (options_.affine_brightness) {
    for (const Factor& f : factors) {
      if (f.pair == 1 || f.key == 0) {
        blocks.push_back(f.blocks[2]);
        sizes.push_back(2);
      }
    }
  }
  int nm = 0;
  for (int s : sizes) nm += s;
  const int kept_frames = static_cast<int>(head.size()) - 1;  // frames 1 (and 2)
  for (int k = 1; k <= kept_frames; ++k) {
    blocks.push_back(all[k]->position.data());
    sizes.push_back(3);
  }
  // The pair and key factors from the models kept by this Add's solve (keep_linearization;
  // formed within relinearize_px of the solution), the others evaluated here.
  std::vector<double*> constant = {key_.position.data()};
  for (PhotometricFrameState* f : all) {
    if (f->fixed) constant.push_back(f->position.data());
  }
  std::vector<int> start(blocks.size(), 0);
  for (size_t i = 1; i < blocks.size(); ++i) start[i] = start[i - 1] + sizes[i - 1];
  std::vector<Factor*> evaluate, kept;
  for (Factor& f : factors) {
    const bool have = cache_ != nullptr && FindKept(*cache_, f, constant) != nullptr;
    (have ? kept : evaluate).push_back(&f);
  }
  Eigen::MatrixXd h;
  Eigen::VectorXd g;
  DenseNormal(evaluate, blocks, sizes, &h, &g);
  for (Factor* f : kept) AddKeptNormal(*cache_, *f, constant, blocks, start, &h, &g);
  const int nk = kept_frames * 3;
  Eigen::MatrixXd hk = h.bottomRightCorner(nk, nk);
  Eigen::VectorXd gk = g.tail(nk);
  if (nm > 0) {
    // Schur complement with a pseudo-inverse of H_mm (brightness of a flat patch is weak).
    const Eigen::SelfAdjointEigenSolver<Eigen::MatrixXd> eig(h.topLeftCorner(nm, nm));
    const double top = std::max(eig.eigenvalues().maxCoeff(), 0.0);
    Eigen::VectorXd inv = Eigen::VectorXd::Zero(nm);
    for (int i = 0; i < nm; ++i) {
      if (eig.eigenvalues()[i] > 1e-12 * top) inv[i] = 1.0 / eig.eigenvalues()[i];
    }
    const Eigen::MatrixXd hmm_inv = eig.eigenvectors() * inv.asDiagonal() * eig.eigenvectors().transpose();
    const Eigen::MatrixXd hkm = h.bottomLeftCorner(nk, nm);
    hk -= hkm * hmm_inv * hkm.transpose();
    gk -= hkm * hmm_inv * g.head(nm);
  }
  // H = S^T S, r0 = S^-T g: 0.5 |S dx + r0|^2 = 0.5 dx^T H dx + g^T dx + const.
  Eigen::VectorXd lin(nk);
  for (int k = 1; k <= kept_frames; ++k) {
    for (int d = 0; d < 3; ++d) lin[(k - 1) * 3 + d] = all[k]->position[d];
  }
  prior_ = GaussianPrior(hk, gk, lin);
  frames_.pop_front();
  return static_cast<int>(kept.size());
}

int PhotometricWindow::ResolveForBenchmark(const std::vector<Eigen::Vector3d>& initial) {
  std::vector<PhotometricFrameState*> all;
  for (PhotometricFrameState& f : frames_) all.push_back(&f);
  for (size_t k = 0; k < all.size() && k < initial.size(); ++k) {
    for (int d = 0; d < 3; ++d) all[k]->position[d] = initial[k][d];
  }
  Builder builder(rig_, options_, offsets_);
  std::vector<Factor> factors;
  builder.Pairs(all, 1, 0, &factors);
  builder.Keys(key_, all, 0, 0, &factors);
  builder.Velocity(all, 2, &factors);
  std::vector<double*> constant = {key_.position.data()};
  for (PhotometricFrameState* f : all) {
    if (f->fixed) constant.push_back(f->position.data());
  }
  return Solve(options_.solver, factors, constant, options_.max_iterations).iterations;
}

int SolvePhotometricBatch(const Rig& rig,
                          const PhotometricWindowOptions& options,
                          const std::vector<Eigen::Vector3d>& patch_offsets_m,
                          std::vector<PhotometricFrameState>* frames) {
  std::string error;
  if (!options.Check(&error)) throw InputError("", 0, "photometric window options", error);
  std::vector<Eigen::Vector3d> offsets = patch_offsets_m;
  if (offsets.empty()) offsets.push_back(Eigen::Vector3d::Zero());
  std::vector<PhotometricFrameState*> all;
  for (PhotometricFrameState& f : *frames) all.push_back(&f);
  if (all.size() < 2) return 0;
  Builder builder(rig, options, offsets);
  std::vector<Factor> factors;
  builder.Pairs(all, 1, 0, &factors);
  all[0]->is_key = true;
  builder.Keys(*all[0], all, 1, 0, &factors);
  builder.Velocity(all, 2, &factors);
  // The reference the window is tested against: always Ceres.
  return SolveCeres(factors, {all[0]->position.data()}, 10 * options.max_iterations, false)
      .iterations;
}

bool PhotometricPairResiduals(const Rig& rig,
                              const PhotometricWindowOptions& options,
                              const std::vector<Eigen::Vector3d>& patch_offsets_m,
                              int camera,
                              int level,
                              const PhotometricPyramid& prev_images,
                              const PhotometricPyramid& next_images,
                              const Eigen::Vector3d& prev,
                              const Eigen::Vector3d& next,
                              const Eigen::Vector2d& brightness,
                              Eigen::VectorXd* residuals,
                              Eigen::MatrixXd* jacobian,
                              const Eigen::Vector3d* plane_reference) {
  std::vector<Eigen::Vector3d> offsets = patch_offsets_m;
  if (offsets.empty()) offsets.push_back(Eigen::Vector3d::Zero());
  const std::vector<Eigen::Vector2d> pixels = PatchOffsets(options.patch_half_px);
  const double scale = std::ldexp(1.0, -level);
  std::vector<PatchPlane> planes(offsets.size());
  for (size_t j = 0; j < offsets.size(); ++j) {
    const Eigen::Vector3d reference = plane_reference != nullptr ? *plane_reference : prev;
    MakePatchPlane(rig.cameras.at(camera), reference + offsets[j], options.surface_normal,
                   options.patch_half_px / scale, options.warp, &planes[j]);
  }
  PairCost cost(&rig.cameras.at(camera), &prev_images.levels.at(level),
                &next_images.levels.at(level), offsets, std::move(planes), &pixels, scale,
                options.patch_half_px, MakeRobust(options), true);
  const int m = cost.num_residuals();
  double xp[3] = {prev[0], prev[1], prev[2]}, xn[3] = {next[0], next[1], next[2]};
  double ab[2] = {brightness[0], brightness[1]};
  const double* params[3] = {xp, xn, ab};
  Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor> jp(m, 3), jn(m, 3);
  Eigen::Matrix<double, Eigen::Dynamic, 2, Eigen::RowMajor> jab(m, 2);
  double* jac[3] = {jp.data(), jn.data(), jab.data()};
  residuals->resize(m);
  if (!cost.Evaluate(params, residuals->data(), jacobian != nullptr ? jac : nullptr)) return false;
  if (jacobian != nullptr) {
    jacobian->resize(m, 8);
    jacobian->leftCols(3) = jp;
    jacobian->middleCols(3, 3) = jn;
    jacobian->rightCols(2) = jab;
  }
  return true;
}

}  // namespace collinear
