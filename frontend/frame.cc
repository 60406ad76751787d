#include "frontend/frame.h"

#include <algorithm>

#include <opencv2/imgproc.hpp>

#include "estimation/errors.h"

namespace collinear {

const char* PixelFormatName(PixelFormat format) {
  switch (format) {
    case PixelFormat::kMono8:
      return "Mono8";
    case PixelFormat::kRgb8:
      return "RGB8";
    case PixelFormat::kBayerRg8:
      return "BayerRG8";
  }
  return "?";
}

PixelFormat PixelFormatFromName(const std::string& name) {
  if (name == "Mono8") return PixelFormat::kMono8;
  if (name == "RGB8") return PixelFormat::kRgb8;
  if (name == "BayerRG8") return PixelFormat::kBayerRg8;
  throw InputError("unknown pixel format '" + name + "' (Mono8, RGB8 or BayerRG8)");
}

const char* FrameStatusName(FrameStatus status) {
  switch (status) {
    case FrameStatus::kOk:
      return "ok";
    case FrameStatus::kMissing:
      return "missing";
    case FrameStatus::kIncomplete:
      return "incomplete";
    case FrameStatus::kError:
      return "error";
  }
  return "?";
}

std::optional<int64_t> MedianFrameTimeNs(const FrameSet& set, int min_frames) {
  std::vector<int64_t> times;
  for (const Frame& f : set.frames) {
    if (f.status == FrameStatus::kOk) times.push_back(f.t_ns);
  }
  if (times.empty() || static_cast<int>(times.size()) < min_frames) return std::nullopt;
  std::nth_element(times.begin(), times.begin() + times.size() / 2, times.end());
  return times[times.size() / 2];
}

bool FrameGrey(const Frame& frame, cv::Mat* grey, cv::Mat* rgb) {
  if (rgb != nullptr) rgb->release();
  if (frame.status != FrameStatus::kOk || frame.image.empty()) return false;
  switch (frame.format) {
    case PixelFormat::kMono8:
      if (frame.image.type() != CV_8UC1) return false;
      *grey = frame.image;
      return true;
    case PixelFormat::kRgb8:
      if (frame.image.type() != CV_8UC3) return false;
      cv::cvtColor(frame.image, *grey, cv::COLOR_RGB2GRAY);
      if (rgb != nullptr) *rgb = frame.image;
      return true;
    case PixelFormat::kBayerRg8: {
      if (frame.image.type() != CV_8UC1) return false;
      cv::Mat colour;
      cv::cvtColor(frame.image, colour, cv::COLOR_BayerBG2RGB);
      cv::cvtColor(colour, *grey, cv::COLOR_RGB2GRAY);
      if (rgb != nullptr) *rgb = colour;
      return true;
    }
  }
  return false;
}

}  // namespace collinear
