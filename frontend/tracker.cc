#include "frontend/tracker.h"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <condition_variable>
#include <exception>
#include <mutex>
#include <cstdio>
#include <ctime>
#include <limits>

#include <Eigen/Cholesky>
#include <Eigen/LU>

#include "estimation/errors.h"

namespace collinear {

namespace {
using Clock = std::chrono::steady_clock;
double MsSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}
// This thread's CPU time, ms.
double ThreadCpuMs() {
  timespec ts;
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return ts.tv_sec * 1e3 + ts.tv_nsec * 1e-6;
}
// Why a slot without a usable image is degraded, for the per-frame output.
std::string FrameStatusWhy(FrameStatus status) {
  switch (status) {
    case FrameStatus::kMissing:
      return "missing: no frame from the source in time";
    case FrameStatus::kIncomplete:
      return "incomplete: the frame lost packets";
    case FrameStatus::kError:
      return "error: the source failed to get a frame";
    case FrameStatus::kOk:
      break;
  }
  return FrameStatusName(status);
}
// One camera's ray of a fix re-made from the drill track (TrackerOptions::track_max_coast_sets).
struct TrackRay {
  int camera = -1;
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();     // perspective centre, m
  Eigen::Vector3d direction = Eigen::Vector3d::Zero();  // unit
  double sigma_rad = 0.0;  // angular sigma of the ray (sigma_px / focal length in px), rad
  bool used = true;
  double chi = 0.0;  // its lateral miss of the result, in its sigmas
};

// The point nearest the rays (each one's lateral miss whitened by sigma_rad times its range)
// and the prior N(x0, d0), iterated for the ranges; a ray that misses x0 by more than
// max_prior_chi is not used; the worst ray off by more than max_chi is
// dropped and the rest re-solved, until all fit; likewise the worst ray while the result is
// more than max_prior_chi from the prior (rays that agree with each other on something else, a
// wrong lock in several cameras). Returns the normal matrix's inverse.
Eigen::Vector3d FuseRaysWithPrior(std::vector<TrackRay>* rays,
                                  const Eigen::Vector3d& x0,
                                  const Eigen::Matrix3d& d0,
                                  double max_chi,
                                  double max_prior_chi,
                                  Eigen::Matrix3d* covariance) {
  const Eigen::Matrix3d w0 = d0.inverse();
  Eigen::Vector3d x = x0;
  // First each ray against the prior alone: its lateral miss of x0 in the ray's and the
  // prior's lateral sigma (a ray through the drill passes the prediction within it).
  for (TrackRay& r : *rays) {
    const Eigen::Vector3d v = x0 - r.origin;
    const double range = std::max(0.1, r.direction.dot(v));
    const Eigen::Matrix3d p = Eigen::Matrix3d::Identity() - r.direction * r.direction.transpose();
    const double s2 = std::pow(r.sigma_rad * range, 2) + 0.5 * (p * d0 * p).trace();
    r.chi = (p * v).norm() / std::sqrt(s2);
    if (r.chi > max_prior_chi) r.used = false;
  }
  for (;;) {
    Eigen::Matrix3d normal = w0;
    for (int pass = 0; pass < 3; ++pass) {
      normal = w0;
      Eigen::Vector3d rhs = w0 * x0;
      for (const TrackRay& r : *rays) {
        if (!r.used) continue;
        const double range = std::max(0.1, r.direction.dot(x - r.origin));
        const double s = r.sigma_rad * range;
        const Eigen::Matrix3d p =
            (Eigen::Matrix3d::Identity() - r.direction * r.direction.transpose()) / (s * s);
        normal += p;
        rhs += p * r.origin;
      }
      x = normal.ldlt().solve(rhs);
    }
    TrackRay* worst = nullptr;
    for (TrackRay& r : *rays) {
      if (!r.used) continue;
      const Eigen::Vector3d v = x - r.origin;
      const double range = std::max(0.1, r.direction.dot(v));
      r.chi = (v - r.direction * r.direction.dot(v)).norm() / (r.sigma_rad * range);
      if (r.chi > max_chi && (worst == nullptr || r.chi > worst->chi)) worst = &r;
    }
    if (worst == nullptr && std::sqrt((x - x0).dot(w0 * (x - x0))) > max_prior_chi) {
      for (TrackRay& r : *rays) {
        if (r.used && (worst == nullptr || r.chi > worst->chi)) worst = &r;
      }
    }
    if (worst == nullptr) {
      *covariance = normal.inverse();
      return x;
    }
    worst->used = false;
  }
}

// sqrt(d' S^-1 d): how far apart two estimates are in their combined covariance S
// (dimensionless); the gates of the recovery, of the drill track and of the template path.
double MahalanobisDistance(const Eigen::Vector3d& d, const Eigen::Matrix3d& s) {
  return std::sqrt(d.dot(s.ldlt().solve(d)));
}

// Recovery of a lost track (issue 5 §3: distractors and occluders). Without a refinement fix
// (fewer than two cameras' matches agree: the others occluded or on distractors) and without a
// recent drill fix to measure around, the drill measurement is tried from guesses made of what
// is left: each camera whose best candidate is a strong match (TrackerOptions::
// recovery_min_score), on its ray at the last fix's distance from that camera, with the last axis
// turned into the plane of the candidate's bit direction (its template angle); the measurement
// searches +-10 px around the guess and copes with a wrong depth (the scale) and ~10 deg of axis,
// and one camera's chuck width makes a monocular fix (DrillAdjustmentResult::monocular).
struct RecoveryGuess {
  int camera = -1;
  double score = 0.0;
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();  // m
  Eigen::Vector3d axis = Eigen::Vector3d::Zero();    // unit, body -> bit
};
std::vector<RecoveryGuess> RecoveryGuesses(const Rig& rig, const std::vector<CameraOutput>& outputs,
                                           const std::vector<bool>& answered,
                                           const Eigen::Vector3d& last_xyz,
                                           const Eigen::Vector3d& last_axis, double min_score,
                                           int max_guesses) {
  std::vector<RecoveryGuess> guesses;
  for (size_t k = 0; k < outputs.size() && k < rig.cameras.size(); ++k) {
    if (!answered[k] || outputs[k].candidates.empty()) continue;
    const CameraMatch& best = outputs[k].candidates.front();
    if (!(best.score >= min_score)) continue;
    const Camera& cam = rig.cameras[k];
    const Eigen::Vector3d v = cam.RayDirection(best.pixel);
    const double range = v.dot(last_xyz - cam.center());
    if (!(range > 0.1)) continue;  // the last fix behind or at the camera: no depth guess
    RecoveryGuess g;
    g.camera = static_cast<int>(k);
    g.score = best.score;
    g.centre = cam.center() + range * v;
    g.axis = last_axis;
    if (outputs[k].bit_along) {
      // The axis lies in the plane of the two rays (the BWB's and the bit's image points): the
      // last axis projected into it keeps its sign (it is the component along the plane).
      const Eigen::Vector3d m = v.cross(cam.RayDirection(*outputs[k].bit_along));
      if (m.norm() > 1e-9) {
        const Eigen::Vector3d mu = m.normalized();
        const Eigen::Vector3d in_plane = last_axis - mu * mu.dot(last_axis);
        if (in_plane.norm() > 0.3) g.axis = in_plane.normalized();
      }
    }
    guesses.push_back(g);
  }
  std::sort(guesses.begin(), guesses.end(),
            [](const RecoveryGuess& a, const RecoveryGuess& b) { return a.score > b.score; });
  if (guesses.size() > static_cast<size_t>(max_guesses)) guesses.resize(max_guesses);
  return guesses;
}

// The largest eigenvalue of a covariance, >= 0 (the axis' is rank 2).
double LargestEigenvalue(const Eigen::Matrix3d& c) {
  return std::max(0.0, Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(c).eigenvalues().maxCoeff());
}

// The previous drill fix's axis as the next adjustment's prior: the turn since (turn_sigma_rad
// per tangent component) and the fix's own axis uncertainty, its largest variance (the tangent
// plane is not split by the isotropic prior, DrillPrior::axis_sigma_rad). Without the latter a
// chain of single-camera fixes, each one's axis poorly determined out of its image plane and the
// prior of the next, walked 15-28 deg off with 3-4 deg sigmas (room1022 frames 54-111 seen by
// one camera at a time, benchmarks/README.md Session 8: tip8): each prior was taken as exact.
// The fix's own variance is taken up to turn_sigma_rad^2 (the prior's sigma at most sqrt(2) x the
// turn's): behind a looser prior the single camera's adjustment often does not converge (the tilt
// is nearly free), and there the fix's own widening (WidenSingleCameraTilt) covers the rest.
double PriorAxisSigmaRad(const DrillAdjustmentResult& last, double turn_sigma_rad) {
  const double turn2 = turn_sigma_rad * turn_sigma_rad;
  return std::sqrt(turn2 + std::min(turn2, LargestEigenvalue(last.axis_covariance)));
}

// The cameras a drill fix measured (not those that joined with BWB centres only).
int MeasuredCameras(const DrillAdjustmentResult& r) {
  return static_cast<int>(
      std::count_if(r.cameras.begin(), r.cameras.end(),
                    [](const DrillCameraFit& f) { return f.used && !f.centre_only; }));
}

// A single measured camera's drill fix: the axis' tilt out of that camera's image plane (towards
// or away from it) is seen only through the stripes' foreshortening, ~ sin of the axis' angle to
// the ray, and the adjustment's linearised covariance of it is too small in two ways (measured on
// room1022 and room1022 frames 200-499 mosaicked to BayerRG8 with three cameras blanked in turn,
// and room150 RGB8 / BayerRG8; benchmarks/README.md, Session 8: tip8):
//  - the tilt mirrored about side-on (the axis' component along the ray reversed) fits the image
//    about as well (its weighted ssr within kMirrorMaxSsrIncrease in ~95 % of the fixes): the
//    adjustment converges to the branch of its guess, the previous fix's axis, and that is the
//    wrong one in ~4 % of them (chains of fixes 20-38 deg off in the axis with 2.5-5 deg sigmas).
//    The mirrored branch's solution d away then joins the covariance as kMirrorWeight d d^T: the
//    second moment about the chosen branch of a mixture that picks the wrong one with that
//    probability; not when a two-camera axis prior puts the mirror beyond kMirrorMaxPriorChi
//    sigmas.
//  - without a mirror, the tilt still misses by more than its sigma where it is small, at 40-70
//    deg to the ray (room150 CAM2 at 53-58 deg: 1.6-4.8 deg with 0.7-1.2 deg sigmas): a floor,
//    kSingleCameraTiltSigmaRad, in quadrature, propagated as a tilt eps towards the camera: the
//    axis by eps n (n the unit direction from the axis to the camera, perpendicular to it), the tip
//    by L eps n, and, when no other camera's BWB centre pins it, the centre by r eps a (the near
//    side of the stripes stays where the image has it: C = E - r n).
constexpr double kMirrorMaxSsrIncrease = 5.0;
constexpr double kMirrorWeight = 0.1;
constexpr double kMirrorMaxPriorChi = 3.0;
constexpr double kSingleCameraTiltSigmaRad = 0.035;  // 2 deg

void WidenSingleCameraTilt(const Rig& rig, const std::vector<DrillImageObservation>& obs,
                           const std::vector<DrillCentreObservation>& centres, DrillPrior prior,
                           bool prior_axis_measured, const DrillAdjustmentOptions& options,
                           DrillAdjustmentResult* r) {
  if (obs.size() != 1) return;
  const bool pinned = std::any_of(r->cameras.begin(), r->cameras.end(),
                                  [](const DrillCameraFit& f) { return f.used && f.centre_only; });
  const Eigen::Vector3d v = rig.cameras[obs.front().camera].center() - r->centre;
  const Eigen::Vector3d p = v - r->axis * r->axis.dot(v);
  if (!(p.norm() > 1e-9)) return;  // end-on: no tilt direction (the adjustment fails there anyway)
  const Eigen::Vector3d n = p.normalized();
  const double l = options.geometry.bit_length_m;
  const double radius = options.geometry.radius_m;
  const Eigen::Vector3d g_centre =
      pinned ? Eigen::Vector3d::Zero() : Eigen::Vector3d(radius * r->axis);
  const Eigen::Vector3d g_tip = g_centre + l * n;
  const double s2 = kSingleCameraTiltSigmaRad * kSingleCameraTiltSigmaRad;
  // The mirrored branch, both solved without the axis prior (it is what picked the branch).
  const Eigen::Vector3d u = -v.normalized();
  const Eigen::Vector3d mirrored = (r->axis - 2.0 * r->axis.dot(u) * u).normalized();
  const std::optional<Eigen::Vector3d> prior_axis = prior.axis;
  const double prior_axis_sigma_rad = prior.axis_sigma_rad;
  prior.axis.reset();
  std::optional<DrillAdjustmentResult> here, there;
  try {
    here = AdjustDrill(rig, obs, r->centre, r->axis, options, prior, centres);
    there = AdjustDrill(rig, obs, r->centre, mirrored, options, prior, centres);
  } catch (const GeometryError&) {
    here.reset();
  }
  r->centre_covariance += s2 * g_centre * g_centre.transpose();
  r->axis_covariance += s2 * n * n.transpose();
  r->tip_covariance += s2 * g_tip * g_tip.transpose();
  if (!here || !there) return;
  auto ssr = [](const DrillAdjustmentResult& a) {
    return a.redundancy > 0 ? a.sigma0_hat * a.sigma0_hat * a.redundancy : 0.0;
  };
  // The same branch (near side-on the two coincide: the covariance covers the rest).
  const double apart_rad = std::acos(std::clamp(here->axis.dot(there->axis), -1.0, 1.0));
  if (!(apart_rad > 2.0 * std::sqrt(LargestEigenvalue(here->axis_covariance) +
                                     LargestEigenvalue(there->axis_covariance))) ||
      !(ssr(*there) - ssr(*here) <= kMirrorMaxSsrIncrease)) {
    return;
  }
  // Nor when the axis prior, the previous fix's of two or more measured cameras (its axis seen
  // from two sides), excludes it: the drill turns 4-8 deg per frame set, a mirror 75 deg away is
  // not what it did (room150 CAM2). A single camera's prior may be on the mirrored branch itself
  // (room1022 frames 362-379 seen by CAM1 alone, crossing side-on: 13-36 deg off).
  if (prior_axis && prior_axis_measured &&
      std::acos(std::min(1.0, std::abs(prior_axis->dot(there->axis)))) >
          kMirrorMaxPriorChi * prior_axis_sigma_rad) {
    return;
  }
  const Eigen::Vector3d dc = there->centre - r->centre;
  const Eigen::Vector3d da = there->axis - r->axis;
  const Eigen::Vector3d dt = there->tip - r->tip;
  r->centre_covariance += kMirrorWeight * dc * dc.transpose();
  r->axis_covariance += kMirrorWeight * da * da.transpose();
  r->tip_covariance += kMirrorWeight * dt * dt.transpose();
}

// The drill adjustment of the cameras' measurements and BWB centres; when it fails (diverges:
// one camera measured or matched something else, cluttered300 frames 44-47: CAM3's template
// tracked an occluder next to the chuck, 10 px off) and there are three or more cameras, again
// without each one in turn (never the only measured one), the result with the smallest
// sigma0_hat kept and the left-out camera's *status said. Throws the full adjustment's
// GeometryError when every one fails.
DrillAdjustmentResult AdjustDrillLeavingOneOut(const Rig& rig,
                                               const std::vector<DrillImageObservation>& obs,
                                               const Eigen::Vector3d& centre_guess,
                                               const Eigen::Vector3d& axis_guess,
                                               const DrillAdjustmentOptions& options,
                                               const DrillPrior& prior,
                                               const std::vector<DrillCentreObservation>& centres,
                                               std::vector<std::string>* status) {
  try {
    return AdjustDrill(rig, obs, centre_guess, axis_guess, options, prior, centres);
  } catch (const GeometryError&) {
    if (obs.size() + centres.size() < 3) throw;
    std::optional<DrillAdjustmentResult> best;
    int left_out = -1;
    for (size_t j = 0; j < obs.size() + centres.size(); ++j) {
      if (j < obs.size() && obs.size() == 1) continue;
      std::vector<DrillImageObservation> rest_obs;
      std::vector<DrillCentreObservation> rest_centres;
      for (size_t i = 0; i < obs.size(); ++i) {
        if (i != j) rest_obs.push_back(obs[i]);
      }
      for (size_t i = 0; i < centres.size(); ++i) {
        if (obs.size() + i != j) rest_centres.push_back(centres[i]);
      }
      try {
        DrillAdjustmentResult r = AdjustDrill(rig, rest_obs, centre_guess, axis_guess, options,
                                              prior, rest_centres);
        if (!best || r.sigma0_hat < best->sigma0_hat) {
          best = std::move(r);
          left_out = j < obs.size() ? obs[j].camera : centres[j - obs.size()].camera;
        }
      } catch (const GeometryError&) {
      }
    }
    if (!best) throw;
    (*status)[left_out] =
        "dropped: the adjustment with every camera failed, without this one it converged";
    return *best;
  }
}

}  // namespace

