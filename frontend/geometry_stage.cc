#include "frontend/geometry_stage.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>

#include <Eigen/Eigenvalues>
#include <opencv2/imgproc.hpp>

#include "estimation/errors.h"
#include "frontend/point_tracker.h"
#if __has_include("frontend/geometry_tracker.h")
#include "frontend/geometry_tracker.h"
#define COLLINEAR_HAVE_GEOMETRY_TRACKER 1
#endif

namespace collinear {

bool GeometryStageOptions::Check(std::string* error) const {
  if (window < 2) {
    *error = "window must be >= 2";
    return false;
  }
  if (solver != "ceres" && solver != "less") {
    *error = "solver must be ceres or less, got '" + solver + "'";
    return false;
  }
  if (!(restart_m > 0.0)) {
    *error = "restart_m must be > 0";
    return false;
  }
  if (!(lost_max_sigma_m > 0.0)) {
    *error = "lost_max_sigma_m must be > 0";
    return false;
  }
  if (!(lost_max_sigma0 > 0.0)) {
    *error = "lost_max_sigma0 must be > 0 grey levels";
    return false;
  }
  if (!(lost_max_rms > 0.0)) {
    *error = "lost_max_rms must be > 0 grey levels";
    return false;
  }
  if (lost_min_cameras < 1) {
    *error = "lost_min_cameras must be >= 1";
    return false;
  }
  if (!(roi_slack_px >= 0.0)) {
    *error = "roi_slack_px must be >= 0";
    return false;
  }
  return true;
}

#ifdef COLLINEAR_HAVE_GEOMETRY_TRACKER
namespace {

using Clock = std::chrono::steady_clock;

double MsSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

// Frame-sized float pyramids of one camera holding only a region's values (zero elsewhere),
// re-used once the window has let go of them. The values inside the region, less `margin` px
// from its edges where the region is not the image's edge, equal BuildPhotometricPyramid's of
// the whole frame: the region's origin is a multiple of 2^levels (every level's subsampling, and
// the Bayer mosaic's 2 x 2 cell, fall on the whole frame's), and the margin holds the edge effects
// of the demosaicing (2 px) and of each pyrDown (2 level pixels, i.e. 2^(l+1) level-0 px).
class RoiPyramids {
 public:
  // reserve: the pyramids made up front (Reserve) or at the first call (the window's frames,
  // its key frame and the frame being added), so that no frame-sized buffer is allocated and
  // first touched while tracking (page faults: 0.2-1.8 s for 4 x 7 pyramids of 1292 x 964 on
  // this machine under load, once).
  RoiPyramids(int levels, int reserve) : levels_(std::max(levels, 1)), reserve_(reserve) {}
  size_t pool_size() const { return pool_.size(); }
  void Reserve(int rows, int cols) {
    if (pool_.empty() && rows > 0 && cols > 0) Free(rows, cols);
  }

  int align() const { return 1 << levels_; }
  int margin() const { return 2 * (1 << levels_) + 2; }

