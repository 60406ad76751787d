#include "frontend/bwb_processor.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include <Eigen/Geometry>
#include <opencv2/imgproc.hpp>

#include "estimation/errors.h"
#include "frontend/bwb_axis.h"
#include "frontend/window_images.h"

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
  if (!drill_measure.Check(error)) {
    *error = "drill_measure: " + *error;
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
        camera_(camera),
        detector_(std::move(detector)),
        frontend_(camera.name(), options.frontend, detector_) {}

  CameraOutput Process(const Frame& frame, const CameraHint& hint) override {
    frame_ = frame;  // shares the pixels; grey and mask are made only when needed
    grey_.release();
    mask_.release();
    distance_m_ = hint.distance_m;
    researched_.clear();
    const CameraResult r = frontend_.Process(frame, hint.predicted, hint.distance_m, hint.detect);
    // A detected frame: detection's whole grey and mask serve the re-search. (Not grey_:
    // BitAlong's RefineBwbAngle gets an empty grey_ and keeps the template's angle, as before.)
    detection_grey_.release();
    detection_mask_.release();
    frontend_.DetectionImages(&detection_grey_, &detection_mask_);
    CameraOutput out;
    out.mode = CameraModeName(r.mode);
    out.times = r.times;
    const auto t_bit = std::chrono::steady_clock::now();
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
    if (out.bit_along || r.status == CameraStatus::kTracked || r.status == CameraStatus::kDetected) {
      out.times.ms[CameraStageTimes::kBit] =
          std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t_bit)
              .count();
    }
    return out;
  }

  bool Research(const PixelPoint& predicted, CameraMatch* found) override {
    const TemplateBank& bank = detector_->bank();
    const int side = bank.side_px(distance_m_ ? bank.ScaleForDistance(*distance_m_) : 0);
    const int half = options_.research_half_px + side / 2 + 1;
    const cv::Rect rect(static_cast<int>(std::lround(predicted.c)) - half,
                        static_cast<int>(std::lround(predicted.r)) - half, 2 * half + 1,
                        2 * half + 1);
    // A window wholly outside the image holds no candidate (and the detector's search of an
    // empty region would throw from OpenCV).
    if (frame_.image.empty() ||
        (rect & cv::Rect(0, 0, frame_.image.cols, frame_.image.rows)).empty()) {
      return false;
    }
    std::vector<Candidate> c;
    if (!detection_grey_.empty() && options_.local_research) {
      c = detector_->Detect(detection_grey_, detection_mask_, distance_m_, rect);
    } else if (grey_.empty() && options_.local_research &&
               WindowImages::Applies(*detector_, frame_)) {
      if (!window_.Make(frame_, *detector_, rect)) return false;
      c = detector_->Detect(window_.grey(), window_.mask(), distance_m_, rect);
    } else {
      if (!Prepare()) return false;
      c = detector_->Detect(grey_, mask_, distance_m_, rect);
    }
    if (c.empty()) return false;
    researched_.push_back(c.front());
    *found = Match(c.front().point, c.front().score, false);
    return true;
  }

  bool MeasureDrill(const Eigen::Vector3d& centre,
                    const Eigen::Vector3d& axis,
                    DrillImageObservation* out,
                    std::string* why) override {
    DrillImageGuess guess;
    if (!GuessFromPose(camera_, centre, axis, &guess)) {
      *why = "the chuck does not project into the image";
      return false;
    }
    if (!DrillGrey(centre, axis)) {
      *why = "unusable image";
      return false;
    }
    // BayerRG8: the silhouettes are fitted on the raw mosaic's sites, per colour (no
    // demosaicing error; drill_measure.h), the rest on the demosaiced grey.
    const cv::Mat* mosaic = frame_.format == PixelFormat::kBayerRg8 ? &frame_.image : nullptr;
    return collinear::MeasureDrill(drill_grey_, camera_, -1, options_.drill, guess,
                                   options_.drill_measure, out, why, nullptr, mosaic);
  }

  void Feedback(const CameraRefinement& r) override {
    if (r.used && r.pixel && !frame_.image.empty()) {
      frontend_.SetRefined(*r.pixel, researched_);  // a re-found match's template too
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
    cv::Mat rgb;
    if (!FrameGrey(frame_, &grey_, &rgb)) return false;
    if (!rgb.empty()) mask_ = detector_->ColourMask(rgb);
    return true;
  }

  // The grey pixels MeasureDrill may read, in a frame-sized buffer kept between frames: only the
  // box around the drill's image from behind the chuck to beyond the tip, with a margin of a few
  // chuck radii and the measurement's search range, is converted (in tracking mode the frame
  // has no whole-frame grey image). A Mono8 frame is used as it is.
  bool DrillGrey(const Eigen::Vector3d& centre, const Eigen::Vector3d& axis) {
    if (frame_.status != FrameStatus::kOk || frame_.image.empty()) return false;
    if (frame_.format == PixelFormat::kMono8) {
      if (frame_.image.type() != CV_8UC1) return false;
      drill_grey_ = frame_.image;
      return true;
    }
    if (!grey_.empty()) {
      drill_grey_ = grey_;  // a detection frame's whole grey image, already made
      return true;
    }
    const int cols = frame_.image.cols, rows = frame_.image.rows;
    double c0 = cols, c1 = -1, r0 = rows, r1 = -1;
    const double body = options_.drill.body_radius_m;
    for (double t = -0.06; t <= options_.drill.bit_length_m + 0.021; t += 0.03) {
      PixelPoint p, q;
      const Eigen::Vector3d x = centre + t * axis;
      if (camera_.ProjectToPixel(x, &p) != ProjectionStatus::kOk) continue;
      // The margin: the body's radius at that point, seen across the view.
      const Eigen::Vector3d side = axis.cross(camera_.center() - x).normalized();
      double m = 0.0;
      if (camera_.ProjectToPixel(x + 2.0 * body * side, &q) == ProjectionStatus::kOk) {
        m = std::hypot(q.c - p.c, q.r - p.r);
      }
      m += options_.drill_measure.search_px + 8.0;
      c0 = std::min(c0, p.c - m), c1 = std::max(c1, p.c + m);
      r0 = std::min(r0, p.r - m), r1 = std::max(r1, p.r + m);
    }
    // Even origin: the Bayer phase of the whole frame.
    const int x0 = std::max(0, static_cast<int>(std::floor(c0)) & ~1);
    const int y0 = std::max(0, static_cast<int>(std::floor(r0)) & ~1);
    const int x1 = std::min(cols, static_cast<int>(std::ceil(c1)) + 1);
    const int y1 = std::min(rows, static_cast<int>(std::ceil(r1)) + 1);
    if (x1 <= x0 || y1 <= y0) return false;
    const cv::Rect roi(x0, y0, x1 - x0, y1 - y0);
    if (drill_buffer_.rows != rows || drill_buffer_.cols != cols) {
      drill_buffer_.create(rows, cols, CV_8UC1);
      drill_buffer_.setTo(0);
    }
    cv::Mat dst = drill_buffer_(roi);
    if (frame_.format == PixelFormat::kRgb8) {
      if (frame_.image.type() != CV_8UC3) return false;
      cv::cvtColor(frame_.image(roi), dst, cv::COLOR_RGB2GRAY);
    } else {
      if (frame_.image.type() != CV_8UC1) return false;
      cv::cvtColor(frame_.image(roi), drill_rgb_, cv::COLOR_BayerBG2RGB);
      cv::cvtColor(drill_rgb_, dst, cv::COLOR_RGB2GRAY);
    }
    drill_grey_ = drill_buffer_;
    return true;
  }

  // A point on the bit: along the chuck axis, on the side with less body colour. None for grey
  // cameras (the side is not known) or when both sides look alike. Local: only the mask cells
  // (segmentation_cell_px a side, area-averaged as Detector::ColourMask) that the two rays cross
  // are classified, from the frame's own pixels: no colour work on the whole frame.
  std::optional<PixelPoint> BitAlong(const PixelPoint& p, double angle_deg, double px_per_mm) {
    if (!(px_per_mm > 0.0) || frame_.status != FrameStatus::kOk || frame_.image.empty() ||
        frame_.format == PixelFormat::kMono8) {
      return std::nullopt;
    }
    const DetectorOptions& dopt = detector_->options();
    const int k = dopt.segmentation_cell_px;
    const int cols = frame_.image.cols, rows = frame_.image.rows;
    const int cells_x = (cols + k - 1) / k;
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
    // The cells the samples fall in (consecutive samples in one cell counted together).
    cells_.clear();
    for (int side = 0; side < 2; ++side) {
      const double s = side == 0 ? 1.0 : -1.0;
      for (double t = 2.0 * w; t <= 10.0 * w; t += 0.5) {
        const int cc = static_cast<int>(std::lround(p.c + s * t * uc));
        const int rr = static_cast<int>(std::lround(p.r + s * t * ur));
        if (cc < 0 || rr < 0 || cc >= cols || rr >= rows) continue;
        const int cell = (rr / k) * cells_x + cc / k;
        if (!cells_.empty() && cells_.back().cell == cell && cells_.back().side == side) {
          ++cells_.back().samples;
        } else {
          cells_.push_back({cell, side, 1});
        }
      }
    }
    if (cells_.empty()) return std::nullopt;
    cell_rgb_.create(1, static_cast<int>(cells_.size()), CV_8UC3);
    for (size_t i = 0; i < cells_.size(); ++i) {
      const int x0 = (cells_[i].cell % cells_x) * k, y0 = (cells_[i].cell / cells_x) * k;
      cell_rgb_.at<cv::Vec3b>(0, static_cast<int>(i)) =
          CellColour(x0, y0, std::min(k, cols - x0), std::min(k, rows - y0));
    }
    cv::cvtColor(cell_rgb_, cell_hsv_, cv::COLOR_RGB2HSV);
    cv::inRange(cell_hsv_, dopt.hsv_low, dopt.hsv_high, cell_mask_);
    int count[2] = {0, 0};
    for (size_t i = 0; i < cells_.size(); ++i) {
      if (cell_mask_.at<uchar>(0, static_cast<int>(i)) > 0) count[cells_[i].side] += cells_[i].samples;
    }
    if (count[0] == count[1]) return std::nullopt;
    const double s = count[0] < count[1] ? 1.0 : -1.0;
    const double d = options_.bit_along_stripes * w;
    return PixelPoint{p.c + s * d * uc, p.r + s * d * ur};
  }

  // The mean R, G, B of a w x h block at (x0, y0): of the pixels (RGB8) or of each colour's sites
  // (BayerRG8: R at even rows and columns, B at odd ones: close to ColourMask of the
  // demosaiced frame), rounded.
  cv::Vec3b CellColour(int x0, int y0, int w, int h) const {
    int sum[3] = {0, 0, 0}, n[3] = {0, 0, 0};
    for (int y = y0; y < y0 + h; ++y) {
      if (frame_.format == PixelFormat::kRgb8) {
        const cv::Vec3b* row = frame_.image.ptr<cv::Vec3b>(y);
        for (int x = x0; x < x0 + w; ++x) {
          for (int ch = 0; ch < 3; ++ch) {
            sum[ch] += row[x][ch];
            ++n[ch];
          }
        }
      } else {
        const uchar* row = frame_.image.ptr<uchar>(y);
        for (int x = x0; x < x0 + w; ++x) {
          const int ch = (y % 2 == 0) ? (x % 2 == 0 ? 0 : 1) : (x % 2 == 0 ? 1 : 2);
          sum[ch] += row[x];
          ++n[ch];
        }
      }
    }
    cv::Vec3b out;
    for (int ch = 0; ch < 3; ++ch) {
      out[ch] = static_cast<uchar>(n[ch] > 0 ? (sum[ch] + n[ch] / 2) / n[ch] : 0);
    }
    return out;
  }

  struct BitCell {
    int cell;     // row * cells across + column, in segmentation cells
    int side;     // 0: +axis, 1: -axis
    int samples;  // samples on this side in the cell
  };
  BwbProcessorOptions options_;
  Camera camera_;
  std::shared_ptr<const Detector> detector_;
  CameraFrontend frontend_;
  Frame frame_;
  cv::Mat grey_, mask_;
  cv::Mat detection_grey_, detection_mask_;  // the stage's own, when it detected in frame_
  std::optional<double> distance_m_;
  std::vector<Candidate> researched_;
  std::vector<BitCell> cells_;  // BitAlong's buffers, kept between frames
  cv::Mat cell_rgb_, cell_hsv_, cell_mask_;
  WindowImages window_;  // the local re-search's images, kept between frames
  cv::Mat drill_buffer_, drill_rgb_, drill_grey_;  // DrillGrey's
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