bool TrackerOptions::Check(std::string* error) const {
  if (!refinement.Check(error) || !correspondence.Check(error) || !tip.Check(error)) return false;
  if (!bwb.Check(error)) {
    *error = "bwb: " + *error;
    return false;
  }
  if (!(bwb_min_axis_ratio > 0.0 && bwb_min_axis_ratio < 1.0)) {
    *error = "bwb_min_axis_ratio must be in (0, 1)";
    return false;
  }
  if (!drill.Check(error)) {
    *error = "drill: " + *error;
    return false;
  }
  if (drill_axis_max_age < 0 || drill_prior_max_age < 0 || !(drill_prior_sigma_m > 0.0) ||
      !(drill_prior_axis_sigma_rad > 0.0) || !(drill_max_shift_m > 0.0) ||
      !(drill_sigma_scale > 0.0)) {
    *error = "drill_axis_max_age, drill_prior_max_age must be >= 0; drill_prior_sigma_m, "
             "drill_prior_axis_sigma_rad, drill_max_shift_m, drill_sigma_scale > 0";
    return false;
  }
  if (!(drill_max_match_offset_px > 0.0) || track_max_coast_sets < 0 ||
      !(track_prediction_sigma_m > 0.0) ||
      !(track_ray_sigma_px > 0.0) || !(track_max_ray_chi > 0.0) || !(track_min_chi > 0.0) ||
      !(template_sigma_floor_m >= 0.0) || !(drill_tip_sigma_scale > 0.0)) {
    *error = "drill_max_match_offset_px, track_prediction_sigma_m, track_ray_sigma_px, "
             "track_max_ray_chi, track_min_chi, drill_tip_sigma_scale must be > 0; "
             "track_max_coast_sets, template_sigma_floor_m >= 0";
    return false;
  }
  if (!drill_common_errors.Check(error) || !drill_common_errors_bayer.Check(error)) {
    *error = "drill_common_errors(_bayer): " + *error;
    return false;
  }
  if (!(drill_two_camera_gate_probability == 0.0 ||
        (drill_two_camera_gate_probability > 0.0 && drill_two_camera_gate_probability < 0.5))) {
    *error = "drill_two_camera_gate_probability must be 0 (no gate) or in (0, 0.5)";
    return false;
  }
  if (!(drill_single_centre_along_sigma_px > 0.0) ||
      !(drill_single_centre_across_sigma_px > 0.0)) {
    *error = "drill_single_centre_along_sigma_px, drill_single_centre_across_sigma_px must be > 0";
    return false;
  }
  if (recovery_max_age_sets < 0 || recovery_max_guesses < 0 ||
      !(recovery_min_score >= 0.0 && recovery_min_score <= 1.0)) {
    *error = "recovery_max_age_sets, recovery_max_guesses must be >= 0; recovery_min_score in "
             "[0, 1]";
    return false;
  }
  if (!(anchor_prediction_sigma_m > 0.0) || anchor_max_age_sets < 0 ||
      agree_min_shared_cameras < 1 ||
      !(template_max_chi > 0.0)) {
    *error = "anchor_prediction_sigma_m, template_max_chi must be > 0; anchor_max_age_sets >= 0, "
             "agree_min_shared_cameras >= 1";
    return false;
  }
  if (!(camera_timeout_ms >= 0.0)) {
    *error = "camera_timeout_ms must be >= 0 (0: wait for every camera)";
    return false;
  }
  if (!(max_camera_skew_ms >= 0.0)) {
    *error = "max_camera_skew_ms must be >= 0 (0: no check)";
    return false;
  }
  if (queue_capacity < 1) {
    *error = "queue_capacity must be >= 1";
    return false;
  }
  if (failing_detection_every < 1) {
    *error = "failing_detection_every must be >= 1";
    return false;
  }
  if (failing_after_sets < 1) {
    *error = "failing_after_sets must be >= 1";
    return false;
  }
  if (failing_research_every < 1) {
    *error = "failing_research_every must be >= 1";
    return false;
  }
  return true;
}