  // The pyramid of `frame` valid on `wanted` (level 0, clipped to the frame); null for an
  // unusable frame. *valid: where the values equal the whole frame's.
  std::shared_ptr<const PhotometricPyramid> Make(const Frame& frame, const cv::Rect& wanted,
                                                 cv::Rect* valid) {
    if (frame.status != FrameStatus::kOk || frame.image.empty()) return nullptr;
    const cv::Rect image(0, 0, frame.image.cols, frame.image.rows);
    // Widen by the margin, align the origin down and the size up, clip.
    const int a = align(), m = margin();
    int x0 = std::max(0, ((wanted.x - m) / a) * a);
    int y0 = std::max(0, ((wanted.y - m) / a) * a);
    int x1 = std::min(image.width, wanted.x + wanted.width + m);
    int y1 = std::min(image.height, wanted.y + wanted.height + m);
    if (x1 <= x0 || y1 <= y0) return nullptr;
    x1 = std::min(image.width, x0 + ((x1 - x0 + a - 1) / a) * a);
    y1 = std::min(image.height, y0 + ((y1 - y0 + a - 1) / a) * a);
    const cv::Rect rect(x0, y0, x1 - x0, y1 - y0);
    *valid = cv::Rect(rect.x == 0 ? 0 : rect.x + m, rect.y == 0 ? 0 : rect.y + m, 0, 0);
    const int vx1 = rect.x + rect.width == image.width ? image.width : rect.x + rect.width - m;
    const int vy1 = rect.y + rect.height == image.height ? image.height : rect.y + rect.height - m;
    valid->width = std::max(0, vx1 - valid->x);
    valid->height = std::max(0, vy1 - valid->y);

    // The region's grey image, as FrameGrey makes the whole frame's.
    const cv::Mat raw = frame.image(rect);
    switch (frame.format) {
      case PixelFormat::kMono8:
        if (raw.type() != CV_8UC1) return nullptr;
        raw.convertTo(grey_f_, CV_32F);
        break;
      case PixelFormat::kRgb8:
        if (raw.type() != CV_8UC3) return nullptr;
        cv::cvtColor(raw, grey8_, cv::COLOR_RGB2GRAY);
        grey8_.convertTo(grey_f_, CV_32F);
        break;
      case PixelFormat::kBayerRg8:
        if (raw.type() != CV_8UC1) return nullptr;
        cv::cvtColor(raw, rgb_, cv::COLOR_BayerBG2RGB);
        cv::cvtColor(rgb_, grey8_, cv::COLOR_RGB2GRAY);
        grey8_.convertTo(grey_f_, CV_32F);
        break;
    }
    compact_.resize(levels_);
    compact_[0] = grey_f_;
    for (int l = 1; l < levels_; ++l) cv::pyrDown(compact_[l - 1], compact_[l]);

    Entry& e = Free(frame.image.rows, frame.image.cols);
    for (int l = 0; l < levels_; ++l) {
      PhotometricImage& level = e.pyramid->levels[l];
      cv::Mat full(level.rows, level.cols, CV_32FC1, level.data.data());
      if (!e.rect.empty()) {
        const cv::Rect old = LevelRect(e.rect, l, level);
        full(old).setTo(0.0f);
      }
      const cv::Rect dst = LevelRect(rect, l, level);
      compact_[l](cv::Rect(0, 0, dst.width, dst.height)).copyTo(full(dst));
    }
    e.rect = rect;
    return e.pyramid;
  }

 private:
  struct Entry {
    std::shared_ptr<PhotometricPyramid> pyramid;
    cv::Rect rect;  // level 0, the region whose values it holds; empty: all zero
  };

  // The level-l rectangle of the level-0 rect (origin a multiple of 2^l), clipped to the level.
  static cv::Rect LevelRect(const cv::Rect& r, int l, const PhotometricImage& level) {
    const int x = r.x >> l, y = r.y >> l;
    const int w = std::min(level.cols - x, (r.width + (1 << l) - 1) >> l);
    const int h = std::min(level.rows - y, (r.height + (1 << l) - 1) >> l);
    return cv::Rect(x, y, std::max(w, 0), std::max(h, 0));
  }

  // A pyramid nobody else holds (the window keeps the frames it uses), or a new one.
  Entry& Free(int rows, int cols) {
    if (pool_.empty()) {
      for (int i = 0; i < reserve_; ++i) New(rows, cols);
    }
    for (Entry& e : pool_) {
      if (e.pyramid.use_count() == 1 && e.pyramid->levels[0].rows == rows &&
          e.pyramid->levels[0].cols == cols) {
        return e;
      }
    }
    return New(rows, cols);
  }

