#include "estimation/refinement.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "estimation/errors.h"
#include "estimation/intersection.h"

namespace collinear {

const char* MatchClassName(MatchClass c) {
  switch (c) {
    case MatchClass::kNone:
      return "none";
    case MatchClass::kDetection:
      return "detection";
    case MatchClass::kTracking:
      return "tracking";
    case MatchClass::kRefinedLargeResidual:
      return "refined: good score, large residual (current geometry)";
    case MatchClass::kRefinedCurrentMoreThanTwo:
      return "refined: poor score, >2 good (current geometry)";
    case MatchClass::kRefinedCurrentTwo:
      return "refined: poor score, 2 good (current geometry)";
    case MatchClass::kRefinedPreviousLessThanTwo:
      return "refined: poor score, <2 good (previous geometry)";
    case MatchClass::kRefinedPreviousTwo:
      return "refined: poor score, >=2 good failing (previous geometry)";
    case MatchClass::kUnrefined:
      return "unrefined: poor score, no geometry";
  }
  return "?";
}

int MatchClassIndex(MatchClass c) {
  return c == MatchClass::kNone ? -1 : static_cast<int>(c) - 1;
}

const char* GeometrySourceName(GeometrySource s) {
  switch (s) {
    case GeometrySource::kNone:
      return "none";
    case GeometrySource::kCurrent:
      return "current";
    case GeometrySource::kPrevious:
      return "previous";
  }
  return "?";
}

bool RefinementOptions::Check(std::string* error) const {
  if (!(good_score > -1.0 && good_score <= 1.0)) {
    *error = "good_score must be in (-1, 1]";
    return false;
  }
  if (!(max_sigma0_px > 0.0)) {
    *error = "max_sigma0_px must be > 0";
    return false;
  }
  if (!(min_research_score > -1.0 && min_research_score <= 1.0)) {
    *error = "min_research_score must be in (-1, 1]";
    return false;
  }
  return true;
}

namespace {

struct Adjustment {
  bool ok = false;
  double sigma0_px = std::numeric_limits<double>::infinity();
  IntersectionResult result;
};

// Intersects the matches `set` (indices into `pool`) with a priori sigmas of max(1 px, sigma_px)
// for the test statistic: with matches of sigma <= 1 px (tracking) sigma0 is the dissertation's
// in pixels; a detection whose own sigma is larger (a coarse template scale, e.g. 2.5 px) is
// tested against that sigma, so two honest detections 4-5 px off the truth are not rejected at
// 5 px (ds10 frames 0 and 2 had sigma0 6.2 px unit-weighted, 2.7 whitened). Then, when the a
// priori sigmas differ from the test's, once more with them for the covariance. A degenerate set
// is not ok.
Adjustment Adjust(const Rig& rig, const std::vector<CameraMatch>& pool, const std::vector<int>& set,
                  bool with_covariance, int* counter) {
  Adjustment adj;
  if (set.size() < 2) return adj;
  std::vector<IntersectionObservation> obs(set.size());
  bool unit = true;
  for (size_t i = 0; i < set.size(); ++i) {
    const CameraMatch& m = pool[set[i]];
    const Camera& cam = rig.cameras[m.camera];
    obs[i].camera = m.camera;
    obs[i].measured = cam.PixelToPhoto(m.pixel);
    const double test_sigma_px = std::max(1.0, m.sigma_px);
    obs[i].sigma_mm = test_sigma_px * cam.pixel_size_mm();
    unit = unit && m.sigma_px == test_sigma_px;
  }
  try {
    ++*counter;
    adj.result = IntersectPoint(rig, obs);
    adj.sigma0_px = adj.result.redundancy > 0 ? adj.result.sigma0_hat : 0.0;
    if (with_covariance && !unit) {
      for (size_t i = 0; i < set.size(); ++i) {
        obs[i].sigma_mm = pool[set[i]].sigma_px * rig.cameras[pool[set[i]].camera].pixel_size_mm();
      }
      ++*counter;
      const IntersectionResult weighted = IntersectPoint(rig, obs);
      adj.result.point = weighted.point;
      adj.result.covariance = weighted.covariance;
      adj.result.residuals_mm = weighted.residuals_mm;
    }
    adj.ok = std::isfinite(adj.sigma0_px);
  } catch (const GeometryError&) {
    adj.ok = false;
  }
  return adj;
}

// Step 2: the largest subset (size >= 2) of `set` whose sigma0 passes, lowest sigma0 among equal
// sizes. Returns the chosen subset (empty when none passes).
std::vector<int> BestSubset(const Rig& rig, const std::vector<CameraMatch>& pool,
                            const std::vector<int>& set, double threshold, int* counter) {
  const int n = static_cast<int>(set.size());
  for (int size = n; size >= 2; --size) {
    std::vector<int> best;
    double best_sigma0 = std::numeric_limits<double>::infinity();
    for (unsigned mask = 0; mask < (1u << n); ++mask) {
      if (__builtin_popcount(mask) != size) continue;
      std::vector<int> subset;
      for (int i = 0; i < n; ++i) {
        if (mask & (1u << i)) subset.push_back(set[i]);
      }
      const Adjustment a = Adjust(rig, pool, subset, false, counter);
      if (a.ok && a.sigma0_px <= threshold && a.sigma0_px < best_sigma0) {
        best_sigma0 = a.sigma0_px;
        best = subset;
      }
    }
    if (!best.empty()) return best;
  }
  return {};
}

bool Contains(const std::vector<int>& v, int x) { return std::find(v.begin(), v.end(), x) != v.end(); }

}  // namespace

RefinementResult RefineMatches(const Rig& rig,
                               const std::vector<CameraMatch>& matches,
                               const std::optional<Eigen::Vector3d>& previous,
                               const ResearchFunction& research,
                               const RefinementOptions& options) {
  ResearchBatchFunction batch;
  if (research) {
    batch = [&research](const std::vector<ResearchRequest>& requests,
                        std::vector<std::optional<CameraMatch>>* found) {
      for (size_t i = 0; i < requests.size(); ++i) {
        CameraMatch m;
        if (research(requests[i].camera, requests[i].predicted, &m)) (*found)[i] = m;
      }
    };
  }
  return RefineMatchesBatched(rig, matches, previous, batch, options);
}

RefinementResult RefineMatchesBatched(const Rig& rig,
                                      const std::vector<CameraMatch>& matches,
                                      const std::optional<Eigen::Vector3d>& previous,
                                      const ResearchBatchFunction& research,
                                      const RefinementOptions& options) {
  std::string error;
  if (!options.Check(&error)) throw InputError("", 0, "refinement options", error);
  const int num_cameras = static_cast<int>(rig.cameras.size());
  RefinementResult out;
  out.cameras.resize(num_cameras);
  // The pool of matches: the frontend's, then any re-found ones appended.
  std::vector<CameraMatch> pool;
  std::vector<int> match_of_camera(num_cameras, -1);
  for (const CameraMatch& m : matches) {
    if (m.camera < 0 || m.camera >= num_cameras) {
      throw InputError("", 0, "camera", "match for camera index " + std::to_string(m.camera) +
                                            " outside the rig");
    }
    if (match_of_camera[m.camera] >= 0) {
      throw InputError("", 0, "camera", "two matches for camera " + rig.cameras[m.camera].name());
    }
    match_of_camera[m.camera] = static_cast<int>(pool.size());
    pool.push_back(m);
    out.cameras[m.camera].pixel = m.pixel;
  }
  std::vector<int> good;
  for (size_t i = 0; i < pool.size(); ++i) {
    if (pool[i].score >= options.good_score) good.push_back(static_cast<int>(i));
  }
  const int num_good = static_cast<int>(good.size());
  const double thr = options.max_sigma0_px;

  // Steps 1-2: the current frame's geometry.
  std::vector<int> used;
  if (num_good >= 2) {
    const Adjustment all = Adjust(rig, pool, good, false, &out.num_adjustments);
    if (all.ok && all.sigma0_px <= thr) {
      used = good;
    } else if (num_good > 2) {
      used = BestSubset(rig, pool, good, thr, &out.num_adjustments);
    }
  }
  std::vector<int> refined;  // pool indices of re-found matches
  auto research_near = [&](const Eigen::Vector3d& point, const std::vector<int>& skip_cameras,
                           MatchClass cls) {
    if (!research) return;
    std::vector<ResearchRequest> requests;  // in camera order
    for (int c = 0; c < num_cameras; ++c) {
      if (std::find(skip_cameras.begin(), skip_cameras.end(), c) != skip_cameras.end()) continue;
      PixelPoint predicted;
      if (rig.cameras[c].ProjectToPixel(point, &predicted) != ProjectionStatus::kOk ||
          !rig.cameras[c].InImage(predicted)) {
        continue;
      }
      out.cameras[c].predicted = predicted;
      requests.push_back({c, predicted});
    }
    if (requests.empty()) return;
    std::vector<std::optional<CameraMatch>> results(requests.size());
    research(requests, &results);
    for (size_t i = 0; i < requests.size(); ++i) {
      if (!results[i] || results[i]->score < options.min_research_score) continue;
      CameraMatch found = *results[i];
      const int c = requests[i].camera;
      found.camera = c;
      refined.push_back(static_cast<int>(pool.size()));
      pool.push_back(found);
      out.cameras[c].match_class = cls;
      out.cameras[c].pixel = found.pixel;
    }
  };

  if (!used.empty()) {
    out.geometry = GeometrySource::kCurrent;
    const Adjustment core = Adjust(rig, pool, used, false, &out.num_adjustments);
    std::vector<int> used_cameras;
    for (int i : used) used_cameras.push_back(pool[i].camera);
    // Step 3: re-search every camera outside the chosen set.
    research_near(core.result.point, used_cameras, MatchClass::kNone);
    for (int i : refined) {
      const int c = pool[i].camera;
      const int original = match_of_camera[c];
      const bool good_rejected = original >= 0 && Contains(good, original);
      out.cameras[c].match_class = good_rejected ? MatchClass::kRefinedLargeResidual
                                   : num_good > 2 ? MatchClass::kRefinedCurrentMoreThanTwo
                                                  : MatchClass::kRefinedCurrentTwo;
    }
    // A re-found match joins when it keeps sigma0 within the threshold.
    for (int i : refined) {
      std::vector<int> trial = used;
      trial.push_back(i);
      const Adjustment a = Adjust(rig, pool, trial, false, &out.num_adjustments);
      if (a.ok && a.sigma0_px <= thr) used = trial;
    }
  } else if (previous.has_value()) {
    // Step 4: the previous frame's geometry; every camera is searched near its projection, and
    // the good matches and re-found ones are adjusted together.
    out.geometry = GeometrySource::kPrevious;
    std::vector<int> keep_cameras;
    research_near(*previous, keep_cameras,
                  num_good < 2 ? MatchClass::kRefinedPreviousLessThanTwo
                               : MatchClass::kRefinedPreviousTwo);
    // Candidates: per camera the re-found match when there is one, else its good match.
    std::vector<int> candidates;
    for (int c = 0; c < num_cameras; ++c) {
      int pick = -1;
      for (int i : refined) {
        if (pool[i].camera == c) pick = i;
      }
      if (pick < 0 && match_of_camera[c] >= 0 && Contains(good, match_of_camera[c])) {
        pick = match_of_camera[c];
      }
      if (pick >= 0) candidates.push_back(pick);
    }
    const Adjustment all = Adjust(rig, pool, candidates, false, &out.num_adjustments);
    if (all.ok && all.sigma0_px <= thr) {
      used = candidates;
    } else if (candidates.size() > 2) {
      used = BestSubset(rig, pool, candidates, thr, &out.num_adjustments);
    }
  }

  // Classes of the frontend's own matches.
  for (int i = 0; i < static_cast<int>(matches.size()); ++i) {
    CameraRefinement& cr = out.cameras[pool[i].camera];
    if (cr.match_class != MatchClass::kNone) continue;  // re-found: classified above
    const bool is_good = Contains(good, i);
    if (is_good && Contains(used, i)) {
      cr.match_class = pool[i].from_tracking ? MatchClass::kTracking : MatchClass::kDetection;
    } else if (!is_good && out.geometry == GeometrySource::kNone) {
      cr.match_class = MatchClass::kUnrefined;
    } else if (is_good && out.geometry == GeometrySource::kNone) {
      cr.match_class = pool[i].from_tracking ? MatchClass::kTracking : MatchClass::kDetection;
    }
  }

  if (used.size() >= 2) {
    const Adjustment final_adj = Adjust(rig, pool, used, true, &out.num_adjustments);
    if (final_adj.ok) {
      out.has_fix = true;
      out.point = final_adj.result.point;
      out.covariance = final_adj.result.covariance;
      out.sigma0_px = final_adj.sigma0_px;
      out.redundancy = final_adj.result.redundancy;
      for (size_t k = 0; k < used.size(); ++k) {
        const CameraMatch& m = pool[used[k]];
        CameraRefinement& cr = out.cameras[m.camera];
        cr.used = true;
        cr.pixel = m.pixel;
        cr.sigma_px = m.sigma_px;
        cr.residual_px = final_adj.result.residuals_mm[k].norm() / rig.cameras[m.camera].pixel_size_mm();
      }
    }
  }
  return out;
}

}  // namespace collinear
