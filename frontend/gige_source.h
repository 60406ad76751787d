// GigE Vision frame source (Aravis): synchronized frame sets from several cameras, by software
// trigger broadcast, the way the dissertation synchronised its cameras. Works the same on the
// virtual rig (frontend/virtual_rig.h) and on real cameras.
//
// One worker thread per camera owns its ArvCamera and ArvStream (a pool of buffers, packet
// resend on). Next() paces the sets (Options::fps), asks every worker for set k, and waits until
// all have answered or the set's deadline passed: a late, silent or disconnected camera gets
// FrameStatus::kMissing in its slot and never stalls the others. A worker whose camera stops
// answering (GVCP error, heartbeat lost, or a missing frame after which the camera does not
// answer a GVCP probe or no longer has us as its controller) tears it down and reconnects in its
// own thread, re-applying the configuration. A worker still busy when a set is requested is not
// waited for, and skips that set rather than trigger its camera late (which would give a frame of
// another scene time).
//
// Reconnection, bounded (issue 5 section 4): Aravis 0.8 gives every GVCP command to a camera
// that does not answer 5 tries x 500 ms = 2.5 s (not configurable), serialized with the
// heartbeat's reads, and tears a lost camera down with more of them (the heartbeat thread's
// join, the ControlChannelPrivilege release). Run on the worker, those made the time from "the
// camera answers again" to "back in the sets" depend on where in those 2.5 s windows the camera
// returned (1 to 5+ s; tracker_fault_test failed CI at 52 sets for a 2 s stall). So: a lost
// camera is torn down on a thread of its own (never waited for by the worker), and the worker
// asks whether the camera answers with a GVCP probe of its own (one UDP datagram to the camera's
// address, answered in a millisecond, no answer within probe_timeout_ms = not back yet) before
// every Aravis reconnection, so that arv_camera_new is only called on a camera that answers and
// never straddles its return; a camera that answers as ours but gives no frame for
// reconnect_after_missing sets in a row is reconnected too (a safety net: no known cause left
// needs it). Guarantee, with ONE reconnection: a camera that answers again is back in the sets
// within one GVCP try of a command pending on it (<= 0.5 s, Aravis), plus reconnect_interval_ms
// + probe_timeout_ms, plus the reconnection itself (~0.01-0.1 s on loopback, up to ~0.9 s at
// load 15 on two cores), plus two set periods; tests/fault_fixtures.h ReconnectionBoundSeconds
// is this bound, and the fault tests hold the source to it. (Until session 8 about 1 first
// reconnection in 15 after a restart got no frame, and needed a second: Aravis' packet-socket
// receiver took other cameras' packets as its own, GigeSourceOptions::packet_socket.)
// With Options::queue_sets, a capture thread does the pacing and triggering, and Next() takes the
// sets from a bounded queue (frontend/bounded_queue.h).
#ifndef COLLINEAR_FRONTEND_GIGE_SOURCE_H_
#define COLLINEAR_FRONTEND_GIGE_SOURCE_H_

#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "frontend/frame.h"

