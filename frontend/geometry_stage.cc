#include "frontend/geometry_stage.h"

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
  return true;
}

#ifdef COLLINEAR_HAVE_GEOMETRY_TRACKER
namespace {

class GeometryStage : public MotionStage {
 public:
  GeometryStage(const Rig& rig, const GeometryStageOptions& options, GeometryTrackerOptions g)
      : options_(options), tracker_(rig, g) {}

  std::optional<std::vector<std::optional<PixelPoint>>> Predict(const FrameSet& set) override {
    grey_ = GreyImages(set);
    grey_index_ = set.index;
    step_.reset();
    if (!active_) return std::nullopt;
    ++attempted_;
    step_ = tracker_.Track(grey_, set.t_ns);
    if (!step_->ok) return std::nullopt;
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
    if (!agrees) {
      if (grey_index_ != set.index) grey_ = GreyImages(set);
      tracker_.Start(grey_, *fix, set.t_ns);
      active_ = true;
    }
  }

  int predicted() const override { return predicted_; }
  int attempted() const override { return attempted_; }

 private:
  GeometryStageOptions options_;
  GeometryTracker tracker_;
  bool active_ = false;
  std::vector<cv::Mat> grey_;  // of the frame set grey_index_
  int64_t grey_index_ = -1;
  std::optional<GeometryStep> step_;
  int predicted_ = 0;
  int attempted_ = 0;
};

}  // namespace

bool HaveGeometryTracker() { return true; }

std::shared_ptr<MotionStage> MakeGeometryStage(const Rig& rig, const GeometryStageOptions& options) {
  std::string error;
  if (!options.Check(&error)) throw InputError("", 0, "geometry stage options", error);
  GeometryTrackerOptions g;
  g.window = options.window;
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
