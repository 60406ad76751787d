#include "frontend/virtual_rig.h"

#include <arpa/inet.h>
#include <arv.h>
#include <ifaddrs.h>
#include <netinet/in.h>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <mutex>
#include <opencv2/imgproc.hpp>
#include <thread>
#include <utility>
#include <vector>

#include "estimation/errors.h"
#include "estimation/rig_io.h"
#include "frontend/image_io.h"
#include "frontend/thread_priority.h"

namespace collinear {
namespace {

namespace fs = std::filesystem;

int64_t SteadyNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

// Host-order IPv4 address of a dotted string; false when it is not one.
bool ParseIpv4(const std::string& text, uint32_t* address) {
  in_addr a;
  if (inet_pton(AF_INET, text.c_str(), &a) != 1) return false;
  *address = ntohl(a.s_addr);
  return true;
}

std::string Ipv4ToString(uint32_t address) {
  in_addr a;
  a.s_addr = htonl(address);
  char buf[INET_ADDRSTRLEN];
  inet_ntop(AF_INET, &a, buf, sizeof(buf));
  return buf;
}

// True when some interface carries exactly this IPv4 address (Aravis' fake camera looks its
// listening address up among the interfaces, so it must be configured, not just routable).
bool AddressConfigured(uint32_t address) {
  ifaddrs* list = nullptr;
  if (getifaddrs(&list) != 0) return false;
  bool found = false;
  for (ifaddrs* it = list; it != nullptr && !found; it = it->ifa_next) {
    if (it->ifa_addr == nullptr || it->ifa_addr->sa_family != AF_INET) continue;
    const auto* sin = reinterpret_cast<const sockaddr_in*>(it->ifa_addr);
    found = ntohl(sin->sin_addr.s_addr) == address;
  }
  freeifaddrs(list);
  return found;
}

// Parses a duration "5s", "5", "500ms" into seconds.
bool ParseSeconds(std::string text, double* seconds) {
  double scale = 1.0;
  if (text.size() > 2 && text.compare(text.size() - 2, 2, "ms") == 0) {
    scale = 1e-3;
    text.resize(text.size() - 2);
  } else if (!text.empty() && text.back() == 's') {
    text.pop_back();
  }
  if (text.empty()) return false;
  char* end = nullptr;
  const double v = std::strtod(text.c_str(), &end);
  if (end == nullptr || *end != '\0' || !std::isfinite(v) || v < 0.0) return false;
  *seconds = v * scale;
  return true;
}

ArvPixelFormat ToArvPixelFormat(PixelFormat format) {
  switch (format) {
    case PixelFormat::kMono8:
      return ARV_PIXEL_FORMAT_MONO_8;
    case PixelFormat::kBayerRg8:
      return ARV_PIXEL_FORMAT_BAYER_RG_8;
    case PixelFormat::kRgb8:
      return ARV_PIXEL_FORMAT_RGB_8_PACKED;
  }
  return ARV_PIXEL_FORMAT_MONO_8;
}

}  // namespace

std::string DatasetFramePath(const std::string& dir, const std::string& camera, int frame) {
  char name[32];
  std::snprintf(name, sizeof(name), "%06d.png", frame);
  return (fs::path(dir) / camera / name).string();
}

std::vector<std::string> DatasetCameraNames(const std::string& dir) {
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw InputError(dir, 0, "", "not a dataset folder");
  std::vector<std::string> names;
  const std::string rig_path = (fs::path(dir) / "rig.yaml").string();
  if (fs::exists(rig_path)) {
    // The rig file's cameras, in its order; each needs its image folder.
    RigReadOptions read;
    read.require_eop = false;
    for (const Camera& camera : ReadRigFile(rig_path, read).rig.cameras) {
      if (!fs::exists(DatasetFramePath(dir, camera.name(), 0))) {
        throw InputError(DatasetFramePath(dir, camera.name(), 0), 0, "",
                         "camera " + camera.name() + " of " + rig_path + " has no first frame");
      }
      names.push_back(camera.name());
    }
  } else {
    // No rig file: the subfolders that hold a first frame, sorted.
    for (const fs::directory_entry& e : fs::directory_iterator(dir, ec)) {
      if (!e.is_directory()) continue;
      const std::string name = e.path().filename().string();
      if (fs::exists(DatasetFramePath(dir, name, 0))) names.push_back(name);
    }
    std::sort(names.begin(), names.end());
  }
  if (names.empty()) throw InputError(dir, 0, "", "no camera with a 000000.png in the dataset");
  return names;
}

int DatasetFrameCount(const std::string& dir, const std::string& camera) {
  int n = 0;
  while (fs::exists(DatasetFramePath(dir, camera, n))) ++n;
  if (n == 0) throw InputError(DatasetFramePath(dir, camera, 0), 0, "", "missing frame image");
  return n;
}

int DatasetFramesCsvCount(const std::string& dir) {
  const std::string path = (fs::path(dir) / "frames.csv").string();
  std::ifstream in(path);
  if (!in) return -1;
  std::string line;
  if (!std::getline(in, line) || line.rfind("frame", 0) != 0) {
    throw InputError(path, 1, "", "expected the header frame,t_ns");
  }
  int n = 0;
  while (std::getline(in, line)) {
    if (!line.empty() && line != "\r") ++n;
  }
  return n;
}

StallFault ParseStallFault(const std::string& text) {
  const size_t colon = text.find(':');
  const size_t at = text.find('@');
  StallFault f;
  if (colon == std::string::npos || colon == 0 || at == std::string::npos || at < colon ||
      !ParseSeconds(text.substr(colon + 1, at - colon - 1), &f.duration_s) ||
      !ParseSeconds(text.substr(at + 1), &f.start_s) || f.duration_s <= 0.0) {
    throw InputError("", 0, "stall",
                     "'" + text + "' is not CAM:<duration>s@<start>s (e.g. CAM2:5s@10s)");
  }
  f.camera = text.substr(0, colon);
  return f;
}

LagFault ParseLagFault(const std::string& text) {
  const size_t colon = text.find(':');
  LagFault f;
  char* end = nullptr;
  long frames = -1;
  if (colon != std::string::npos && colon > 0 && colon + 1 < text.size()) {
    frames = std::strtol(text.c_str() + colon + 1, &end, 10);
  }
  if (frames < 0 || end == nullptr || *end != '\0') {
    throw InputError("", 0, "lag", "'" + text + "' is not CAM:<frames> (e.g. CAM1:1)");
  }
  f.camera = text.substr(0, colon);
  f.frames = static_cast<int>(frames);
  return f;
}

bool VirtualRigOptions::Check(std::string* error) const {
  uint32_t a = 0;
  if (dataset_dir.empty()) {
    *error = "dataset_dir: empty";
  } else if (!(fps > 0.0 && fps <= 1000.0)) {
    *error = "fps: must be in (0, 1000] Hz";
  } else if (!ParseIpv4(first_address, &a) || (a >> 24) != 127) {
    *error = "first_address: '" + first_address + "' is not a loopback IPv4 address (127.x.x.x)";
  } else if (pixel_format != PixelFormat::kMono8 && pixel_format != PixelFormat::kBayerRg8) {
    *error = "pixel_format: only Mono8 and BayerRG8 are served";
  } else if (!(exposure_us >= 10.0 && exposure_us <= 1e7)) {
    *error = "exposure_us: must be in [10, 1e7] us";
  } else if (realtime_priority < 0 || realtime_priority > 99) {
    *error = "realtime_priority: must be in [0, 99] (0: normal priority)";
  } else if (!(lost_packet_ratio >= 0.0 && lost_packet_ratio <= 1.0)) {
    *error = "lost_packet_ratio: must be in [0, 1]";
  } else if (!(trigger_poll_hz >= 1.0 && trigger_poll_hz <= 10000.0)) {
    *error = "trigger_poll_hz: must be in [1, 10000] Hz";
  } else if (packet_size_bytes != 0 &&
             (packet_size_bytes < 576 || packet_size_bytes > 65000 || packet_size_bytes % 4 != 0)) {
    *error = "packet_size_bytes: must be 0 (Aravis' default) or a multiple of 4 in [576, 65000]";
  } else if (max_cache_bytes < 0) {
    *error = "max_cache_bytes: negative";
  } else {
    return true;
  }
  return false;
}

cv::Mat ToSensorFormat(const cv::Mat& image, PixelFormat format) {
  if (image.depth() != CV_8U) throw InputError("image is not 8 bit");
  if (format == PixelFormat::kMono8) {
    if (image.channels() == 1) return image;
    cv::Mat grey;
    cv::cvtColor(image, grey, image.channels() == 4 ? cv::COLOR_BGRA2GRAY : cv::COLOR_BGR2GRAY);
    return grey;
  }
  if (format == PixelFormat::kBayerRg8) {
    if (image.channels() == 1) return image;  // already a mosaic
    cv::Mat bayer(image.size(), CV_8UC1);
    const int step = image.channels();
    for (int r = 0; r < image.rows; ++r) {
      const uint8_t* src = image.ptr<uint8_t>(r);
      uint8_t* dst = bayer.ptr<uint8_t>(r);
      // RGGB: R at (even, even), B at (odd, odd), G elsewhere; the source is B, G, R.
      const int even = r % 2 == 0 ? 2 : 1;  // channel at even columns
      const int odd = r % 2 == 0 ? 1 : 0;   // channel at odd columns
      int c = 0;
      for (; c + 1 < image.cols; c += 2) {
        dst[c] = src[c * step + even];
        dst[c + 1] = src[(c + 1) * step + odd];
      }
      if (c < image.cols) dst[c] = src[c * step + even];
    }
    return bayer;
  }
  throw InputError(std::string("cannot serve pixel format ") + PixelFormatName(format));
}

// ---------------------------------------------------------------------------------------------

struct VirtualRig::Impl {
  struct Camera {
    Impl* rig = nullptr;
    int index = 0;
    std::string name;
    std::string address;
    int lag = 0;
    ArvGvFakeCamera* device = nullptr;  // null while stalled; owned
    std::vector<cv::Mat> cache;         // decoded frames in the rig's format (empty: decode)
    // Guarded by Impl::mu.
    int64_t trigger_ns = 0;   // steady time of a pending software trigger, 0 when none
    int64_t last_index = -1;  // scene index of the last frame served
    int64_t served = 0;
    int64_t stalls = 0;
    int64_t down_ns = 0;  // steady time of the last stall's start / end, 0 none
    int64_t back_ns = 0;
    bool warned_format = false;
  };

