#include "frontend/gige_source.h"

#include <arpa/inet.h>
#include <arv.h>
#include <dirent.h>
#include <netinet/in.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <atomic>
#include <cerrno>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdlib>
#include <cstring>
#include <mutex>
#include <sstream>
#include <thread>

#include "estimation/errors.h"
#include "frontend/bounded_queue.h"
#include "frontend/thread_priority.h"

namespace collinear {
namespace {

int64_t SteadyNs() {
  return std::chrono::duration_cast<std::chrono::nanoseconds>(
             std::chrono::steady_clock::now().time_since_epoch())
      .count();
}

bool IsIpv4Address(const std::string& text) {
  in_addr a;
  return inet_pton(AF_INET, text.c_str(), &a) == 1;
}

// Takes ownership of a GError and returns its message ("" when none).
std::string TakeError(GError** error) {
  if (*error == nullptr) return "";
  std::string message = (*error)->message != nullptr ? (*error)->message : "unknown error";
  g_clear_error(error);
  return message;
}

// GVCP (GigE Vision control protocol, UDP port 3956) commands of the probe.
constexpr uint16_t kGvcpDiscoveryCmd = 0x0002;     // answered by any camera, changes nothing
constexpr uint16_t kGvcpReadRegisterCmd = 0x0080;  // READREG; the ack's command is cmd + 1
constexpr uint32_t kGvcpControlChannelPrivilege = 0x0a00;  // CCP register (bootstrap map)
constexpr uint32_t kCcpControlBits = 0x3;  // exclusive (bit 0) or control (bit 1) access taken

// Sends one GVCP command (flags: ack required) to ADDRESS:3956 from a socket of its own and
// waits for its acknowledge, up to three tries within timeout_ms. Returns true when acknowledged
// with status 0, with the ack's data in *ack_data. A connected UDP socket, not bound by us (the
// kernel picks the source address on the route to the camera), unicast only: no discovery
// broadcast. On loopback a camera that is gone refuses at once (ICMP port unreachable).
bool GvcpProbe(const std::string& address, uint16_t command, const std::vector<uint8_t>& data,
               int timeout_ms, std::vector<uint8_t>* ack_data) {
  sockaddr_in to{};
  to.sin_family = AF_INET;
  to.sin_port = htons(3956);
  if (inet_pton(AF_INET, address.c_str(), &to.sin_addr) != 1) return false;
  const int fd = socket(AF_INET, SOCK_DGRAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return false;
  bool answered = false;
  if (connect(fd, reinterpret_cast<const sockaddr*>(&to), sizeof(to)) == 0) {
    static std::atomic<uint16_t> next_id{0x4000};
    const int64_t end_ns = SteadyNs() + int64_t{timeout_ms} * 1000000;
    const int kTries = 3;
    for (int t = 0; t < kTries && !answered; ++t) {
      uint16_t id = next_id++;
      if (id == 0) id = next_id++;
      std::vector<uint8_t> packet = {0x42, 0x01, static_cast<uint8_t>(command >> 8),
                                     static_cast<uint8_t>(command & 0xff),
                                     static_cast<uint8_t>(data.size() >> 8),
                                     static_cast<uint8_t>(data.size() & 0xff),
                                     static_cast<uint8_t>(id >> 8), static_cast<uint8_t>(id & 0xff)};
      packet.insert(packet.end(), data.begin(), data.end());
      const int64_t try_end_ns = SteadyNs() + (end_ns - SteadyNs()) / (kTries - t);
      if (send(fd, packet.data(), packet.size(), 0) < 0 && errno != ECONNREFUSED) break;
      while (!answered) {
        const int64_t left_ns = try_end_ns - SteadyNs();
        if (left_ns <= 0) break;
        pollfd p{fd, POLLIN, 0};
        const int n = poll(&p, 1, static_cast<int>((left_ns + 999999) / 1000000));
        if (n <= 0) break;
        uint8_t ack[600];
        const ssize_t got = recv(fd, ack, sizeof(ack), 0);
        if (got < 0) {
          // Refused (nobody on the port): this try is lost; wait out its slice, like a timeout.
          const int64_t rest_ns = try_end_ns - SteadyNs();
          if (rest_ns > 0) std::this_thread::sleep_for(std::chrono::nanoseconds(rest_ns));
          break;
        }
        if (got < 8) continue;
        const uint16_t status = static_cast<uint16_t>(ack[0] << 8 | ack[1]);
        const uint16_t ack_command = static_cast<uint16_t>(ack[2] << 8 | ack[3]);
        const uint16_t ack_id = static_cast<uint16_t>(ack[6] << 8 | ack[7]);
        if (ack_command != command + 1 || ack_id != id) continue;  // a late answer to a try
        answered = status == 0;
        if (answered && ack_data != nullptr) ack_data->assign(ack + 8, ack + got);
        if (!answered) break;
      }
    }
  }
  close(fd);
  return answered;
}

// What a probe of a camera found.
enum class Liveness {
  kSilent,       // no answer to GVCP
  kAnswers,      // answers (discovery)
  kOurs,         // answers, and its ControlChannelPrivilege has control taken (by us)
  kNotControlled,  // answers, but nobody has control of it: it restarted (a power cycle)
};

// Does the camera answer GVCP? With check_control, also: has someone (us) control of it? (A
// read of CCP, as the heartbeat does; the discovery probe changes nothing on the camera.)
Liveness Probe(const std::string& address, int timeout_ms, bool check_control) {
  std::vector<uint8_t> ack;
  if (!check_control) {
    return GvcpProbe(address, kGvcpDiscoveryCmd, {}, timeout_ms, &ack) ? Liveness::kAnswers
                                                                     : Liveness::kSilent;
  }
  const uint32_t r = kGvcpControlChannelPrivilege;
  const std::vector<uint8_t> data = {static_cast<uint8_t>(r >> 24), static_cast<uint8_t>(r >> 16),
                                     static_cast<uint8_t>(r >> 8), static_cast<uint8_t>(r)};
  if (!GvcpProbe(address, kGvcpReadRegisterCmd, data, timeout_ms, &ack)) return Liveness::kSilent;
  if (ack.size() < 4) return Liveness::kAnswers;
  const uint32_t ccp = uint32_t{ack[0]} << 24 | uint32_t{ack[1]} << 16 | uint32_t{ack[2]} << 8 |
                       uint32_t{ack[3]};
  return (ccp & kCcpControlBits) != 0 ? Liveness::kOurs : Liveness::kNotControlled;
}

// The stream's nonzero Aravis counters ("n_completed_buffers 12, n_ignored_packets 40, ..."),
// to tell on a "lost" event where the frames went (ignored as late, underruns, timeouts).
std::string StreamCounters(ArvStream* stream) {
  if (stream == nullptr) return "no stream";
  std::ostringstream os;
  const guint n = arv_stream_get_n_infos(stream);
  for (guint i = 0; i < n; ++i) {
    if (arv_stream_get_info_type(stream, i) != G_TYPE_UINT64) continue;
    const uint64_t v = arv_stream_get_info_uint64(stream, i);
    if (v == 0) continue;
    if (os.tellp() > 0) os << ", ";
    os << arv_stream_get_info_name(stream, i) << " " << v;
  }
  if (ARV_IS_GV_STREAM(stream)) {
    os << (os.tellp() > 0 ? "; " : "") << "port " << arv_gv_stream_get_port(ARV_GV_STREAM(stream));
  }
  return os.str();
}

// Sets the receive buffer of this process's UDP socket bound to `port` (an Aravis stream's, which
// Aravis itself sizes only when its first frame has begun: too late for that frame's burst).
// False when there is none.
bool SetUdpReceiveBuffer(uint16_t port, int bytes) {
  DIR* dir = opendir("/proc/self/fd");
  if (dir == nullptr) return false;
  bool done = false;
  while (dirent* e = readdir(dir)) {
    char* end = nullptr;
    const long fd = std::strtol(e->d_name, &end, 10);
    if (end == e->d_name || *end != '\0' || fd == dirfd(dir)) continue;
    sockaddr_in a{};
    socklen_t n = sizeof(a);
    int type = 0;
    socklen_t tn = sizeof(type);
    if (getsockname(static_cast<int>(fd), reinterpret_cast<sockaddr*>(&a), &n) != 0 ||
        a.sin_family != AF_INET || ntohs(a.sin_port) != port ||
        getsockopt(static_cast<int>(fd), SOL_SOCKET, SO_TYPE, &type, &tn) != 0 ||
        type != SOCK_DGRAM) {
      continue;
    }
    // SO_RCVBUFFORCE (CAP_NET_ADMIN, e.g. root) is not capped by net.core.rmem_max (Debian's
    // default 208 kB is less than one frame's burst); SO_RCVBUF, capped, otherwise.
    done = setsockopt(static_cast<int>(fd), SOL_SOCKET, SO_RCVBUFFORCE, &bytes, sizeof(bytes)) ==
               0 ||
           setsockopt(static_cast<int>(fd), SOL_SOCKET, SO_RCVBUF, &bytes, sizeof(bytes)) == 0;
    break;
  }
  closedir(dir);
  return done;
}

std::string Ms(double seconds) {
  std::ostringstream os;
  os.setf(std::ios::fixed);
  os.precision(0);
  os << seconds * 1e3 << " ms";
  return os.str();
}

// The address (or Aravis device id) of the camera with this DeviceSerialNumber, found by GigE
// Vision discovery (a broadcast on every interface: callers allow it only inside a private
// network namespace); "" when none answers. Aravis matches its own ids, not bare serials.
std::string FindBySerial(const std::string& serial) {
  static std::mutex discovery_mu;  // Aravis' device list is one global
  std::lock_guard<std::mutex> lock(discovery_mu);
  arv_update_device_list();
  for (unsigned i = 0; i < arv_get_n_devices(); ++i) {
    const char* s = arv_get_device_serial_nbr(i);
    if (s == nullptr || serial != s) continue;
    const char* address = arv_get_device_address(i);
    if (address != nullptr && IsIpv4Address(address)) return address;
    const char* id = arv_get_device_id(i);
    return id != nullptr ? id : "";
  }
  return "";
}

}  // namespace

const char* GigeTriggerName(GigeTrigger trigger) {
  return trigger == GigeTrigger::kSoftware ? "software" : "free";
}

GigeTrigger GigeTriggerFromName(const std::string& name) {
  if (name == "software") return GigeTrigger::kSoftware;
  if (name == "free") return GigeTrigger::kFreeRun;
  throw InputError("", 0, "trigger", "unknown trigger '" + name + "' (software or free)");
}

bool GigeSourceOptions::Check(std::string* error) const {
  if (cameras.empty()) {
    *error = "cameras: none given";
  } else if (!names.empty() && names.size() != cameras.size()) {
    *error = "names: " + std::to_string(names.size()) + " names for " +
             std::to_string(cameras.size()) + " cameras";
  } else if (!(fps >= 0.0 && fps <= 10000.0)) {
    *error = "fps: must be in [0, 10000] Hz";
  } else if (!pixel_format.empty() && pixel_format != "Mono8" && pixel_format != "BayerRG8" &&
             pixel_format != "RGB8") {
    *error = "pixel_format: '" + pixel_format + "' is not Mono8, BayerRG8 or RGB8";
  } else if (width < 0 || height < 0) {
    *error = "width/height: negative";
  } else if (packet_size != 0 && (packet_size < 576 || packet_size > 65000)) {
    *error = "packet_size: must be 0 (camera's) or in [576, 65000] bytes";
  } else if (n_buffers < 2) {
    *error = "n_buffers: at least 2";
  } else if (packet_timeout_ms <= 0 || frame_retention_ms <= 0) {
    *error = "packet_timeout_ms/frame_retention_ms: must be positive";
  } else if (frame_timeout_ms <= 0) {
    *error = "frame_timeout_ms: must be positive";
  } else if (reconnect_interval_ms <= 0) {
    *error = "reconnect_interval_ms: must be positive";
  } else if (probe_timeout_ms <= 0) {
    *error = "probe_timeout_ms: must be positive";
  } else if (reconnect_after_missing < 0) {
    *error = "reconnect_after_missing: negative";
  } else if (max_sets < 0) {
    *error = "max_sets: negative";
  } else if (queue_sets < 0) {
    *error = "queue_sets: negative";
  } else if (consumer_sets < 0) {
    *error = "consumer_sets: negative";
  } else if (realtime_priority < 0 || realtime_priority > 99) {
    *error = "realtime_priority: must be in [0, 99] (0: normal priority)";
  } else if (!(trigger_grid_hz >= 0.0 && trigger_grid_hz <= 10000.0)) {
    *error = "trigger_grid_hz: must be in [0, 10000] Hz";
  } else if (trigger_grid_hz > 0.0 && fps > trigger_grid_hz) {
    *error = "trigger_grid_hz: below fps (the grid cannot serve more sets than it has instants)";
  } else if (trigger_grid_hz > 0.0 &&
             !(trigger_grid_lead_ms >= 0.0 && trigger_grid_lead_ms * 1e-3 < 1.0 / trigger_grid_hz)) {
    *error = "trigger_grid_lead_ms: must be in [0, one grid period)";
  } else {
    for (const std::string& id : cameras) {
      if (!IsIpv4Address(id) && !allow_discovery) {
        *error = "cameras: '" + id +
                 "' is not an IPv4 address; opening by serial needs GigE Vision discovery, a "
                 "broadcast on every interface (allow it only inside a private network namespace)";
        return false;
      }
    }
    return true;
  }
  return false;
}

struct GigeFrameSource::Impl {
  struct Worker {
    Impl* src = nullptr;
    int index = 0;
    std::string id;
    std::string name;
    std::string address;  // IPv4 address the camera was last opened at ("" before, for a serial)
    // Owned by the worker thread (and by the constructor before the thread starts).
    ArvCamera* camera = nullptr;
    ArvStream* stream = nullptr;
    gulong control_lost_handler = 0;
    std::atomic<bool> control_lost{false};
    int64_t next_reconnect_ns = 0;
    int missing_in_a_row = 0;  // consecutive sets triggered in time that got no frame
    uint64_t base_resend_requests = 0, base_resent = 0, base_missing_packets = 0;
    // The zero-copy frame pool of the current stream (owned by the worker thread): each slot's
    // memory is a cv::Mat (block) that an ArvBuffer wraps (arv_buffer_new_full) and that the
    // buffer keeps a reference to (its user data); a delivered Frame's image is a view of the
    // block, sharing its reference count. So a block's count is 2 exactly when only the pool and
    // its buffer refer to it, and only then does the buffer go back to the stream.
    struct Slot {
      cv::Mat block;               // 1 x payload bytes
      ArvBuffer* buffer = nullptr;  // ours while !in_stream, the stream's while in_stream
      bool in_stream = false;
    };
    std::vector<Slot> slots;
    size_t payload = 0;
    bool pool_dry = false;  // the last capture found every buffer held (for the timeline)
    double trigger_ms = 0;  // the last TriggerSoftware round trip; guarded by Impl::mu
    // Guarded by Impl::mu.
    int64_t requested = -1;     // newest set asked for
    bool busy = false;          // working on a request (maybe one of a closed set)
    bool in_time = false;       // `requested` was issued while this worker was idle
    bool answering = true;      // the last request got a frame (complete or not)
    int64_t result_set = -1;    // set of `result`
    Frame result;
    GigeCameraStats stats;
    std::thread thread;
  };