Tracker::Tracker(const Rig& rig,
                 std::vector<std::unique_ptr<CameraProcessor>> processors,
                 const TrackerOptions& options)
    : rig_(rig), options_(options) {
  std::string error;
  if (!options_.Check(&error)) throw InputError("", 0, "tracker options", error);
  if (processors.size() != rig_.cameras.size()) {
    throw InputError("", 0, "cameras", "the tracker needs one camera stage per rig camera (" +
                                           std::to_string(rig_.cameras.size()) + "), got " +
                                           std::to_string(processors.size()));
  }
  workers_.resize(processors.size());
  for (size_t k = 0; k < processors.size(); ++k) {
    Worker& w = workers_[k];
    w.processor = std::move(processors[k]);
    w.queue = std::make_unique<BoundedQueue<Job>>(options_.queue_capacity);
    CameraProcessor* processor = w.processor.get();
    BoundedQueue<Job>* queue = w.queue.get();
    w.thread = std::thread([processor, queue] {
      while (std::optional<Job> job = queue->Pop()) {
        if (job->task) {
          job->task();
          continue;
        }
        RunJob(processor, &*job);
      }
    });
  }
}

bool Tracker::RunJob(CameraProcessor* processor, Job* job) {
  // Taken by the other thread (the tracker's or the camera's worker) already.
  if (job->claimed && job->claimed->exchange(true)) return false;
  try {
    const double wake_ms = MsSince(job->handed_off);
    const double cpu0_ms = ThreadCpuMs();
    CameraOutput out = processor->Process(job->frame, job->hint);
    out.cpu_ms = ThreadCpuMs() - cpu0_ms;
    out.wake_ms = wake_ms;
    job->result->set_value(std::move(out));
  } catch (const std::exception& e) {
    CameraOutput failed;
    failed.status = FrameStatus::kError;
    failed.note = e.what();
    job->result->set_value(failed);
  }
  return true;
}

Tracker::~Tracker() {
  for (Worker& w : workers_) w.queue->Close();
  for (Worker& w : workers_) {
    if (w.thread.joinable()) w.thread.join();
  }
}

void Tracker::ShareOut(const std::vector<int>& cameras, bool on_workers,
                       const std::function<void(size_t i, bool on_worker)>& task) {
  // The tasks, taken one by one (next) by whichever thread is free: the tracker's own thread,
  // already running, and the cameras' workers, idle until the next set (a camera whose stage
  // is asked here answered this set, so its worker's queue is empty). On a loaded machine a
  // worker's wake-up costs milliseconds: the tracker does not wait idle for it. Each task runs
  // once, on one thread, so the results do not depend on which thread made them (tested against
  // the serial path). The state is shared with the workers' helpers, which may run after this
  // returned (and then find nothing left to take, never calling `task`, whose captures may be
  // gone by then).
  // A task's exception is kept (a worker's thread must not end in one) and, as the serial path
  // would have it, the first task's (by i) is rethrown here once every task has finished.
  struct Shared {
    std::function<void(size_t, bool)> task;
    size_t count = 0;
    std::atomic<size_t> next{0};
    std::mutex mutex;
    std::condition_variable all_done;
    size_t done = 0;
    std::vector<std::exception_ptr> errors;  // per task
  };
  if (cameras.empty()) return;
  auto shared = std::make_shared<Shared>();
  shared->task = task;
  shared->count = cameras.size();
  shared->errors.resize(cameras.size());
  const std::thread::id tracker_thread = std::this_thread::get_id();
  auto work = [tracker_thread](Shared* sh) {
    for (size_t i = sh->next++; i < sh->count; i = sh->next++) {
      try {
        sh->task(i, std::this_thread::get_id() != tracker_thread);
      } catch (...) {
        sh->errors[i] = std::current_exception();
      }
      std::lock_guard<std::mutex> lock(sh->mutex);
      if (++sh->done == sh->count) sh->all_done.notify_all();
    }
  };
  if (on_workers) {
    // One helper per camera but the last (the tracker's thread is the last one's), on a worker
    // whose queue is empty: one that has not even started an earlier set's helper is not
    // getting a core now, and a push must not block the tracker. (Only this thread pushes.)
    for (size_t i = 0; i + 1 < cameras.size(); ++i) {
      BoundedQueue<Job>& queue = *workers_[cameras[i]].queue;
      if (queue.size() != 0) continue;
      Job job;
      job.task = [work, shared] { work(shared.get()); };
      queue.Push(std::move(job));
    }
  }
  work(shared.get());
  {
    std::unique_lock<std::mutex> lock(shared->mutex);
    shared->all_done.wait(lock, [&] { return shared->done == shared->count; });
  }
  for (const std::exception_ptr& e : shared->errors) {
    if (e) std::rethrow_exception(e);
  }
}

double Tracker::MeasureDrills(const std::vector<int>& cameras, const Eigen::Vector3d& centre,
                            const Eigen::Vector3d& axis, std::vector<DrillJob>* jobs) {
  // Each camera's MeasureDrill reads only its own stage's frame and buffers.
  std::vector<DrillJob> results(cameras.size());
  ShareOut(cameras, options_.drill_on_workers, [&](size_t i, bool on_worker) {
    DrillJob& job = results[i];
    job.on_worker = on_worker;
    const double cpu0_ms = ThreadCpuMs();
    try {
      job.ok = workers_[cameras[i]].processor->MeasureDrill(centre, axis, &job.observation,
                                                            &job.why);
    } catch (const std::exception& e) {
      job.ok = false;
      job.why = e.what();
    }
    job.cpu_ms = ThreadCpuMs() - cpu0_ms;
  });
  double workers_cpu_ms = 0.0;
  for (size_t i = 0; i < cameras.size(); ++i) {
    DrillJob& job = (*jobs)[cameras[i]];
    job = std::move(results[i]);
    timer_.Add("drill cpu", job.cpu_ms);
    if (job.on_worker) workers_cpu_ms += job.cpu_ms;
  }
  return workers_cpu_ms;
}

namespace {
// A failing camera's budget: left out `after` times, budgeted from the next set on, working in
// every `every`-th one.
constexpr char kIdleNote[] = "left out of the last fixes (failing_research_every)";
bool WithinBudget(int left_out, int after, int every) {
  return every <= 1 || left_out < after || (left_out - after) % every == every - 1;
}
}  // namespace

bool Tracker::DetectsThisSet(int k) const {
  const int left_out = k < static_cast<int>(left_out_sets_.size()) ? left_out_sets_[k] : 0;
  return WithinBudget(left_out, options_.failing_after_sets, options_.failing_detection_every);
}

