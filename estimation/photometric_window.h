// Tracking from geometry, Ceres form (Lee 2014 ch. 4, extended): the 3D positions of a rigidly
// moving target over a sliding window of the last K frames, from a photometric residual per pixel
// per camera, solved by Ceres; every new frame costs one short solve.
//
// Unknowns: one 3D position X_k per frame of the window (m) and, with affine_brightness, a gain
// and an offset (a, b) per camera and consecutive frame pair.
//
// Residuals, between CONSECUTIVE frames (chosen over residuals against the first frame's
// reference patch: the target's appearance changes slowly under perspective, lighting and
// occlusion, so neighbouring frames match best, and every frame joins the window with the same
// kind of factor; the price is that nothing ties the window to the very first appearance, so
// errors can accumulate as a random walk, which the window's joint solve slows but does not stop):
//   for camera c, target patch j (3D offset d_j from X on the rigid target), pixel offset o:
//     e = I_k(s p_c(X_k + d_j) + o) - (a I_{k-1}(s p_c(X_{k-1} + d_j) + o) + b)
//   (shown with the dissertation's translation warp; with the default warp = kAffine the later
//   frame's sample is at s p_c(X_k + d_j) + A o, A the plane-induced affine map of the patch from
//   the earlier frame to this one, photometric_motion.h, so a motion in depth or an oblique view
//   no longer biases the pair and key residuals)
//   with p_c the level-0 projection *including lens distortion* (camera.h policy), s = 2^-level,
//   bicubic interpolation (ceres::BiCubicInterpolator) and analytic Jacobians (the projection
//   Jacobian of photometric_motion.h times the bicubic gradient; tested against ceres::Jet).
// Robust loss per PIXEL (not per patch): the residual returned to Ceres is sign(e) sqrt(rho(e^2))
// with the Jacobian of that expression, so that the sum of squares is sum rho(e^2) (Huber or
// Cauchy with scale loss_scale, grey levels). Ceres' own LossFunction would act on the whole
// patch's squared norm, down-weighting a camera instead of its occluded pixels.
// Constant-velocity prior between three consecutive frames (dt from the time stamps):
//   r = (2 / (dt1 + dt2)) ((X_k+1 - X_k)/dt2 - (X_k - X_k-1)/dt1) / accel_sigma   (an
//   acceleration in units of its standard deviation).
//
// Solver: Ceres by default; optionally the same Levenberg-Marquardt on the brightness-reduced
// normal equations (PhotometricSolver). With Ceres at level 0 (relinearize_px > 0, the default)
// the factors that do not touch the newest frame enter as one linearised Gaussian factor on the
// older positions, re-linearised where they moved (photometric_window.cc,
// SolveCeresLinearizedOlder): every frame costs about the same whatever K; with
// keep_linearization those factors' models are also kept from one Add() to the next, so that a
// frame re-samples only the older factors whose positions moved. The covariance of the newest position comes from one
// linearisation at the solution, brightness eliminated (Schur complement), either way.
// Pyramids: on the coarse levels only the newest position (and its brightness) is solved, from
// the newest pair, the older ones held (by options.coarse_solver, the reduced LM by default);
// level 0 solves the whole window. The coarse levels are
// there to catch a motion larger than the patch from the constant-velocity prediction; the
// window's accuracy comes from level 0.
//
// Sliding: after each solve with K frames the oldest frame leaves the window, either
//   - marginalised (marginalize_oldest = true): its factors (the pair into the second frame,
//     the constant-velocity prior over the oldest three, the earlier marginal prior) are
//     linearised at the current estimate and the oldest position and that pair's brightness are
//     eliminated by the Schur complement, giving a Gaussian prior on the next one or two positions
//     (the standard sliding-window filter; exact for a linear problem, so the window then agrees
//     with the batch solve of all frames up to the linearisation error); or
//   - fixed (false): the new oldest frame's position is held at its estimate from then on, the
//     information of the dropped frames is lost and the held position takes its error along.
// Key frame (key_frame = true, the default; added after the Table 4.4 runs showed the chain of
// consecutive pairs drifting 3-5 mm over 90 book frames while LK-then-triangulation stayed at
// 0.26 mm): every frame of the window also gets a residual against a KEY frame's patch,
//     e = I_k(s p_c(X_k + d_j) + o) - (a' I_key(s p_c(X_key + d_j) + o) + b')
// with X_key held fixed and its own gain and offset (a', b') per camera and frame. The key is the
// start frame; it is re-keyed to the newest frame (its estimate then held) when, for a camera of
// the newest pair, the key patch is no longer inside the images or the raw rms of the key residual
// exceeds rekey_rms_ratio times the newest pair's (appearance changed: perspective, scale,
// light; a ratio, because the consecutive pair's own raw rms is already 5-10 grey levels on
// the rendered book90_fixed sequence). Between re-keys the
// error no longer accumulates frame by frame: the key residual ties every frame to one image.
// The start frame's position is given and held fixed while it is in the window.
// With K = 2 no three frames are ever together in the window, so there is no
// constant-velocity prior (it still gives the prediction for the warm start).
#ifndef COLLINEAR_ESTIMATION_PHOTOMETRIC_WINDOW_H_
#define COLLINEAR_ESTIMATION_PHOTOMETRIC_WINDOW_H_