  GigeSourceOptions options;
  std::vector<std::unique_ptr<Worker>> workers;
  mutable std::mutex mu;
  std::condition_variable work_cv;   // workers wait for a request
  std::condition_variable done_cv;   // Next() waits for answers
  bool stop = false;
  std::atomic<bool> stop_requested{false};
  int64_t current_set = -1;  // the open set, -1 between sets
  int64_t next_index = 0;
  int64_t schedule_start_ns = 0;
  std::atomic<int64_t> late_sets{0};  // sets asked for more than half a period after they were due
  std::atomic<int64_t> dropped_sets{0};  // queue mode: sets not triggered, the queue being full
  // Queue mode (queue_sets > 0 and fps > 0): the capture thread and its sets.
  std::unique_ptr<BoundedQueue<FrameSet>> queue;
  std::thread capture;
  std::mutex stop_mu;
  std::condition_variable stop_cv;  // wakes the capture thread's pacing for a stop
  // GigeSourceTiming's samples, ms (guarded by mu; the last kTimingSamples sets).
  static constexpr size_t kTimingSamples = 100000;
  std::vector<double> wake_late_ms, trigger_ms, capture_ms;
  int64_t due_ns = 0;  // the due time of the set being paced (Pace), steady ns
  // Threads tearing lost cameras down (see Disconnect), joined by the destructor.
  std::mutex reaper_mu;
  std::vector<std::thread> reapers;

