// Sliding-window smoothing of the 3D track (issue 5 §1, `--smoother=window --window=K`): the BWB
// centre of the last K frame sets re-estimated together from their 2D observations with a
// constant-velocity prior, solved with Ceres at every frame on the sliding window
// (sliding_window.h), which marginalises (or fixes) the oldest frame beyond K.
//
// Unknowns: one object point X_t per frame. Terms:
//   observation  W (CorrectPhoto(measured) - collinearity(X_t + offset))   (Eq. 2.18, whitened by
//                the observation convention of network.h with sigma = sigma_px * pixel size);
//   motion       the second difference, for frames dt1 = t_{t-1} - t_{t-2} and dt2 = t_t - t_{t-1}
//                apart, [(X_t - X_{t-1}) / dt2 - (X_{t-1} - X_{t-2}) / dt1] / (sigma_a (dt1+dt2)/2),
//                i.e. (X_t - 2 X_{t-1} + X_{t-2}) / (sigma_a dt^2) at a constant frame interval: the
//                mean acceleration over the two intervals is ~ N(0, sigma_a^2) per axis;
//   start        (X_1 - X_0) / (sigma_v0 dt) on the first two frames: the initial velocity
//                ~ N(0, sigma_v0^2), so that a second frame with fewer than two cameras is
//                determined.
// The second difference spans three frames, the sliding window's links two consecutive states,
// so the window's state is the pair s_t = (X_t, X_{t-1}) (6 values) and the link between s_{t-1}
// and s_t carries, besides the motion term, the identity of the two copies of X_{t-1} as a stiff
// residual (copy - X_{t-1}) / link_sigma_m; with link_sigma_m far below every other sigma the
// copies agree to ~link_sigma^2 times the other weights, and the window equals a batch solve of
// the 3D points (track_smoother_test checks it to 1e-6 m).
//
// The observed image point is the projection of X_t + offset: zero for plain collinearity; a fixed
// offset per observation, or one filled in by an offset function of the camera and the frame's
// initial point (the BWB appearance model: the observed centre in camera i is the projection of
// C + k r n_i), plugs in there without touching the rest.
//
// Output per frame: the filtered estimate of the newest frame (what a real-time user gets) with
// its covariance from the window's information, the lag-1 smoothed previous frame with its
// covariance (the second half of the newest state), and optionally every smoothed state of the
// window.
#ifndef COLLINEAR_ESTIMATION_TRACK_SMOOTHER_H_
#define COLLINEAR_ESTIMATION_TRACK_SMOOTHER_H_

#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "estimation/camera.h"
#include "estimation/network.h"
#include "estimation/sliding_window.h"
#include "estimation/types.h"

namespace collinear {

// One 2D observation of the target in a frame: what the refinement used.
struct SmootherObservation {
  int camera = -1;        // index into the rig
  PixelPoint pixel;       // measured (distorted) image point, px
  double sigma_px = 1.0;  // a priori sigma of c and of r, px (> 0)
  // The observed point is the projection of X + offset_m (m, object frame); zero: collinearity.
  Eigen::Vector3d offset_m = Eigen::Vector3d::Zero();
};

// A per-camera 3D offset as a function of the camera (rig index) and the frame's initial point
// estimate (m); when set it replaces every observation's offset_m.
using ObservationOffsetFunction =
    std::function<Eigen::Vector3d(const Camera& camera, int camera_index,
                                  const Eigen::Vector3d& point_m)>;

enum class SmootherKind { kNone, kWindow };
const char* SmootherKindName(SmootherKind kind);              // "none", "window"
SmootherKind SmootherKindFromName(const std::string& name);  // throws InputError

struct TrackSmootherOptions {
  int window = 5;                    // K frames in the window, >= 2
  // What happens to the oldest frame beyond K (sliding_window.h).
  SlidingWindowOptions::Oldest oldest = SlidingWindowOptions::Oldest::kMarginalize;
  double accel_sigma_mps2 = 2.0;     // sigma_a of the mean acceleration per axis, m/s^2 (> 0)
  double initial_velocity_sigma_mps = 2.0;  // sigma_v0 of the first frames' velocity, m/s (> 0)
  // Frames without observations are carried by the prior; after this long without any the track
  // restarts (and waits for a frame with two cameras), s.
  double max_gap_s = 0.5;
  // Stiffness of the identity of the two copies of X_{t-1} (see the top), m (> 0, far below the
  // point sigmas).
  double link_sigma_m = 1e-7;
  WeightModel weight_model = WeightModel::kPropagated;  // how sigma_px becomes the weight
  int max_iterations = 10;           // Levenberg-Marquardt iterations per frame
  double function_tolerance = 1e-10;   // relative cost change at convergence
  double gradient_tolerance = 1e-12;   // max norm of the gradient at convergence
  double parameter_tolerance = 1e-10;  // relative step size at convergence
  bool output_smoothed = false;      // also return every smoothed state of the window
  ObservationOffsetFunction offset;  // null: the observations' own offset_m

