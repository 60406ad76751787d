#include "frontend/frame.h"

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

}  // namespace collinear
