#include "frontend/tracker.h"

#include <cmath>

#include "estimation/errors.h"

namespace collinear {

namespace {
using Clock = std::chrono::steady_clock;
double MsSince(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}
}  // namespace

bool TrackerOptions::Check(std::string* error) const {
  if (!refinement.Check(error) || !correspondence.Check(error) || !tip.Check(error)) return false;
  if (!(camera_timeout_ms >= 0.0)) {
    *error = "camera_timeout_ms must be >= 0 (0: wait for every camera)";
    return false;
  }
  if (queue_capacity < 1) {
    *error = "queue_capacity must be >= 1";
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
        try {
          job->result->set_value(processor->Process(job->frame, job->hint));
        } catch (const std::exception& e) {
          CameraOutput failed;
          failed.status = FrameStatus::kError;
          failed.note = e.what();
          job->result->set_value(failed);
        }
      }
    });
  }
}

Tracker::~Tracker() {
  for (Worker& w : workers_) w.queue->Close();
  for (Worker& w : workers_) {
    if (w.thread.joinable()) w.thread.join();
  }
}

TrackRecord Tracker::Process(const FrameSet& set) {
  const Clock::time_point t0 = Clock::now();
  const int n = static_cast<int>(workers_.size());
  TrackRecord rec;
  rec.frame = set.index;
  rec.t_ns = set.t_ns;
  rec.cameras.resize(n);
  std::vector<CameraOutput> outputs(n);
  std::vector<bool> answered(n, false);
  std::vector<std::shared_future<CameraOutput>> futures(n);
  std::vector<bool> dispatched(n, false);

  // Tracking from geometry: one joint solve gives every camera its start (geometry_stage.h).
  std::optional<std::vector<std::optional<PixelPoint>>> joint;
  if (options_.motion_stage && previous_) {
    const Clock::time_point tg = Clock::now();
    joint = options_.motion_stage->Predict(set);
    timer_.Add("geometry", MsSince(tg));
  }

  // Dispatch every camera that is free and has a frame.
  for (int k = 0; k < n; ++k) {
    Worker& w = workers_[k];
    rec.cameras[k].camera = rig_.cameras[k].name();
    if (w.has_pending) {
      if (w.pending.wait_for(std::chrono::seconds(0)) == std::future_status::ready) {
        w.has_pending = false;  // a late result of an earlier set: discarded
      } else {
        rec.cameras[k].status = "busy with an earlier frame set (late)";
        rec.cameras[k].mode = "late";
        continue;
      }
    }
    if (k >= static_cast<int>(set.frames.size()) || set.frames[k].status != FrameStatus::kOk) {
      rec.cameras[k].mode = "missing";
      rec.cameras[k].status =
          k < static_cast<int>(set.frames.size()) ? FrameStatusName(set.frames[k].status) : "absent";
      continue;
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
    job.result = std::make_shared<std::promise<CameraOutput>>();
    futures[k] = job.result->get_future().share();
    w.pending = futures[k];
    w.has_pending = true;
    w.queue->Push(std::move(job));
    dispatched[k] = true;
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
  const ResearchFunction research = [&](int camera, const PixelPoint& predicted,
                                        CameraMatch* found) {
    if (!answered[camera]) return false;
    return workers_[camera].processor->Research(predicted, found);
  };
  const RefinementResult ref =
      RefineMatches(rig_, chosen, previous_, research, options_.refinement);
  timer_.Add("refinement", MsSince(t1));

  // Tip.
  rec.has_fix = ref.has_fix;
  rec.geometry = GeometrySourceName(ref.geometry);
  if (ref.has_fix) {
    rec.xyz = ref.point;
    rec.covariance = ref.covariance;
    rec.sigma0_px = ref.sigma0_px;
    if (options_.estimate_tip) {
      const Clock::time_point t2 = Clock::now();
      std::vector<BitObservation> bits;
      for (int k = 0; k < n; ++k) {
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
      try {
        if (bits.size() >= 2) {
          rec.tip = EstimateTip(rig_, ref.point, ref.covariance, bits, options_.tip).tip;
        }
      } catch (const GeometryError&) {
        rec.tip.reset();
      }
      timer_.Add("tip", MsSince(t2));
    }
  }
  for (int k = 0; k < n; ++k) {
    const CameraRefinement& cr = ref.cameras[k];
    CameraTrackState& cs = rec.cameras[k];
    cs.match_class = MatchClassName(cr.match_class);
    cs.class_index = MatchClassIndex(cr.match_class);
    cs.used = cr.used;
    cs.residual_px = cr.residual_px;
    if (cr.pixel) {
      cs.c = cr.pixel->c;
      cs.r = cr.pixel->r;
    }
    if (answered[k] && !outputs[k].candidates.empty()) cs.score = outputs[k].candidates.front().score;
    rec.n_cameras += cr.used;
    if (answered[k]) workers_[k].processor->Feedback(cr);
  }
  previous_ = ref.has_fix ? std::optional<Eigen::Vector3d>(ref.point) : std::nullopt;
  if (options_.motion_stage) options_.motion_stage->Feedback(set, previous_);
  rec.latency_ms = MsSince(t0);
  timer_.Add("total", rec.latency_ms);
  return rec;
}

}  // namespace collinear
