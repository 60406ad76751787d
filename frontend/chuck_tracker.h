// Tracking from geometry with a model of the drill's front (issue 6 §3, the room experiments):
// the rigid motion of the striped chuck followed directly through the image intensities of every
// rig camera over a sliding window, with no 2D tracking and no triangulation (Lee 2014 ch. 4's
// idea, with the patch replaced by the pixels of a 3D model).
//
// Why not the point tracker (geometry_tracker.h) on this target: the BWB centre C lies on the
// chuck's axis, inside the chuck; what a camera's patch around C's image sees is the chuck's
// near surface, the background beside its silhouette and, for cameras behind the drill, the
// body. The random walk turns the drill by 2-9 deg per frame (truth.csv dir_X..), which moves
// the visible stripe fronts (C + k r n_i, estimation/bwb_model.h) relative to C by up to r per
// radian, and a translation-only patch cannot follow it; the static background inside the
// patch pulls towards zero motion. Measured on the 30-frame room variants, both the patch tracker
// and LK-then-triangulation lose the 10 mm track after a few frames.
//
// Model (body frame: z along the bit from C, the pose of scene.h): three coaxial capped
// cylinders, the striped chuck (|z| <= 1.5 stripe widths, radius r), the nose in front of it
// (0.7 r) and the motor body behind it (body radius); only the part of the body within
// body_crop_m of the chuck is sampled. Everything is rotationally symmetric about z, so the roll
// is not observable and is held by a prior.
//
// Samples: when a frame joins the window, for each camera every level-0 pixel in the box around
// the model's image whose ray (lens-corrected) hits the model first (self-occlusion by the body
// included) on a sampled part, with all four neighbours at +-0.5 px hitting it too (pixels on the
// silhouette mix the background), becomes a body-frame point b (its first hit). A residual of
// frame j's sample in frame k (both frames' poses free unless held):
//   e = I_k(p_c(C_k + R_k b)) - (a I_j(p_c(C_j + R_j b)) + b0)
// bicubic, p_c with lens distortion (ProjectPixelWithJacobian), robust per pixel (Cauchy or Huber
// as in photometric_window.h: the residual is sign(e) sqrt(rho(e^2))), an affine brightness
// (a, b0) per camera and pair. A sample is used in frame k only when its ray at the current
// prediction still hits the model at that point (not turned away or hidden by the body).
// Residuals: every consecutive pair of the window, and every frame against the key frame (the
// start; re-keyed to the newest frame when the key residual's rms exceeds rekey_rms_ratio times
// the newest pair's, or the drill has turned by more than rekey_angle_deg since the key).
// Priors: constant velocity of C and of the rotation over each three consecutive frames
// (accelerations over their sigmas), the roll.
// Window: the oldest frame of the window is held at its estimate (the photometric_window.h
// "fixed" choice), the start frame too; on a coarse pyramid level only the newest pose is solved
// from the constant-velocity prediction, then the whole window at level 0 (4 levels by default:
// with 2 the room sequences' jumps of 6 mm = 2 px against the prediction lost the track).
// Measured (benchmarks/README.md, geomroom): on the five 30-frame room variants every frame within
// 10 mm at K = 2, 5, 10, RMSE 0.43-0.54 mm, against LK-then-triangulation's 10-14 of 29 frames and
// 12-19 mm; about 0.25-0.8 s CPU per frame (K = 2..10, ~1000 samples per camera): not real time.
#ifndef COLLINEAR_FRONTEND_CHUCK_TRACKER_H_
#define COLLINEAR_FRONTEND_CHUCK_TRACKER_H_

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <deque>
#include <memory>
#include <string>
#include <vector>

#include <opencv2/core.hpp>

#include "estimation/camera.h"
#include "estimation/photometric_image.h"
#include "frontend/geometry_tracker.h"