  // Appends to a camera's timeline (GigeCameraStats::events).
  void Event(Worker* w, const std::string& what) {
    std::lock_guard<std::mutex> lock(mu);
    auto& events = w->stats.events;
    if (events.size() >= 64) events.erase(events.begin());
    events.emplace_back(SteadyNs() * 1e-9, what);
  }

  bool QueueMode() const { return options.queue_sets > 0 && options.fps > 0.0; }

  // The cameras' trigger-check grid period, ns (whole microseconds, as Aravis' fake camera
  // computes it: 1000000 / frequency, truncated); 0 without a grid.
  int64_t GridNs() const {
    if (options.trigger_grid_hz <= 0.0) return 0;
    return static_cast<int64_t>(1e6 / options.trigger_grid_hz) * 1000;
  }
  // The set period, ns: 1 / fps, or with a grid the whole number of grid periods nearest to it.
  int64_t PeriodNs() const {
    const int64_t grid = GridNs();
    if (grid == 0) return static_cast<int64_t>(1e9 / options.fps);
    return grid * std::max<int64_t>(1, std::llround(options.trigger_grid_hz / options.fps));
  }
  // With a grid: the steady time nearest to t_ns that is trigger_grid_lead_ms before a grid
  // instant of the real-time clock (the grid's clock); t_ns itself without one.
  int64_t SnapToGrid(int64_t t_ns) const {
    const int64_t grid = GridNs();
    if (grid == 0) return t_ns;
    const int64_t real_minus_steady =
        std::chrono::duration_cast<std::chrono::nanoseconds>(
            std::chrono::system_clock::now().time_since_epoch())
            .count() -
        SteadyNs();
    const int64_t lead = static_cast<int64_t>(options.trigger_grid_lead_ms * 1e6);
    const int64_t real = t_ns + real_minus_steady + lead;
    const int64_t instant = (real + grid / 2) / grid * grid;
    return instant - lead - real_minus_steady;
  }

