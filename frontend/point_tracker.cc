#include "frontend/point_tracker.h"

#include <chrono>
#include <cmath>
#include <opencv2/imgproc.hpp>

#include "estimation/errors.h"
#include "frontend/ncc.h"

namespace collinear {

bool PointTrackerOptions::Check(std::string* error) const {
  if (!lk.Check(error) || !intersection.Check(error)) return false;
  if (!(sigma_px > 0.0)) {
    *error = "sigma_px must be > 0";
    return false;
  }
  if (!(max_residual_px > 0.0)) {
    *error = "max_residual_px must be > 0";
    return false;
  }
  if (!(max_lk_error > 0.0)) {
    *error = "max_lk_error must be > 0";
    return false;
  }
  return true;
}

LkPointTracker::LkPointTracker(const Rig& rig, const PointTrackerOptions& options)
    : rig_(rig), options_(options) {
  std::string error;
  if (!options_.Check(&error)) throw InputError("", 0, "point tracker options", error);
  for (const Camera& cam : rig_.cameras) {
    if (!cam.has_image_geometry()) {
      throw InputError("", 0, "cameras", "camera " + cam.name() + " has no image geometry");
    }
  }
  const size_t n = rig_.cameras.size();
  prev_.resize(n);
  next_.resize(n);
  prev_valid_.assign(n, false);
  points_.assign(n, std::nullopt);
}

void LkPointTracker::Start(const std::vector<cv::Mat>& grey, const Eigen::Vector3d& X,
                           int64_t t_ns) {
  std::vector<std::optional<PixelPoint>> pixels(rig_.cameras.size());
  for (size_t k = 0; k < rig_.cameras.size(); ++k) {
    PixelPoint p;
    if (rig_.cameras[k].ProjectToPixel(X, &p) == ProjectionStatus::kOk &&
        rig_.cameras[k].InImage(p)) {
      pixels[k] = p;
    }
  }
  Start(grey, pixels, X, t_ns);
}

void LkPointTracker::Start(const std::vector<cv::Mat>& grey,
                           const std::vector<std::optional<PixelPoint>>& pixels,
                           const Eigen::Vector3d& X, int64_t t_ns) {
  const size_t n = rig_.cameras.size();
  if (grey.size() != n || pixels.size() != n) {
    throw InputError("", 0, "images", "the point tracker needs one image and one start per rig "
                                      "camera (" + std::to_string(n) + ")");
  }
  for (size_t k = 0; k < n; ++k) {
    prev_valid_[k] = !grey[k].empty();
    if (prev_valid_[k]) prev_[k].Build(grey[k], options_.lk);
    points_[k] = prev_valid_[k] ? pixels[k] : std::nullopt;
  }
  X_ = X;
  t_ns_ = t_ns;
  started_ = true;
}

PointStep LkPointTracker::Track(const std::vector<cv::Mat>& grey, int64_t t_ns) {
  const auto t0 = std::chrono::steady_clock::now();
  PointStep step;
  const size_t n = rig_.cameras.size();
  step.pixels.assign(n, std::nullopt);
  if (!started_) {
    step.why = "not started";
    return step;
  }
  if (grey.size() != n) {
    throw InputError("", 0, "images", "the point tracker needs one image per rig camera (" +
                                          std::to_string(n) + ")");
  }
  // Per camera: LK from its last good image and point (or from the projection of the last fix
  // when it lost the point).
  std::vector<std::optional<PixelPoint>> tracked(n);
  std::vector<LkTrack> out;
  for (size_t k = 0; k < n; ++k) {
    if (grey[k].empty()) continue;  // missing frame: the camera keeps its last good state
    next_[k].Build(grey[k], options_.lk);
    if (prev_valid_[k]) {
      std::optional<PixelPoint> from = points_[k];
      if (!from) {
        PixelPoint p;
        if (rig_.cameras[k].ProjectToPixel(X_, &p) == ProjectionStatus::kOk &&
            rig_.cameras[k].InImage(p)) {
          from = p;
        }
      }
      if (from) {
        TrackLucasKanade(prev_[k], next_[k], {*from}, options_.lk, &out);
        if (out[0].tracked && out[0].error <= options_.max_lk_error &&
            rig_.cameras[k].InImage(out[0].point)) {
          tracked[k] = out[0].point;
        }
      }
    }
    std::swap(prev_[k], next_[k]);
    prev_valid_[k] = true;
    points_[k] = tracked[k];  // nullopt: re-seeded from the 3D fix next frame
  }

  // Intersection with rejection of the worst camera while there is redundancy.
  std::vector<int> cams;
  for (size_t k = 0; k < n; ++k) {
    if (tracked[k]) cams.push_back(static_cast<int>(k));
  }
  IntersectionResult result;
  bool have = false;
  while (static_cast<int>(cams.size()) >= 2) {
    std::vector<IntersectionObservation> obs;
    for (int k : cams) {
      IntersectionObservation o;
      o.camera = k;
      o.measured = rig_.cameras[k].PixelToPhoto(*tracked[k]);
      o.sigma_mm = options_.sigma_px * rig_.cameras[k].pixel_size_mm();
      obs.push_back(o);
    }
    try {
      result = IntersectPoint(rig_, obs, options_.intersection);
    } catch (const GeometryError& e) {
      step.why = std::string("intersection: ") + e.what();
      break;
    }
    have = true;
    if (cams.size() == 2) break;
    int worst = -1;
    double worst_px = 0.0;
    for (size_t i = 0; i < cams.size(); ++i) {
      const double px = result.residuals_mm[i].norm() / rig_.cameras[cams[i]].pixel_size_mm();
      if (px > worst_px) {
        worst_px = px;
        worst = static_cast<int>(i);
      }
    }
    if (worst_px <= options_.max_residual_px) break;
    points_[cams[worst]].reset();
    cams.erase(cams.begin() + worst);
    have = false;
  }
  if (have) {
    step.ok = true;
    step.X = result.point;
    step.covariance = result.covariance;
    step.sigma0 = result.redundancy > 0 ? result.sigma0_hat : 0.0;
    step.cameras_used = static_cast<int>(cams.size());
    for (int k : cams) step.pixels[k] = tracked[k];
    X_ = result.point;
  } else if (step.why.empty()) {
    step.why = "fewer than two cameras tracked the point";
  }
  t_ns_ = t_ns;
  step.solve_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  return step;
}

bool MarkerDetectionOptions::Check(std::string* error) const {
  if (half_sizes_px.empty()) {
    *error = "half_sizes_px must not be empty";
    return false;
  }
  for (int h : half_sizes_px) {
    if (h < 3) {
      *error = "half_sizes_px must be >= 3";
      return false;
    }
  }
  if (angle_step_deg < 1 || angle_step_deg > 90) {
    *error = "angle_step_deg must be in 1..90";
    return false;
  }
  if (!(min_score > 0.0 && min_score <= 1.0)) {
    *error = "min_score must be in (0, 1]";
    return false;
  }
  return true;
}

namespace {

// The quadrant pattern rotated by angle: white where x' y' >= 0 in the rotated frame (regions 0
// and 3 of the renderer's kQuadrants), anti-aliased by 4 x 4 supersampling. Side 2 h + 1, its
// centre at pixel (h, h).
cv::Mat QuadrantTemplate(int h, double angle_rad) {
  cv::Mat t(2 * h + 1, 2 * h + 1, CV_32F);
  const double c = std::cos(angle_rad), s = std::sin(angle_rad);
  for (int r = 0; r < t.rows; ++r) {
    for (int col = 0; col < t.cols; ++col) {
      double sum = 0.0;
      for (int i = 0; i < 4; ++i) {
        for (int j = 0; j < 4; ++j) {
          const double x = col - h + (j + 0.5) / 4 - 0.5, y = r - h + (i + 0.5) / 4 - 0.5;
          const double xr = c * x + s * y, yr = -s * x + c * y;
          sum += (xr * yr >= 0.0) ? 1.0 : 0.0;
        }
      }
      t.at<float>(r, col) = static_cast<float>(255.0 * sum / 16.0);
    }
  }
  return t;
}

}  // namespace

std::optional<MarkerDetection> DetectQuadrantMarker(const cv::Mat& grey,
                                                    const MarkerDetectionOptions& options) {
  std::string error;
  if (!options.Check(&error)) throw InputError("", 0, "marker detection options", error);
  if (grey.empty() || grey.type() != CV_8UC1) {
    throw InputError("", 0, "image", "marker detection needs an 8-bit grey image");
  }
  cv::Mat image;
  grey.convertTo(image, CV_32F);
  std::optional<MarkerDetection> best;
  PeakOptions peaks;
  peaks.max_peaks = 1;
  peaks.min_score = options.min_score;
  for (int h : options.half_sizes_px) {
    if (2 * h + 1 >= std::min(image.cols, image.rows)) continue;
    const cv::Mat flat = FlatWindows(image, cv::Size(2 * h + 1, 2 * h + 1), 5.0);
    for (int a = 0; a < 180; a += options.angle_step_deg) {
      cv::Mat scores;
      NccMap(image, QuadrantTemplate(h, a * M_PI / 180.0), flat, &scores);
      const std::vector<NccPeak> p = FindPeaks(scores, peaks);
      if (p.empty() || (best && p[0].score <= best->score)) continue;
      MarkerDetection d;
      d.centre = {p[0].point.c + h, p[0].point.r + h};  // map = top-left corner
      d.score = p[0].score;
      d.half_size_px = h;
      d.angle_deg = a;
      best = d;
    }
  }
  return best;
}

std::vector<cv::Mat> GreyImages(const FrameSet& set) {
  std::vector<cv::Mat> grey(set.frames.size());
  for (size_t k = 0; k < set.frames.size(); ++k) FrameGrey(set.frames[k], &grey[k]);
  return grey;
}

}  // namespace collinear