  bool Check(std::string* error) const;
};

struct SmootherEstimate {
  // "ok", "waiting" (no track yet: its first frame needs two cameras), "restarted" (the first
  // frame of a new track after a gap longer than max_gap_s ended the previous one), "failed" (the
  // solve failed: no estimate this frame).
  std::string status = "waiting";
  bool has_estimate = false;
  int64_t t_ns = 0;
  Eigen::Vector3d xyz = Eigen::Vector3d::Zero();         // filtered newest point, m
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();  // its covariance (a priori sigma0 = 1), m^2
  // The previous frame re-estimated with this one (lag-1 smoothing), when the window has two.
  bool has_lag1 = false;
  int64_t lag1_t_ns = 0;
  Eigen::Vector3d lag1_xyz = Eigen::Vector3d::Zero();         // m
  Eigen::Matrix3d lag1_covariance = Eigen::Matrix3d::Zero();  // m^2
  // output_smoothed: the window's points, oldest first, with their times.
  std::vector<int64_t> smoothed_t_ns;
  std::vector<Eigen::Vector3d> smoothed_xyz;  // m
  int num_observations = 0;  // this frame's
  int window_size = 0;       // frames in the window after this one
  int iterations = 0;        // Levenberg-Marquardt iterations of this frame's solve
  double solve_ms = 0.0;     // wall time of AddFrame (solve and covariance), ms
};

class TrackSmoother {
 public:
  // Throws InputError for bad options.
  TrackSmoother(const Rig& rig, const TrackSmootherOptions& options);
  ~TrackSmoother();
  TrackSmoother(const TrackSmoother&) = delete;
  TrackSmoother& operator=(const TrackSmoother&) = delete;

  // Adds the frame at t_ns (strictly increasing while the track runs) with its observations (any
  // number, at most one per camera is expected but not required) and solves. InputError for a bad
  // camera index or sigma, or a time not after the previous frame's.
  SmootherEstimate AddFrame(int64_t t_ns, const std::vector<SmootherObservation>& observations);
  // Forgets the track: the next frame with two cameras starts again.
  void Reset();

  bool started() const { return window_ != nullptr; }
  const TrackSmootherOptions& options() const { return options_; }

 private:
  bool Start(int64_t t_ns, const std::vector<SmootherObservation>& observations);

  Rig rig_;
  TrackSmootherOptions options_;
  std::unique_ptr<SlidingWindow> window_;
  int64_t frames_in_track_ = 0;
  int64_t last_t_ns_ = 0;
  int64_t last_observed_t_ns_ = 0;
  int64_t previous_dt_ns_ = 0;  // t_{t-1} - t_{t-2} of the newest link, 0 before the second frame
  bool restart_pending_ = false;  // a gap ended the track: the next start says "restarted"
};

// The cost functions, exposed for their Jacobian tests.
namespace track_smoother_internal {
// Observation of the first three state components (X_t) plus a fixed offset; state size 6.
ceres::CostFunction* NewObservationCost(const Camera& camera, const SmootherObservation& obs,
                                        WeightModel weight_model);
// Link between s_prev = (X_{t-1}, X_{t-2}) and s = (X_t, X_{t-1}'): 6 residuals, the copy
// identity (X_{t-1}' - X_{t-1}) / link_sigma and the motion term: with first_link the start term
// (X_t - X_{t-1}) / (sigma_v0 dt2), else the second difference (dt1 > 0).
ceres::CostFunction* NewLinkCost(double dt1_s, double dt2_s, bool first_link,
                                 const TrackSmootherOptions& options);
// The first state's second half tied to its first: (s[3:6] - s[0:3]) / link_sigma (3 residuals).
ceres::CostFunction* NewFirstStateCost(double link_sigma_m);
}  // namespace track_smoother_internal

}  // namespace collinear

#endif  // COLLINEAR_ESTIMATION_TRACK_SMOOTHER_H_
