// The virtual GigE rig: every camera of a dataset folder served as a GigE Vision device on
// loopback through Aravis' in-library fake GigE camera (ArvGvFakeCamera), so that the live path
// (GVCP control, GVSP streaming, software trigger, packet loss) is exercised without cameras.
//
// Each camera is its own device: serial number = camera name, one loopback address per camera
// (consecutive from Options::first_address), Width/Height = the dataset image size, PixelFormat
// Mono8 or BayerRG8, ExposureTimeAbs and AcquisitionFrameRate as GenICam features, TriggerMode
// On + TriggerSource Software supported. The images are the dataset's PNGs, looping at the end.
//
// Scene time: a frame shows the scene at its trigger's time. Triggers of all cameras within half
// a nominal frame period (1 / (2 fps)) of each other form one epoch and show the same dataset
// frame; each new epoch advances the scene index by one (looping over the dataset). So a software
// trigger sent to all cameras yields frames of the same scene index, and a camera that missed
// triggers (a stall) joins the others again by itself. In free run the fill time stands for the
// trigger time (the fake cameras fill on a shared wall-clock grid).
#ifndef COLLINEAR_FRONTEND_VIRTUAL_RIG_H_
#define COLLINEAR_FRONTEND_VIRTUAL_RIG_H_

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "frontend/frame.h"

namespace collinear {

// The cameras of a dataset folder, in rig order. Until the rig YAML reader is used here, the
// names are the subfolders of `dir` that hold a 000000.png, sorted. Throws InputError naming the
// folder when there is none.
std::vector<std::string> DatasetCameraNames(const std::string& dir);

// Number of frames of camera `camera` in the dataset: consecutive NNNNNN.png from 000000. Throws
// InputError when there is none.
int DatasetFrameCount(const std::string& dir, const std::string& camera);

// Path of one frame image: DIR/CAM/NNNNNN.png.
std::string DatasetFramePath(const std::string& dir, const std::string& camera, int frame);

// A camera that stops answering for a while and comes back (--stall=CAM2:5s@10s).
struct StallFault {
  std::string camera;
  double start_s = 0.0;     // seconds after VirtualRig::Start when it goes silent
  double duration_s = 0.0;  // seconds of silence
};
// Parses "CAM:<duration>s@<start>s" (the 's' suffixes optional). Throws InputError.
StallFault ParseStallFault(const std::string& text);

// A camera whose images lag the others' by `frames` scene frames (--lag=CAM1:1).
struct LagFault {
  std::string camera;
  int frames = 1;  // scene frames behind
};
// Parses "CAM:<frames>". Throws InputError.
LagFault ParseLagFault(const std::string& text);

struct VirtualRigOptions {
  std::string dataset_dir;                  // dataset folder (rig.yaml, CAMk/NNNNNN.png, ...)
  double fps = 10.0;                        // nominal frame rate, Hz: AcquisitionFrameRate default
  std::string first_address = "127.0.0.10";  // loopback address of the first camera (127/8 only)
  PixelFormat pixel_format = PixelFormat::kMono8;  // kMono8 or kBayerRg8
  double exposure_us = 5000.0;              // ExposureTimeAbs default, microseconds
  double lost_packet_ratio = 0.0;           // GVSP packets dropped at random on every camera, 0..1
  std::vector<StallFault> stalls;           // cameras that go silent and come back
  std::vector<LagFault> lags;               // cameras that serve an older scene frame
  double trigger_poll_hz = 500.0;  // how often a camera in trigger mode checks for a trigger, Hz
  bool add_loopback_addresses = true;  // run `ip addr add A/32 dev lo` for missing addresses
  int64_t max_cache_bytes = int64_t{2} << 30;  // decoded images kept in memory; beyond that the
                                               // PNGs are decoded when served

  bool Check(std::string* error) const;
};

// Per-camera counters of the virtual rig.
struct VirtualCameraStats {
  std::string name;
  std::string address;
  int64_t frames_served = 0;     // frames handed to the GVSP sender
  int64_t last_scene_index = -1;  // scene index of the last frame served (before any lag)
  int64_t stalls = 0;            // times it went silent
  bool online = false;           // answering GVCP now
};

class VirtualRig {
 public:
  // Reads the dataset's camera list and frame counts and checks the options; throws InputError.
  explicit VirtualRig(const VirtualRigOptions& options);
  ~VirtualRig();
  VirtualRig(const VirtualRig&) = delete;
  VirtualRig& operator=(const VirtualRig&) = delete;

  // Creates the devices (adding loopback addresses if needed) and starts the fault schedule.
  // Throws InputError when an address cannot be used.
  void Start();
  // Destroys the devices. Idempotent; also done by the destructor.
  void Stop();

  const std::vector<std::string>& CameraNames() const;
  // The loopback address of each camera, in CameraNames() order.
  std::vector<std::string> Addresses() const;
  int FrameCount() const;  // frames in the loop (the shortest camera's count)
  int Width() const;
  int Height() const;
  std::vector<VirtualCameraStats> Stats() const;

  // The image a camera serves for a scene index, in the rig's pixel format (what a consumer must
  // receive bit for bit). Mono8/BayerRG8 are CV_8UC1.
  cv::Mat ExpectedImage(int camera, int64_t scene_index) const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

// Converts a dataset image (grey or BGR, 8 bit) to the served pixel format: Mono8 = grey; BayerRG8
// = an RGGB mosaic of a colour image (a grey image is taken as already mosaicked).
cv::Mat ToSensorFormat(const cv::Mat& image, PixelFormat format);

}  // namespace collinear

#endif  // COLLINEAR_FRONTEND_VIRTUAL_RIG_H_