#include <Eigen/Core>
#include <array>
#include <cstdint>
#include <deque>
#include <memory>
#include <string>
#include <vector>

#include "estimation/camera.h"
#include "estimation/photometric_image.h"
#include "estimation/photometric_motion.h"

namespace collinear {

enum class PhotometricLoss { kNone, kHuber, kCauchy };
// The least-squares solver of the window (the batch always uses Ceres):
//   kCeres      Ceres (Levenberg-Marquardt, DENSE_SCHUR with the brightness blocks eliminated
//               first: each is private to one pair or key factor);
//   kReducedLm  the same Levenberg-Marquardt written out on the brightness-reduced 3K x 3K
//               system, reusing the normal blocks of factors whose positions have settled
//               (moved < 1 um) for the rest of the solve: no per-evaluation overhead of a
//               general sparse solver. Tested equal to kCeres; faster (bench_geometry).
enum class PhotometricSolver { kCeres, kReducedLm };
const char* PhotometricSolverName(PhotometricSolver solver);  // "ceres", "reduced-lm"
// Throws InputError for an unknown name.
PhotometricSolver PhotometricSolverFromName(const std::string& name);
const char* PhotometricLossName(PhotometricLoss loss);  // "none", "huber", "cauchy"
// Throws InputError for an unknown name.
PhotometricLoss PhotometricLossFromName(const std::string& name);

struct PhotometricWindowOptions {
  int window = 5;                  // K, frames in the window (2..50)
  int patch_half_px = 7;           // patch half side, level pixels (>= 1)
  int pyramid_levels = 3;          // levels used (>= 1; at most what the pyramids hold)
  bool affine_brightness = true;   // a gain and offset per camera and frame pair
  PhotometricLoss loss = PhotometricLoss::kHuber;
  double loss_scale = 10.0;        // robust loss scale, grey levels (> 0)
  bool marginalize_oldest = true;  // false: fix the oldest frame
  double accel_sigma_m_per_s2 = 5.0;  // constant-velocity prior, m/s^2 (> 0)
  int max_iterations = 10;         // Ceres iterations at level 0 per frame (>= 1; coarse levels <= 4)
  bool key_frame = true;           // residuals against a key frame too (see above)
  double rekey_rms_ratio = 3.0;    // re-key when key rms > this x newest pair rms (> 0)
  // Patch warp (photometric_motion.h): kAffine warps the earlier frame's patch into the later
  // frame through the target's local plane (scale and shape change under depth motion and
  // oblique views); kTranslation is the dissertation's pure 2D shift.
  PhotometricWarp warp = PhotometricWarp::kAffine;
  // Normal of the target's local surface (object frame, any length); zero: facing each camera.
  Eigen::Vector3d surface_normal = Eigen::Vector3d::Zero();
  PhotometricSolver solver = PhotometricSolver::kCeres;  // see PhotometricSolver
  // Ceres at level 0: the factors that do not touch the newest frame enter the solve as one
  // linearised (Gauss-Newton) factor, re-linearised while an older position moves more than this
  // from its linearisation point (px-equivalent, PxEquivalent; >= 0). 0: Ceres evaluates every
  // factor at every iteration (the form before session 4).
  double relinearize_px = 1e-3;
  // With relinearize_px > 0: the older factors' Gauss-Newton models are kept from one Add() to
  // the next (the pair and key factors of the frames that stay in the window, formed at the
  // previous solve's solution or last linearisation point) and re-linearised only where a position
  // has moved more than relinearize_px from where the model was formed, by the same rule as within
  // one solve. false: every Add() first re-linearises all older factors (the form of session 4).
  bool keep_linearization = true;
  // The solver of the coarse pyramid levels, where only the newest position and its pair's and
  // key's brightness are free (a 3-unknown problem of ~8 factors): the reduced LM by default,
  // whatever `solver` is, because Ceres' per-solve and per-iteration overhead there cost as much
  // as the residuals (bench_geometry, session 5); level 0, which gives the estimate, uses `solver`.
  PhotometricSolver coarse_solver = PhotometricSolver::kReducedLm;

