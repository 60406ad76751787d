// Frames and synchronized frame sets: what every frame source (GigE via Aravis, a recorded
// dataset, the renderer) delivers to the per-camera frontend.
#ifndef COLLINEAR_FRONTEND_FRAME_H_
#define COLLINEAR_FRONTEND_FRAME_H_

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

namespace collinear {

// Pixel formats of the sensor data (GenICam names).
enum class PixelFormat { kMono8, kRgb8, kBayerRg8 };
const char* PixelFormatName(PixelFormat format);  // "Mono8", "RGB8", "BayerRG8"
// Throws InputError for an unknown name.
PixelFormat PixelFormatFromName(const std::string& name);

// Why a camera's slot in a frame set holds no usable image.
enum class FrameStatus {
  kOk = 0,
  kMissing,     // no frame arrived in time for this set
  kIncomplete,  // the frame arrived with lost packets that were not recovered
  kError,       // the source reported an error for this camera
};
const char* FrameStatusName(FrameStatus status);

// One camera's image. Mono8 and BayerRG8 are CV_8UC1, RGB8 is CV_8UC3 (in R, G, B order).
struct Frame {
  std::string camera;          // camera name, as in the rig
  int64_t frame_id = -1;       // the source's frame counter (dataset frame index, GigE frame id)
  int64_t t_ns = 0;            // scene/exposure time, ns
  int64_t received_t_ns = 0;   // host time when the frame was complete, ns (steady clock)
  PixelFormat format = PixelFormat::kMono8;
  FrameStatus status = FrameStatus::kOk;
  cv::Mat image;               // empty unless status == kOk
};

// The grey image of a usable frame: Mono8 shared, RGB8 and BayerRG8 converted (GenICam BayerRG8,
// R G / G B, is what OpenCV calls BayerBG). With rgb, also the frame's colour image for colour
// formats (RGB8 shared, BayerRG8 demosaiced), left empty for Mono8. False when the frame did not
// arrive (status != kOk, no image) or its image type does not fit its format.
bool FrameGrey(const Frame& frame, cv::Mat* grey, cv::Mat* rgb = nullptr);

// Frames of all cameras taken at one scene time, in rig order.
struct FrameSet {
  int64_t index = -1;  // running index of the set
  int64_t t_ns = 0;    // scene time, ns
  std::vector<Frame> frames;
};

// The set's scene time by its cameras' clocks: the median timestamp (Frame::t_ns) of the frames
// that arrived (status kOk); none when fewer than min_frames did.
std::optional<int64_t> MedianFrameTimeNs(const FrameSet& set, int min_frames = 1);

// A source of synchronized frame sets. Implementations: RecordedDatasetSource (a dataset folder),
// GigeFrameSource (Aravis), RendererSource (the synthetic world). Not thread-safe: one consumer.
class FrameSource {
 public:
  virtual ~FrameSource() = default;
  // Camera names, in the order of FrameSet::frames.
  virtual std::vector<std::string> CameraNames() const = 0;
  // The next frame set; false at the end of the source (or when stopped).
  virtual bool Next(FrameSet* set) = 0;
};

}  // namespace collinear

#endif  // COLLINEAR_FRONTEND_FRAME_H_