  Entry& New(int rows, int cols) {
    Entry e;
    e.pyramid = std::make_shared<PhotometricPyramid>();
    e.pyramid->levels.resize(levels_);
    int r = rows, c = cols;
    for (int l = 0; l < levels_; ++l) {
      e.pyramid->levels[l].Resize(r, c);  // zero-filled
      r = (r + 1) / 2;
      c = (c + 1) / 2;
    }
    pool_.push_back(std::move(e));
    return pool_.back();
  }

  int levels_;
  int reserve_;
  std::vector<Entry> pool_;
  cv::Mat grey8_, grey_f_, rgb_;
  std::vector<cv::Mat> compact_;
};

class GeometryStage : public MotionStage {
 public:
  GeometryStage(const Rig& rig, const GeometryStageOptions& options, GeometryTrackerOptions g)
      : rig_(rig), options_(options), tracker_(rig, g) {
    for (size_t k = 0; k < rig_.cameras.size(); ++k) rois_.emplace_back(g.pyramid_levels, g.window + 2);
    valid_.resize(rig_.cameras.size());
    // What the coarsest level's patch (and its bicubic support) reaches around its centre, px
    // (level 0), with room for the affine warp's stretch.
    reach_px_ = 1.5 * (g.patch_half_px + 3) * (1 << (g.pyramid_levels - 1));
    verbose_ = std::getenv("COLLINEAR_GEOMETRY_VERBOSE") != nullptr;
    // The region pyramids' buffers now (the tracker is made before the first frame set), not in
    // the first frame set's latency.
    if (options_.roi) {
      for (size_t k = 0; k < rig_.cameras.size(); ++k) {
        const ImageSize& size = rig_.cameras[k].image_size();
        rois_[k].Reserve(size.rows, size.cols);
      }
    }
  }

  std::optional<std::vector<std::optional<PixelPoint>>> Predict(const FrameSet& set) override {
    step_.reset();
    if (!active_) return std::nullopt;
    ++attempted_;
    const Clock::time_point t0 = Clock::now();
    // The constant-velocity prediction of this set's point (the window's own warm start).
    Eigen::Vector3d predicted = last_X_;
    if (have_velocity_ && set.t_ns > last_t_ns_) {
      predicted += velocity_m_per_s_ * (1e-9 * static_cast<double>(set.t_ns - last_t_ns_));
    }
    PhotometricFrame frame;
    if (options_.roi) {
      frame = RoiFrame(set, {last_X_, predicted});
    } else {
      frame = WholeFrame(set);
    }
    times_.emplace_back("geometry images", MsSince(t0));
    const Clock::time_point t1 = Clock::now();
    step_ = tracker_.TrackPyramids(frame, set.t_ns);
    times_.emplace_back("geometry solve", MsSince(t1));
    std::string why = step_->why;
    const bool lost = !step_->ok || Lost(*step_, frame, &why);
    if (verbose_) {
      const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(step_->covariance);
      std::fprintf(stderr, "geometry set %ld: %s sigma_max %.3f mm sigma0 %.2f rms", (long)set.index,
                   lost ? ("lost: " + why).c_str() : "ok",
                   1e3 * std::sqrt(std::max(0.0, eig.eigenvalues().maxCoeff())), step_->sigma0);
      for (double r : step_->photometric_rms) std::fprintf(stderr, " %.1f", r);
      std::fprintf(stderr, " solve %.2f ms pool %zu\n", step_->solve_ms, rois_[0].pool_size());
    }
    if (lost) {
      ++lost_;
      active_ = false;
      return std::nullopt;
    }
    if (set.t_ns > last_t_ns_) {
      velocity_m_per_s_ = (step_->X - last_X_) / (1e-9 * static_cast<double>(set.t_ns - last_t_ns_));
      have_velocity_ = true;
    }
    last_X_ = step_->X;
    last_t_ns_ = set.t_ns;
    ++predicted_;
    return step_->pixels;
  }