  bool Check(std::string* error) const;
};

// The result of one frame.
struct PhotometricWindowStep {
  bool ok = false;
  std::string why;                                       // why not ok
  Eigen::Vector3d position = Eigen::Vector3d::Zero();    // newest frame, m
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();  // of position, sigma0_hat^2 H^-1, m^2
  std::vector<bool> camera_used;          // per rig camera: in the newest pair
  std::vector<double> photometric_rms;    // per rig camera, newest pair, grey levels (raw)
  double sigma0 = 0.0;                    // sqrt(2 cost / (residuals - unknowns)), level 0
  int iterations = 0;                     // Ceres iterations, all levels
  // Level 0: pair and key factors whose model kept from the previous Add() was used instead of
  // re-sampling them (keep_linearization), in the solve and the marginalisation.
  int kept_factors = 0;
  double solve_ms = 0.0;                  // wall time of Add()
};

// The state of one frame inside the window or the batch.
struct PhotometricFrameState {
  PhotometricFrame images;
  int64_t t_ns = 0;
  std::array<double, 3> position{};  // m, a Ceres parameter block
  // Brightness (a, b) of the pair (previous frame -> this one) per rig camera.
  std::vector<std::array<double, 2>> brightness;
  // Brightness (a', b') of the pair (key frame -> this one) per rig camera (key_frame only).
  std::vector<std::array<double, 2>> key_brightness;
  bool fixed = false;
  bool is_key = false;  // this frame is the key frame (no key residual to itself)
  // Serial number of the frame in its window (from Start(), -1 outside a window): names the
  // frame's factors in the kept linearisation (keep_linearization).
  int64_t id = -1;
};

class PhotometricWindow {
 public:
  // patch_offsets_m: the 3D offsets of the patch centres on the rigid target from the tracked
  // point (m); empty means one patch at the point itself. Throws InputError for bad options.
  PhotometricWindow(const Rig& rig,
                    const PhotometricWindowOptions& options,
                    std::vector<Eigen::Vector3d> patch_offsets_m = {});

  // Starts (or restarts) the track at `position` (m, held fixed) in this frame.
  void Start(const PhotometricFrame& frame, const Eigen::Vector3d& position, int64_t t_ns);
  // Adds the next frame, predicts its position by constant velocity, solves the window, slides.
  PhotometricWindowStep Add(const PhotometricFrame& frame, int64_t t_ns);

  bool started() const { return !frames_.empty(); }
  // The positions of the frames now in the window, oldest first (after sliding).
  std::vector<Eigen::Vector3d> positions() const;
  const PhotometricWindowOptions& options() const { return options_; }
  int rekeys() const { return rekeys_; }  // key frame changes since Start()

  // For the benchmark: re-solves the current window (level 0, without sliding) from the given
  // positions of its frames; returns the Ceres iterations.
  int ResolveForBenchmark(const std::vector<Eigen::Vector3d>& initial);

  struct MarginalPrior;
  struct LinearizationCache;

 private:
  // Returns the factors whose kept model was used (PhotometricWindowStep::kept_factors).
  int Marginalize();

  Rig rig_;
  PhotometricWindowOptions options_;
  std::vector<Eigen::Vector3d> offsets_;
  std::deque<PhotometricFrameState> frames_;
  std::shared_ptr<MarginalPrior> prior_;  // on frames_[0] (and frames_[1]), may be null
  // The key frame (key_frame): its images and its position, held constant in every solve.
  PhotometricFrameState key_;
  int rekeys_ = 0;
  int64_t next_id_ = 0;  // id of the next frame added
  // The pair and key factors' models at the end of the last Add() (keep_linearization); shared
  // and immutable, so that a copy of the window (the benchmark) can reuse it.
  std::shared_ptr<const LinearizationCache> cache_;
};

// All frames in one problem (the same factors as the window at level 0, no marginalisation):
// frames[0]'s position fixed, every consecutive pair, every constant-velocity triple and, with
// key_frame, every frame's residual against frames[0] (the batch never re-keys). Starts from
// the positions in frames and overwrites them. Returns the Ceres iterations.
int SolvePhotometricBatch(const Rig& rig,
                          const PhotometricWindowOptions& options,
                          const std::vector<Eigen::Vector3d>& patch_offsets_m,
                          std::vector<PhotometricFrameState>* frames);

// The per-pixel photometric residuals of one camera between two frames, for tests: e at
// positions prev, next with brightness (a, b) (a = 1, b = 0 without affine_brightness), and the
// analytic Jacobian d e / d(prev, next, a, b) (rows: residuals, 8 columns). Robust loss applied
// as in the solver. False when a patch is not fully inside an image. The affine warp's plane is
// built at plane_reference (default: prev) and held constant, as in the solver, where each
// factor's plane is fixed when the factor is built: the Jacobian does not differentiate it.
bool PhotometricPairResiduals(const Rig& rig,
                              const PhotometricWindowOptions& options,
                              const std::vector<Eigen::Vector3d>& patch_offsets_m,
                              int camera,
                              int level,
                              const PhotometricPyramid& prev_images,
                              const PhotometricPyramid& next_images,
                              const Eigen::Vector3d& prev,
                              const Eigen::Vector3d& next,
                              const Eigen::Vector2d& brightness,
                              Eigen::VectorXd* residuals,
                              Eigen::MatrixXd* jacobian,
                              const Eigen::Vector3d* plane_reference = nullptr);

}  // namespace collinear

#endif  // COLLINEAR_ESTIMATION_PHOTOMETRIC_WINDOW_H_
