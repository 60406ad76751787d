// The virtual GigE rig over loopback: 4 cameras of 1292 x 964 Mono8 served by Aravis' fake GigE
// cameras (frontend/virtual_rig.h) and read back as software-triggered frame sets by
// GigeFrameSource, both in this process (so they share this machine's cores, as the rig and the
// tracker will). Each benchmark asks for sets at a fixed rate and reports the rate reached and
// the incomplete and missing frames; the highest clean rate is the rig's capacity.
//
//   bench_gige [--benchmark_filter=...]      (as root: runs in a private network namespace)
#include <benchmark/benchmark.h>
#include <sched.h>
#include <sys/resource.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "frontend/gige_source.h"
#include "frontend/virtual_rig.h"

namespace collinear {
namespace {

constexpr int kCameras = 4;
constexpr int kFrames = 8;
constexpr int kWidth = 1292;
constexpr int kHeight = 964;

std::string g_dataset;

// Textured noise so that every frame differs; the content does not change the network load.
void WriteDataset(const std::string& dir) {
  for (int c = 0; c < kCameras; ++c) {
    const std::string cam = "CAM" + std::to_string(c);
    std::filesystem::create_directories(dir + "/" + cam);
    for (int f = 0; f < kFrames; ++f) {
      cv::Mat image(kHeight, kWidth, CV_8UC1);
      cv::RNG rng(100 * c + f);
      rng.fill(image, cv::RNG::UNIFORM, 0, 256);
      cv::imwrite(DatasetFramePath(dir, cam, f), image);
    }
  }
}

// args: set rate (Hz), GVSP packet size (bytes), trigger (0 software, 1 free run).
void BM_VirtualRig4Cameras(benchmark::State& state) {
  const double rate_hz = static_cast<double>(state.range(0));
  VirtualRigOptions ro;
  ro.dataset_dir = g_dataset;
  ro.fps = rate_hz;
  ro.first_address = "127.0.0.10";
  VirtualRig rig(ro);
  rig.Start();
  GigeSourceOptions so;
  so.cameras = rig.Addresses();
  so.fps = rate_hz;
  so.packet_size = static_cast<int>(state.range(1));
  so.trigger = state.range(2) == 0 ? GigeTrigger::kSoftware : GigeTrigger::kFreeRun;
  so.frame_timeout_ms = std::max(200, static_cast<int>(3000.0 / rate_hz));
  GigeFrameSource source(so);
  FrameSet set;
  for (int i = 0; i < 5; ++i) source.Next(&set);  // warm up (first frames of the acquisition)
  const std::vector<GigeCameraStats> before = source.Stats();
  int64_t sets = 0;
  const auto start = std::chrono::steady_clock::now();
  const int64_t n_sets = static_cast<int64_t>(4.0 * rate_hz);  // about 4 s of sets
  for (auto _ : state) {
    for (int64_t i = 0; i < n_sets; ++i) {
      source.Next(&set);
      ++sets;
    }
  }
  const double elapsed_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const std::vector<GigeCameraStats> after = source.Stats();
  int64_t ok = 0, incomplete = 0, missing = 0;
  uint64_t lost_packets = 0;
  for (size_t c = 0; c < after.size(); ++c) {
    lost_packets += after[c].missing_packets - before[c].missing_packets;
    ok += after[c].ok - before[c].ok;
    incomplete += after[c].incomplete - before[c].incomplete;
    missing += after[c].missing + after[c].errors - before[c].missing - before[c].errors;
  }
  state.counters["asked_hz"] = rate_hz;
  state.counters["sets_hz"] = sets / elapsed_s;
  state.counters["MB_s"] = ok * static_cast<double>(kWidth) * kHeight / elapsed_s / 1e6;
  state.counters["incomplete"] = static_cast<double>(incomplete);
  state.counters["missing"] = static_cast<double>(missing);
  // Every packet the streams lost, also in frames no set took (free run).
  state.counters["lost_packets"] = static_cast<double>(lost_packets);
}

void RateArgs(benchmark::internal::Benchmark* b) {
  for (int free_run : {0, 1}) {
    for (int rate : {10, 20, 30, 40, 60}) b->Args({rate, 1400, free_run});
    for (int packet : {9000, 60000}) {
      for (int rate : {10, 20, 40, 60, 80, 100, 150}) b->Args({rate, packet, free_run});
    }
  }
  b->ArgNames({"rate_hz", "packet", "free_run"});
}
BENCHMARK(BM_VirtualRig4Cameras)
    ->Apply(RateArgs)
    ->Iterations(1)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

// CPU seconds (user + system) of this process's threads whose name starts with `prefix` (Aravis
// names its stream threads "arv_gv_stream"; the fake cameras' threads have no name of their own).
double ThreadsCpuSeconds(const std::string& prefix) {
  double s = 0.0;
  const double tick = static_cast<double>(sysconf(_SC_CLK_TCK));
  for (const auto& e : std::filesystem::directory_iterator("/proc/self/task")) {
    std::ifstream comm(e.path() / "comm");
    std::string name;
    std::getline(comm, name);
    if (name.rfind(prefix, 0) != 0) continue;
    std::ifstream stat(e.path() / "stat");
    std::string line;
    std::getline(stat, line);
    std::istringstream fields(line.substr(line.rfind(')') + 2));
    std::string f;
    double utime = 0, stime = 0;
    for (int i = 3; i <= 15 && fields >> f; ++i) {
      if (i == 14) utime = std::stod(f);
      if (i == 15) stime = std::stod(f);
    }
    s += (utime + stime) / tick;
  }
  return s;
}

// The live job's serving side alone: the virtual rig and GigE source configured exactly as
// `collinear track --source=virtual:` configures them (BayerRG8, 65000-byte GVSP packets set by
// the rig, a queue of 5 sets, 60 ms frame retention, 500 ms deadline), with a consumer that only
// takes the sets (no tracking). args: set rate (Hz), trigger checks per set (the fake cameras'
// trigger_poll_hz = rate x this; 0: the rig's default, 100 Hz), phase lock (> 0: the source's
// schedule aligned to the fake cameras' check grid, GigeSourceOptions::trigger_grid_hz, with
// this lead in tenths of a millisecond; 0: not aligned).
// Counters: delivered sets/s (sets_hz from the first request, steady_sets_hz from the 5th set),
// sets dropped (queue full) and triggered late by the source,
// incomplete / missing frames, the end-to-end latency trigger -> set in the consumer's hands
// p50 / p99 (ms) and the process's CPU in cores.
// Args 4 and 5 (session 8, zc8): copy (1: the consumer clones every frame, the copy out of the
// Aravis buffer the source made before its frames became zero-copy), and the SCHED_FIFO
// priority of the source's and the rig's serving threads (0: normal). Counters added with them:
// the process's CPU per delivered set (ms), the source's pacing wake-up, TriggerSoftware and
// trigger -> set complete p50 / p99 (GigeFrameSource::Timing), and frame buffers allocated.
// Arg 6 (flt8): Aravis' packet-socket receiver (1) or the stream's UDP socket (0, the source's
// default, GigeSourceOptions::packet_socket), with the CPU of the receiving (Aravis stream)
// threads per set, ms.
void BM_VirtualRigServeOnly(benchmark::State& state) {
  const bool copy = state.range(3) != 0;
  const int priority = static_cast<int>(state.range(4));
  const double rate_hz = static_cast<double>(state.range(0));
  VirtualRigOptions ro;
  ro.dataset_dir = g_dataset;
  ro.fps = rate_hz;
  ro.first_address = "127.0.0.10";
  ro.pixel_format = PixelFormat::kBayerRg8;
  ro.packet_size_bytes = 65000;
  if (state.range(1) > 0) ro.trigger_poll_hz = rate_hz * static_cast<double>(state.range(1));
  ro.realtime_priority = priority;
  VirtualRig rig(ro);
  rig.Start();
  GigeSourceOptions so;
  so.cameras = rig.Addresses();
  so.names = rig.CameraNames();
  so.fps = rate_hz;
  so.frame_retention_ms = 60;
  so.frame_timeout_ms = 500;
  so.realtime_priority = priority;
  so.queue_sets = std::max(5, static_cast<int>(std::ceil(0.5 * rate_hz)));  // track's default
  if (state.range(2) > 0) {
    so.trigger_grid_hz = ro.trigger_poll_hz;
    so.trigger_grid_lead_ms = 0.1 * static_cast<double>(state.range(2));
  }
  so.packet_socket = state.range(5) != 0;
  const int64_t n_sets = static_cast<int64_t>(5.0 * rate_hz) + 5;  // 5 s of sets + warm-up
  so.max_sets = n_sets;
  GigeFrameSource source(so);
  FrameSet set;
  std::vector<double> latency_ms;
  int64_t delivered = 0;
  rusage r0{};
  getrusage(RUSAGE_SELF, &r0);
  const auto start = std::chrono::steady_clock::now();
  auto steady_start = start;  // after the acquisition's slow first sets
  int64_t checksum = 0;
  for (auto _ : state) {
    while (source.Next(&set)) {
      if (copy) {
        for (const Frame& f : set.frames) {
          if (f.image.empty()) continue;
          const cv::Mat c = f.image.clone();
          checksum += c.data[c.total() / 2];
        }
      }
      const double ms = (std::chrono::duration_cast<std::chrono::nanoseconds>(
                             std::chrono::system_clock::now().time_since_epoch())
                             .count() -
                         set.t_ns) *
                        1e-6;
      if (delivered++ >= 5) latency_ms.push_back(ms);
      if (delivered == 5) steady_start = std::chrono::steady_clock::now();
    }
  }
  const double elapsed_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  rusage r1{};
  getrusage(RUSAGE_SELF, &r1);
  auto cpu_s = [](const rusage& r) {
    return r.ru_utime.tv_sec + r.ru_stime.tv_sec + 1e-6 * (r.ru_utime.tv_usec + r.ru_stime.tv_usec);
  };
  int64_t incomplete = 0, missing = 0;
  for (const GigeCameraStats& s : source.Stats()) {
    incomplete += s.incomplete;
    missing += s.missing + s.errors;
  }
  std::sort(latency_ms.begin(), latency_ms.end());
  auto pct = [&](double p) {
    if (latency_ms.empty()) return 0.0;
    return latency_ms[std::min(latency_ms.size() - 1,
                               static_cast<size_t>(p / 100.0 * latency_ms.size()))];
  };
  state.counters["asked_hz"] = rate_hz;
  state.counters["poll_hz"] = ro.trigger_poll_hz;
  state.counters["sets_hz"] = delivered / elapsed_s;
  // From the 5th set on: the rate the rig keeps once the acquisition runs.
  state.counters["steady_sets_hz"] =
      (delivered - 5) /
      std::chrono::duration<double>(std::chrono::steady_clock::now() - steady_start).count();
  state.counters["delivered"] = static_cast<double>(delivered);
  state.counters["dropped"] = static_cast<double>(source.DroppedSets());
  state.counters["late"] = static_cast<double>(source.LateSets());
  state.counters["incomplete"] = static_cast<double>(incomplete);
  state.counters["missing"] = static_cast<double>(missing);
  state.counters["e2e_p50_ms"] = pct(50);
  state.counters["e2e_p99_ms"] = pct(99);
  state.counters["cores"] = (cpu_s(r1) - cpu_s(r0)) / elapsed_s;
  state.counters["cpu_ms_per_set"] = 1e3 * (cpu_s(r1) - cpu_s(r0)) / std::max<int64_t>(1, delivered);
  const GigeSourceTiming t = source.Timing();
  state.counters["wake_p99_ms"] = t.wake_late_p99_ms;
  state.counters["trigger_p50_ms"] = t.trigger_p50_ms;
  state.counters["trigger_p99_ms"] = t.trigger_p99_ms;
  state.counters["capture_p50_ms"] = t.capture_p50_ms;
  state.counters["capture_p99_ms"] = t.capture_p99_ms;
  int pool = 0;
  int64_t no_buffer = 0;
  for (const GigeCameraStats& s : source.Stats()) {
    pool = std::max(pool, s.pool_buffers);
    no_buffer += s.no_buffer;
  }
  state.counters["pool_buffers"] = pool;
  state.counters["no_buffer"] = static_cast<double>(no_buffer);
  state.counters["recv_ms_per_set"] = 1e3 * ThreadsCpuSeconds("arv_gv_stream") / delivered;
  benchmark::DoNotOptimize(checksum);
}

void ServeOnlyArgs(benchmark::internal::Benchmark* b) {
  for (int rate : {30, 45, 60, 80, 100, 120, 150}) {
    b->Args({rate, 0, 0, 0, 0, 0});   // the rig's default: checks at 100 Hz, not phase-locked
    b->Args({rate, 1, 60, 0, 0, 0});  // one check per set, phase-locked, triggered 6 ms ahead
  }
  b->Args({60, 1, 60, 0, 0, 1});  // the packet-socket receiver, beside {60, 1, 60, 0, 0, 0}
  b->ArgNames({"rate_hz", "checks_per_set", "lead_0_1ms", "copy", "rt", "packet_socket"});
}
BENCHMARK(BM_VirtualRigServeOnly)
    ->Apply(ServeOnlyArgs)
    ->Iterations(1)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

// Session 8 (zc8): at the live rates, the rig's default checks (100 Hz, unlocked, as `collinear
// track` runs it by default), with and without the consumer's copy of every frame, at normal and
// at SCHED_FIFO 10 priority; then locked to the checks (`--trigger_lock`, one check per set,
// the lead track gives it: min(6 ms, 0.4 period)); and at 60 Hz (no set late) for the CPU per
// set with and without the copy.
void ZeroCopyArgs(benchmark::internal::Benchmark* b) {
  for (int rate : {90, 100, 110}) {
    for (int copy : {1, 0}) {
      for (int priority : {0, 10}) b->Args({rate, 0, 0, copy, priority, 0});
    }
    for (int priority : {0, 10}) b->Args({rate, 1, std::min(60, 4000 / rate), 0, priority, 0});
  }
  for (int copy : {1, 0}) b->Args({60, 0, 0, copy, 0, 0});
  // flt8's packet-socket receiver against the UDP socket (the default), zero-copy, 90 Hz.
  for (int packet_socket : {1, 0}) b->Args({90, 0, 0, 0, 0, packet_socket});
  b->ArgNames({"rate_hz", "checks_per_set", "lead_0_1ms", "copy", "rt", "packet_socket"});
}
BENCHMARK(BM_VirtualRigServeOnly)
    ->Name("BM_VirtualRigServeOnlyZeroCopy")
    ->Apply(ZeroCopyArgs)
    ->Iterations(1)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace collinear

int main(int argc, char** argv) {
  // A private network namespace (root) keeps the GigE traffic on this process's own loopback.
  if (unshare(CLONE_NEWNET) == 0) {
    if (std::system("ip link set lo up") != 0) return 1;
  } else {
    std::cerr << "bench_gige: no private network namespace (not root?); using the host's lo\n";
  }
  const std::string dir =
      (std::filesystem::temp_directory_path() / ("collinear_bench_gige_" + std::to_string(getpid())))
          .string();
  std::filesystem::create_directories(dir);
  collinear::g_dataset = dir;
  collinear::WriteDataset(dir);
  benchmark::Initialize(&argc, argv);
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  std::filesystem::remove_all(dir);
  return 0;
}