  VirtualRigOptions options;
  std::vector<std::string> names;
  std::vector<std::unique_ptr<Camera>> cameras;
  int n_frames = 0;
  int width = 0;
  int height = 0;

  mutable std::mutex mu;
  // Recent epochs (scene index, steady time of the first trigger), oldest first; guarded by mu.
  std::vector<std::pair<int64_t, int64_t>> epochs;
  std::thread monitor_thread;
  std::condition_variable monitor_cv;
  bool stop_monitor = false;
  bool running = false;
  std::thread fault_thread;
  std::condition_variable fault_cv;
  bool stop_faults = false;
  int64_t first_served_ns = 0;  // steady time of the first frame served, 0 before; guarded by mu

  cv::Mat LoadImage(int camera, int frame, PixelFormat format) const {
    const std::string path = DatasetFramePath(options.dataset_dir, names[camera], frame);
    cv::Mat image = ToSensorFormat(ReadImage(path), format);
    if (image.cols != width || image.rows != height) {
      throw InputError(path, 0, "", "image is " + std::to_string(image.cols) + "x" +
                                        std::to_string(image.rows) + ", the dataset's first is " +
                                        std::to_string(width) + "x" + std::to_string(height));
    }
    return image;
  }

  int64_t PeriodNs() const { return std::llround(1e9 / options.fps); }
  int64_t SceneTimeNs(int64_t scene_index) const {
    return VirtualRig::kSceneEpochNs + scene_index * PeriodNs();
  }
  int SceneFrame(int64_t scene_index) const {
    return static_cast<int>(((scene_index % n_frames) + n_frames) % n_frames);
  }

