#include "frontend/lk_motion.h"

#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cmath>

#include "estimation/errors.h"
#include "estimation/intersection.h"
#include "estimation/photometric_motion.h"

namespace collinear {

const char* LkMotionModeName(LkMotionMode mode) {
  switch (mode) {
    case LkMotionMode::kJoint:
      return "joint";
    case LkMotionMode::kReseededEqual:
      return "reseeded_equal";
    case LkMotionMode::kReseededGradient:
      return "reseeded_gradient";
  }
  return "?";
}

LkMotionMode LkMotionModeFromName(const std::string& name) {
  if (name == "joint") return LkMotionMode::kJoint;
  if (name == "reseeded_equal") return LkMotionMode::kReseededEqual;
  if (name == "reseeded_gradient") return LkMotionMode::kReseededGradient;
  throw InputError(
      "", 0, "mode",
      "unknown LK motion mode '" + name + "' (joint, reseeded_equal, reseeded_gradient)");
}

bool LkMotionOptions::Check(std::string* error) const {
  if (!lk.Check(error)) return false;
  if (!(min_condition > 0.0 && min_condition < 1.0)) {
    if (error != nullptr) *error = "min_condition must be in (0, 1)";
    return false;
  }
  return true;
}

Eigen::Matrix2d LkGradientMatrix(const LkWindow& window) {
  Eigen::Matrix2d g = Eigen::Matrix2d::Zero();
  for (int j = 0; j < window.size; ++j) {
    for (int i = 0; i < window.size; ++i) {
      const size_t k = static_cast<size_t>(j) * window.stride + i;
      const double gx = window.grad_x[k], gy = window.grad_y[k];
      g(0, 0) += gx * gx;
      g(0, 1) += gx * gy;
      g(1, 1) += gy * gy;
    }
  }
  g(1, 0) = g(0, 1);
  return g;
}

Eigen::Vector2d LkMismatch(const LkWindow& a, const std::vector<float>& b) {
  Eigen::Vector2d m = Eigen::Vector2d::Zero();
  for (int j = 0; j < a.size; ++j) {
    for (int i = 0; i < a.size; ++i) {
      const size_t k = static_cast<size_t>(j) * a.stride + i;
      const double diff = static_cast<double>(a.image[k]) - b[k];  // A - B = -It
      m.x() += diff * a.grad_x[k];
      m.y() += diff * a.grad_y[k];
    }
  }
  return m;
}

LkMotionTracker::LkMotionTracker(const Rig& rig, const LkMotionOptions& options)
    : rig_(rig), options_(options) {
  std::string error;
  if (!options_.Check(&error)) throw InputError("", 0, "LK motion options", error);
  for (const Camera& cam : rig_.cameras) {
    if (!cam.has_image_geometry()) {
      throw InputError("", 0, "cameras", "camera " + cam.name() + " has no image geometry");
    }
  }
  prev_.resize(rig_.cameras.size());
  next_.resize(rig_.cameras.size());
  prev_valid_.assign(rig_.cameras.size(), false);
}

void LkMotionTracker::Start(const std::vector<cv::Mat>& grey,
                            const Eigen::Vector3d& X,
                            int64_t /*t_ns*/) {
  const size_t n = rig_.cameras.size();
  if (grey.size() != n) {
    throw InputError(
        "", 0, "images",
        "the LK motion tracker needs one image per rig camera (" + std::to_string(n) + ")");
  }
  for (size_t k = 0; k < n; ++k) {
    prev_valid_[k] = !grey[k].empty();
    if (prev_valid_[k]) prev_[k].Build(grey[k], options_.lk);
  }
  X_ = X;
  started_ = true;
}

LkMotionStep LkMotionTracker::Track(const std::vector<cv::Mat>& grey, int64_t /*t_ns*/) {
  const auto t0 = std::chrono::steady_clock::now();
  LkMotionStep step;
  const size_t n = rig_.cameras.size();
  if (!started_) {
    step.why = "not started";
    return step;
  }
  if (grey.size() != n) {
    throw InputError(
        "", 0, "images",
        "the LK motion tracker needs one image per rig camera (" + std::to_string(n) + ")");
  }
  std::vector<int> cams;
  for (size_t k = 0; k < n; ++k) {
    if (grey[k].empty()) continue;
    next_[k].Build(grey[k], options_.lk);
    if (prev_valid_[k]) cams.push_back(static_cast<int>(k));
  }
  step = options_.mode == LkMotionMode::kJoint ? Joint(cams) : Reseeded(cams);
  if (step.ok) X_ = step.X;
  for (size_t k = 0; k < n; ++k) {
    if (grey[k].empty()) continue;
    std::swap(prev_[k], next_[k]);
    prev_valid_[k] = true;
  }
  step.solve_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return step;
}

// Eq. 4.27 with LK's windows: on each level from the coarsest down, the previous image's window
// at p_k(X) / 2^l with its gradients is fixed (Table 2.3); each iteration samples the next image's
// window at p_k(X + dX) / 2^l and solves the 3x3 system. dX is 3D, so nothing doubles going down.
LkMotionStep LkMotionTracker::Joint(const std::vector<int>& cams) {
  LkMotionStep step;
  step.pixels.assign(rig_.cameras.size(), std::nullopt);
  const LucasKanadeOptions& lk = options_.lk;
  int top = lk.max_level;
  for (int k : cams) {
    top = std::min({top, prev_[k].num_levels() - 1, next_[k].num_levels() - 1});
  }
  const double area = static_cast<double>(lk.window_size) * lk.window_size;
  std::vector<LkWindow> a(rig_.cameras.size());
  std::vector<Eigen::Matrix2d> g(rig_.cameras.size());
  LkWindow b;
  Eigen::Vector3d dX = Eigen::Vector3d::Zero();
  std::vector<int> used;
  for (int l = top; l >= 0; --l) {
    const double s = 1.0 / static_cast<double>(1 << l);
    used.clear();
    for (int k : cams) {
      PixelPoint p;
      if (rig_.cameras[k].ProjectToPixel(X_, &p) != ProjectionStatus::kOk) continue;
      const LkPyramid::Level& A = prev_[k].level(l);
      const PixelPoint centre{p.c * s - A.x0, p.r * s - A.y0};
      if (!SampleLkWindow(A, prev_[k].border_px(), centre, lk, &a[k])) continue;
      g[k] = LkGradientMatrix(a[k]);
      // LK's trackability test (minimum eigenvalue per window pixel).
      const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(g[k]);
      if (eig.eigenvalues()[0] / area < lk.min_eigenvalue) continue;
      used.push_back(k);
    }
    if (used.size() < 2) {
      if (l == 0) {
        step.why = "fewer than two cameras with a trackable window";
        return step;
      }
      continue;
    }
    int it = 0;
    for (; it < lk.max_iterations; ++it) {
      Eigen::Matrix3d N = Eigen::Matrix3d::Zero();
      Eigen::Vector3d c = Eigen::Vector3d::Zero();
      std::vector<Eigen::Matrix<double, 2, 3>> js;
      for (int k : used) {
        PixelPoint p;
        Eigen::Matrix<double, 2, 3> J;
        if (ProjectPixelWithJacobian(rig_.cameras[k], X_ + dX, &p, &J) != ProjectionStatus::kOk) {
          step.why = "camera " + rig_.cameras[k].name() + ": the point left the projection domain";
          return step;
        }
        const LkPyramid::Level& B = next_[k].level(l);
        const PixelPoint q{p.c * s - B.x0, p.r * s - B.y0};
        if (!SampleLkWindow(B, next_[k].border_px(), q, lk, &b)) {
          step.why = "camera " + rig_.cameras[k].name() + ": the window left the image";
          return step;
        }
        const Eigen::Matrix<double, 2, 3> Js = s * J;
        N += Js.transpose() * g[k] * Js;
        c += Js.transpose() * LkMismatch(a[k], b.image);
        js.push_back(Js);
      }
      const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(N);
      if (!(eig.eigenvalues()[0] > options_.min_condition * eig.eigenvalues()[2])) {
        step.why = "the 3D motion is not observable (rays nearly parallel)";
        return step;
      }
      const Eigen::Vector3d delta = N.ldlt().solve(c);
      dX += delta;
      double step_px = 0.0;
      for (const auto& Js : js) step_px = std::max(step_px, (Js * delta).norm());
      if (step_px <= lk.epsilon_px) {
        ++it;
        break;
      }
    }
    if (l == 0) step.iterations = it;
  }
  if (!dX.allFinite()) {
    step.why = "no finite motion";
    return step;
  }
  step.ok = true;
  step.X = X_ + dX;
  step.cameras_used = static_cast<int>(used.size());
  for (int k : used) {
    PixelPoint p;
    if (rig_.cameras[k].ProjectToPixel(step.X, &p) == ProjectionStatus::kOk) step.pixels[k] = p;
  }
  return step;
}

LkMotionStep LkMotionTracker::Reseeded(const std::vector<int>& cams) {
  LkMotionStep step;
  step.pixels.assign(rig_.cameras.size(), std::nullopt);
  std::vector<int> used;
  std::vector<PixelPoint> tracked(rig_.cameras.size());
  std::vector<Eigen::Matrix2d> g(rig_.cameras.size(), Eigen::Matrix2d::Identity());
  std::vector<LkTrack> out;
  LkWindow a;
  for (int k : cams) {
    PixelPoint p;
    if (rig_.cameras[k].ProjectToPixel(X_, &p) != ProjectionStatus::kOk) continue;
    TrackLucasKanade(prev_[k], next_[k], {p}, options_.lk, &out);
    if (!out[0].tracked || !rig_.cameras[k].InImage(out[0].point)) continue;
    if (options_.mode == LkMotionMode::kReseededGradient) {
      const LkPyramid::Level& A = prev_[k].level(0);
      if (!SampleLkWindow(A, prev_[k].border_px(), {p.c - A.x0, p.r - A.y0}, options_.lk, &a)) {
        continue;
      }
      g[k] = LkGradientMatrix(a);
    }
    tracked[k] = out[0].point;
    step.pixels[k] = out[0].point;
    used.push_back(k);
  }
  if (used.size() < 2) {
    step.why = "fewer than two cameras tracked the point";
    return step;
  }
  std::vector<IntersectionObservation> obs;
  for (int k : used) {
    IntersectionObservation o;
    o.camera = k;
    o.measured = rig_.cameras[k].PixelToPhoto(tracked[k]);
    o.sigma_mm = rig_.cameras[k].pixel_size_mm();  // equal weights (LkPointTracker's)
    obs.push_back(o);
  }
  try {
    step.X = IntersectPoint(rig_, obs).point;
  } catch (const GeometryError& e) {
    step.why = std::string("intersection: ") + e.what();
    return step;
  }
  if (options_.mode == LkMotionMode::kReseededGradient) {
    // Gauss-Newton on sum_k (p_k* - p_k(X))^T G_k (p_k* - p_k(X)) from the equal-weight point.
    for (int it = 0; it < 20; ++it) {
      Eigen::Matrix3d N = Eigen::Matrix3d::Zero();
      Eigen::Vector3d c = Eigen::Vector3d::Zero();
      for (int k : used) {
        PixelPoint p;
        Eigen::Matrix<double, 2, 3> J;
        if (ProjectPixelWithJacobian(rig_.cameras[k], step.X, &p, &J) != ProjectionStatus::kOk) {
          step.why = "camera " + rig_.cameras[k].name() + ": not projectable";
          return step;
        }
        const Eigen::Vector2d r(tracked[k].c - p.c, tracked[k].r - p.r);
        N += J.transpose() * g[k] * J;
        c += J.transpose() * g[k] * r;
      }
      const Eigen::Vector3d delta = N.ldlt().solve(c);
      step.X += delta;
      if (!(delta.norm() > 1e-12)) break;
    }
  }
  if (!step.X.allFinite()) {
    step.why = "no finite position";
    return step;
  }
  step.ok = true;
  step.cameras_used = static_cast<int>(used.size());
  return step;
}

}  // namespace collinear