namespace collinear {

enum class GigeTrigger {
  kSoftware,  // TriggerMode On, TriggerSource Software; one TriggerSoftware per camera per set
  kFreeRun,   // TriggerMode Off; each set takes each camera's first frame received after the
              // set was requested (no synchronization beyond the cameras' own clocks)
};
const char* GigeTriggerName(GigeTrigger trigger);  // "software", "free"
GigeTrigger GigeTriggerFromName(const std::string& name);  // throws InputError

struct GigeSourceOptions {
  // The cameras: IPv4 addresses ("127.0.0.10"; opened directly, no broadcast), or
  // DeviceSerialNumbers ("CAM0"), found by GigE Vision discovery (arv_update_device_list, a
  // broadcast on every interface) and refused unless allow_discovery is set.
  std::vector<std::string> cameras;
  // Names of the cameras in the frame sets; empty: each camera's DeviceSerialNumber.
  std::vector<std::string> names;
  bool allow_discovery = false;  // permit opening by serial (only inside a private netns!)
  GigeTrigger trigger = GigeTrigger::kSoftware;
  double fps = 10.0;            // set rate, Hz; 0 = the next set as soon as the previous is done
  std::string pixel_format;     // "" keeps the camera's; else "Mono8", "BayerRG8", "RGB8"
  int width = 0;                // 0 keeps the camera's, pixels
  int height = 0;               // 0 keeps the camera's, pixels
  double exposure_us = 0.0;     // <= 0 keeps the camera's, microseconds
  int packet_size = 0;          // GVSP packet size, bytes (GevSCPSPacketSize); 0 keeps the camera's
  int n_buffers = 8;            // stream buffer pool per camera
  bool packet_resend = true;    // ask the camera to resend lost GVSP packets
  int packet_timeout_ms = 20;   // wait for a missing packet before asking for a resend, ms
  int frame_retention_ms = 200;  // give up on an incomplete frame after this, ms
  int frame_timeout_ms = 500;   // a camera's frame must arrive this long after the trigger, ms
  int reconnect_interval_ms = 1000;  // between reconnection attempts (probes) of a lost camera, ms
  int probe_timeout_ms = 100;   // a GVCP probe of a camera's liveness gets its answer within this, ms
  // Consecutive sets without a frame (triggered in time) after which a camera that still answers
  // GVCP as ours is reconnected all the same: its stream does not work (a connection configured
  // against registers that changed under it). 0: never. With 2% packet loss a frame is missing
  // (leader or trailer lost) in ~3% of the sets: five in a row ~1e-8.
  int reconnect_after_missing = 5;
  // Aravis' packet-socket receiver (an AF_PACKET ring on the interface, ARAVIS_HAS_PACKET_SOCKET,
  // root only) instead of the stream's UDP socket. Off: Aravis 0.8 opens that ring for every
  // packet on the interface and attaches its filter (source = the camera, port = the stream's)
  // only after mapping the 32 MB ring, so a stream created while other cameras send there takes
  // their packets as its own; the first foreign frame id becomes its "last frame", and its own
  // camera's frames whose ids are up to 100 below that are all discarded as late (a camera that
  // restarted counts from 65401 again, behind the others: no frame after its reconnection;
  // benchmarks/README.md, "Session 8: flt8").
  bool packet_socket = false;
  int64_t max_sets = 0;         // sets of the schedule (delivered or dropped); 0 = unlimited
  // Frame sets captured ahead of the consumer (fps > 0): a capture thread keeps the schedule
  // and queues up to this many sets, so that a consumer's transient stall (a slow frame set,
  // a wait for a core) delays sets instead of losing them; when the queue is full at a set's
  // due time, that set is not triggered and counts as dropped by processing (DroppedSets), so
  // a consumer truly slower than the rate drops sets instead of falling ever further behind
  // (a delivered set is at most queue_sets periods old). 0: no queue, Next() triggers each set
  // itself (a set asked for more than half a period late is dropped, as before). 5: on the
  // shared 2-core machine (load 7-10) the live demo at 10 Hz dropped 1-3 of 200 sets with 3 and
  // none with 5 (benchmarks/README.md, "Live (perf3)").
  int queue_sets = 5;
  // Cameras that look for a trigger only at the instants of a wall-clock grid (Aravis 0.8's fake
  // camera, i.e. the virtual rig: every 1 / trigger_poll_hz s of CLOCK_REALTIME, whole
  // microseconds): the grid's rate, Hz, and the schedule (fps > 0) is phase-locked to it, each
  // set triggered trigger_grid_lead_ms before a grid instant, the set period a whole number of
  // grid periods, so that a triggered frame leaves the camera trigger_grid_lead_ms after its
  // trigger instead of up to a grid period later. 0: no grid (real cameras act on a trigger
  // when it arrives). With the grid at the set rate, a camera checks once per set instead of at
  // 100 Hz, each check costing it ~1 ms of spinning (virtual_rig.h, trigger_poll_hz).
  double trigger_grid_hz = 0.0;
  double trigger_grid_lead_ms = 3.0;  // trigger this long before a grid instant, ms (< a period)
  // Zero-copy frames: Aravis writes each frame into memory that the delivered Frame's image then
  // owns (no copy out of the stream buffer). Each camera has a pool of n_buffers + queue_sets +
  // consumer_sets + 1 such buffers, allocated and touched at connection; a buffer goes back to
  // the stream once no Frame refers to it any more (cv::Mat reference count). consumer_sets:
  // the sets the consumer may hold besides the queue (the one it works on, the previous ones it
  // keeps); when it holds more, the pool runs dry: the camera is not triggered for that set, its
  // slot is kMissing and GigeCameraStats::no_buffer counts it (never a frame overwritten under a
  // Frame).
  int consumer_sets = 4;
  // SCHED_FIFO priority (1..99) of the source's light, latency-bound threads: the capture
  // (pacing) thread, the camera workers (trigger, hand-over of the frame) and Aravis' stream
  // receivers. 0: normal priority. When the process may not (no CAP_SYS_NICE), one line on
  // stderr and normal priority.
  int realtime_priority = 0;