  cv::Mat Image(const Camera& cam, int64_t scene_index, PixelFormat format) const {
    const int frame = SceneFrame(scene_index);
    if (format == options.pixel_format && !cam.cache.empty()) return cam.cache[frame];
    return LoadImage(cam.index, frame, format);
  }

  // The scene index of the frame a camera is about to serve. The scene time of a frame is the
  // time of its trigger (as seen by TriggerMonitor; the fill time in free run, or when the
  // monitor missed it). Triggers of all cameras within 3/4 of a nominal frame period of each
  // other form one epoch and share its scene index; a trigger outside the recent epochs, or a
  // second one for the same camera, opens the next epoch. A software trigger broadcast reaches
  // all cameras within a millisecond or so on a quiet machine, but the host's per-camera threads
  // send it: at load 12 on two cores they spread over more than half a period (50 ms at 10 Hz),
  // and a camera whose trigger came last was put in the next epoch, out of step
  // (tracker_fault_test failed 3 of 6 runs; 0 of 12 with 3/4). Wider would take a camera that
  // skipped a set (its worker busy) into the epoch before its own. A camera that missed triggers (stalled, busy) therefore
  // joins the others' scene time again by itself, and a frame served late (Aravis' fake camera
  // serves the first triggered frame of an acquisition up to 100 ms late) keeps its trigger's.
  int64_t NextSceneIndex(Camera* cam) {
    const int64_t now = SteadyNs();
    const int64_t window_ns = static_cast<int64_t>(0.75e9 / options.fps);
    std::lock_guard<std::mutex> lock(mu);
    int64_t t = now;
    if (cam->trigger_ns != 0 && now - cam->trigger_ns < 1000000000) t = cam->trigger_ns;
    cam->trigger_ns = 0;
    int64_t index = -1;
    for (auto it = epochs.rbegin(); it != epochs.rend() && index < 0; ++it) {
      if (std::llabs(t - it->second) <= window_ns && cam->last_index != it->first) {
        index = it->first;
      }
    }
    if (index < 0) {
      index = epochs.empty() ? 0 : epochs.back().first + 1;
      epochs.emplace_back(index, t);
      if (epochs.size() > 16) epochs.erase(epochs.begin());
    }
    cam->last_index = index;
    ++cam->served;
    if (first_served_ns == 0) {
      first_served_ns = now;
      fault_cv.notify_all();  // the stall schedule counts from here
    }
    return index;
  }