TrackRecord Tracker::Process(const FrameSet& set) {
  const Clock::time_point t0 = Clock::now();
  const double cpu0_ms = ThreadCpuMs();
  double cameras_cpu_ms = 0.0;  // the workers' CPU time for this set
  const int n = static_cast<int>(workers_.size());
  TrackRecord rec;
  rec.frame = set.index;
  rec.t_ns = set.t_ns;
  rec.cameras.resize(n);
  std::vector<CameraOutput> outputs(n);
  std::vector<bool> answered(n, false);
  std::vector<std::shared_future<CameraOutput>> futures(n);
  std::vector<bool> dispatched(n, false);
  const bool help = options_.help_cameras && options_.camera_timeout_ms == 0.0;
  std::vector<std::optional<Job>> helpable(n);  // the cameras' jobs this thread may take
  std::vector<bool> helped(n, false);             // ... and took (its CPU is this thread's)
  std::vector<bool> budgeted(n, false);  // detection budgeted out (failing_detection_every)
  left_out_sets_.resize(n, 0);
  // Re-search and drill measurement budgeted out (failing_research_every).
  std::vector<bool> idle(n, false);
  for (int k = 0; k < n; ++k) {
    idle[k] = !WithinBudget(left_out_sets_[k], options_.failing_after_sets,
                            options_.failing_research_every);
  }

  // The set's scene time by its cameras' clocks, against which a lagging camera shows.
  std::optional<int64_t> median_t_ns;
  if (options_.max_camera_skew_ms > 0.0) median_t_ns = MedianFrameTimeNs(set, 2);
  // Tracking from geometry: one joint solve gives every camera its start (geometry_stage.h).
  std::optional<std::vector<std::optional<PixelPoint>>> joint;
  if (options_.motion_stage && previous_) {
    const Clock::time_point tg = Clock::now();
    joint = options_.motion_stage->Predict(set);
    timer_.Add("geometry", MsSince(tg));
    for (const auto& [stage, ms] : options_.motion_stage->TakeTimes()) timer_.Add(stage, ms);
  }

  // Dispatch every camera that is free and has a frame.
  for (int k = 0; k < n; ++k) {
    Worker& w = workers_[k];
    rec.cameras[k].camera = rig_.cameras[k].name();
    // A camera without a frame in this set is "missing" whether or not its worker is still busy
    // with an earlier set: the source's reason is the one to report (under load, a worker late
    // from the set before made a missing frame read "late").
    const bool has_frame =
        k < static_cast<int>(set.frames.size()) && set.frames[k].status == FrameStatus::kOk;
    if (w.has_pending) {
      if (w.pending.wait_for(std::chrono::seconds(0)) == std::future_status::ready) {
        w.has_pending = false;  // a late result of an earlier set: discarded
      } else if (has_frame) {
        rec.cameras[k].status = "busy with an earlier frame set (late)";
        rec.cameras[k].mode = "late";
        continue;
      }
    }
    if (!has_frame) {
      rec.cameras[k].mode = "missing";
      rec.cameras[k].status = k < static_cast<int>(set.frames.size())
                                  ? FrameStatusWhy(set.frames[k].status)
                                  : "absent from the frame set";
      continue;
    }
    if (median_t_ns) {
      const double skew_ms = (set.frames[k].t_ns - *median_t_ns) * 1e-6;
      if (std::abs(skew_ms) > options_.max_camera_skew_ms) {
        char why[96];
        std::snprintf(why, sizeof(why), "frame %.1f ms %s than the others' (out of step)",
                      std::abs(skew_ms), skew_ms < 0 ? "older" : "newer");
        rec.cameras[k].mode = "out-of-step";
        rec.cameras[k].status = why;
        continue;
      }
    }
    Job job;
    job.frame = set.frames[k];
    if (previous_) {
      PixelPoint p;
      if (joint && k < static_cast<int>(joint->size())) {
        job.hint.predicted = (*joint)[k];
      } else if (rig_.cameras[k].ProjectToPixel(*previous_, &p) == ProjectionStatus::kOk) {
        job.hint.predicted = p;
      }
      job.hint.distance_m = (*previous_ - rig_.cameras[k].center()).norm();
    }
    job.hint.detect = DetectsThisSet(k) || !job.hint.predicted;
    budgeted[k] = !job.hint.detect;
    job.result = std::make_shared<std::promise<CameraOutput>>();
    futures[k] = job.result->get_future().share();
    w.pending = futures[k];
    w.has_pending = true;
    if (help) {
      job.claimed = std::make_shared<std::atomic<bool>>(false);
      helpable[k] = job;  // shares the promise and the claim with the queued one
    }
    job.handed_off = Clock::now();
    if (help) helpable[k]->handed_off = job.handed_off;
    w.queue->Push(std::move(job));
    dispatched[k] = true;
  }
  // Waiting for every camera (camera_timeout_ms == 0): instead of sitting idle until each worker
  // is woken, this thread processes the cameras whose workers have not started yet, last first
  // (the workers, once running, take theirs from the first). Each job is run once, by whichever
  // thread claims it; the camera's stage is used by one thread at a time, so the results do not
  // depend on who ran it (tested).
  for (int k = n - 1; k >= 0 && help; --k) {
    if (helpable[k]) helped[k] = RunJob(workers_[k].processor.get(), &*helpable[k]);
  }
  const Clock::time_point deadline =
      t0 + std::chrono::microseconds(static_cast<int64_t>(options_.camera_timeout_ms * 1e3));
  for (int k = 0; k < n; ++k) {
    if (!dispatched[k]) continue;
    if (options_.camera_timeout_ms > 0.0 &&
        futures[k].wait_until(deadline) != std::future_status::ready) {
      rec.cameras[k].mode = "late";
      rec.cameras[k].status = "no result within the camera timeout";
      continue;
    }
    workers_[k].has_pending = false;
    outputs[k] = futures[k].get();
    timer_.Add(outputs[k].times);
    if (outputs[k].cpu_ms >= 0.0) {
      timer_.Add("camera cpu", outputs[k].cpu_ms);
      if (!helped[k]) cameras_cpu_ms += outputs[k].cpu_ms;
    }
    if (outputs[k].wake_ms >= 0.0) timer_.Add("camera wake-up", outputs[k].wake_ms);
    answered[k] = outputs[k].status == FrameStatus::kOk;
    rec.cameras[k].mode = outputs[k].mode;
    if (!answered[k]) rec.cameras[k].status = outputs[k].note;
  }
  timer_.Add("cameras", MsSince(t0));

  // Correspondence among candidates, then refinement.
  const Clock::time_point t1 = Clock::now();
  std::vector<std::vector<CameraMatch>> lists(n);
  bool several = false;
  for (int k = 0; k < n; ++k) {
    if (!answered[k]) continue;
    lists[k] = outputs[k].candidates;
    for (CameraMatch& m : lists[k]) m.camera = k;
    several = several || lists[k].size() > 1;
  }
  std::vector<CameraMatch> chosen;
  if (several) {
    const CorrespondenceResult corr =
        ChooseByEpipolarCorrespondence(rig_, lists, options_.correspondence);
    chosen = corr.matches;
    if (chosen.empty()) {
      for (int k = 0; k < n; ++k) {
        if (!lists[k].empty()) chosen.push_back(lists[k].front());
      }
    }
  } else {
    for (int k = 0; k < n; ++k) {
      if (!lists[k].empty()) chosen.push_back(lists[k].front());
    }
  }
  // The budget's premise, in this set: two or more other cameras have a match to make the fix
  // with. Otherwise an idle camera works as usual (one of the others failing must not leave
  // the fix with a single camera).
  for (int k = 0; k < n; ++k) {
    if (!idle[k]) continue;
    int others = 0;
    for (int j = 0; j < n; ++j) {
      others += j != k && std::any_of(chosen.begin(), chosen.end(),
                                      [j](const CameraMatch& c) { return c.camera == j; });
    }
    idle[k] = others >= 2;
  }
  double research_ms = 0.0;
  bool researched = false;
  // The re-searches of a refinement step, of the cameras that answered this set, in parallel
  // (research_on_workers): each camera's Research reads only its own stage's frame and buffers.
  // The refinement consumes the results in camera order.
  const ResearchBatchFunction research = [&](const std::vector<ResearchRequest>& requests,
                                             std::vector<std::optional<CameraMatch>>* found) {
    std::vector<size_t> asked;  // indices into requests
    std::vector<int> cameras;
    for (size_t i = 0; i < requests.size(); ++i) {
      if (!answered[requests[i].camera] || idle[requests[i].camera]) continue;
      asked.push_back(i);
      cameras.push_back(requests[i].camera);
    }
    if (asked.empty()) return;
    const Clock::time_point tr = Clock::now();
    double workers_cpu_ms = 0.0;  // the workers' share, for the set's CPU time
    std::mutex cpu_mutex;
    // A camera's error propagates from ShareOut (the first camera's, after all finished).
    ShareOut(cameras, options_.research_on_workers, [&](size_t j, bool on_worker) {
      const double rcpu0_ms = ThreadCpuMs();
      CameraMatch m;
      if (workers_[cameras[j]].processor->Research(requests[asked[j]].predicted, &m)) {
        (*found)[asked[j]] = m;
      }
      if (on_worker) {
        const double ms = ThreadCpuMs() - rcpu0_ms;
        std::lock_guard<std::mutex> lock(cpu_mutex);
        workers_cpu_ms += ms;
      }
    });
    research_ms += MsSince(tr);
    cameras_cpu_ms += workers_cpu_ms;
    researched = true;
  };
  const RefinementResult refined =
      RefineMatchesBatched(rig_, chosen, previous_, research, options_.refinement);
  timer_.Add("refinement", MsSince(t1));
  // The re-searches inside the refinement (part of it), in the sets that had any.
  if (researched) timer_.Add("research", research_ms);

  // The bit's image lines of the used cameras: the chuck axis for the BWB model, and the tip.
  RefinementResult ref = refined;
  // On a weak track (an anchor at most recovery_max_age_sets old, but none in the last
  // drill_prior_max_age frame sets), a refinement fix of two cameras has no redundancy to check a
  // fresh detection by: a detection weaker than recovery_min_score (NCC) with one other camera
  // is not used as a template match (a BWB centre of the drill fix, a ray of the drill track's
  // fix, the template path's fix); only its own drill measurement may use it. (room150
  // BayerRG8 frame 113: CAM1's candidate, NCC 0.63, a still thing in its image corner, on
  // CAM3's ray 256 mm off the drill; the drill fix of CAM3 and this BWB centre had 1.5-3 mm
  // sigmas.)
  std::vector<bool> weak_detection(n, false);
  bool any_weak_detection = false;
  if (ref.has_fix && anchor_ && sets_ - anchor_->set > options_.drill_prior_max_age &&
      sets_ - anchor_->set <= options_.recovery_max_age_sets) {
    int used = 0;
    for (int k = 0; k < n; ++k) used += ref.cameras[k].used;
    for (int k = 0; k < n && used == 2; ++k) {
      if (!ref.cameras[k].used || !answered[k] || outputs[k].mode != "detection") continue;
      double score = outputs[k].candidates.empty() ? 0.0 : outputs[k].candidates.front().score;
      for (const CameraMatch& m : chosen) {
        if (m.camera == k) score = m.score;
      }
      if (score < options_.recovery_min_score) weak_detection[k] = any_weak_detection = true;
    }
  }
  std::vector<BitObservation> bits;
  for (int k = 0; k < n && ref.has_fix; ++k) {
    const CameraRefinement& cr = ref.cameras[k];
    if (!cr.used || !cr.pixel || !answered[k] || !outputs[k].bit_along ||
        outputs[k].candidates.empty()) {
      continue;
    }
    // The bit was measured for the stage's best candidate: use it only when the final pixel
    // is that candidate (refined by a few pixels at most), shifted with it.
    const PixelPoint& best = outputs[k].candidates.front().pixel;
    if (std::hypot(cr.pixel->c - best.c, cr.pixel->r - best.r) > 3.0) continue;
    BitObservation b;
    b.camera = k;
    b.bwb = *cr.pixel;
    b.along = {outputs[k].bit_along->c + cr.pixel->c - best.c,
               outputs[k].bit_along->r + cr.pixel->r - best.r};
    b.sigma_px = outputs[k].candidates.front().sigma_px;
    bits.push_back(b);
  }
  if (options_.bwb_model && ref.has_fix) {
    const Clock::time_point t2 = Clock::now();
    if (bits.size() >= 2) {
      TipOptions axis_options = options_.tip;
      axis_options.min_plane_angle_ratio =
          std::max(axis_options.min_plane_angle_ratio, options_.bwb_min_axis_ratio);
      try {
        previous_axis_ = EstimateBitDirection(rig_, ref.point, bits, axis_options);
      } catch (const GeometryError&) {
        // Too few or too parallel planes: keep the last good axis.
      }
    }
    if (previous_axis_ && ApplyBwbModel(rig_, *previous_axis_, options_.bwb, &ref)) {
      rec.bwb_axis = previous_axis_;
    }
    timer_.Add("bwb model", MsSince(t2));
  }

  // The model-based drill measurement and adjustment (estimation/drill_adjustment.h): the
  // guess is the fix's centre and the best axis available (the last drill axis when recent,
  // else the bit lines').
  std::optional<DrillAdjustmentResult> drill;
  std::vector<std::string> drill_status(n);
  int drill_measured = 0;
  // Without a fix from the refinement (no camera's match agreed), a recent drill fix carried
  // forward is the guess, and the drill adjustment alone may make the fix.
  const bool drill_recent = last_drill_ && sets_ - last_drill_set_ <= options_.drill_axis_max_age;
  // The drill track's last point, carried to this frame set at constant velocity when the one
  // before it is recent too: the measurement's guess when the refinement's point is far from it
  // (the refinement followed something else), and a second reference for the result.
  std::optional<Eigen::Vector3d> predicted;
  Eigen::Matrix3d predicted_covariance = Eigen::Matrix3d::Zero();
  int64_t predicted_age = 0;  // frame sets since the track's last point
  if (options_.drill_model && track_ && sets_ - track_->set <= options_.drill_axis_max_age &&
      sets_ - last_drill_set_ <= options_.track_max_coast_sets) {
    predicted_age = sets_ - track_->set;
    predicted = track_->xyz;
    if (track_before_ && track_->set - track_before_->set <= 2) {
      *predicted += (track_->xyz - track_before_->xyz) * static_cast<double>(predicted_age) /
                    static_cast<double>(track_->set - track_before_->set);
    }
    const double s = options_.track_prediction_sigma_m * static_cast<double>(predicted_age);
    predicted_covariance = track_->covariance + Eigen::Matrix3d::Identity() * (s * s);
  }
  // The anchor carried to this frame set (TrackerOptions::anchor_prediction_sigma_m): the prior
  // of a weak fix (one measured camera) made when the last drill fix was weak too, or when the
  // track is being recovered.
  std::optional<Eigen::Vector3d> anchor_predicted;
  Eigen::Matrix3d anchor_covariance = Eigen::Matrix3d::Zero();
  if (anchor_ && sets_ - anchor_->set <= options_.anchor_max_age_sets) {
    const double age = static_cast<double>(sets_ - anchor_->set);
    anchor_predicted = anchor_->xyz;
    if (anchor_before_ && anchor_->set - anchor_before_->set <= 2) {
      *anchor_predicted += (anchor_->xyz - anchor_before_->xyz) * age /
                           static_cast<double>(anchor_->set - anchor_before_->set);
    }
    const double s = options_.anchor_prediction_sigma_m * age;
    anchor_covariance = anchor_->covariance + Eigen::Matrix3d::Identity() * (s * s);
  }
  // The refinement's cameras whose matches the fix showed wrong: back to detection.
  std::vector<bool> send_back(n, false);
  bool drill_over_refinement = false;  // a drill fix used although far from the refinement's
  // No refinement fix: the lost track may be recovered from single cameras' strong candidates
  // (RecoveryGuesses) when there is a last fix to take the depth from.
  const bool can_recover = options_.drill_model && !ref.has_fix && track_ &&
                           sets_ - track_->set <= options_.recovery_max_age_sets &&
                           (last_drill_ || previous_axis_);
  bool recovered = false;  // the drill fix was made from a recovery guess
  if (options_.drill_model && (ref.has_fix || drill_recent || can_recover)) {
    const Clock::time_point t3 = Clock::now();
    std::optional<Eigen::Vector3d> axis;
    if (drill_recent) {
      axis = last_drill_->axis;
    } else if (previous_axis_) {
      axis = previous_axis_;
    } else if (bits.size() >= 2 && ref.has_fix) {
      // No well-conditioned axis yet (the first frames): the bit lines' direction however
      // conditioned, only as the measurement's guess (it copes with ~10 deg).
      try {
        axis = EstimateBitDirection(rig_, ref.point, bits, options_.tip);
      } catch (const GeometryError&) {
      }
    }
    if (!axis && last_drill_) axis = last_drill_->axis;
    Eigen::Vector3d first_guess = ref.has_fix ? ref.point : predicted.value_or(track_->xyz);
    // A recovery guess's reference for the shift test: the anchor's prediction when there is
    // one, else the drill track's last point, with its covariance and age in frame sets.
    std::optional<Eigen::Vector3d> recovery_reference;
    Eigen::Matrix3d recovery_covariance = Eigen::Matrix3d::Zero();
    double recovery_age = 1.0;
    if (predicted && ref.has_fix && (*predicted - ref.point).norm() > options_.drill_max_shift_m) {
      first_guess = *predicted;
    }
    // The adjustment's reported covariances with the image samples' sigmas times
    // drill_sigma_scale (their errors shared within an image), the widths' and priors' their own
    // (DrillAdjustmentOptions::image_covariance_scale).
    DrillAdjustmentOptions drill_options = options_.drill;
    drill_options.image_covariance_scale *= options_.drill_sigma_scale;
    // Fixes of two or more measured cameras: errors shared within each image instead, by the
    // frames' format (TrackerOptions::drill_common_errors_bayer).
    const bool bayer = std::any_of(set.frames.begin(), set.frames.end(), [](const Frame& f) {
      return f.format == PixelFormat::kBayerRg8;
    });
    drill_options.common =
        bayer ? options_.drill_common_errors_bayer : options_.drill_common_errors;
    drill_options.two_camera_gate_probability = options_.drill_two_camera_gate_probability;
    // One attempt at the drill fix from a guess of the centre.
    auto attempt = [&](const Eigen::Vector3d& guess) {
      std::vector<int> to_measure;
      for (int k = 0; k < n; ++k) {
        if (answered[k] && !idle[k]) to_measure.push_back(k);
      }
      std::vector<DrillJob> measured(n);
      for (int k = 0; k < n; ++k) {
        if (idle[k]) measured[k].why = kIdleNote;
      }
      cameras_cpu_ms += MeasureDrills(to_measure, guess, *axis, &measured);
      std::vector<DrillImageObservation> obs;
      for (int k = 0; k < n; ++k) {
        if (!answered[k]) continue;
        if (measured[k].ok) {
          measured[k].observation.camera = k;
          obs.push_back(std::move(measured[k].observation));
          drill_status[k] = "measured";
        } else {
          drill_status[k] = "not measured: " + measured[k].why;
        }
      }
      drill_measured = static_cast<int>(obs.size());
      // The previous drill fix as a prior when it is recent. One camera: its centre carried to
      // this set at constant velocity, widened by the motion since, and its axis.
      // Two or more: the previous axis alone (it settles the axis when the cameras' planes are
      // nearly parallel, and lets a wrong camera among them be found).
      // One camera with the chuck's silhouette width makes a monocular fix (its depth from the
      // apparent size, DrillAdjustmentResult::monocular).
      const bool widths =
          obs.size() == 1 &&
          std::any_of(obs.front().axis.begin(), obs.front().axis.end(),
                      [](const DrillAxisSample& a) { return a.half_width_px > 0.0; });
      DrillPrior prior;
      const bool prior_recent =
          drill_recent && sets_ - last_drill_set_ <= options_.drill_prior_max_age;
      if (prior_recent) {
        prior.axis = last_drill_->axis;
        prior.axis_sigma_rad =
            PriorAxisSigmaRad(*last_drill_, options_.drill_prior_axis_sigma_rad);
        // After a fix of two or more cameras, its centre.
        if (obs.size() == 1 && last_drill_->num_cameras_used() >= 2) {
          const double s = options_.drill_prior_sigma_m;
          prior.centre = *predicted;
          prior.centre_covariance =
              last_drill_->centre_covariance + Eigen::Matrix3d::Identity() * (s * s);
        }
      }
      // After a single-camera fix, or recovering the track: the anchor's prediction, and only
      // when this camera's width anchors the depth: chains of prior-only fixes drift along
      // their depth and run away (on the whole room1022 sequence 33 chained fixes ended 0.5 m
      // off with rms(error / sigma) 5), and so did chains of width fixes each the next one's
      // prior (room150 BayerRG8 frames 93-111, TrackerOptions::anchor_prediction_sigma_m).
      if (obs.size() == 1 && !prior.centre && widths && anchor_predicted) {
        prior.centre = *anchor_predicted;
        prior.centre_covariance = anchor_covariance;
      }
      // The refinement's other cameras join with their matched BWB centres (the images of the
      // apparent centre, bwb_model.h).
      std::vector<DrillCentreObservation> centres;
      // With a single measured camera they do (drill_single_bwb_centres), with their measured
      // scatter (drill_single_centre_along / across_sigma_px): they settle its depth.
      const bool single = obs.size() == 1 && options_.drill_single_bwb_centres;
      for (int k = 0; k < n && !obs.empty() && (options_.drill_bwb_centres || single); ++k) {
        const CameraRefinement& cr = ref.cameras[k];
        if (!cr.used || !cr.pixel || drill_status[k] == "measured" || weak_detection[k]) continue;
        const double sigma_px = cr.sigma_px > 0.0 ? cr.sigma_px : 1.0;
        DrillCentreObservation c;
        c.camera = k;
        c.pixel = *cr.pixel;
        c.along_sigma_px = sigma_px * options_.bwb.along_sigma_scale;
        c.across_sigma_px = sigma_px * options_.bwb.across_sigma_scale;
        if (single && !options_.drill_bwb_centres) {
          c.along_sigma_px =
              std::max(c.along_sigma_px, options_.drill_single_centre_along_sigma_px);
          c.across_sigma_px =
              std::max(c.across_sigma_px, options_.drill_single_centre_across_sigma_px);
        }
        c.offset_m = options_.bwb.offset_m();
        centres.push_back(c);
      }
      if (obs.size() == 1 && !prior.centre && centres.empty() && !widths) {
        // Without a recent drill fix, the anchor, the other cameras' BWB centres or the chuck's
        // width one camera's depth rests on the stripes' scale alone.
        drill_status[obs.front().camera] = "measured, but one camera without a centre prior";
      } else if (!obs.empty()) {
        try {
          DrillAdjustmentResult r = AdjustDrillLeavingOneOut(rig_, obs, guess, *axis,
                                                             drill_options, prior, centres,
                                                             &drill_status);
          WidenSingleCameraTilt(rig_, obs, centres, prior,
                                prior_recent && MeasuredCameras(*last_drill_) >= 2, drill_options,
                                &r);
          // Off by at most drill_max_shift_m from the refinement's point, or from the prediction
          // per frame set since the last drill fix.
          double shift_m = ref.has_fix ? (r.centre - ref.point).norm()
                                       : std::numeric_limits<double>::infinity();
          if (predicted) {
            shift_m = std::min(shift_m, (r.centre - *predicted).norm() /
                                            static_cast<double>(predicted_age));
          }
          if (recovery_reference) {
            // From the last fix, in the motion's sigma since and the fix's own (a single
            // camera's depth is tens of mm uncertain): far only when far in both.
            const Eigen::Vector3d d = r.centre - *recovery_reference;
            const Eigen::Matrix3d sd = r.centre_covariance + recovery_covariance;
            const bool within = MahalanobisDistance(d, sd) <= options_.track_min_chi;
            shift_m = std::min(shift_m, within ? 0.0 : d.norm() / recovery_age);
          }
          // Far from both: still right when the images agree with it (the refinement's
          // matches in the cameras both used are on the drill fix's projection), and then the
          // refinement's other cameras' matches are what moved its point.
          // At least TrackerOptions::agree_min_shared_cameras such cameras.
          std::vector<int> off_cameras;
          if (shift_m > options_.drill_max_shift_m && ref.has_fix && r.num_cameras_used() >= 2) {
            int shared = 0;
            bool agree = true;
            for (const DrillCameraFit& f : r.cameras) {
              const CameraRefinement& cr = ref.cameras[f.camera];
              if (!f.used || f.centre_only || !cr.used || !cr.pixel) continue;
              PixelPoint p;
              ++shared;
              agree = agree && PredictBwbPixel(rig_.cameras[f.camera], r.centre, r.axis,
                                               options_.bwb, &p) == ProjectionStatus::kOk &&
                      std::hypot(p.c - cr.pixel->c, p.r - cr.pixel->r) <=
                          options_.drill_max_match_offset_px;
            }
            for (int k = 0; k < n && agree && shared >= options_.agree_min_shared_cameras; ++k) {
              const CameraRefinement& cr = ref.cameras[k];
              if (!cr.used || !cr.pixel) continue;
              PixelPoint p;
              if (PredictBwbPixel(rig_.cameras[k], r.centre, r.axis, options_.bwb, &p) !=
                      ProjectionStatus::kOk ||
                  std::hypot(p.c - cr.pixel->c, p.r - cr.pixel->r) >
                      options_.drill_max_match_offset_px) {
                off_cameras.push_back(k);
              }
            }
            if (agree && shared >= options_.agree_min_shared_cameras) {
              shift_m = 0.0;
              drill_over_refinement = true;
              for (int k : off_cameras) send_back[k] = true;
            }
          }
          const double max_sigma_m =
              std::sqrt(Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d>(r.centre_covariance)
                            .eigenvalues()
                            .maxCoeff());
          if (r.monocular && !(max_sigma_m <= options_.drill_monocular_max_sigma_m)) {
            char why[128];
            std::snprintf(why, sizeof(why),
                          "one camera's drill fix too weak (sigma %.0f mm > %.0f): not used",
                          max_sigma_m * 1e3, options_.drill_monocular_max_sigma_m * 1e3);
            for (const DrillImageObservation& o : obs) drill_status[o.camera] = why;
          } else if (shift_m > options_.drill_max_shift_m) {
            char why[128];
            std::snprintf(why, sizeof(why),
                          "drill fix %.0f mm from the refinement's and the predicted: not used",
                          shift_m * 1e3);
            for (const DrillImageObservation& o : obs) drill_status[o.camera] = why;
            for (const DrillCentreObservation& c : centres) drill_status[c.camera] = why;
          } else {
            for (const DrillCameraFit& f : r.cameras) {
              const std::string what = f.centre_only ? " (BWB centre)" : "";
              drill_status[f.camera] = f.used ? "used" + what : "dropped" + what + ": " + f.why;
            }
            drill = std::move(r);
          }
        } catch (const GeometryError& e) {
          for (const DrillImageObservation& o : obs) {
            drill_status[o.camera] = std::string("adjustment failed: ") + e.what();
          }
          for (const DrillCentreObservation& c : centres) {
            drill_status[c.camera] = std::string("adjustment failed: ") + e.what();
          }
        }
      }
    };
    if (axis && (ref.has_fix || predicted)) {
      attempt(first_guess);
      // Measured around the prediction and no fix: the drill may have turned (on room1022 the
      // constant-velocity prediction misses by 75 mm at frame 340), and the refinement's point
      // be right; measure around it as well and keep what the images support.
      if (!drill && ref.has_fix && (first_guess - ref.point).norm() > 0.0) {
        const std::vector<std::string> first = drill_status;
        const int first_measured = drill_measured;
        attempt(ref.point);
        if (!drill) {
          drill_status = first;
          drill_measured = first_measured;
        }
      }
    }
    if (!drill && can_recover && axis) {
      if (anchor_predicted) {
        recovery_reference = anchor_predicted;
        recovery_covariance = anchor_covariance;
        recovery_age = static_cast<double>(std::max<int64_t>(1, sets_ - anchor_->set));
      } else {
        recovery_reference = track_->xyz;
        recovery_age = static_cast<double>(std::max<int64_t>(1, sets_ - track_->set));
        const double sm = options_.track_prediction_sigma_m * recovery_age;
        recovery_covariance = track_->covariance + Eigen::Matrix3d::Identity() * (sm * sm);
      }
      const std::vector<std::string> first = drill_status;
      const int first_measured = drill_measured;
      for (const RecoveryGuess& g :
           RecoveryGuesses(rig_, outputs, answered, track_->xyz, *axis,
                           options_.recovery_min_score, options_.recovery_max_guesses)) {
        axis = g.axis;
        attempt(g.centre);
        if (drill) {
          recovered = true;
          break;
        }
        drill_status = first;
        drill_measured = first_measured;
      }
    }
    timer_.Add("drill", MsSince(t3));
  }

  // No drill fix and the refinement's point far from the drill track's prediction: re-made
  // from the refinement's rays and the prediction (TrackerOptions::track_max_coast_sets).
  std::optional<Eigen::Vector3d> track_fix;
  Eigen::Matrix3d track_fix_covariance = Eigen::Matrix3d::Zero();
  std::string track_note;
  int track_fix_rays = 0;  // the rays the re-made fix used
  // Far by distance and by the two covariances (the template path's with its floor).
  bool refinement_off_track = false;
  if (ref.has_fix && predicted) {
    const double floor = options_.template_sigma_floor_m;
    const Eigen::Vector3d d = ref.point - *predicted;
    const Eigen::Matrix3d s = ref.covariance + predicted_covariance +
                              Eigen::Matrix3d::Identity() * (floor * floor);
    refinement_off_track =
        d.norm() / static_cast<double>(predicted_age) > options_.drill_max_shift_m &&
        MahalanobisDistance(d, s) > options_.track_min_chi;
  }
  // A single camera's drill fix competes with it, near the track or not (the smaller
  // covariance wins).
  const bool single_drill = drill && drill->num_cameras_used() <= 1;
  if ((!drill && refinement_off_track) || (single_drill && ref.has_fix && predicted)) {
    std::vector<TrackRay> rays;
    // The matches are images of the apparent centre C + offset n(C, a, O) (bwb_model.h): each
    // ray is moved by -offset n, at the prediction with the last axis, to pass through C.
    Eigen::Vector3d ray_axis = Eigen::Vector3d::Zero();
    bool has_ray_axis = true;
    if (drill_recent) {
      ray_axis = last_drill_->axis;
    } else if (previous_axis_) {
      ray_axis = *previous_axis_;
    } else {
      has_ray_axis = false;
    }
    for (int k = 0; k < n; ++k) {
      const CameraRefinement& cr = ref.cameras[k];
      const Camera& cam = rig_.cameras[k];
      if (!cr.used || !cr.pixel || !(cam.pixel_size_mm() > 0.0) || weak_detection[k]) continue;
      TrackRay t;
      t.camera = k;
      t.origin = cam.center();
      if (options_.bwb_model && has_ray_axis) {
        const Eigen::Vector3d v = cam.center() - *predicted;
        const Eigen::Vector3d perp = v - ray_axis * ray_axis.dot(v);
        if (perp.norm() > 1e-9) t.origin -= options_.bwb.offset_m() * perp.normalized();
      }
      t.direction = cam.RayDirection(*cr.pixel);
      t.sigma_rad = std::max(cr.sigma_px, options_.track_ray_sigma_px) * cam.pixel_size_mm() /
                    cam.iop().f();
      rays.push_back(t);
    }
    track_fix = FuseRaysWithPrior(&rays, *predicted, predicted_covariance,
                                  options_.track_max_ray_chi, options_.track_min_chi,
                                  &track_fix_covariance);
    // Every ray dropped: the fix is the prediction alone, carried forward; it is not a
    // measurement, and is not fed back into the drill track (cluttered300 frames 205-207: at a
    // sharp turn the constant-velocity prediction missed by 54 mm, and the next prediction,
    // made from it, by 155 mm with a 24 mm sigma). Only one frame set ahead; older, the
    // refinement's point stands, with the distance to the prediction in its covariance
    // (template_max_chi), and its cameras go back to detection.
    track_fix_rays = static_cast<int>(
        std::count_if(rays.begin(), rays.end(), [](const TrackRay& t) { return t.used; }));
    const bool stale_prediction_only = track_fix_rays == 0 && predicted_age > 1;

    char why[160];
    std::snprintf(why, sizeof(why),
                  "the refinement's point %.0f mm from the drill track's prediction: re-made "
                  "from its rays and the prediction",
                  (ref.point - *track_fix).norm() * 1e3);
    track_note = why;
    for (const TrackRay& t : rays) {
      if (!t.used) send_back[t.camera] = true;
    }
    if (stale_prediction_only && !single_drill) {
      track_fix.reset();
      track_note.clear();
    } else if (single_drill) {
      const double drill_trace = drill->centre_covariance.trace();
      if (drill_trace <= track_fix_covariance.trace()) {
        track_fix.reset();
        std::fill(send_back.begin(), send_back.end(), false);
      } else {
        for (int k = 0; k < n; ++k) {
          if (drill_status[k].rfind("used", 0) == 0) {
            drill_status[k] = "not used: the drill track's fix is more precise than this "
                              "single camera's";
          }
        }
        drill.reset();
      }
    }
  }

  // Tip, from the (corrected) centre.
  rec.has_fix = ref.has_fix || drill.has_value();
  rec.geometry = ref.has_fix ? GeometrySourceName(ref.geometry)
                 : recovered  ? "recovery"
                              : "drill prediction";
  std::string withheld;  // why a weak fix is not given out (TrackerOptions::template_max_chi)
  if (rec.has_fix) {
    rec.xyz = ref.point;
    // The template path's matches carry offsets its covariance does not know of.
    const double floor = options_.template_sigma_floor_m;
    rec.covariance = ref.covariance + Eigen::Matrix3d::Identity() * (floor * floor);
    rec.sigma0_px = ref.sigma0_px;
    if (track_fix) {
      rec.method = "drill track";
      rec.xyz = *track_fix;
      rec.covariance = track_fix_covariance;
      if (track_fix_rays == 0) {
        // The prediction alone, one set ahead: the refinement's point disagrees with it, and
        // which one is wrong the images do not say (a sharp turn or a wrong lock). The
        // distance joins its covariance, as a template fix's does (template_max_chi).
        const Eigen::Vector3d d = ref.point - *track_fix;
        rec.covariance += d * d.transpose();
      }
    }
    if (drill) {
      rec.method = "drill";
      rec.xyz = drill->centre;
      rec.covariance = drill->centre_covariance;
      rec.tip = drill->tip;
      rec.tip_covariance = options_.drill_tip_sigma_scale * options_.drill_tip_sigma_scale *
                           drill->tip_covariance;
      rec.bwb_axis = drill->axis;
      rec.drill_sigma0 = drill->sigma0_hat;
      rec.drill_cameras = MeasuredCameras(*drill);
    } else if (options_.estimate_tip && last_drill_ &&
               sets_ - last_drill_set_ <= options_.drill_axis_max_age) {
      // No drill fix this time, a recent one: its axis is a better bit direction than this
      // frame's bit lines (on the rendered room sequence, the bit lines' tip misses by ~0.1 m
      // when the drill measurement fails; the axis turns ~4 deg per frame).
      // Its covariance: the centre's plus the axis', widened by the turn since (per tangent
      // component), times the bit length squared (tip = C + L a).
      const double l = options_.drill.geometry.bit_length_m;
      const Eigen::Vector3d& a = last_drill_->axis;
      const double turn =
          options_.drill_prior_axis_sigma_rad * static_cast<double>(sets_ - last_drill_set_);
      rec.tip = rec.xyz + l * a;
      rec.tip_covariance =
          rec.covariance +
          l * l *
              (options_.drill_tip_sigma_scale * options_.drill_tip_sigma_scale *
                   last_drill_->axis_covariance +
               (Eigen::Matrix3d::Identity() - a * a.transpose()) * (turn * turn));
    } else if (options_.estimate_tip) {
      const Clock::time_point t2 = Clock::now();
      try {
        if (bits.size() >= 2) {
          const TipResult t = EstimateTip(rig_, rec.xyz, rec.covariance, bits, options_.tip);
          rec.tip = t.tip;
          rec.tip_covariance = t.covariance;
        }
      } catch (const GeometryError&) {
        rec.tip.reset();
        rec.tip_covariance.reset();
      }
      timer_.Add("tip", MsSince(t2));
    }
  }
  // A weak detection (above) not measured in the drill fix is in no fix: back to detection.
  for (int k = 0; k < n; ++k) {
    if (weak_detection[k] && !(drill && drill_status[k].rfind("used", 0) == 0)) send_back[k] = true;
  }
  // A fix not made by the drill adjustment (the template path's, the drill track's) far from the
  // drill track (TrackerOptions::template_max_chi): the distance joins its covariance, or no fix.
  if (rec.has_fix && !drill && !track_fix && any_weak_detection) {
    // The template path's fix of the two cameras (the drill track's left the weak one out).
    withheld = "no fix: a weak detection with one other camera on a weak track";
  } else if (rec.has_fix && !drill && track_ &&
             sets_ - track_->set <= options_.recovery_max_age_sets) {
    // The drill track's prediction when there is one, else its last point with the motion's
    // sigma per frame set since.
    Eigen::Vector3d reference = track_->xyz;
    Eigen::Matrix3d reference_covariance;
    if (predicted) {
      reference = *predicted;
      reference_covariance = predicted_covariance;
    } else {
      const double s =
          options_.track_prediction_sigma_m * static_cast<double>(sets_ - track_->set);
      reference_covariance = track_->covariance + Eigen::Matrix3d::Identity() * (s * s);
    }
    const Eigen::Vector3d d = rec.xyz - reference;
    if (MahalanobisDistance(d, rec.covariance + reference_covariance) >
        options_.template_max_chi) {
      rec.covariance += d * d.transpose();
      if (rec.tip_covariance) *rec.tip_covariance += d * d.transpose();
      // Farther than a single camera's weakest drill fix may be uncertain: no fix.
      if (d.norm() > options_.drill_monocular_max_sigma_m) {
        char why[160];
        std::snprintf(why, sizeof(why), "no fix: the %s fix's point is %.0f mm from the drill track's",
                      rec.method.empty() ? "template" : rec.method.c_str(), d.norm() * 1e3);
        withheld = why;
      }
    }
  }
  // Each answered camera's verdict (CameraProcessor::Feedback), given after the loop.
  std::vector<std::optional<CameraRefinement>> feedback(n);
  for (int k = 0; k < n; ++k) {
    const CameraRefinement& cr = ref.cameras[k];
    CameraTrackState& cs = rec.cameras[k];
    cs.match_class = MatchClassName(cr.match_class);
    cs.class_index = MatchClassIndex(cr.match_class);
    cs.used = cr.used && !send_back[k];
    cs.residual_px = cr.residual_px;
    if (cr.pixel) {
      cs.c = cr.pixel->c;
      cs.r = cr.pixel->r;
    }
    if (answered[k] && !outputs[k].candidates.empty()) cs.score = outputs[k].candidates.front().score;
    if (answered[k] && ref.has_fix && !cr.used && cs.status.empty()) {
      // Present but left out of the fix: say why (no candidate, or the refinement rejected it).
      char why[128];
      if (outputs[k].candidates.empty()) {
        std::snprintf(why, sizeof(why), "no candidate found");
      } else {
        // How far its match is from the fix's projection: what made the refinement drop it.
        const PixelPoint& mine = cr.pixel ? *cr.pixel : outputs[k].candidates.front().pixel;
        PixelPoint proj;
        double off_px = std::nan("");
        if (rig_.cameras[k].ProjectToPixel(ref.point, &proj) == ProjectionStatus::kOk) {
          off_px = std::hypot(proj.c - mine.c, proj.r - mine.r);
        }
        const bool chosen_here = std::any_of(chosen.begin(), chosen.end(),
                                             [k](const CameraMatch& c) { return c.camera == k; });
        if (!chosen_here) {
          // The epipolar correspondence chose none of its candidates.
          std::snprintf(why, sizeof(why), "no candidate matched the others' (%.1f px from the fix)",
                        off_px);
        } else {
          std::snprintf(why, sizeof(why), "rejected by the refinement (%s; %.1f px from the fix)",
                        cs.match_class.c_str(), off_px);
        }
      }
      cs.status = why;
      if (budgeted[k] && outputs[k].candidates.empty()) {
        std::snprintf(why, sizeof(why),
                      "left out of the last fixes: re-searched only (detection every %d sets)",
                      options_.failing_detection_every);
        cs.status = why;
      }
      if (idle[k] && outputs[k].candidates.empty()) {
        std::snprintf(why, sizeof(why),
                      "left out of the last fixes: %s (re-search and drill measurement every %d "
                      "sets)",
                      budgeted[k] ? "idle" : "detected only", options_.failing_research_every);
        cs.status = why;
      }
    }
    if (weak_detection[k] && send_back[k]) {
      cs.status = "a weak detection with one other camera on a weak track: not used, back to "
                  "detection";
    } else if (send_back[k]) {
      char why[128];
      std::snprintf(why, sizeof(why), "its match does not fit the %s fix: back to detection",
                    track_fix ? "drill track's" : drill ? "drill" : "drill track's predicted");
      cs.status = why;
    } else if (track_fix && cr.used) {
      cs.status = track_note;
    }
    rec.n_cameras += cr.used && !send_back[k];
    if (cr.used && cr.pixel && !send_back[k]) {
      // The match's a priori sigma: the chosen one's, else the stage's best candidate's.
      double sigma_px = 1.0;
      if (answered[k] && !outputs[k].candidates.empty()) {
        sigma_px = outputs[k].candidates.front().sigma_px;
      }
      for (const CameraMatch& m : chosen) {
        if (m.camera == k) sigma_px = m.sigma_px;
      }
      rec.observations.push_back({k, cr.pixel->c, cr.pixel->r, sigma_px});
    }
    cs.drill = drill_status[k];
    if (!answered[k]) continue;
    if (send_back[k]) {
      feedback[k] = CameraRefinement();
      continue;
    }
    if (drill && drill_status[k].rfind("used", 0) == 0) {
      // Re-anchor the camera on the adjusted model: its tracked point is the apparent centre
      // (bwb_model.h) of the drill fix, so that LK does not drift along the stripes.
      PixelPoint p;
      if (PredictBwbPixel(rig_.cameras[k], drill->centre, drill->axis, options_.bwb, &p) ==
              ProjectionStatus::kOk &&
          rig_.cameras[k].InImage(p)) {
        CameraRefinement anchored = cr;
        anchored.used = true;
        anchored.pixel = p;
        feedback[k] = anchored;
        continue;
      }
    }
    feedback[k] = cr;
  }
  {
    // A camera left in detection whose refined point is not one of its candidates (a re-found
    // match) may pick its template by verifying rotations there (CameraFrontend::SetRefined: a
    // few near a candidate's angle, ~0.1 ms; all of them without one, ~2 ms); a tracked camera's
    // Feedback takes microseconds, and waking the workers costs more (measured: the median
    // latency rose 1-3 ms when every set shared them out). So they are shared out like the
    // re-searches (research_on_workers) only in sets that re-searched and with at least two
    // cameras not tracked: one such camera's work cannot be split. Each Feedback touches only its
    // own stage.
    std::vector<int> cameras;
    int untracked = 0;
    for (int k = 0; k < n; ++k) {
      if (!feedback[k]) continue;
      cameras.push_back(k);
      untracked += !(outputs[k].mode == "tracking" && !outputs[k].candidates.empty());
    }
    const bool share = options_.research_on_workers && researched && untracked >= 2;
    const Clock::time_point tf = Clock::now();
    ShareOut(cameras, share, [&](size_t j, bool) {
      workers_[cameras[j]].processor->Feedback(*feedback[cameras[j]]);
    });
    timer_.Add("feedback", MsSince(tf));
  }
  if (!withheld.empty()) {
    // Not a fix: neither the drill track's nor the anchor's next point.
    drill.reset();
    track_fix.reset();
    rec.has_fix = false;
    rec.method.clear();
    rec.drill_cameras = 0;
    rec.drill_sigma0 = 0.0;
    rec.xyz.setZero();
    rec.covariance.setZero();
    rec.tip.reset();
    rec.tip_covariance.reset();
    rec.bwb_axis.reset();
    rec.n_cameras = 0;
    rec.observations.clear();
    for (CameraTrackState& cs : rec.cameras) {
      if (cs.used) cs.status = withheld;
      cs.used = false;
    }
  }
  // The detection budget's count (failing_detection_every): left out of a fix that two or more
  // other cameras made; anything else (used, no fix, no frame) starts it again.
  // In the fix: its match used, or its drill measurement (a drill fix).
  std::vector<bool> in_fix(n, false);
  int in_fix_cameras = 0;
  for (int k = 0; k < n; ++k) {
    in_fix[k] = rec.has_fix && (rec.cameras[k].used || rec.cameras[k].drill.rfind("used", 0) == 0);
    in_fix_cameras += in_fix[k];
  }
  for (int k = 0; k < n; ++k) {
    const bool left_out = answered[k] && rec.has_fix && !in_fix[k] && in_fix_cameras >= 2;
    left_out_sets_[k] = left_out ? left_out_sets_[k] + 1 : 0;
  }
  rec.drill_measured = drill_measured;
  if (drill) {
    rec.n_cameras = drill->num_cameras_used();
    last_drill_ = drill;
    last_drill_set_ = sets_;
    if (drill->num_cameras_used() >= 2) {
      anchor_before_ = anchor_;
      anchor_ = TrackPoint{rec.xyz, rec.covariance, sets_};
    }
  }
  if (drill || (track_fix && track_fix_rays > 0)) {
    track_before_ = track_;
    track_ = TrackPoint{rec.xyz, rec.covariance, sets_};
  }
  ++sets_;
  // The refinement's own point: its projections are where the matches are (the apparent
  // centres), for the next frame's hints and re-search.
  // Without one, the drill fix's centre (its projections are a few pixels from the apparent
  // centres: close enough for the hints).
  previous_ = refined.has_fix ? std::optional<Eigen::Vector3d>(refined.point) : std::nullopt;
  if (!previous_ && drill) previous_ = drill->centre;
  // The refinement's point was wrong: the fix's.
  if (drill_over_refinement) previous_ = drill->centre;
  if (track_fix) previous_ = track_fix;
  if (options_.motion_stage) {
    options_.motion_stage->Feedback(set, previous_);
    for (const auto& [stage, ms] : options_.motion_stage->TakeTimes()) timer_.Add(stage, ms);
  }
  rec.latency_ms = MsSince(t0);
  timer_.Add("total", rec.latency_ms);
  // CPU time: the tracker's thread, and with the cameras' workers the set's whole cost.
  const double own_cpu_ms = ThreadCpuMs() - cpu0_ms;
  timer_.Add("tracker cpu", own_cpu_ms);
  timer_.Add("set cpu", own_cpu_ms + cameras_cpu_ms);
  return rec;
}

}  // namespace collinear