namespace collinear {

struct ChuckTrackerOptions {
  int window = 5;                 // K, frames in the window (2..50)
  double radius_m = 0.025;        // chuck radius r, m (scene target.bwb_radius_m)
  double stripe_width_m = 0.02;   // each of the three stripes, m (chuck length 3 widths)
  double nose_length_m = 0.03;    // nose in front of the chuck, radius 0.7 r, m
  double body_radius_m = 0.045;   // motor body behind the chuck, m
  double body_crop_m = 0.03;      // length of the body sampled behind the chuck, m
  int pyramid_levels = 4;         // levels (1: level 0 only); the coarse ones solve the newest pose
  int sample_step_px = 1;         // sample every n-th pixel of the model's image (>= 1)
  int min_samples = 20;           // a camera with fewer usable samples in a pair is left out
  std::string loss = "cauchy";    // none|huber|cauchy, per pixel
  double loss_scale = 10.0;       // grey levels
  bool affine_brightness = true;  // gain and offset per camera and pair
  bool key_frame = true;          // residuals against a key frame too
  double rekey_rms_ratio = 3.0;   // re-key when key rms > this x newest pair rms
  double rekey_angle_deg = 30.0;  // re-key when the drill turned more than this since the key, deg
  double accel_sigma_m_per_s2 = 5.0;          // constant-velocity prior of C, m/s^2
  double angular_accel_sigma_rad_per_s2 = 100.0;  // constant angular velocity prior, rad/s^2
  double roll_sigma_rad = 0.01;   // prior on the (unobservable) roll change per solve, rad
  int max_iterations = 10;        // Ceres iterations per level

  bool Check(std::string* error) const;
};

class ChuckTracker {
 public:
  // Throws InputError for bad options or a rig camera without image geometry.
  ChuckTracker(const Rig& rig, const ChuckTrackerOptions& options);
  // Starts at the BWB centre C (m) with the unit bit direction `axis` in this frame (grey per rig
  // camera: CV_8UC1/CV_8UC3/CV_32FC1, empty where missing). Throws InputError for a bad axis.
  void Start(const std::vector<cv::Mat>& grey, const Eigen::Vector3d& centre,
             const Eigen::Vector3d& axis, int64_t t_ns);
  // step.X is C; ok = false (and X the prediction) when fewer than two cameras gave samples.
  GeometryStep Track(const std::vector<cv::Mat>& grey, int64_t t_ns);
  bool started() const { return !frames_.empty(); }
  Eigen::Vector3d axis() const;  // the newest frame's unit bit direction
  int rekeys() const { return rekeys_; }

  // Frame state (public for the implementation's helpers).
  struct Sample {
    Eigen::Vector3d body;  // body-frame point, m
    double value = 0;      // level-0 grey value in its own frame (for the rms only)
  };
  struct FrameState {
    PhotometricFrame images;
    int64_t t_ns = 0;
    double C[3] = {0, 0, 0};      // m, Ceres block
    double delta[3] = {0, 0, 0};  // rotation update, R = Exp(delta) R0, Ceres block
    Eigen::Matrix3d R0 = Eigen::Matrix3d::Identity();  // body -> world
    std::vector<std::vector<Sample>> samples;  // per camera
    std::vector<std::array<double, 2>> brightness, key_brightness;  // per camera
    bool fixed = false;
  };

 private:
  void MakeSamples(FrameState* f) const;
  // Solves the window (and the key residuals) at pyramid level `level`; newest_only holds every
  // frame but the newest. Returns Ceres iterations.
  int Solve(int level, bool newest_only, std::vector<double>* rms_pair,
            std::vector<double>* rms_key, std::vector<int>* used);

  Rig rig_;
  ChuckTrackerOptions options_;
  std::deque<std::shared_ptr<FrameState>> frames_;
  std::shared_ptr<FrameState> key_;
  std::shared_ptr<FrameState> dropped_;  // the frame that left the window last (for the prior)
  int rekeys_ = 0;
};

// The model's samples of one camera in one frame (its images and pose C, Exp(delta) R0), as the
// tracker takes them when a frame joins the window: body-frame points, m.
std::vector<ChuckTracker::Sample> ChuckModelSamples(const Rig& rig,
                                                    const ChuckTrackerOptions& options,
                                                    int camera,
                                                    const ChuckTracker::FrameState& frame);

// For tests: the residuals of `body` points (samples of frame ref) in frame next, camera
// `camera`, pyramid level `level`, at the poses and brightness in ref and next (C, delta; next's
// brightness[camera]), robust or raw, and the analytic Jacobian d e / d(C_ref, delta_ref,
// C_next, delta_next, a, b0) (rows: residuals, 14 columns).
void ChuckPairResiduals(const Rig& rig,
                        const ChuckTrackerOptions& options,
                        int camera,
                        int level,
                        const ChuckTracker::FrameState& ref,
                        const ChuckTracker::FrameState& next,
                        const std::vector<Eigen::Vector3d>& body,
                        bool robust,
                        Eigen::VectorXd* residuals,
                        Eigen::MatrixXd* jacobian);

}  // namespace collinear

#endif  // COLLINEAR_FRONTEND_CHUCK_TRACKER_H_