  void Feedback(const FrameSet& set, const std::optional<Eigen::Vector3d>& fix) override {
    if (!fix) {
      active_ = false;
      step_.reset();
      return;
    }
    const bool agrees = active_ && step_ && step_->ok && (step_->X - *fix).norm() <= options_.restart_m;
    if (verbose_ && step_) {
      std::fprintf(stderr, "geometry set %ld: fix - solution %.2f mm\n", (long)set.index,
                   1e3 * (step_->X - *fix).norm());
    }
    if (!agrees) {
      const Clock::time_point t0 = Clock::now();
      const PhotometricFrame frame = options_.roi ? RoiFrame(set, {*fix}) : WholeFrame(set);
      tracker_.StartPyramids(frame, *fix, set.t_ns);
      times_.emplace_back("geometry restart", MsSince(t0));
      active_ = true;
      last_X_ = *fix;
      last_t_ns_ = set.t_ns;
      have_velocity_ = false;
    }
  }

  int predicted() const override { return predicted_; }
  int attempted() const override { return attempted_; }
  int lost() const override { return lost_; }
  std::vector<std::pair<std::string, double>> TakeTimes() override {
    std::vector<std::pair<std::string, double>> t;
    t.swap(times_);
    return t;
  }

 private:
  PhotometricFrame WholeFrame(const FrameSet& set) {
    PhotometricFrame frame(rig_.cameras.size());
    const std::vector<cv::Mat> grey = GreyImages(set);
    for (size_t k = 0; k < frame.size() && k < grey.size(); ++k) {
      if (!grey[k].empty()) {
        frame[k] = BuildPhotometricPyramid(grey[k], tracker_.options().pyramid_levels);
      }
      valid_[k] = cv::Rect(0, 0, grey[k].cols, grey[k].rows);
    }
    return frame;
  }

  // Each camera's region: the bounding box of the points' projections, widened by the patch's
  // reach and the slack (at least half the image motion between the first two points).
  PhotometricFrame RoiFrame(const FrameSet& set, const std::vector<Eigen::Vector3d>& points) {
    PhotometricFrame frame(rig_.cameras.size());
    for (size_t k = 0; k < frame.size() && k < set.frames.size(); ++k) {
      valid_[k] = cv::Rect();
      std::vector<PixelPoint> p;
      for (const Eigen::Vector3d& X : points) {
        PixelPoint q;
        if (rig_.cameras[k].ProjectToPixel(X, &q) == ProjectionStatus::kOk) p.push_back(q);
      }
      if (p.size() != points.size()) continue;  // behind the camera: no view this frame
      double c0 = p[0].c, c1 = p[0].c, r0 = p[0].r, r1 = p[0].r;
      for (const PixelPoint& q : p) {
        c0 = std::min(c0, q.c);
        c1 = std::max(c1, q.c);
        r0 = std::min(r0, q.r);
        r1 = std::max(r1, q.r);
      }
      const double motion = std::hypot(c1 - c0, r1 - r0);
      const double grow = reach_px_ + std::max(options_.roi_slack_px, 0.5 * motion);
      // Far outside the image (by more than the region reaches): not seen.
      const cv::Rect image(0, 0, rig_.cameras[k].image_size().cols, rig_.cameras[k].image_size().rows);
      const cv::Rect wanted(static_cast<int>(std::floor(c0 - grow)),
                            static_cast<int>(std::floor(r0 - grow)),
                            static_cast<int>(std::ceil(c1 - c0 + 2 * grow)) + 1,
                            static_cast<int>(std::ceil(r1 - r0 + 2 * grow)) + 1);
      if ((wanted & image).empty()) continue;
      frame[k] = rois_[k].Make(set.frames[k], wanted, &valid_[k]);
    }
    return frame;
  }

