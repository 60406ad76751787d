#include "frontend/bwb_processor.h"

#include <algorithm>
#include <chrono>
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
    } else if (grey_.empty() && LocalResearchApplies()) {
      if (!PrepareLocal(rect)) return false;
      c = detector_->Detect(local_grey_, local_mask_, distance_m_, rect);
    } else {
      if (!Prepare()) return false;
      c = detector_->Detect(grey_, mask_, distance_m_, rect);
    }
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
    cv::Mat rgb;
    if (!FrameGrey(frame_, &grey_, &rgb)) return false;
    if (!rgb.empty()) mask_ = detector_->ColourMask(rgb);
    return true;
  }

  // Whether the local re-search gives the whole frame's result: the detector reads the grey
  // image only inside the search window and the mask only through its blobs (blob search, no
  // handle cue), and the mask's cells tile the frame exactly (Detector::ColourMask's INTER_AREA
  // then averages whole k x k blocks, as it does on an aligned part of the frame).
  bool LocalResearchApplies() const {
    const DetectorOptions& d = detector_->options();
    const int k = d.segmentation_cell_px;
    return options_.local_research && d.blob_search && !d.handle_cue && k >= 1 &&
           frame_.status == FrameStatus::kOk && !frame_.image.empty() &&
           frame_.image.cols % k == 0 && frame_.image.rows % k == 0;
  }

  // The frame's RGB pixels of `rect` (even origin for BayerRG8) into *rgb: RGB8 shares the
  // frame's, BayerRG8 is demosaiced with a margin of 2 px so that the pixels of rect are those
  // of the whole frame's demosaicing (3 x 3 neighbourhoods; at the frame's border the same
  // border rule applies to both). False for grey frames.
  bool RgbOf(const cv::Rect& rect, cv::Mat* rgb) {
    if (frame_.format == PixelFormat::kRgb8) {
      if (frame_.image.type() != CV_8UC3) return false;
      *rgb = frame_.image(rect);
      return true;
    }
    if (frame_.format != PixelFormat::kBayerRg8 || frame_.image.type() != CV_8UC1) return false;
    const cv::Rect image(0, 0, frame_.image.cols, frame_.image.rows);
    const int x0 = std::max(0, (rect.x - 2) & ~1), y0 = std::max(0, (rect.y - 2) & ~1);
    const cv::Rect wide = cv::Rect(x0, y0, rect.br().x + 2 - x0, rect.br().y + 2 - y0) & image;
    cv::cvtColor(frame_.image(wide), bayer_rgb_, cv::COLOR_BayerBG2RGB);
    *rgb = bayer_rgb_(cv::Rect(rect.x - wide.x, rect.y - wide.y, rect.width, rect.height));
    return true;
  }

  // The body mask (Detector::ColourMask's values) of the cells `cells` into local_mask_.
  void MaskCells(const cv::Rect& cells) {
    if (cells.empty()) return;
    const int k = detector_->options().segmentation_cell_px;
    const cv::Rect px(cells.x * k, cells.y * k, cells.width * k, cells.height * k);
    cv::Mat rgb;
    if (!RgbOf(px, &rgb)) return;
    cv::Mat mask = local_mask_(cells);
    if (k > 1) {
      cv::resize(rgb, cell_small_, cells.size(), 0, 0, cv::INTER_AREA);
    } else {
      rgb.copyTo(cell_small_);
    }
    cv::cvtColor(cell_small_, cell_hsv_local_, cv::COLOR_RGB2HSV);
    cv::inRange(cell_hsv_local_, detector_->options().hsv_low, detector_->options().hsv_high,
                mask);
  }

  // The re-search's local images (see BwbProcessorOptions::local_research): the grey pixels of
  // the search window and the body mask around it, in frame-sized buffers kept between frames.
  bool PrepareLocal(const cv::Rect& search) {
    const cv::Mat& image = frame_.image;
    const cv::Rect full(0, 0, image.cols, image.rows);
    // Grey: the window and a template's side around it (the detector reads no other grey
    // pixel: the coarse-to-fine search refines a peak at the window's edge with templates
    // centred within 3 px of it, BestAround).
    const int margin = MaxTemplateSidePx() + 8;
    const cv::Rect window = cv::Rect(search.x - margin, search.y - margin,
                                     search.width + 2 * margin, search.height + 2 * margin) &
                            full;
    switch (frame_.format) {
      case PixelFormat::kMono8:
        if (image.type() != CV_8UC1) return false;
        local_grey_ = image;
        break;
      case PixelFormat::kRgb8:
      case PixelFormat::kBayerRg8: {
        local_grey_buffer_.create(image.rows, image.cols, CV_8UC1);
        local_grey_ = local_grey_buffer_;
        cv::Mat rgb;
        if (window.empty()) break;
        if (!RgbOf(window, &rgb)) return false;
        cv::Mat out = local_grey_(window);
        cv::cvtColor(rgb, out, cv::COLOR_RGB2GRAY);
        break;
      }
    }
    if (frame_.format == PixelFormat::kMono8) {
      local_mask_.release();  // grey cameras: no colour segmentation, as the whole frame's
      return true;
    }
    // Mask: the cells within reach of the window, then grown while a body-colour cell lies on
    // the computed area's edge (inside the frame), so that every blob touching it is whole.
    const int k = detector_->options().segmentation_cell_px;
    const cv::Rect all_cells(0, 0, image.cols / k, image.rows / k);
    local_mask_.create(all_cells.height, all_cells.width, CV_8UC1);
    local_mask_.setTo(0);
    const int reach = ResearchReachPx();
    const cv::Rect wanted(search.x - reach, search.y - reach, search.width + 2 * reach,
                          search.height + 2 * reach);
    cv::Rect area(cv::Point(std::max(0, wanted.x) / k, std::max(0, wanted.y) / k),
                  cv::Point(std::min(image.cols, std::max(0, wanted.br().x) + k - 1) / k,
                            std::min(image.rows, std::max(0, wanted.br().y) + k - 1) / k));
    area &= all_cells;
    MaskCells(area);
    const int grow = std::max(8, reach / k);
    while (true) {
      auto any = [&](const cv::Rect& line) {
        return !line.empty() && cv::countNonZero(local_mask_(line)) > 0;
      };
      const bool left = area.x > 0 && any({area.x, area.y, 1, area.height});
      const bool top = area.y > 0 && any({area.x, area.y, area.width, 1});
      const bool right =
          area.br().x < all_cells.width && any({area.br().x - 1, area.y, 1, area.height});
      const bool bottom =
          area.br().y < all_cells.height && any({area.x, area.br().y - 1, area.width, 1});
      if (!(left || top || right || bottom)) break;
      const cv::Rect grown =
          cv::Rect(cv::Point(left ? area.x - grow : area.x, top ? area.y - grow : area.y),
                   cv::Point(right ? area.br().x + grow : area.br().x,
                             bottom ? area.br().y + grow : area.br().y)) &
          all_cells;
      // The new strips around the old area.
      MaskCells({grown.x, grown.y, grown.width, area.y - grown.y});
      MaskCells({grown.x, area.br().y, grown.width, grown.br().y - area.br().y});
      MaskCells({grown.x, area.y, area.x - grown.x, area.height});
      MaskCells({area.br().x, area.y, grown.br().x - area.br().x, area.height});
      area = grown;
    }
    return true;
  }

  int MaxTemplateSidePx() const {
    int side = 0;
    for (int s = 0; s < detector_->bank().num_scales(); ++s) {
      side = std::max(side, detector_->bank().side_px(s));
    }
    return side;
  }

  // How far from the search window a blob's pixels may lie and still put a chuck window
  // (Detector::DetectAroundBlobs) into it, px: the largest chuck offset beyond a blob's end
  // (1.5 stripe widths) plus its window's half side and a whole template side (generous: the
  // window's half side would do for a blob whose end is where its second moments put it), over
  // the scales. Blobs touching that margin are then grown whole.
  int ResearchReachPx() const {
    const DetectorOptions& d = detector_->options();
    const TemplateBank& bank = detector_->bank();
    const double stripe_mm = d.templates.bwb.stripe_width_mm;
    double reach = 0.0;
    for (int s = 0; s < bank.num_scales(); ++s) {
      const double ppm = bank.px_per_mm(s);
      const double offset = 1.5 * stripe_mm * ppm;
      const double half = std::max<double>(d.blob_window_min_px,
                                           0.5 * offset + d.blob_window_stripes * stripe_mm * ppm);
      reach = std::max(reach, offset + half + bank.side_px(s));
    }
    return static_cast<int>(std::ceil(reach));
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
  std::shared_ptr<const Detector> detector_;
  CameraFrontend frontend_;
  Frame frame_;
  cv::Mat grey_, mask_;
  cv::Mat detection_grey_, detection_mask_;  // the stage's own, when it detected in frame_
  std::optional<double> distance_m_;
  std::vector<Candidate> researched_;
  std::vector<BitCell> cells_;  // BitAlong's buffers, kept between frames
  cv::Mat cell_rgb_, cell_hsv_, cell_mask_;
  // The local re-search's buffers (PrepareLocal), kept between frames.
  cv::Mat local_grey_buffer_, local_grey_, local_mask_, bayer_rgb_, cell_small_, cell_hsv_local_;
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
