#include "frontend/geometry_tracker.h"

#include <chrono>

#include <opencv2/imgproc.hpp>

#include "estimation/errors.h"
#include "estimation/photometric_motion.h"

namespace collinear {

bool GeometryTrackerOptions::Check(std::string* error) const {
  auto fail = [&](const std::string& what) {
    if (error != nullptr) *error = what;
    return false;
  };
  if (window < 2 || window > 50) return fail("window must be in 2..50 frames");
  if (patch_half_px < 1) return fail("patch_half_px must be >= 1");
  if (pyramid_levels < 1 || pyramid_levels > 8) return fail("pyramid_levels must be in 1..8");
  if (loss != "none" && loss != "huber" && loss != "cauchy") {
    return fail("loss must be none, huber or cauchy, not '" + loss + "'");
  }
  if (!(loss_scale > 0.0)) return fail("loss_scale must be > 0 grey levels");
  if (!(accel_sigma_m_per_s2 > 0.0)) return fail("accel_sigma_m_per_s2 must be > 0");
  if (max_iterations < 1) return fail("max_iterations must be >= 1");
  if (!(rekey_rms_ratio > 0.0)) return fail("rekey_rms_ratio must be > 0");
  if (!surface_normal.allFinite()) return fail("surface_normal must be finite");
  for (const Eigen::Vector3d& d : patch_offsets_m) {
    if (!d.allFinite()) return fail("patch_offsets_m must be finite");
  }
  return true;
}

const char* GeometrySolverName(GeometryTrackerOptions::Solver solver) {
  return solver == GeometryTrackerOptions::Solver::kLess ? "less" : "ceres";
}

GeometryTrackerOptions::Solver GeometrySolverFromName(const std::string& name) {
  if (name == "less") return GeometryTrackerOptions::Solver::kLess;
  if (name == "ceres") return GeometryTrackerOptions::Solver::kCeres;
  throw InputError("", 0, "solver", "unknown geometry solver '" + name + "' (less|ceres)");
}

std::shared_ptr<PhotometricPyramid> BuildPhotometricPyramid(const cv::Mat& grey, int levels) {
  if (grey.empty()) throw InputError("", 0, "image", "empty image");
  auto pyramid = std::make_shared<PhotometricPyramid>();
  pyramid->levels.resize(std::max(levels, 1));
  PhotometricImage& base = pyramid->levels[0];
  base.Resize(grey.rows, grey.cols);
  cv::Mat base_view(base.rows, base.cols, CV_32FC1, base.data.data());
  if (grey.type() == CV_8UC1 || grey.type() == CV_32FC1) {
    grey.convertTo(base_view, CV_32F);
  } else if (grey.type() == CV_8UC3) {
    cv::Mat g;
    cv::cvtColor(grey, g, cv::COLOR_BGR2GRAY);
    g.convertTo(base_view, CV_32F);
  } else {
    throw InputError("", 0, "image", "geometry tracker needs CV_8UC1, CV_8UC3 or CV_32FC1 images");
  }
  for (int l = 1; l < static_cast<int>(pyramid->levels.size()); ++l) {
    const PhotometricImage& below = pyramid->levels[l - 1];
    PhotometricImage& level = pyramid->levels[l];
    level.Resize((below.rows + 1) / 2, (below.cols + 1) / 2);
    const cv::Mat src(below.rows, below.cols, CV_32FC1, const_cast<float*>(below.data.data()));
    cv::Mat dst(level.rows, level.cols, CV_32FC1, level.data.data());
    cv::pyrDown(src, dst, dst.size());
  }
  return pyramid;
}

namespace {

PhotometricWindowOptions WindowOptions(const GeometryTrackerOptions& o) {
  PhotometricWindowOptions w;
  w.window = o.window;
  w.patch_half_px = o.patch_half_px;
  w.pyramid_levels = o.pyramid_levels;
  w.affine_brightness = o.affine_brightness;
  w.loss = PhotometricLossFromName(o.loss);
  w.loss_scale = o.loss_scale;
  w.marginalize_oldest = o.marginalize_oldest;
  w.accel_sigma_m_per_s2 = o.accel_sigma_m_per_s2;
  w.max_iterations = o.max_iterations;
  w.key_frame = o.key_frame;
  w.rekey_rms_ratio = o.rekey_rms_ratio;
  w.surface_normal = o.surface_normal;
  return w;
}

}  // namespace

GeometryTracker::GeometryTracker(const Rig& rig, const GeometryTrackerOptions& options)
    : rig_(rig), options_(options) {
  std::string error;
  if (!options_.Check(&error)) throw InputError("", 0, "geometry tracker options", error);
  if (options_.solver == GeometryTrackerOptions::Solver::kCeres) {
    window_ = std::make_unique<PhotometricWindow>(rig_, WindowOptions(options_),
                                                  options_.patch_offsets_m);
  }
}

PhotometricFrame GeometryTracker::Pyramids(const std::vector<cv::Mat>& grey) const {
  PhotometricFrame frame(rig_.cameras.size());
  for (size_t c = 0; c < rig_.cameras.size() && c < grey.size(); ++c) {
    if (!grey[c].empty()) frame[c] = BuildPhotometricPyramid(grey[c], options_.pyramid_levels);
  }
  return frame;
}

void GeometryTracker::Start(const std::vector<cv::Mat>& grey,
                            const Eigen::Vector3d& X,
                            int64_t t_ns) {
  StartPyramids(Pyramids(grey), X, t_ns);
}

void GeometryTracker::StartPyramids(const PhotometricFrame& frame, const Eigen::Vector3d& X,
                            int64_t t_ns) {
  if (window_ != nullptr) {
    window_->Start(frame, X, t_ns);
  } else {
    prev_ = frame;
  }
  X_ = X;
  velocity_m_per_s_.setZero();
  t_prev_ns_ = t_ns;
  started_ = true;
}

void GeometryTracker::FillPixels(const PhotometricFrame& frame, GeometryStep* step) const {
  step->pixels.assign(rig_.cameras.size(), std::nullopt);
  for (size_t c = 0; c < rig_.cameras.size(); ++c) {
    if (c >= frame.size() || frame[c] == nullptr) continue;
    PixelPoint p;
    if (rig_.cameras[c].ProjectToPixel(step->X, &p) == ProjectionStatus::kOk &&
        rig_.cameras[c].InImage(p)) {
      step->pixels[c] = p;
    }
  }
}

GeometryStep GeometryTracker::Track(const std::vector<cv::Mat>& grey, int64_t t_ns) {
  if (!started_) {
    GeometryStep step;
    step.why = "not started";
    return step;
  }
  return TrackPyramids(Pyramids(grey), t_ns);
}

GeometryStep GeometryTracker::TrackPyramids(const PhotometricFrame& frame, int64_t t_ns) {
  GeometryStep step;
  if (!started_) {
    step.why = "not started";
    return step;
  }
  if (window_ != nullptr) {
    const PhotometricWindowStep w = window_->Add(frame, t_ns);
    step.ok = w.ok;
    step.why = w.why;
    step.X = w.position;
    step.covariance = w.covariance;
    step.photometric_rms = w.photometric_rms;
    step.sigma0 = w.sigma0;
    step.iterations = w.iterations;
    step.solve_ms = w.solve_ms;
  } else {
    const auto t0 = std::chrono::steady_clock::now();
    std::vector<PhotometricView> views;
    for (size_t c = 0; c < rig_.cameras.size(); ++c) {
      if (prev_[c] != nullptr && frame[c] != nullptr) {
        views.push_back({static_cast<int>(c), prev_[c].get(), frame[c].get()});
      }
    }
    PhotometricLessOptions lo;
    lo.patch_half_px = options_.patch_half_px;
    lo.pyramid_levels = options_.pyramid_levels;
    lo.surface_normal = options_.surface_normal;
    const double dt_s = 1e-9 * static_cast<double>(t_ns - t_prev_ns_);
    const PhotometricLessResult r =
        SolvePhotometricMotionLess(rig_, X_, views, lo, velocity_m_per_s_ * dt_s);
    step.ok = r.ok;
    step.why = r.why;
    // A rank-deficient step (one camera) still moves by the minimum-norm motion, the best the
    // image says; with no camera the position stays.
    if (!r.cameras_used.empty() && r.motion_m.allFinite()) {
      X_ += r.motion_m;
      if (dt_s > 0.0) velocity_m_per_s_ = r.motion_m / dt_s;
    }
    step.X = X_;
    step.covariance = r.covariance_m2;
    step.photometric_rms = r.photometric_rms;
    step.sigma0 = r.sigma0_hat;
    step.iterations = r.iterations;
    prev_ = frame;
    step.solve_ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  }
  t_prev_ns_ = t_ns;
  FillPixels(frame, &step);
  return step;
}

}  // namespace collinear