  bool Check(std::string* error) const;
};

// Per-camera counters of a GigeFrameSource.
struct GigeCameraStats {
  std::string name;
  std::string id;              // address or serial as given
  int64_t ok = 0;              // complete frames delivered
  int64_t incomplete = 0;      // frames with lost packets that were not recovered
  int64_t missing = 0;         // sets in which this camera's slot was kMissing
  int64_t errors = 0;          // sets with kError (trigger or control failure)
  int64_t stale = 0;           // frames that arrived after their set was closed (dropped)
  int64_t reconnects = 0;      // successful reconnections after a loss
  int64_t disconnects = 0;     // times the camera was declared lost
  uint64_t resend_requests = 0;  // GVSP packet resend requests sent (this and earlier streams)
  uint64_t resent_packets = 0;   // packets recovered by resend
  uint64_t missing_packets = 0;  // packets never recovered
  // Sets (also counted in `missing`) for which the camera was not triggered because every frame
  // buffer of its pool was still held by delivered Frames (GigeSourceOptions::consumer_sets).
  int64_t no_buffer = 0;
  int pool_buffers = 0;        // frame buffers allocated for the current stream (zero-copy pool)
  bool connected = false;
  std::string last_error;      // why the camera was last declared lost
  // The connection's timeline, oldest first (at most the last 64 events): steady-clock seconds
  // and what happened (lost and why, probes unanswered, reconnection and how long it took), to
  // explain an outage in a test's failure message or a live log.
  std::vector<std::pair<double, std::string>> events;
};

// Where a set's time goes on the serving side (fps > 0), ms, p50 / p99 over the sets so far:
// how late the pacing thread woke for a set's due time, the TriggerSoftware GVCP round trips of
// a set (the slowest camera's), and trigger -> the set's last frame in (or its deadline).
struct GigeSourceTiming {
  int64_t sets = 0;
  double wake_late_p50_ms = 0, wake_late_p99_ms = 0;
  double trigger_p50_ms = 0, trigger_p99_ms = 0;
  double capture_p50_ms = 0, capture_p99_ms = 0;
};

class GigeFrameSource : public FrameSource {
 public:
  // Opens and configures every camera and starts acquisition. Throws InputError naming the
  // camera when one cannot be opened or configured (an unreachable address, a bad feature).
  explicit GigeFrameSource(const GigeSourceOptions& options);
  ~GigeFrameSource() override;
  GigeFrameSource(const GigeFrameSource&) = delete;
  GigeFrameSource& operator=(const GigeFrameSource&) = delete;

  std::vector<std::string> CameraNames() const override;
  // Blocks until the next set is due, triggers, and waits at most frame_timeout_ms for the
  // frames. Frame::frame_id is the GigE block id, Frame::t_ns the camera timestamp (ns),
  // FrameSet::t_ns the host time of the trigger (ns, system clock).
  bool Next(FrameSet* set) override;
  std::vector<GigeCameraStats> Stats() const;
  // Sets of the schedule (fps > 0) lost because the consumer's processing could not keep the
  // served rate: with queue_sets > 0 the sets not triggered because the queue was full; without,
  // the sets Next() was called for more than half a period after they were due (LateSets).
  int64_t DroppedSets() const;
  // Sets triggered more than half a period after they were due (fps > 0): without a queue, by
  // the consumer (= DroppedSets); with one, by the capture thread itself, i.e. the cameras'
  // frames took longer than the period (the source, not the consumer, limits the rate).
  int64_t LateSets() const;
  GigeSourceTiming Timing() const;

  // Stops after the current set: Next() then returns false (safe from another thread).
  void RequestStop();

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace collinear

#endif  // COLLINEAR_FRONTEND_GIGE_SOURCE_H_