  // Waits until set `index` is due (fps > 0), counting it late when it is asked for more than
  // half a period after that; false when a stop was requested meanwhile.
  bool Pace(int64_t index) {
    if (options.fps <= 0.0) return true;
    const int64_t period_ns = PeriodNs();
    const int64_t now = SteadyNs();
    if (index > 0 && now - (schedule_start_ns + index * period_ns) > period_ns / 2) ++late_sets;
    if (index == 0 || now - (schedule_start_ns + (index - 1) * period_ns) > 2 * period_ns) {
      // First set, or fell behind by more than a period: restart the schedule from now (with a
      // grid, from its next instant).
      schedule_start_ns = now - index * period_ns;
      if (GridNs() > 0) {
        int64_t due = SnapToGrid(now);
        if (due < now) due += GridNs();
        schedule_start_ns = due - index * period_ns;
      }
    }
    // Follows the grid's (real-time) clock should it drift from the steady one.
    schedule_start_ns += SnapToGrid(schedule_start_ns + index * period_ns) -
                         (schedule_start_ns + index * period_ns);
    int64_t due = schedule_start_ns + index * period_ns;
    if (GridNs() > 0 && due + static_cast<int64_t>(options.trigger_grid_lead_ms * 1e6) < now) {
      // The grid's look for this set has passed: a trigger now would wait for the next look
      // anyway, and the set after it would be asked for late again. Trigger a lead before that
      // next look instead, so that the schedule stays locked (the lateness is counted above).
      due = SnapToGrid(now);
      while (due < now) due += GridNs();
      schedule_start_ns = due - index * period_ns;
    }
    due_ns = due;
    if (due <= now) return !stop_requested;
    std::unique_lock<std::mutex> lock(stop_mu);
    stop_cv.wait_for(lock, std::chrono::nanoseconds(due - now),
                     [&] { return stop_requested.load(); });
    return !stop_requested;
  }

  void CaptureLoop() {
    SetCurrentThreadRealtimeOrWarn(options.realtime_priority, "gige-source");
    for (int64_t index = 0; options.max_sets == 0 || index < options.max_sets; ++index) {
      if (!Pace(index)) break;
      // Single producer: the queue cannot fill between this test and the push.
      if (queue->size() >= queue->capacity()) {
        ++dropped_sets;  // the consumer is still behind by a whole queue: this set is lost
        continue;
      }
      FrameSet set;
      CaptureSet(index, &set);
      if (!queue->Push(std::move(set))) break;
    }
    queue->Close();
  }

  // Triggers every free worker for set `index` and collects the frames (missing after the
  // set's deadline).
  void CaptureSet(int64_t index, FrameSet* set);
  // The per-camera frame counters (ok, incomplete, missing, errors) of a delivered set; mu held.
  void CountDeliveredLocked(const FrameSet& set);

  static void OnControlLost(ArvGvDevice* device, gpointer data) {
    static_cast<Worker*>(data)->control_lost = true;
  }

  // Opens, configures and starts one camera; on failure returns the reason and leaves the
  // worker disconnected.
  std::string Connect(Worker* w) {
    GError* error = nullptr;
    std::string target = w->id;
    if (!IsIpv4Address(target)) {
      target = FindBySerial(w->id);
      if (target.empty()) return "no camera with serial number " + w->id + " answers discovery";
    }
    if (IsIpv4Address(target)) w->address = target;
    ArvCamera* camera = arv_camera_new(target.c_str(), &error);
    if (camera == nullptr || error != nullptr) {
      std::string why = TakeError(&error);
      if (camera != nullptr) g_object_unref(camera);
      return "cannot open: " + (why.empty() ? std::string("no answer") : why);
    }
    auto fail = [&](const std::string& what) {
      std::string why = TakeError(&error);
      g_object_unref(camera);
      return what + ": " + why;
    };
    if (!options.pixel_format.empty()) {
      arv_camera_set_pixel_format_from_string(camera, options.pixel_format.c_str(), &error);
      if (error != nullptr) return fail("PixelFormat " + options.pixel_format);
    }
    if (options.width > 0) {
      arv_camera_set_integer(camera, "Width", options.width, &error);
      if (error != nullptr) return fail("Width");
    }
    if (options.height > 0) {
      arv_camera_set_integer(camera, "Height", options.height, &error);
      if (error != nullptr) return fail("Height");
    }
    if (options.exposure_us > 0.0) {
      arv_camera_set_exposure_time(camera, options.exposure_us, &error);
      if (error != nullptr) return fail("ExposureTime");
    }
    if (options.packet_size > 0 && arv_camera_is_gv_device(camera)) {
      arv_camera_gv_set_packet_size(camera, options.packet_size, &error);
      if (error != nullptr) return fail("GevSCPSPacketSize");
    }
    arv_camera_set_acquisition_mode(camera, ARV_ACQUISITION_MODE_CONTINUOUS, &error);
    if (error != nullptr) return fail("AcquisitionMode");
    if (options.trigger == GigeTrigger::kSoftware) {
      arv_camera_set_trigger(camera, "Software", &error);
      if (error != nullptr) return fail("TriggerMode/TriggerSource Software");
    } else {
      arv_camera_clear_triggers(camera, &error);
      if (error != nullptr) return fail("TriggerMode Off");
      if (options.fps > 0.0 && arv_camera_is_frame_rate_available(camera, nullptr)) {
        arv_camera_set_frame_rate(camera, options.fps, &error);
        if (error != nullptr) return fail("AcquisitionFrameRate");
      }
    }
    std::string name;
    if (options.names.empty()) {
      const char* serial = arv_camera_get_device_serial_number(camera, &error);
      if (error != nullptr || serial == nullptr) return fail("DeviceSerialNumber");
      name = serial;
    } else {
      name = options.names[w->index];
    }
    const guint payload = arv_camera_get_payload(camera, &error);
    if (error != nullptr || payload == 0) return fail("PayloadSize");
    if (arv_camera_is_gv_device(camera)) {
      // Before the stream exists (GigeSourceOptions::packet_socket says why).
      arv_gv_device_set_stream_options(
          ARV_GV_DEVICE(arv_camera_get_device(camera)),
          options.packet_socket ? ARV_GV_STREAM_OPTION_NONE
                                : ARV_GV_STREAM_OPTION_PACKET_SOCKET_DISABLED);
    }
    ArvStream* stream = arv_camera_create_stream(
        camera, options.realtime_priority > 0 ? &Impl::OnStreamEvent : nullptr, this, &error);
    if (stream == nullptr || error != nullptr) {
      if (stream != nullptr) g_object_unref(stream);
      return fail("stream");
    }
    if (ARV_IS_GV_STREAM(stream)) {
      g_object_set(stream, "packet-resend",
                   options.packet_resend ? ARV_GV_STREAM_PACKET_RESEND_ALWAYS
                                         : ARV_GV_STREAM_PACKET_RESEND_NEVER,
                   "packet-timeout", static_cast<guint>(options.packet_timeout_ms * 1000),
                   "frame-retention", static_cast<guint>(options.frame_retention_ms * 1000),
                   nullptr);
      if (!options.packet_socket) {
        // The UDP socket must hold a whole frame's burst: Aravis sizes it only once the first
        // frame has begun, and the system's default (~208 kB) is a few of the 20 datagrams of a
        // 1292 x 964 frame at 65000-byte packets (set 0 came incomplete under load). Four
        // frames' worth, sized here once (SetUdpReceiveBuffer: not capped by net.core.rmem_max
        // when we may force it); FIXED with size 0 makes Aravis leave the socket alone, instead
        // of re-sizing it, capped, at the first frame. Only when ours failed does Aravis size it.
        const gint size = static_cast<gint>(
            std::min<guint64>(std::max<guint64>(guint64{4} * payload, 1 << 20), 1 << 28));
        const bool sized = SetUdpReceiveBuffer(arv_gv_stream_get_port(ARV_GV_STREAM(stream)), size);
        g_object_set(stream, "socket-buffer", ARV_GV_STREAM_SOCKET_BUFFER_FIXED,
                     "socket-buffer-size", sized ? 0 : size, nullptr);
      }
    }
    w->slots.clear();
    w->payload = payload;
    w->pool_dry = false;
    // The whole pool now, its pages touched: allocated (and faulted in) while the tracker runs,
    // 1.25 MB blocks cost the receive threads or the workers about what the copy did
    // (benchmarks/README.md, Session 8: zc8).
    while (AddSlot(w, stream)) {
    }
    ArvDevice* device = arv_camera_get_device(camera);
    w->control_lost = false;
    w->control_lost_handler =
        g_signal_connect(device, "control-lost", G_CALLBACK(&Impl::OnControlLost), w);
    arv_camera_start_acquisition(camera, &error);
    if (error != nullptr) {
      g_signal_handler_disconnect(device, w->control_lost_handler);
      g_object_unref(stream);
      return fail("AcquisitionStart");
    }
    w->camera = camera;
    w->stream = stream;
    std::lock_guard<std::mutex> lock(mu);
    w->name = name;
    w->stats.name = name;
    w->stats.connected = true;
    w->stats.pool_buffers = static_cast<int>(w->slots.size());
    return "";
  }