  // Records when each camera's TriggerSoftware register was set (by a GVCP write from the
  // host), polling every 1 ms (well inside the half period that tells epochs apart), so that a
  // frame's scene time is its trigger's even when the fake camera's thread serves it late (up to
  // 1 / trigger_poll_hz). Under `mu`, so that a reading races neither the device's destruction
  // nor Fill's consumption of it (the device clears the register before calling Fill).
  void TriggerMonitor() {
    SetCurrentThreadRealtimeOrWarn(options.realtime_priority, "virtual-rig");
    std::unique_lock<std::mutex> lock(mu);
    while (!stop_monitor) {
      const int64_t now = SteadyNs();
      for (auto& cam : cameras) {
        if (cam->device == nullptr || cam->trigger_ns != 0) continue;
        guint32 value = 0;
        ArvFakeCamera* fake = arv_gv_fake_camera_get_fake_camera(cam->device);
        if (arv_fake_camera_read_register(fake, ARV_FAKE_CAMERA_REGISTER_TRIGGER_SOFTWARE,
                                          &value) &&
            value == 1) {
          cam->trigger_ns = now;
        }
      }
      monitor_cv.wait_for(lock, std::chrono::milliseconds(1));
    }
  }

  // ArvFakeCameraFillPattern: called by the fake camera's thread for every frame it sends, with
  // the buffer's geometry already set from its registers (Width, Height, OffsetX/Y).
  static void Fill(ArvBuffer* buffer,
                   void* data,
                   guint32 exposure_time_us,
                   guint32 gain,
                   ArvPixelFormat pixel_format) {
    auto* cam = static_cast<Camera*>(data);
    Impl* rig = cam->rig;
    // The fake camera's thread (a new one for every device, i.e. after a stall), at its first
    // frame: its priority (it handled only GVCP before).
    thread_local bool priority_set = false;
    if (!priority_set) {
      SetCurrentThreadRealtimeOrWarn(rig->options.realtime_priority, "virtual-rig");
      priority_set = true;
    }
    const int w = arv_buffer_get_image_width(buffer);
    const int h = arv_buffer_get_image_height(buffer);
    const int x0 = arv_buffer_get_image_x(buffer);
    const int y0 = arv_buffer_get_image_y(buffer);
    auto* dst = static_cast<uint8_t*>(const_cast<void*>(arv_buffer_get_data(buffer, nullptr)));
    if (dst == nullptr || w <= 0 || h <= 0) return;
    const int64_t index = rig->NextSceneIndex(cam) - cam->lag;
    // After the fake camera's own (fill-time) timestamp: the scene time (see the header).
    arv_buffer_set_timestamp(buffer, static_cast<guint64>(rig->SceneTimeNs(index)));
    PixelFormat format;
    if (pixel_format == ARV_PIXEL_FORMAT_MONO_8) {
      format = PixelFormat::kMono8;
    } else if (pixel_format == ARV_PIXEL_FORMAT_BAYER_RG_8) {
      format = PixelFormat::kBayerRg8;
    } else {
      // Only the 8-bit formats of the dataset are served; others get a black frame.
      if (!cam->warned_format) {
        std::cerr << "virtual-rig: " << cam->name << ": pixel format 0x" << std::hex
                  << pixel_format << std::dec << " not served (Mono8, BayerRG8); sending zeros\n";
        cam->warned_format = true;
      }
      std::memset(dst, 0, static_cast<size_t>(w) * h * ARV_PIXEL_FORMAT_BIT_PER_PIXEL(pixel_format) /
                              8);
      return;
    }
    cv::Mat image;
    try {
      image = rig->Image(*cam, index, format);
    } catch (const std::exception& e) {
      std::cerr << "virtual-rig: " << cam->name << ": " << e.what() << "\n";
      std::memset(dst, 0, static_cast<size_t>(w) * h);
      return;
    }
    for (int r = 0; r < h; ++r) {
      uint8_t* row = dst + static_cast<size_t>(r) * w;
      const int sr = y0 + r;
      if (sr >= image.rows || x0 >= image.cols) {
        std::memset(row, 0, w);
        continue;
      }
      const int n = std::min(w, image.cols - x0);
      std::memcpy(row, image.ptr<uint8_t>(sr) + x0, n);
      if (n < w) std::memset(row + n, 0, w - n);
    }
  }

