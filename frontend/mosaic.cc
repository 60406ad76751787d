#include "frontend/mosaic.h"

#include <cmath>
#include <cstdio>
#include <filesystem>

#include <opencv2/highgui.hpp>
#include <opencv2/imgproc.hpp>

#include "estimation/errors.h"
#include "frontend/image_io.h"

namespace collinear {

cv::Scalar MatchClassColour(int class_index) {
  switch (class_index) {
    case 0:
      return {0, 0, 255};  // detection: red
    case 1:
      return {255, 0, 0};  // tracking: blue
    case 2:
      return {0, 255, 255};  // refined, good score large residual: yellow
    case 3:
      return {0, 200, 0};  // refined, >2 good, current geometry: green
    case 4:
      return {255, 255, 0};  // refined, 2 good, current geometry: cyan
    case 5:
    case 6:
      return {114, 128, 250};  // refined by the previous frame's geometry: salmon
    case 7:
      return {160, 160, 160};  // unrefined
    default:
      return {90, 90, 90};
  }
}

namespace {
cv::Mat ToBgr(const Frame& f) {
  cv::Mat bgr;
  if (f.image.empty()) return bgr;
  switch (f.format) {
    case PixelFormat::kMono8:
      cv::cvtColor(f.image, bgr, cv::COLOR_GRAY2BGR);
      break;
    case PixelFormat::kRgb8:
      cv::cvtColor(f.image, bgr, cv::COLOR_RGB2BGR);
      break;
    case PixelFormat::kBayerRg8:
      // GenICam BayerRG8 (R at (0,0)) is OpenCV's BayerBG layout naming.
      cv::cvtColor(f.image, bgr, cv::COLOR_BayerBG2BGR);
      break;
  }
  return bgr;
}

void Text(cv::Mat& img, const std::string& s, cv::Point at, double scale, cv::Scalar colour) {
  cv::putText(img, s, at, cv::FONT_HERSHEY_SIMPLEX, scale, cv::Scalar(0, 0, 0), 3, cv::LINE_AA);
  cv::putText(img, s, at, cv::FONT_HERSHEY_SIMPLEX, scale, colour, 1, cv::LINE_AA);
}
}  // namespace

cv::Mat ComposeMosaic(const FrameSet& set, const TrackRecord& record, int tile_width) {
  const int n = static_cast<int>(std::max(set.frames.size(), record.cameras.size()));
  const int cols = n <= 1 ? 1 : 2;
  const int rows = (n + cols - 1) / cols;
  // Tile height from the first image's aspect ratio (964/1292 for the room cameras).
  double aspect = 964.0 / 1292.0;
  for (const Frame& f : set.frames) {
    if (!f.image.empty()) {
      aspect = static_cast<double>(f.image.rows) / f.image.cols;
      break;
    }
  }
  const int tile_h = static_cast<int>(std::lround(tile_width * aspect));
  cv::Mat mosaic(rows * tile_h, cols * tile_width, CV_8UC3, cv::Scalar(30, 30, 30));
  for (int k = 0; k < n; ++k) {
    cv::Mat tile = mosaic(cv::Rect((k % cols) * tile_width, (k / cols) * tile_h, tile_width, tile_h));
    double scale = 1.0;
    if (k < static_cast<int>(set.frames.size())) {
      cv::Mat bgr = ToBgr(set.frames[k]);
      if (!bgr.empty()) {
        scale = static_cast<double>(tile_width) / bgr.cols;
        cv::resize(bgr, tile, tile.size(), 0, 0, cv::INTER_AREA);
      }
    }
    const CameraTrackState* cs = k < static_cast<int>(record.cameras.size()) ? &record.cameras[k] : nullptr;
    const std::string name = cs ? cs->camera : (k < static_cast<int>(set.frames.size()) ? set.frames[k].camera : "?");
    Text(tile, name + "  " + (cs ? cs->mode : ""), {8, 22}, 0.6, {255, 255, 255});
    if (cs && cs->c && cs->r) {
      const cv::Point centre(static_cast<int>(*cs->c * scale), static_cast<int>(*cs->r * scale));
      const int half = 14;
      cv::rectangle(tile, centre - cv::Point(half, half), centre + cv::Point(half, half),
                    MatchClassColour(cs->class_index), 2, cv::LINE_AA);
      char buf[96];
      std::snprintf(buf, sizeof(buf), "score %.2f  res %.1f px%s", cs->score, cs->residual_px,
                    cs->used ? "" : "  (not used)");
      Text(tile, buf, {8, 44}, 0.5, MatchClassColour(cs->class_index));
    }
    if (cs && !cs->status.empty()) Text(tile, cs->status, {8, 66}, 0.45, {0, 165, 255});
    char line[160];
    if (record.has_fix) {
      std::snprintf(line, sizeof(line), "BA: %d cams, sigma0 %.2f px  XYZ %.4f %.4f %.4f m",
                    record.n_cameras, record.sigma0_px, record.xyz.x(), record.xyz.y(),
                    record.xyz.z());
    } else {
      std::snprintf(line, sizeof(line), "BA: no fix (%s)", record.geometry.c_str());
    }
    Text(tile, line, {8, tile_h - 12}, 0.45, {255, 255, 255});
  }
  return mosaic;
}

MosaicSink::MosaicSink(const std::string& spec, double fps, int png_every)
    : fps_(fps), png_every_(png_every < 1 ? 1 : png_every) {
  if (spec.empty() || spec == "none") {
    kind_ = Kind::kNone;
  } else if (spec == "window") {
    kind_ = Kind::kWindow;
  } else if (spec.rfind("video:", 0) == 0) {
    kind_ = Kind::kVideo;
    target_ = spec.substr(6);
    if (target_.empty()) throw InputError("", 0, "display", "video: needs a file name");
  } else if (spec.rfind("png:", 0) == 0) {
    kind_ = Kind::kPng;
    target_ = spec.substr(4);
    std::error_code ec;
    std::filesystem::create_directories(target_, ec);
    if (ec) throw InputError(target_, 0, "display", "cannot create the snapshot folder");
  } else {
    throw InputError("", 0, "display",
                     "expected window, video:FILE, png:DIR or none, got '" + spec + "'");
  }
}

MosaicSink::~MosaicSink() {
  if (video_.isOpened()) video_.release();
}

void MosaicSink::Show(const FrameSet& set, const TrackRecord& record) {
  if (kind_ == Kind::kNone) return;
  const cv::Mat m = ComposeMosaic(set, record);
  switch (kind_) {
    case Kind::kWindow:
      cv::imshow("collinear track", m);
      cv::waitKey(1);
      break;
    case Kind::kVideo:
      if (!video_.isOpened()) {
        video_.open(target_, cv::VideoWriter::fourcc('M', 'J', 'P', 'G'), fps_, m.size());
        if (!video_.isOpened()) throw InputError(target_, 0, "display", "cannot write the video");
      }
      video_.write(m);
      break;
    case Kind::kPng:
      if (count_ % png_every_ == 0) {
        char name[64];
        std::snprintf(name, sizeof(name), "/mosaic_%06lld.png", static_cast<long long>(set.index));
        WriteImageAtomic(target_ + name, m);
      }
      break;
    case Kind::kNone:
      break;
  }
  ++count_;
}

}  // namespace collinear
