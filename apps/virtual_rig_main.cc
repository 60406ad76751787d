// collinear virtual-rig: serves every camera of a dataset as a GigE Vision device on loopback.
#include <gflags/gflags.h>

#include <atomic>
#include <chrono>
#include <csignal>
#include <iostream>
#include <sstream>
#include <thread>

#include "apps/common_flags.h"
#include "apps/mains.h"
#include "estimation/errors.h"
#include "frontend/virtual_rig.h"

DEFINE_string(dataset, "", "dataset folder (rig.yaml, CAMk/NNNNNN.png, frames.csv)");
DEFINE_double(fps, 10.0, "nominal frame rate, Hz (AcquisitionFrameRate; scene-index sync window)");
DEFINE_string(address, "127.0.0.10",
              "loopback address of the first camera; the others follow consecutively");
DEFINE_string(pixel_format, "Mono8", "served pixel format: Mono8 or BayerRG8");
DEFINE_double(exposure_us, 5000.0, "ExposureTimeAbs default, microseconds");
DEFINE_double(lost_packet_ratio, 0.0, "fraction of GVSP packets dropped on every camera, 0..1");
DEFINE_string(stall, "",
              "cameras that stop answering and come back: CAM:<duration>s@<start>s[,...]");
DEFINE_string(lag, "", "cameras serving an older scene frame: CAM:<frames>[,...]");
DEFINE_double(duration_s, 0.0, "stop after this many seconds (0: until SIGINT/SIGTERM)");
DEFINE_bool(add_loopback, true, "add missing addresses to lo with `ip addr add` (needs root)");

namespace collinear {
namespace apps {
namespace {

std::atomic<bool> g_stop{false};
void OnSignal(int) { g_stop = true; }

std::vector<std::string> SplitList(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream ss(text);
  std::string item;
  while (std::getline(ss, item, ',')) {
    if (!item.empty()) out.push_back(item);
  }
  return out;
}

VirtualRigOptions OptionsFromFlags() {
  if (FLAGS_dataset.empty()) throw InputError("", 0, "dataset", "flag --dataset is required");
  VirtualRigOptions o;
  o.dataset_dir = FLAGS_dataset;
  o.fps = FLAGS_fps;
  o.first_address = FLAGS_address;
  o.pixel_format = PixelFormatFromName(FLAGS_pixel_format);
  o.exposure_us = FLAGS_exposure_us;
  o.lost_packet_ratio = FLAGS_lost_packet_ratio;
  for (const std::string& s : SplitList(FLAGS_stall)) o.stalls.push_back(ParseStallFault(s));
  for (const std::string& s : SplitList(FLAGS_lag)) o.lags.push_back(ParseLagFault(s));
  o.add_loopback_addresses = FLAGS_add_loopback;
  if (FLAGS_frames < 0) throw InputError("", 0, "frames", "--frames must be >= 0");
  if (!(FLAGS_duration_s >= 0.0)) throw InputError("", 0, "duration_s", "--duration_s must be >= 0");
  return o;
}

}  // namespace

int VirtualRigMain() {
  const VirtualRigOptions options = OptionsFromFlags();
  VirtualRig rig(options);
  rig.Start();
  const std::vector<std::string> addresses = rig.Addresses();
  for (size_t i = 0; i < addresses.size(); ++i) {
    std::cout << "virtual-rig: " << rig.CameraNames()[i] << " at " << addresses[i] << " ("
              << rig.Width() << "x" << rig.Height() << " " << PixelFormatName(options.pixel_format)
              << ", " << rig.FrameCount() << " frames looping)\n";
  }
  std::cout << "virtual-rig: ready" << std::endl;
  std::signal(SIGINT, OnSignal);
  std::signal(SIGTERM, OnSignal);
  const auto start = std::chrono::steady_clock::now();
  auto print_status = [&](const std::vector<VirtualCameraStats>& stats) {
    const double elapsed_s =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    std::cout << "virtual-rig: t=" << static_cast<int>(elapsed_s) << "s frames served:";
    for (const VirtualCameraStats& s : stats) {
      std::cout << "  " << s.name << " " << s.frames_served << (s.online ? "" : " (silent)");
    }
    std::cout << std::endl;
  };
  auto last_report = start;
  while (!g_stop) {
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
    const auto now = std::chrono::steady_clock::now();
    const std::vector<VirtualCameraStats> stats = rig.Stats();
    bool all_done = FLAGS_frames > 0;
    for (const VirtualCameraStats& s : stats) all_done = all_done && s.frames_served >= FLAGS_frames;
    const bool timed_out = FLAGS_duration_s > 0.0 &&
                           std::chrono::duration<double>(now - start).count() >= FLAGS_duration_s;
    if (all_done || timed_out) break;
    if (now - last_report >= std::chrono::seconds(5)) {
      last_report = now;
      print_status(stats);
    }
  }
  print_status(rig.Stats());
  rig.Stop();
  return 0;
}

}  // namespace apps
}  // namespace collinear