  // The solve's verdict on itself (see the header); *why says which test failed.
  bool Lost(const GeometryStep& step, const PhotometricFrame& frame, std::string* why) const {
    const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(step.covariance);
    const double max_sigma = std::sqrt(std::max(0.0, eig.eigenvalues().maxCoeff()));
    if (!step.covariance.allFinite() || !(max_sigma <= options_.lost_max_sigma_m)) {
      *why = "position undetermined";
      return true;
    }
    if (!(step.sigma0 <= options_.lost_max_sigma0)) {
      *why = "patches no longer match (sigma0)";
      return true;
    }
    int matching = 0;
    for (size_t k = 0; k < step.photometric_rms.size(); ++k) {
      if (k < frame.size() && frame[k] != nullptr && step.photometric_rms[k] > 0.0 &&
          step.photometric_rms[k] <= options_.lost_max_rms) {
        ++matching;
      }
    }
    if (matching < options_.lost_min_cameras) {
      *why = "patches no longer match";
      return true;
    }
    // The solution inside the regions whose values were made (by the patch's level-0 reach).
    const double inner = reach_px_ / (1 << (tracker_.options().pyramid_levels - 1));
    for (size_t k = 0; k < frame.size(); ++k) {
      if (frame[k] == nullptr || k >= step.pixels.size() || !step.pixels[k]) continue;
      // Where the region is the image's edge, the window's own test (a patch inside the image)
      // applies.
      const PixelPoint& p = *step.pixels[k];
      const cv::Rect& v = valid_[k];
      const int cols = frame[k]->levels[0].cols, rows = frame[k]->levels[0].rows;
      if ((v.x > 0 && p.c - inner < v.x) || (v.y > 0 && p.r - inner < v.y) ||
          (v.x + v.width < cols && p.c + inner > v.x + v.width) ||
          (v.y + v.height < rows && p.r + inner > v.y + v.height)) {
        *why = "left the image region";
        return true;
      }
    }
    return false;
  }

  Rig rig_;
  GeometryStageOptions options_;
  GeometryTracker tracker_;
  std::vector<RoiPyramids> rois_;  // per camera
  std::vector<cv::Rect> valid_;    // per camera: where this frame's pyramid values hold
  double reach_px_ = 0.0;
  bool active_ = false;
  std::optional<GeometryStep> step_;
  // The last point the stage stands on (its solution or the restart's fix), its time and the
  // velocity from the two before, for the regions.
  Eigen::Vector3d last_X_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d velocity_m_per_s_ = Eigen::Vector3d::Zero();
  bool have_velocity_ = false;
  int64_t last_t_ns_ = 0;
  int predicted_ = 0;
  int attempted_ = 0;
  int lost_ = 0;
  std::vector<std::pair<std::string, double>> times_;
  bool verbose_ = false;  // COLLINEAR_GEOMETRY_VERBOSE: one line per solve on stderr
};

}  // namespace

bool HaveGeometryTracker() { return true; }

std::shared_ptr<MotionStage> MakeGeometryStage(const Rig& rig, const GeometryStageOptions& options) {
  std::string error;
  if (!options.Check(&error)) throw InputError("", 0, "geometry stage options", error);
  GeometryTrackerOptions g;
  g.window = options.window;
  g.max_iterations = options.max_iterations;
  g.key_frame = options.key_frame;
  g.solver = options.solver == "less" ? GeometryTrackerOptions::Solver::kLess
                                      : GeometryTrackerOptions::Solver::kCeres;
  if (!g.Check(&error)) throw InputError("", 0, "geometry tracker options", error);
  return std::make_shared<GeometryStage>(rig, options, g);
}

#else

bool HaveGeometryTracker() { return false; }

std::shared_ptr<MotionStage> MakeGeometryStage(const Rig&, const GeometryStageOptions& options) {
  std::string error;
  if (!options.Check(&error)) throw InputError("", 0, "geometry stage options", error);
  throw InputError("", 0, "tracker",
                   "this build has no geometry tracker (frontend/geometry_tracker.h): use "
                   "--tracker=lk");
}

#endif

}  // namespace collinear