  // Creates and configures one fake GigE device, as a camera powers up: with its registers at the
  // rig's values before any host has control of it. Aravis' fake camera answers GVCP from its
  // creation, before the registers below are written; a host that took control in between (a
  // reconnecting GigeFrameSource probes every few ms) would keep a connection made against the
  // fake camera's own defaults (512 x 512, its packet size: a payload that is not the frames'),
  // and get no frames through it (tracker_fault_test: CAM1 reconnected 0.1 s after its return
  // and then missed 47 sets, 14 s). So when a host took control during the configuration, the
  // device is created anew (the host sees one more power cycle and reconnects at once).
  ArvGvFakeCamera* CreateDevice(Camera* cam) {
    for (int attempt = 0;; ++attempt) {
      ArvGvFakeCamera* device = CreateDeviceOnce(cam);
      if (attempt >= 4 ||
          arv_fake_camera_get_control_channel_privilege(arv_gv_fake_camera_get_fake_camera(device)) ==
              0) {
        return device;
      }
      g_object_unref(device);
    }
  }
  ArvGvFakeCamera* CreateDeviceOnce(Camera* cam) {
    ArvGvFakeCamera* device =
        arv_gv_fake_camera_new_full(cam->address.c_str(), cam->name.c_str(), nullptr);
    if (device == nullptr || !arv_gv_fake_camera_is_running(device)) {
      if (device != nullptr) g_object_unref(device);
      throw InputError("", 0, "address",
                       "cannot serve camera " + cam->name + " at " + cam->address +
                           " (address not on an interface, or port 3956 already in use)");
    }
    ArvFakeCamera* fake = arv_gv_fake_camera_get_fake_camera(device);
    arv_fake_camera_set_fill_pattern(fake, &Impl::Fill, cam);
    arv_fake_camera_write_register(fake, ARV_FAKE_CAMERA_REGISTER_SENSOR_WIDTH, width);
    arv_fake_camera_write_register(fake, ARV_FAKE_CAMERA_REGISTER_SENSOR_HEIGHT, height);
    arv_fake_camera_write_register(fake, ARV_FAKE_CAMERA_REGISTER_WIDTH, width);
    arv_fake_camera_write_register(fake, ARV_FAKE_CAMERA_REGISTER_HEIGHT, height);
    arv_fake_camera_write_register(fake, ARV_FAKE_CAMERA_REGISTER_PIXEL_FORMAT,
                                   ToArvPixelFormat(options.pixel_format));
    arv_fake_camera_write_register(fake, ARV_FAKE_CAMERA_REGISTER_ACQUISITION_FRAME_PERIOD_US,
                                   static_cast<guint32>(std::lround(1e6 / options.fps)));
    arv_fake_camera_write_register(fake, ARV_FAKE_CAMERA_REGISTER_EXPOSURE_TIME_US,
                                   static_cast<guint32>(std::lround(options.exposure_us)));
    arv_fake_camera_set_trigger_frequency(fake, options.trigger_poll_hz);
    g_object_set(device, "gvsp-lost-ratio", options.lost_packet_ratio, nullptr);
    if (options.packet_size_bytes > 0) {
      // GevSCPSPacketSize: the low 16 bits of the stream channel 0 SCPS register at 0xd04 (the
      // GigE Vision bootstrap map; Aravis' name for it is in a private header).
      constexpr guint32 kStreamChannel0PacketSizeRegister = 0x0d04;
      arv_fake_camera_write_register(fake, kStreamChannel0PacketSizeRegister,
                                     static_cast<guint32>(options.packet_size_bytes));
    }
    return device;
  }