  // Aravis' stream thread, at its start: real-time priority (options.realtime_priority > 0).
  static void OnStreamEvent(void* data, ArvStreamCallbackType type, ArvBuffer*) {
    if (type != ARV_STREAM_CALLBACK_TYPE_INIT) return;
    SetCurrentThreadRealtimeOrWarn(static_cast<Impl*>(data)->options.realtime_priority,
                                   "gige-source");
  }

  // The most frame buffers a camera's pool holds: the stream's own, the queued sets', the
  // consumer's and the set being collected.
  size_t MaxSlots() const {
    return static_cast<size_t>(options.n_buffers + std::max(0, options.queue_sets) +
                               options.consumer_sets + 1);
  }

  static void ReleaseBlock(gpointer data) { delete static_cast<cv::Mat*>(data); }

  // A new pool buffer, given to `stream`; false when the pool is at its size.
  bool AddSlot(Worker* w, ArvStream* stream) {
    if (w->slots.size() >= MaxSlots()) return false;
    Worker::Slot slot;
    slot.block.create(1, static_cast<int>(w->payload), CV_8UC1);
    // Its pages faulted in and zeroed here, not by Aravis' receive thread while a frame's
    // packets arrive (it then lost packets: gige_source_test's LostPackets missed frames).
    std::memset(slot.block.data, 0, w->payload);
    slot.buffer = arv_buffer_new_full(w->payload, slot.block.data, new cv::Mat(slot.block),
                                      &Impl::ReleaseBlock);
    slot.in_stream = true;
    arv_stream_push_buffer(stream, slot.buffer);
    w->slots.push_back(std::move(slot));
    return true;
  }

  // Gives the stream back every pool buffer no Frame refers to any more (the pool is allocated
  // whole at connection; the top-up below is for a pool that was not). Returns the buffers the
  // stream now has.
  int RecycleSlots(Worker* w) {
    int in_stream = 0;
    for (Worker::Slot& slot : w->slots) {
      if (!slot.in_stream && __atomic_load_n(&slot.block.u->refcount, __ATOMIC_ACQUIRE) == 2) {
        arv_stream_push_buffer(w->stream, slot.buffer);
        slot.in_stream = true;
      }
      in_stream += slot.in_stream ? 1 : 0;
    }
    const size_t before = w->slots.size();
    while (in_stream < options.n_buffers && AddSlot(w, w->stream)) ++in_stream;
    if (w->slots.size() != before) {
      std::lock_guard<std::mutex> lock(mu);
      w->stats.pool_buffers = static_cast<int>(w->slots.size());
    }
    return in_stream;
  }

  // The stream is gone (or going, on a reaper thread, which releases the buffers it holds): the
  // buffers out of it are released here. Frames still holding a block keep it alive.
  static void ReleaseSlots(Worker* w) {
    for (Worker::Slot& slot : w->slots) {
      if (!slot.in_stream) g_object_unref(slot.buffer);
    }
    w->slots.clear();
  }

  // Stream counters (this stream plus the ones before it).
  void UpdateStreamStats(Worker* w) {
    uint64_t resent = 0, missing = 0, requests = 0;
    if (w->stream != nullptr && ARV_IS_GV_STREAM(w->stream)) {
      arv_gv_stream_get_statistics(ARV_GV_STREAM(w->stream), &resent, &missing);
      requests = arv_stream_get_info_uint64_by_name(w->stream, "n_resend_requests");
    }
    std::lock_guard<std::mutex> lock(mu);
    w->stats.resent_packets = w->base_resent + resent;
    w->stats.missing_packets = w->base_missing_packets + missing;
    w->stats.resend_requests = w->base_resend_requests + requests;
  }

