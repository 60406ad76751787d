#include "frontend/bwb_processor.h"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

#include "estimation/errors.h"
#include "frontend/bwb_axis.h"

namespace collinear {

bool BwbProcessorOptions::Check(std::string* error) const {
  if (!frontend.Check(error)) return false;
  if (research_half_px < 1) {
    *error = "research_half_px must be >= 1";
    return false;
  }
  if (!(sigma_px > 0.0)) {
    *error = "sigma_px must be > 0";
    return false;
  }
  if (!(bit_along_stripes > 0.0)) {
    *error = "bit_along_stripes must be > 0";
    return false;
  }
  return true;
}

namespace {

class BwbProcessor : public CameraProcessor {
 public:
  BwbProcessor(const Camera& camera,
               const BwbProcessorOptions& options,
               std::shared_ptr<const Detector> detector)
      : options_(options),
        detector_(std::move(detector)),
        frontend_(camera.name(), options.frontend, detector_) {}

  CameraOutput Process(const Frame& frame, const CameraHint& hint) override {
    frame_ = frame;  // shares the pixels; grey and mask are made only when needed
    grey_.release();
    mask_.release();
    distance_m_ = hint.distance_m;
    researched_.clear();
    const CameraResult r = frontend_.Process(frame, hint.predicted, hint.distance_m);
    CameraOutput out;
    out.mode = CameraModeName(r.mode);
    switch (r.status) {
      case CameraStatus::kTracked: {
        CameraMatch m = Match(*r.point, r.score, true);
        out.candidates.push_back(m);
        out.bit_along = BitAlong(*r.point, r.angle_deg, r.px_per_mm);
        break;
      }
      case CameraStatus::kDetected:
        for (const Candidate& c : r.candidates) {
          CameraMatch m = Match(c.point, c.score, false);
          m.sigma_px = std::max(options_.sigma_px, options_.detection_sigma_per_side *
                                                       detector_->bank().side_px(c.scale_index));
          out.candidates.push_back(m);
        }
        out.bit_along = BitAlong(r.candidates.front().point, r.candidates.front().angle_deg,
                                 r.candidates.front().px_per_mm);
        break;
      case CameraStatus::kLost:
        out.note = "tracking lost (LK or NCC verification failed): detecting next frame";
        break;
      case CameraStatus::kNotFound:
        break;
      case CameraStatus::kNoImage:
        out.status = FrameStatus::kError;
        out.note = "unusable image";
        break;
    }
    return out;
  }

  bool Research(const PixelPoint& predicted, CameraMatch* found) override {
    if (!Prepare()) return false;
    const TemplateBank& bank = detector_->bank();
    const int side = bank.side_px(distance_m_ ? bank.ScaleForDistance(*distance_m_) : 0);
    const int half = options_.research_half_px + side / 2 + 1;
    const cv::Rect rect(static_cast<int>(std::lround(predicted.c)) - half,
                        static_cast<int>(std::lround(predicted.r)) - half, 2 * half + 1,
                        2 * half + 1);
    const std::vector<Candidate> c = detector_->Detect(grey_, mask_, distance_m_, rect);
    if (c.empty()) return false;
    researched_.push_back(c.front());
    *found = Match(c.front().point, c.front().score, false);
    return true;
  }

  void Feedback(const CameraRefinement& r) override {
    if (r.used && r.pixel && !frame_.image.empty()) {
      frontend_.SetRefined(*r.pixel);
    } else {
      frontend_.SetLost();
    }
  }

 private:
  CameraMatch Match(const PixelPoint& p, double score, bool tracking) const {
    CameraMatch m;
    m.pixel = p;
    m.score = score;
    m.sigma_px = options_.sigma_px;
    m.from_tracking = tracking;
    return m;
  }

  bool Prepare() {
    if (!grey_.empty()) return true;
    if (frame_.status != FrameStatus::kOk || frame_.image.empty()) return false;
    cv::Mat rgb;
    switch (frame_.format) {
      case PixelFormat::kMono8:
        grey_ = frame_.image;
        return true;
      case PixelFormat::kRgb8:
        rgb = frame_.image;
        break;
      case PixelFormat::kBayerRg8:
        cv::cvtColor(frame_.image, rgb, cv::COLOR_BayerBG2RGB);
        break;
    }
    cv::cvtColor(rgb, grey_, cv::COLOR_RGB2GRAY);
    mask_ = detector_->ColourMask(rgb);
    return true;
  }

  // A point on the bit: along the chuck axis, on the side with less body colour. None for grey
  // cameras (the side is not known) or when both sides look alike.
  std::optional<PixelPoint> BitAlong(const PixelPoint& p, double angle_deg, double px_per_mm) {
    if (!(px_per_mm > 0.0) || !Prepare() || mask_.empty()) return std::nullopt;
    const double w = options_.frontend.detector.templates.bwb.stripe_width_mm * px_per_mm;
    // The template step (10 deg) is too coarse for the 3D chuck axis of the BWB model: refined
    // between the neighbouring angles (frontend/bwb_axis.h).
    int scale = 0;
    for (int s = 1; s < detector_->bank().num_scales(); ++s) {
      if (std::abs(detector_->bank().px_per_mm(s) - px_per_mm) <
          std::abs(detector_->bank().px_per_mm(scale) - px_per_mm)) {
        scale = s;
      }
    }
    const double a = RefineBwbAngle(*detector_, grey_, p, scale, angle_deg) * M_PI / 180.0;
    const double uc = std::cos(a), ur = std::sin(a);
    int count[2] = {0, 0};
    for (int side = 0; side < 2; ++side) {
      const double s = side == 0 ? 1.0 : -1.0;
      for (double t = 2.0 * w; t <= 10.0 * w; t += 0.5) {
        const int cc = static_cast<int>(std::lround(p.c + s * t * uc));
        const int rr = static_cast<int>(std::lround(p.r + s * t * ur));
        if (cc >= 0 && rr >= 0 && cc < mask_.cols && rr < mask_.rows) {
          count[side] += mask_.at<uchar>(rr, cc) > 0;
        }
      }
    }
    if (count[0] == count[1]) return std::nullopt;
    const double s = count[0] < count[1] ? 1.0 : -1.0;
    const double d = options_.bit_along_stripes * w;
    return PixelPoint{p.c + s * d * uc, p.r + s * d * ur};
  }

  BwbProcessorOptions options_;
  std::shared_ptr<const Detector> detector_;
  CameraFrontend frontend_;
  Frame frame_;
  cv::Mat grey_, mask_;
  std::optional<double> distance_m_;
  std::vector<Candidate> researched_;
};

}  // namespace

std::unique_ptr<CameraProcessor> MakeBwbProcessor(const Camera& camera,
                                                  const BwbProcessorOptions& options,
                                                  std::shared_ptr<const Detector> detector) {
  std::string error;
  if (!options.Check(&error)) throw InputError("", 0, "camera stage options", error);
  if (!detector) detector = std::make_shared<const Detector>(options.frontend.detector);
  return std::make_unique<BwbProcessor>(camera, options, std::move(detector));
}

}  // namespace collinear