  // The stalls, timed from the first frame served (the host's first trigger or, in free run, its
  // AcquisitionStart), not from Start(): how long the host takes to connect (seconds under load)
  // must not eat into the schedule.
  void FaultLoop() {
    int64_t start_ns = 0;
    {
      std::unique_lock<std::mutex> lock(mu);
      fault_cv.wait(lock, [this] { return stop_faults || first_served_ns != 0; });
      if (stop_faults) return;
      start_ns = first_served_ns;
    }
    struct Event {
      int64_t t_ns;
      int camera;
      bool down;
    };
    std::vector<Event> events;
    for (const StallFault& s : options.stalls) {
      const int c = static_cast<int>(std::find(names.begin(), names.end(), s.camera) -
                                     names.begin());
      events.push_back({start_ns + static_cast<int64_t>(s.start_s * 1e9), c, true});
      events.push_back(
          {start_ns + static_cast<int64_t>((s.start_s + s.duration_s) * 1e9), c, false});
    }
    std::stable_sort(events.begin(), events.end(),
                     [](const Event& a, const Event& b) { return a.t_ns < b.t_ns; });
    for (const Event& e : events) {
      {
        std::unique_lock<std::mutex> lock(mu);
        const auto deadline = std::chrono::steady_clock::time_point(std::chrono::nanoseconds(e.t_ns));
        if (fault_cv.wait_until(lock, deadline, [this] { return stop_faults; })) return;
      }
      Camera* cam = cameras[e.camera].get();
      if (e.down) {
        ArvGvFakeCamera* device = nullptr;
        {
          std::lock_guard<std::mutex> lock(mu);
          std::swap(device, cam->device);
          if (device != nullptr) {
            ++cam->stalls;
            cam->down_ns = SteadyNs();
          }
        }
        // Unref joins the device's thread, which may be waiting for `mu` in Fill.
        if (device != nullptr) g_object_unref(device);
        std::cerr << "virtual-rig: " << cam->name << " stops answering\n";
      } else {
        ArvGvFakeCamera* device = nullptr;
        try {
          device = CreateDevice(cam);
        } catch (const std::exception& ex) {
          std::cerr << "virtual-rig: " << ex.what() << "\n";
          continue;
        }
        const int64_t answering_ns = SteadyNs();  // its GVCP socket is open from here
        bool keep = false;
        {
          std::lock_guard<std::mutex> lock(mu);
          if (cam->device == nullptr && running) {
            cam->device = device;
            cam->back_ns = answering_ns;
            keep = true;
          }
        }
        if (!keep) g_object_unref(device);
        std::cerr << "virtual-rig: " << cam->name << " answers again\n";
      }
    }
  }
};

VirtualRig::VirtualRig(const VirtualRigOptions& options) : impl_(new Impl) {
  std::string error;
  if (!options.Check(&error)) throw InputError("", 0, error.substr(0, error.find(':')), error);
  Impl& m = *impl_;
  m.options = options;
  m.names = DatasetCameraNames(options.dataset_dir);
  uint32_t first = 0;
  ParseIpv4(options.first_address, &first);
  m.n_frames = 0;
  const cv::Mat first_image =
      ToSensorFormat(ReadImage(DatasetFramePath(options.dataset_dir, m.names[0], 0)),
                     options.pixel_format);
  m.width = first_image.cols;
  m.height = first_image.rows;
  // Every camera must have every frame: those listed in frames.csv, or the first camera's.
  int expected_frames = DatasetFramesCsvCount(options.dataset_dir);
  const std::string frames_source =
      expected_frames >= 0 ? (fs::path(options.dataset_dir) / "frames.csv").string()
                           : "camera " + m.names[0];
  for (size_t i = 0; i < m.names.size(); ++i) {
    auto cam = std::make_unique<Impl::Camera>();
    cam->rig = &m;
    cam->index = static_cast<int>(i);
    cam->name = m.names[i];
    if (cam->name.size() >= 16) {
      throw InputError(options.dataset_dir, 0, "", "camera name '" + cam->name +
                                                       "' is longer than a GigE Vision serial "
                                                       "number (15 characters)");
    }
    const uint32_t a = first + static_cast<uint32_t>(i);
    if ((a >> 24) != 127) throw InputError("", 0, "address", "addresses leave 127.0.0.0/8");
    cam->address = Ipv4ToString(a);
    const int n = DatasetFrameCount(options.dataset_dir, cam->name);
    if (expected_frames < 0) expected_frames = n;
    if (n < expected_frames) {
      throw InputError(DatasetFramePath(options.dataset_dir, cam->name, n), 0, "",
                       "missing frame (" + frames_source + " has " +
                           std::to_string(expected_frames) + " frames)");
    }
    if (n > expected_frames) {
      throw InputError(DatasetFramePath(options.dataset_dir, m.names[0], expected_frames), 0, "",
                       "missing frame (camera " + cam->name + " has " + std::to_string(n) + ")");
    }
    m.n_frames = n;
    m.cameras.push_back(std::move(cam));
  }
  for (const StallFault& s : options.stalls) {
    if (std::find(m.names.begin(), m.names.end(), s.camera) == m.names.end()) {
      throw InputError("", 0, "stall", "no camera '" + s.camera + "' in the dataset");
    }
  }
  for (const LagFault& l : options.lags) {
    auto it = std::find(m.names.begin(), m.names.end(), l.camera);
    if (it == m.names.end()) throw InputError("", 0, "lag", "no camera '" + l.camera + "' in the dataset");
    m.cameras[it - m.names.begin()]->lag = l.frames;
  }
  const int64_t bytes = static_cast<int64_t>(m.width) * m.height * m.n_frames *
                        static_cast<int64_t>(m.names.size());
  if (bytes <= options.max_cache_bytes) {
    // PNG decoding is the start-up's cost (150 frames x 4 RGB8 cameras: ~55 s of one core at
    // load 10): on every core. A bad image throws the error of the first one in camera-major
    // order, as a serial load would.
    const int n_jobs = m.n_frames * static_cast<int>(m.cameras.size());
    for (auto& cam : m.cameras) cam->cache.resize(m.n_frames);
    std::vector<std::exception_ptr> errors(n_jobs);
    std::atomic<int> next{0};
    auto load = [&] {
      for (int j = next++; j < n_jobs; j = next++) {
        Impl::Camera& cam = *m.cameras[j / m.n_frames];
        try {
          cam.cache[j % m.n_frames] = m.LoadImage(cam.index, j % m.n_frames, options.pixel_format);
        } catch (...) {
          errors[j] = std::current_exception();
        }
      }
    };
    const int n_threads =
        std::max(1, std::min<int>(std::thread::hardware_concurrency(), std::min(n_jobs, 8)));
    std::vector<std::thread> threads;
    for (int t = 1; t < n_threads; ++t) threads.emplace_back(load);
    load();
    for (std::thread& t : threads) t.join();
    for (const std::exception_ptr& e : errors) {
      if (e) std::rethrow_exception(e);
    }
  }
}

VirtualRig::~VirtualRig() { Stop(); }

void VirtualRig::Start() {
  Impl& m = *impl_;
  if (m.running) return;
  for (auto& cam : m.cameras) {
    uint32_t a = 0;
    ParseIpv4(cam->address, &a);
    if (!AddressConfigured(a)) {
      if (!m.options.add_loopback_addresses) {
        throw InputError("", 0, "address",
                         cam->address + " is not on an interface; add it with `ip addr add " +
                             cam->address + "/32 dev lo` (root) or run in a network namespace");
      }
      const std::string cmd = "ip addr add " + cam->address + "/32 dev lo 2>/dev/null";
      if (std::system(cmd.c_str()) != 0 || !AddressConfigured(a)) {
        throw InputError("", 0, "address",
                         "cannot add " + cam->address + " to lo (needs root: `ip addr add " +
                             cam->address + "/32 dev lo`)");
      }
    }
  }
  try {
    for (auto& cam : m.cameras) {
      ArvGvFakeCamera* device = m.CreateDevice(cam.get());
      std::lock_guard<std::mutex> lock(m.mu);
      cam->device = device;
    }
  } catch (...) {
    m.running = true;
    Stop();
    throw;
  }
  {
    std::lock_guard<std::mutex> lock(m.mu);
    m.running = true;
    m.stop_faults = false;
    m.stop_monitor = false;
    m.first_served_ns = 0;
  }
  m.monitor_thread = std::thread([&m] { m.TriggerMonitor(); });
  if (!m.options.stalls.empty()) m.fault_thread = std::thread([&m] { m.FaultLoop(); });
}

void VirtualRig::Stop() {
  Impl& m = *impl_;
  {
    std::lock_guard<std::mutex> lock(m.mu);
    if (!m.running) return;
    m.running = false;
    m.stop_faults = true;
    m.stop_monitor = true;
  }
  m.fault_cv.notify_all();
  m.monitor_cv.notify_all();
  if (m.fault_thread.joinable()) m.fault_thread.join();
  if (m.monitor_thread.joinable()) m.monitor_thread.join();
  for (auto& cam : m.cameras) {
    ArvGvFakeCamera* device = nullptr;
    {
      std::lock_guard<std::mutex> lock(m.mu);
      std::swap(device, cam->device);
    }
    if (device != nullptr) g_object_unref(device);
  }
}

const std::vector<std::string>& VirtualRig::CameraNames() const { return impl_->names; }

std::vector<std::string> VirtualRig::Addresses() const {
  std::vector<std::string> out;
  for (const auto& cam : impl_->cameras) out.push_back(cam->address);
  return out;
}

int VirtualRig::FrameCount() const { return impl_->n_frames; }
int VirtualRig::Width() const { return impl_->width; }
int VirtualRig::Height() const { return impl_->height; }

std::vector<VirtualCameraStats> VirtualRig::Stats() const {
  std::lock_guard<std::mutex> lock(impl_->mu);
  std::vector<VirtualCameraStats> out;
  for (const auto& cam : impl_->cameras) {
    VirtualCameraStats s;
    s.name = cam->name;
    s.address = cam->address;
    s.frames_served = cam->served;
    s.last_scene_index = cam->last_index;
    s.stalls = cam->stalls;
    s.online = cam->device != nullptr;
    s.last_down_s = cam->down_ns * 1e-9;
    s.last_back_s = cam->back_ns * 1e-9;
    out.push_back(s);
  }
  return out;
}

int64_t VirtualRig::SceneTimeNs(int64_t scene_index) const {
  return impl_->SceneTimeNs(scene_index);
}

int64_t VirtualRig::SceneIndexAtTime(int64_t t_ns) const {
  const double period = static_cast<double>(impl_->PeriodNs());
  return std::llround(static_cast<double>(t_ns - kSceneEpochNs) / period);
}

int VirtualRig::SceneFrame(int64_t scene_index) const { return impl_->SceneFrame(scene_index); }

cv::Mat VirtualRig::ExpectedImage(int camera, int64_t scene_index) const {
  return impl_->Image(*impl_->cameras.at(camera), scene_index, impl_->options.pixel_format);
}

}  // namespace collinear