  // Tears the camera down. `lost`: it stopped answering, so skip the polite AcquisitionStop, and
  // do it on a thread of its own: Aravis' teardown of a camera that does not answer blocks for
  // its GVCP timeouts (the heartbeat thread's join waits for its pending read, the release of
  // ControlChannelPrivilege for its own 2.5 s), which must not delay the worker's probes and
  // reconnection. The old connection cannot disturb the new one: a camera ignores writes from
  // anyone but its controller (the release included), and a camera that restarted has none
  // until the new connection takes control.
  void Disconnect(Worker* w, bool lost, const std::string& why, bool polite = true) {
    if (w->camera == nullptr) return;
    if (lost) Event(w, "lost: " + why + " [" + StreamCounters(w->stream) + "]");
    UpdateStreamStats(w);
    {
      std::lock_guard<std::mutex> lock(mu);
      w->base_resent = w->stats.resent_packets;
      w->base_missing_packets = w->stats.missing_packets;
      w->base_resend_requests = w->stats.resend_requests;
      w->stats.connected = false;
      if (lost) {
        ++w->stats.disconnects;
        w->stats.last_error = why;
      }
    }
    ArvDevice* device = arv_camera_get_device(w->camera);
    if (w->control_lost_handler != 0) g_signal_handler_disconnect(device, w->control_lost_handler);
    w->control_lost_handler = 0;
    ArvCamera* camera = nullptr;
    ArvStream* stream = nullptr;
    std::swap(camera, w->camera);
    std::swap(stream, w->stream);
    ReleaseSlots(w);
    if (lost) {
      // The first probe at the next set: it costs a datagram, not Aravis' timeouts.
      w->next_reconnect_ns = SteadyNs();
      std::lock_guard<std::mutex> lock(reaper_mu);
      reapers.emplace_back([this, w, camera, stream] {
        const int64_t t0 = SteadyNs();
        if (stream != nullptr) g_object_unref(stream);
        g_object_unref(camera);
        Event(w, "old connection closed in " + Ms((SteadyNs() - t0) * 1e-9));
      });
      return;
    }
    if (polite) arv_camera_stop_acquisition(camera, nullptr);
    if (stream != nullptr) g_object_unref(stream);
    g_object_unref(camera);
    w->next_reconnect_ns = SteadyNs() + int64_t{options.reconnect_interval_ms} * 1000000;
  }

  // Makes a complete buffer of pool slot `slot` the frame's image, without a copy: a view of the
  // slot's block (sharing its reference count). False when the buffer holds no image we serve.
  static bool TakeImage(ArvBuffer* buffer, const Worker::Slot& slot, Frame* frame) {
    size_t size = 0;
    const void* data = arv_buffer_get_image_data(buffer, &size);
    const int w = arv_buffer_get_image_width(buffer);
    const int h = arv_buffer_get_image_height(buffer);
    const ArvPixelFormat pf = arv_buffer_get_image_pixel_format(buffer);
    int type = CV_8UC1;
    if (pf == ARV_PIXEL_FORMAT_MONO_8) {
      frame->format = PixelFormat::kMono8;
    } else if (pf == ARV_PIXEL_FORMAT_BAYER_RG_8) {
      frame->format = PixelFormat::kBayerRg8;
    } else if (pf == ARV_PIXEL_FORMAT_RGB_8_PACKED) {
      frame->format = PixelFormat::kRgb8;
      type = CV_8UC3;
    } else {
      return false;
    }
    const size_t need = static_cast<size_t>(w) * h * CV_MAT_CN(type);
    if (data == nullptr || w <= 0 || h <= 0 || size < need) return false;
    const ptrdiff_t offset = static_cast<const uint8_t*>(data) - slot.block.data;
    if (offset < 0 || static_cast<size_t>(offset) + need > slot.block.total()) return false;
    frame->image = slot.block.colRange(static_cast<int>(offset), static_cast<int>(offset + need))
                       .reshape(CV_MAT_CN(type), h);
    return true;
  }

  Worker::Slot* FindSlot(Worker* w, ArvBuffer* buffer) {
    for (Worker::Slot& slot : w->slots) {
      if (slot.buffer == buffer) return &slot;
    }
    return nullptr;
  }

  // Triggers the camera (in software mode) and waits for its frame until deadline_ns.
  Frame Capture(Worker* w, int64_t deadline_ns, int64_t* stale) {
    Frame f;
    f.status = FrameStatus::kMissing;
    // Frames still queued belong to earlier sets that were closed without them.
    while (ArvBuffer* old = arv_stream_try_pop_buffer(w->stream)) {
      ++*stale;
      arv_stream_push_buffer(w->stream, old);
    }
    if (RecycleSlots(w) == 0) {
      // Every frame buffer is held by delivered Frames: a trigger now would have its frame
      // dropped by Aravis (or, with a buffer taken back, overwrite a Frame's image). Not
      // triggered; not a camera fault (missing_in_a_row unchanged).
      if (!w->pool_dry) {
        Event(w, "no free frame buffer: all " + std::to_string(w->slots.size()) +
                     " held by delivered frames (consumer_sets " +
                     std::to_string(options.consumer_sets) + "); not triggered");
      }
      w->pool_dry = true;
      std::lock_guard<std::mutex> lock(mu);
      ++w->stats.no_buffer;
      return f;
    }
    if (w->pool_dry) Event(w, "frame buffers free again");
    w->pool_dry = false;
    const uint64_t request_real_ns = static_cast<uint64_t>(g_get_real_time()) * 1000;
    if (options.trigger == GigeTrigger::kSoftware) {
      GError* error = nullptr;
      const int64_t t0 = SteadyNs();
      arv_camera_software_trigger(w->camera, &error);
      const double took_s = (SteadyNs() - t0) * 1e-9;
      {
        std::lock_guard<std::mutex> lock(mu);
        w->trigger_ms = took_s * 1e3;
      }
      // Aravis retries an unanswered GVCP command every 500 ms: a trigger that took that long
      // waited for a camera that did not answer (and may have come back since).
      if (took_s > 0.4) Event(w, "TriggerSoftware took " + Ms(took_s));
      if (error != nullptr) {
        Disconnect(w, true, "TriggerSoftware: " + TakeError(&error));
        f.status = FrameStatus::kError;
        return f;
      }
    }
    while (true) {
      const int64_t remaining_ns = deadline_ns - SteadyNs();
      if (remaining_ns <= 0) break;
      ArvBuffer* buffer = arv_stream_timeout_pop_buffer(w->stream, remaining_ns / 1000 + 1);
      if (buffer == nullptr) break;
      // A frame whose first packet came before the request is an old one.
      if (arv_buffer_get_system_timestamp(buffer) < request_real_ns) {
        ++*stale;
        arv_stream_push_buffer(w->stream, buffer);
        continue;
      }
      f.frame_id = static_cast<int64_t>(arv_buffer_get_frame_id(buffer));
      f.t_ns = static_cast<int64_t>(arv_buffer_get_timestamp(buffer));
      f.received_t_ns = SteadyNs();
      Worker::Slot* slot = FindSlot(w, buffer);
      if (slot != nullptr && arv_buffer_get_status(buffer) == ARV_BUFFER_STATUS_SUCCESS &&
          TakeImage(buffer, *slot, &f)) {
        f.status = FrameStatus::kOk;
        slot->in_stream = false;  // the Frame has it now; back to the stream when released
        RecycleSlots(w);          // the stream gets a free buffer in its place at once
      } else {
        f.status = FrameStatus::kIncomplete;
        f.image.release();
        arv_stream_push_buffer(w->stream, buffer);
      }
      break;
    }
    if (w->control_lost) {
      Disconnect(w, true, "control lost (no heartbeat answer)");
    } else if (f.status == FrameStatus::kMissing && !w->address.empty()) {
      // No frame: is the camera still there, and still ours? A camera that restarted (power
      // cycle) answers GVCP but has no controller, and its triggered frames never come; the
      // heartbeat would say so only within its period plus its retries (1 to 5 s).
      const Liveness l = Probe(w->address, options.probe_timeout_ms, /*check_control=*/true);
      if (l == Liveness::kSilent) {
        Disconnect(w, true, "no frame, and no answer to a GVCP probe");
      } else if (l == Liveness::kNotControlled) {
        Disconnect(w, true, "no frame, and the camera has no controller (it restarted)");
      }
    }
    w->missing_in_a_row = f.status == FrameStatus::kMissing ? w->missing_in_a_row + 1 : 0;
    if (w->camera != nullptr && options.reconnect_after_missing > 0 &&
        w->missing_in_a_row >= options.reconnect_after_missing) {
      // The camera answers as ours: stop its acquisition before leaving it. Otherwise its
      // AcquisitionStart stays set across controllers, and Aravis' fake camera restarts its
      // stream as soon as the next host takes control, to the stream destination registers of
      // that moment (the old host's, or port 0 written by the old stream's teardown), before the
      // new host writes its own; it keeps that destination until acquisition stops (frames
      // filled, none received: tracker_fault_test, CAM1's second reconnection).
      arv_camera_stop_acquisition(w->camera, nullptr);
      Disconnect(w, true,
                 "no frame in " + std::to_string(w->missing_in_a_row) +
                     " sets in a row, although it answers GVCP as ours");
    }
    if (w->camera == nullptr) w->missing_in_a_row = 0;
    return f;
  }

