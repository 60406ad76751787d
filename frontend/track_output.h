// Per-frame results of the real-time tracker and their streamed outputs: the CSV of issue 5
// (header frame,t_ns,X,Y,Z,sX,sY,sZ,tip_X,tip_Y,tip_Z,n_cameras,latency_ms; empty position fields
// in a frame without a fix), JSON lines (stdout or a UDP port) with everything per camera. Each
// record is written and flushed as it is produced, so that an interrupted run leaves a complete
// file up to the last frame processed.
#ifndef COLLINEAR_FRONTEND_TRACK_OUTPUT_H_
#define COLLINEAR_FRONTEND_TRACK_OUTPUT_H_

#include <cstdint>
#include <cstdio>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

namespace collinear {

struct CameraTrackState {
  std::string camera;
  std::string mode;        // "detection", "tracking", "lost", "missing" ...
  std::string match_class; // Table 3.3 class name
  int class_index = -1;    // Table 3.3 index, -1 none
  double score = 0.0;      // matching score (NCC)
  double residual_px = 0.0;
  bool used = false;       // in the 3D adjustment
  std::optional<double> c, r;  // the match, px
  std::string status;      // frame status / degradation reason, "" when ok
  // The drill measurement (TrackerOptions::drill_model): "" not tried, "used", "dropped: why",
  // "not measured: why", ...
  std::string drill;
};

// One 2D observation the refinement used in the frame's 3D adjustment (the smoother's input).
struct UsedObservation {
  int camera = -1;        // rig index
  double c = 0.0, r = 0.0;  // the final match, px
  double sigma_px = 1.0;  // its a priori sigma, px
};

struct TrackRecord {
  int64_t frame = -1;
  int64_t t_ns = 0;
  bool has_fix = false;
  Eigen::Vector3d xyz = Eigen::Vector3d::Zero();     // BWB centre, m
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();  // m^2
  std::optional<Eigen::Vector3d> tip;                // m
  // The tip's covariance, m^2, when it was propagated (JSON "tip_cov", 9 values, row-major, and
  // "tip_sigma", 3 values, m; not in the CSV).
  std::optional<Eigen::Matrix3d> tip_covariance;
  // The unit chuck axis the BWB centre model used for xyz (estimation/bwb_model.h), when it was
  // applied: with the cameras' c, r it gives the per-camera observation model (not in the CSV).
  std::optional<Eigen::Vector3d> bwb_axis;
  int n_cameras = 0;                                 // cameras in the adjustment
  // How xyz was made: "drill" (the drill adjustment, estimation/drill_adjustment.h), else ""
  // (the refinement with the BWB model or the plain intersection).
  std::string method;
  int drill_measured = 0;  // cameras whose drill measurement succeeded
  int drill_cameras = 0;   // of those, in the drill fix (n_cameras adds the BWB-centre cameras)
  double drill_sigma0 = 0.0;  // the drill adjustment's sigma0_hat
  double sigma0_px = 0.0;
  std::string geometry;                              // "current", "previous", "none"
  double latency_ms = 0.0;                           // frame set complete -> result, ms
  // End to end, a live source's trigger (its FrameSet::t_ns, host clock) -> result, ms: the GigE
  // transfer, the wait in the source's queue of sets and latency_ms; < 0 when the source has no
  // trigger time (a recorded dataset). JSON "e2e_latency_ms" when known; not in the CSV.
  double e2e_latency_ms = -1.0;
  std::vector<CameraTrackState> cameras;
  std::vector<UsedObservation> observations;         // the adjustment's, camera order
  // The sliding-window smoother's filtered estimate of this frame (--smoother=window).
  bool smoother_on = false;                          // the run has a smoother: CSV/JSON carry it
  bool has_smoothed = false;                         // it has an estimate this frame
  Eigen::Vector3d smoothed_xyz = Eigen::Vector3d::Zero();            // m
  Eigen::Matrix3d smoothed_covariance = Eigen::Matrix3d::Zero();     // m^2
  double smoother_ms = 0.0;                          // its solve time this frame, ms
};

// The CSV header of issue 5, exactly.
extern const char kTrackCsvHeader[];
// Appended to the header when the run has a smoother (TrackRecord::smoother_on):
// ",smooth_X,smooth_Y,smooth_Z,smooth_sX,smooth_sY,smooth_sZ,smoother_ms" (empty position fields in
// a frame without a smoothed estimate).
extern const char kTrackCsvSmootherColumns[];

// One CSV line (no newline) and one JSON object (no newline). With smoother_on the CSV line has
// the kTrackCsvSmootherColumns and the JSON "smoother_ms", plus "smoothed_xyz" (m) and
// "smoothed_cov" (9 values, m^2, row-major) when has_smoothed.
std::string TrackCsvLine(const TrackRecord& r);
std::string TrackJsonLine(const TrackRecord& r);

// Streams records to a CSV file, stdout (JSON lines) and/or a UDP destination (JSON lines, one
// datagram per record), each flushed per record.
class TrackWriter {
 public:
  struct Options {
    std::string csv_path;         // "" = none
    bool json_stdout = false;
    std::string udp_destination;  // "host:port", "" = none (e.g. 127.0.0.1:5005)
    bool smoother_columns = false;  // the CSV header carries kTrackCsvSmootherColumns
  };
  // Throws InputError naming the path or destination when it cannot be opened.
  explicit TrackWriter(const Options& options);
  ~TrackWriter();
  TrackWriter(const TrackWriter&) = delete;
  TrackWriter& operator=(const TrackWriter&) = delete;

  void Write(const TrackRecord& record);
  void Close();

 private:
  FILE* csv_ = nullptr;
  bool json_stdout_ = false;
  int udp_fd_ = -1;
  std::vector<unsigned char> udp_addr_;  // sockaddr_in storage
};

}  // namespace collinear

#endif  // COLLINEAR_FRONTEND_TRACK_OUTPUT_H_
