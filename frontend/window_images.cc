#include "frontend/window_images.h"

#include <algorithm>
#include <cmath>

#include <opencv2/imgproc.hpp>

namespace collinear {

namespace {

int MaxTemplateSidePx(const Detector& detector) {
  int side = 0;
  for (int s = 0; s < detector.bank().num_scales(); ++s) {
    side = std::max(side, detector.bank().side_px(s));
  }
  return side;
}

// How far from the search window a blob's pixels may lie and still put a chuck window
// (Detector::DetectAroundBlobs) into it, px: the largest chuck offset beyond a blob's end
// (1.5 stripe widths) plus its window's half side and a whole template side (generous: the
// window's half side would do for a blob whose end is where its second moments put it), over
// the scales. Blobs touching that margin are then grown whole.
int ReachPx(const Detector& detector) {
  const DetectorOptions& d = detector.options();
  const TemplateBank& bank = detector.bank();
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

bool ColourFrame(const Frame& frame) {
  if (frame.status != FrameStatus::kOk || frame.image.empty()) return false;
  return (frame.format == PixelFormat::kRgb8 && frame.image.type() == CV_8UC3) ||
         (frame.format == PixelFormat::kBayerRg8 && frame.image.type() == CV_8UC1);
}

}  // namespace

bool WindowImages::Applies(const Detector& detector, const Frame& frame) {
  const DetectorOptions& d = detector.options();
  const int k = d.segmentation_cell_px;
  return d.blob_search && !d.handle_cue && k >= 1 && ColourFrame(frame) &&
         frame.image.cols % k == 0 && frame.image.rows % k == 0;
}

// RGB8 shares the frame's pixels; BayerRG8 is demosaiced with a margin of 2 px so that the
// pixels of rect are those of the whole frame's demosaicing (3 x 3 neighbourhoods; at the
// frame's border the same border rule applies to both).
bool WindowImages::RgbOf(const Frame& frame, const cv::Rect& rect, cv::Mat* rgb) {
  if (!ColourFrame(frame)) return false;
  if (frame.format == PixelFormat::kRgb8) {
    *rgb = frame.image(rect);
    return true;
  }
  const cv::Rect image(0, 0, frame.image.cols, frame.image.rows);
  const int x0 = std::max(0, (rect.x - 2) & ~1), y0 = std::max(0, (rect.y - 2) & ~1);
  const cv::Rect wide = cv::Rect(x0, y0, rect.br().x + 2 - x0, rect.br().y + 2 - y0) & image;
  cv::cvtColor(frame.image(wide), bayer_rgb_, cv::COLOR_BayerBG2RGB);
  *rgb = bayer_rgb_(cv::Rect(rect.x - wide.x, rect.y - wide.y, rect.width, rect.height));
  return true;
}

void WindowImages::MaskCells(const Frame& frame, const Detector& detector,
                             const cv::Rect& cells) {
  if (cells.empty()) return;
  const int k = detector.options().segmentation_cell_px;
  const cv::Rect px(cells.x * k, cells.y * k, cells.width * k, cells.height * k);
  cv::Mat rgb;
  if (!RgbOf(frame, px, &rgb)) return;
  cv::Mat mask = mask_(cells);
  if (k > 1) {
    cv::resize(rgb, cell_small_, cells.size(), 0, 0, cv::INTER_AREA);
  } else {
    rgb.copyTo(cell_small_);
  }
  cv::cvtColor(cell_small_, cell_hsv_, cv::COLOR_RGB2HSV);
  cv::inRange(cell_hsv_, detector.options().hsv_low, detector.options().hsv_high, mask);
}

bool WindowImages::AddGrey(const Frame& frame, const cv::Rect& rect) {
  if (!ColourFrame(frame)) return false;
  grey_.create(frame.image.rows, frame.image.cols, CV_8UC1);
  const cv::Rect window = rect & cv::Rect(0, 0, frame.image.cols, frame.image.rows);
  if (window.empty()) return true;
  cv::Mat rgb;
  if (!RgbOf(frame, window, &rgb)) return false;
  cv::Mat out = grey_(window);
  cv::cvtColor(rgb, out, cv::COLOR_RGB2GRAY);
  return true;
}

bool WindowImages::Make(const Frame& frame, const Detector& detector, const cv::Rect& search) {
  // Grey: the window and a template's side around it (the detector reads no other grey pixel:
  // the coarse-to-fine search refines a peak at the window's edge with templates centred
  // within 3 px of it, Detector::BestAround).
  const int margin = MaxTemplateSidePx(detector) + 8;
  if (!AddGrey(frame, cv::Rect(search.x - margin, search.y - margin, search.width + 2 * margin,
                               search.height + 2 * margin))) {
    return false;
  }
  // Mask: the cells within reach of the window, then grown while a body-colour cell lies on the
  // computed area's edge (inside the frame), so that every blob touching it is whole.
  const cv::Mat& image = frame.image;
  const int k = detector.options().segmentation_cell_px;
  const cv::Rect all_cells(0, 0, image.cols / k, image.rows / k);
  mask_.create(all_cells.height, all_cells.width, CV_8UC1);
  mask_.setTo(0);
  const int reach = ReachPx(detector);
  const cv::Rect wanted(search.x - reach, search.y - reach, search.width + 2 * reach,
                        search.height + 2 * reach);
  cv::Rect area(cv::Point(std::max(0, wanted.x) / k, std::max(0, wanted.y) / k),
                cv::Point(std::min(image.cols, std::max(0, wanted.br().x) + k - 1) / k,
                          std::min(image.rows, std::max(0, wanted.br().y) + k - 1) / k));
  area &= all_cells;
  MaskCells(frame, detector, area);
  const int grow = std::max(8, reach / k);
  while (!area.empty()) {
    auto any = [&](const cv::Rect& line) {
      return !line.empty() && cv::countNonZero(mask_(line)) > 0;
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
    MaskCells(frame, detector, {grown.x, grown.y, grown.width, area.y - grown.y});
    MaskCells(frame, detector, {grown.x, area.br().y, grown.width, grown.br().y - area.br().y});
    MaskCells(frame, detector, {grown.x, area.y, area.x - grown.x, area.height});
    MaskCells(frame, detector, {area.br().x, area.y, grown.br().x - area.br().x, area.height});
    area = grown;
  }
  return true;
}

}  // namespace collinear