  // One reconnection attempt of a lost camera: a probe, and only when the camera answers it, the
  // Aravis connection (which, on a camera that does not answer, would block for its GVCP
  // timeouts and could straddle the camera's return).
  void Reconnect(Worker* w) {
    const int64_t t0 = SteadyNs();
    const int64_t interval_ns = int64_t{options.reconnect_interval_ms} * 1000000;
    if (!w->address.empty()) {
      if (Probe(w->address, options.probe_timeout_ms, /*check_control=*/false) ==
          Liveness::kSilent) {
        std::lock_guard<std::mutex> lock(mu);
        w->next_reconnect_ns = t0 + interval_ns;
        w->stats.last_error = "no answer to a GVCP probe";
        return;
      }
      Event(w, "answers a GVCP probe");
    }
    const std::string why = Connect(w);
    const double took_s = (SteadyNs() - t0) * 1e-9;
    Event(w, why.empty() ? "reconnected in " + Ms(took_s) + " [" + StreamCounters(w->stream) + "]"
                         : "reconnection failed in " + Ms(took_s) + ": " + why);
    std::lock_guard<std::mutex> lock(mu);
    if (why.empty()) {
      ++w->stats.reconnects;
    } else {
      w->next_reconnect_ns = SteadyNs() + interval_ns;
      w->stats.last_error = why;
    }
  }

  void WorkerLoop(Worker* w) {
    SetCurrentThreadRealtimeOrWarn(options.realtime_priority, "gige-source");
    int64_t handled = -1;
    while (true) {
      int64_t set = 0;
      int64_t deadline_ns = 0;
      bool in_time = false;
      {
        std::unique_lock<std::mutex> lock(mu);
        work_cv.wait(lock, [&] { return stop || w->requested > handled; });
        if (stop) break;
        set = w->requested;
        deadline_ns = set_deadline_ns;
        handled = set;
        in_time = w->in_time && set == current_set;
        w->busy = true;
      }
      Frame f;
      f.status = FrameStatus::kMissing;
      int64_t stale = 0;
      if (!in_time) {
        // A set requested while this worker was busy: its trigger would reach the camera late,
        // out of step with the others' (a frame of another scene time). Skip to the next set.
      } else if (w->camera != nullptr) {
        f = Capture(w, deadline_ns, &stale);
      } else if (SteadyNs() >= w->next_reconnect_ns) {
        // This set's slot stays missing, and is handed in now, so that the set does not wait
        // for the probe or the reconnection; the trigger of the next set reaches this camera at
        // the same time as the others', so that it joins their scene time (not one set late).
        {
          std::lock_guard<std::mutex> lock(mu);
          if (set == current_set) {
            w->result = f;
            w->result.camera = w->name;
            w->result_set = set;
            done_cv.notify_all();
          }
        }
        Reconnect(w);
      }
      UpdateStreamStats(w);
      std::lock_guard<std::mutex> lock(mu);
      w->busy = false;
      f.camera = w->name;
      w->stats.stale += stale;
      if (set == current_set && w->result_set != set) {
        w->result = std::move(f);
        w->result_set = set;
        done_cv.notify_all();
      } else if (f.status == FrameStatus::kOk || f.status == FrameStatus::kIncomplete) {
        ++w->stats.stale;
      }
      w->answering = f.status == FrameStatus::kOk || f.status == FrameStatus::kIncomplete;
    }
    // Each worker closes its own camera, so that cameras that stopped answering (every GVCP
    // command then waits for its timeouts) are closed in parallel. A camera whose last request
    // got no frame is not asked to stop acquiring.
    Disconnect(w, false, "", /*polite=*/w->answering);
  }

