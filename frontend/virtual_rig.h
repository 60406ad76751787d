// The virtual GigE rig: every camera of a dataset folder served as a GigE Vision device on
// loopback through Aravis' in-library fake GigE camera (ArvGvFakeCamera), so that the live path
// (GVCP control, GVSP streaming, software trigger, packet loss) is exercised without cameras.
//
// Each camera is its own device: serial number = camera name, one loopback address per camera
// (consecutive from Options::first_address), Width/Height = the dataset image size, PixelFormat
// Mono8 or BayerRG8, ExposureTimeAbs and AcquisitionFrameRate as GenICam features, TriggerMode
// On + TriggerSource Software supported. The images are the dataset's PNGs, looping at the end.
//
// Scene time: a frame shows the scene at its trigger's time. Triggers of all cameras within 3/4
// of a nominal frame period (0.75 / fps) of each other form one epoch and show the same dataset
// frame; each new epoch advances the scene index by one (looping over the dataset). So a software
// trigger sent to all cameras yields frames of the same scene index, and a camera that missed
// triggers (a stall) joins the others again by itself. In free run the fill time stands for the
// trigger time (the fake cameras fill on a shared wall-clock grid).
//
// Faults: a lost-packet ratio drops GVSP packets at random (Aravis 0.8's fake camera ignores
// packet-resend requests, so every loss leaves its frame incomplete); a stall destroys the device
// for a while and creates it anew, like a power cycle (the host loses control and must reconnect
// and reconfigure; the registers come back with the rig's defaults); a lag makes a camera serve
// the scene frame `frames` epochs older than the others'. ExposureTimeAbs and gain are features
// only: the images are served as the dataset has them.
//
// Timestamps: every frame's GVSP timestamp is the scene time of the image it shows,
// SceneTimeNs(scene index) (the clocks of the virtual cameras are perfectly synchronized, as
// PTP-synchronized cameras would be), so that a host can map a frame back to the dataset frame
// (SceneFrameAtTime) and see a lagging camera by its older timestamp.
//
// Packet size: Aravis 0.8's fake camera starts with small GVSP packets (~1.3 kB: ~930 packets for
// a 1292 x 964 Mono8 frame) and ignores resend requests, so with a lost-packet ratio of even 0.1%
// most frames are incomplete. Options::packet_size_bytes sets the devices' GevSCPSPacketSize
// register at creation (loopback carries datagrams up to 64 kB): 65000-byte packets are ~20 per
// frame, so at 2% loss about two thirds of the frames arrive complete, as jumbo frames plus
// packet resend would give on a real link.
//
// Binding: each device's GVCP/GVSP sockets are bound to its 127.x address; Aravis also binds a
// discovery socket to 255.255.255.255:3956, which on the host's namespace could answer broadcast
// discovery arriving on other interfaces. Run the rig in a private network namespace (the tests
// and bench_gige do) where that matters.
#ifndef COLLINEAR_FRONTEND_VIRTUAL_RIG_H_
#define COLLINEAR_FRONTEND_VIRTUAL_RIG_H_

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "frontend/frame.h"

namespace collinear {

// The cameras of a dataset folder, in rig order: those of DIR/rig.yaml (each must have
// DIR/<name>/000000.png), or without a rig file the subfolders that hold a 000000.png, sorted.
// Throws InputError naming the file or folder.
std::vector<std::string> DatasetCameraNames(const std::string& dir);

// Number of frames of camera `camera` in the dataset: consecutive NNNNNN.png from 000000. Throws
// InputError when there is none.
int DatasetFrameCount(const std::string& dir, const std::string& camera);

// Number of frames listed in DIR/frames.csv (rows after the header), -1 when there is no such
// file. Throws InputError for a file without the frame,t_ns header.
int DatasetFramesCsvCount(const std::string& dir);

// Path of one frame image: DIR/CAM/NNNNNN.png.
std::string DatasetFramePath(const std::string& dir, const std::string& camera, int frame);

// A camera that stops answering for a while and comes back (--stall=CAM2:5s@10s).
struct StallFault {
  std::string camera;
  double start_s = 0.0;     // seconds after the rig served its first frame when it goes silent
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
  // How often a camera in trigger mode checks for a trigger, Hz: a triggered frame is sent at the
  // next check, up to 1 / trigger_poll_hz after its trigger (its scene time is the trigger's all
  // the same, see TriggerMonitor). Aravis 0.8's fake camera sleeps in whole milliseconds to the
  // next check and spins for the rest, about 1 ms per check: at 500 Hz each camera spun half a
  // core (on this 2-core machine, 4 cameras took ~40% of the cores from the tracker at 20 sets/s);
  // at 100 Hz a tenth, for at most 10 ms more per frame (benchmarks/README.md, Session 5: tidy5).
  double trigger_poll_hz = 100.0;
  int packet_size_bytes = 0;  // GevSCPSPacketSize the devices start with, bytes; 0: Aravis'
                              // default (the host may change it unless it keeps the camera's)
  // SCHED_FIFO priority (1..99) of the rig's camera threads (Aravis' fake cameras: GVCP,
  // trigger checks, filling and sending GVSP) and its trigger monitor, so that the simulated
  // cameras, which would be hardware of their own, are not starved of the host's cores by a busy
  // consumer in the same process. 0: normal priority; when not permitted, one line on stderr.
  int realtime_priority = 0;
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
  double last_down_s = 0.0;      // steady-clock time it last went silent, s (0: never)
  double last_back_s = 0.0;      // steady-clock time it last answered again, s (0: never)
};

class VirtualRig {
 public:
  // Reads the dataset's camera list and frame counts and checks the options; throws InputError
  // (naming the first missing image) when a camera lacks a frame of frames.csv (or, without it,
  // of the first camera).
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
  int FrameCount() const;  // frames in the loop
  int Width() const;
  int Height() const;
  std::vector<VirtualCameraStats> Stats() const;

  // The image a camera serves for a scene index, in the rig's pixel format (what a consumer must
  // receive bit for bit). Mono8/BayerRG8 are CV_8UC1.
  cv::Mat ExpectedImage(int camera, int64_t scene_index) const;

  // The timestamp served with the frames of a scene index, ns: kSceneEpochNs + index * period
  // (period = round(1e9 / fps)); positive also for the negative indices of a lagging camera.
  int64_t SceneTimeNs(int64_t scene_index) const;
  // The scene index whose time is nearest to t_ns.
  int64_t SceneIndexAtTime(int64_t t_ns) const;
  // The dataset frame (0..FrameCount()-1) a scene index shows (the dataset loops).
  int SceneFrame(int64_t scene_index) const;
  static constexpr int64_t kSceneEpochNs = int64_t{1000} * 1000000000;  // 1000 s

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

// Converts a dataset image (grey or BGR, 8 bit) to the served pixel format: Mono8 = grey; BayerRG8
// = an RGGB mosaic of a colour image (a grey image is taken as already mosaicked).
cv::Mat ToSensorFormat(const cv::Mat& image, PixelFormat format);

}  // namespace collinear

#endif  // COLLINEAR_FRONTEND_VIRTUAL_RIG_H_
