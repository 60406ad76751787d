// The live multi-camera view in the dissertation's manner (Figures 3.10-3.14): every camera's
// image in a grid, each with its camera id, mode, the match rectangle coloured by its Table 3.3
// class (red detection, blue tracking, yellow/green/cyan refined by the current geometry, salmon
// by the previous frame's), the adjustment result (sigma0 and cameras used) and the 3D position.
#ifndef COLLINEAR_FRONTEND_MOSAIC_H_
#define COLLINEAR_FRONTEND_MOSAIC_H_

#include <memory>
#include <string>

#include <opencv2/core.hpp>
#include <opencv2/videoio.hpp>

#include "frontend/frame.h"
#include "frontend/track_output.h"

namespace collinear {

// The colour (B, G, R) of a Table 3.3 class index (-1: none).
cv::Scalar MatchClassColour(int class_index);

// Composes the mosaic; each camera tile is scaled to tile_width pixels wide.
cv::Mat ComposeMosaic(const FrameSet& set, const TrackRecord& record, int tile_width = 646);

// Where the mosaic goes: "window" (an OpenCV window), "video:FILE" (MJPG AVI), "png:DIR" (one
// snapshot every `png_every` frame sets), or "none".
class MosaicSink {
 public:
  // Throws InputError for an unknown spec or an unwritable file.
  MosaicSink(const std::string& spec, double fps, int png_every = 30);
  ~MosaicSink();
  void Show(const FrameSet& set, const TrackRecord& record);
  bool enabled() const { return kind_ != Kind::kNone; }

 private:
  enum class Kind { kNone, kWindow, kVideo, kPng };
  Kind kind_ = Kind::kNone;
  std::string target_;
  double fps_ = 10.0;
  int png_every_ = 30;
  int64_t count_ = 0;
  cv::VideoWriter video_;
};

}  // namespace collinear

#endif  // COLLINEAR_FRONTEND_MOSAIC_H_