  int64_t set_deadline_ns = 0;  // guarded by mu
};

GigeFrameSource::GigeFrameSource(const GigeSourceOptions& options) : impl_(new Impl) {
  std::string error;
  if (!options.Check(&error)) throw InputError("", 0, error.substr(0, error.find(':')), error);
  Impl& m = *impl_;
  m.options = options;
  for (size_t i = 0; i < options.cameras.size(); ++i) {
    auto w = std::make_unique<Impl::Worker>();
    w->src = &m;
    w->index = static_cast<int>(i);
    w->id = options.cameras[i];
    w->stats.id = w->id;
    if (IsIpv4Address(w->id)) w->address = w->id;
    m.workers.push_back(std::move(w));
  }
  for (auto& w : m.workers) {
    const std::string why = m.Connect(w.get());
    if (!why.empty()) {
      for (auto& other : m.workers) m.Disconnect(other.get(), false, "");
      throw InputError("", 0, "camera", "GigE camera " + w->id + ": " + why);
    }
  }
  for (auto& w : m.workers) {
    Impl::Worker* raw = w.get();
    w->thread = std::thread([&m, raw] { m.WorkerLoop(raw); });
  }
  if (m.QueueMode()) {
    m.queue = std::make_unique<BoundedQueue<FrameSet>>(static_cast<size_t>(options.queue_sets));
    m.capture = std::thread([&m] { m.CaptureLoop(); });
  }
}

GigeFrameSource::~GigeFrameSource() {
  Impl& m = *impl_;
  if (m.capture.joinable()) {
    RequestStop();
    m.queue->Close();
    m.capture.join();
  }
  {
    std::lock_guard<std::mutex> lock(m.mu);
    m.stop = true;
  }
  m.work_cv.notify_all();
  for (auto& w : m.workers) {
    if (w->thread.joinable()) w->thread.join();
  }
  std::lock_guard<std::mutex> lock(m.reaper_mu);
  for (std::thread& t : m.reapers) t.join();
}

std::vector<std::string> GigeFrameSource::CameraNames() const {
  std::lock_guard<std::mutex> lock(impl_->mu);
  std::vector<std::string> names;
  for (const auto& w : impl_->workers) names.push_back(w->name);
  return names;
}

void GigeFrameSource::RequestStop() {
  {
    std::lock_guard<std::mutex> lock(impl_->stop_mu);
    impl_->stop_requested = true;
  }
  impl_->stop_cv.notify_all();
}

bool GigeFrameSource::Next(FrameSet* set) {
  Impl& m = *impl_;
  if (m.stop_requested) return false;
  if (m.QueueMode()) {
    std::optional<FrameSet> queued = m.queue->Pop();
    if (!queued) return false;
    *set = std::move(*queued);
    // Counted when delivered (GigeCameraStats), not when captured: a set still queued when the
    // consumer stops was never seen.
    std::lock_guard<std::mutex> lock(m.mu);
    m.CountDeliveredLocked(*set);
    return true;
  }
  if (m.options.max_sets > 0 && m.next_index >= m.options.max_sets) return false;
  const int64_t index = m.next_index++;
  // The caller (the tracker) was not ready for this set at the served rate: the set is
  // triggered late, i.e. a frame set of the nominal schedule is lost to processing.
  m.Pace(index);
  m.CaptureSet(index, set);
  return true;
}

void GigeFrameSource::Impl::CaptureSet(int64_t index, FrameSet* set) {
  Impl& m = *this;
  set->index = index;
  set->t_ns = g_get_real_time() * 1000;
  set->frames.clear();
  std::unique_lock<std::mutex> lock(m.mu);
  const int64_t start_ns = SteadyNs();
  m.current_set = index;
  m.set_deadline_ns = start_ns + int64_t{m.options.frame_timeout_ms} * 1000000;
  // A worker still busy with an earlier set (blocked on a camera that stopped answering, or
  // reconnecting) is not waited for: its slot is missing unless it answers in time anyway.
  std::vector<const Impl::Worker*> wait_for;
  for (auto& w : m.workers) {
    w->requested = index;
    w->in_time = !w->busy;
    if (w->in_time) wait_for.push_back(w.get());
  }
  m.work_cv.notify_all();
  const auto deadline =
      std::chrono::steady_clock::time_point(std::chrono::nanoseconds(m.set_deadline_ns));
  // A little grace after the deadline for workers already holding their frame.
  m.done_cv.wait_until(lock, deadline + std::chrono::milliseconds(5), [&] {
    for (const Impl::Worker* w : wait_for) {
      if (w->result_set != index) return false;
    }
    return true;
  });
  if (m.options.fps > 0.0 && m.capture_ms.size() < kTimingSamples) {
    double trigger = 0.0;
    for (auto& w : m.workers) {
      if (w->result_set == index) trigger = std::max(trigger, w->trigger_ms);
    }
    m.wake_late_ms.push_back(std::max<int64_t>(0, start_ns - m.due_ns) * 1e-6);
    m.trigger_ms.push_back(trigger);
    m.capture_ms.push_back((SteadyNs() - start_ns) * 1e-6);
  }
  for (auto& w : m.workers) {
    Frame f;
    if (w->result_set == index) {
      f = std::move(w->result);
    } else {
      f.camera = w->name;
      f.status = FrameStatus::kMissing;
    }
    set->frames.push_back(std::move(f));
  }
  m.current_set = -1;
  if (!m.QueueMode()) m.CountDeliveredLocked(*set);
}

void GigeFrameSource::Impl::CountDeliveredLocked(const FrameSet& set) {
  for (size_t k = 0; k < set.frames.size() && k < workers.size(); ++k) {
    GigeCameraStats& stats = workers[k]->stats;
    switch (set.frames[k].status) {
      case FrameStatus::kOk:
        ++stats.ok;
        break;
      case FrameStatus::kIncomplete:
        ++stats.incomplete;
        break;
      case FrameStatus::kMissing:
        ++stats.missing;
        break;
      case FrameStatus::kError:
        ++stats.errors;
        break;
    }
  }
}

int64_t GigeFrameSource::LateSets() const { return impl_->late_sets.load(); }

GigeSourceTiming GigeFrameSource::Timing() const {
  std::lock_guard<std::mutex> lock(impl_->mu);
  GigeSourceTiming t;
  t.sets = static_cast<int64_t>(impl_->capture_ms.size());
  auto pct = [](std::vector<double> v, double* p50, double* p99) {
    if (v.empty()) return;
    std::sort(v.begin(), v.end());
    *p50 = v[v.size() / 2];
    *p99 = v[std::min(v.size() - 1, static_cast<size_t>(0.99 * v.size()))];
  };
  pct(impl_->wake_late_ms, &t.wake_late_p50_ms, &t.wake_late_p99_ms);
  pct(impl_->trigger_ms, &t.trigger_p50_ms, &t.trigger_p99_ms);
  pct(impl_->capture_ms, &t.capture_p50_ms, &t.capture_p99_ms);
  return t;
}

int64_t GigeFrameSource::DroppedSets() const {
  return impl_->QueueMode() ? impl_->dropped_sets.load() : impl_->late_sets.load();
}

std::vector<GigeCameraStats> GigeFrameSource::Stats() const {
  std::lock_guard<std::mutex> lock(impl_->mu);
  std::vector<GigeCameraStats> out;
  for (const auto& w : impl_->workers) out.push_back(w->stats);
  return out;
}

}  // namespace collinear
