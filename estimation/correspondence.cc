#include "estimation/correspondence.h"

#include <cmath>
#include <functional>

#include "estimation/errors.h"
#include "estimation/intersection.h"

namespace collinear {

bool CorrespondenceOptions::Check(std::string* error) const {
  if (!(max_sigma0 > 0.0)) {
    *error = "max_sigma0 must be > 0";
    return false;
  }
  if (!(min_depth_m >= 0.0 && max_depth_m > min_depth_m)) {
    *error = "need 0 <= min_depth_m < max_depth_m";
    return false;
  }
  if (max_candidates < 1) {
    *error = "max_candidates must be >= 1";
    return false;
  }
  return true;
}

namespace {

struct Tested {
  bool ok = false;
  Eigen::Vector3d point;
  double sigma0 = 0.0;
};

// Intersects the given candidates with their own sigmas and applies the depth / volume tests.
Tested Test(const Rig& rig, const std::vector<const CameraMatch*>& set,
            const CorrespondenceOptions& opt) {
  Tested t;
  std::vector<IntersectionObservation> obs(set.size());
  for (size_t i = 0; i < set.size(); ++i) {
    const Camera& cam = rig.cameras[set[i]->camera];
    obs[i].camera = set[i]->camera;
    obs[i].measured = cam.PixelToPhoto(set[i]->pixel);
    obs[i].sigma_mm = set[i]->sigma_px * cam.pixel_size_mm();
  }
  IntersectionResult r;
  try {
    r = IntersectPoint(rig, obs);
  } catch (const GeometryError&) {
    return t;
  }
  const bool box = (opt.volume_lo.array() <= opt.volume_hi.array()).all();
  if (box && ((r.point.array() < opt.volume_lo.array()).any() ||
              (r.point.array() > opt.volume_hi.array()).any())) {
    return t;
  }
  for (const CameraMatch* m : set) {
    const double depth = (r.point - rig.cameras[m->camera].center()).norm();
    if (depth < opt.min_depth_m || depth > opt.max_depth_m) return t;
  }
  t.sigma0 = r.redundancy > 0 ? r.sigma0_hat : 0.0;
  t.ok = std::isfinite(t.sigma0) && t.sigma0 <= opt.max_sigma0;
  t.point = r.point;
  return t;
}

}  // namespace

CorrespondenceResult ChooseByEpipolarCorrespondence(
    const Rig& rig,
    const std::vector<std::vector<CameraMatch>>& candidates,
    const CorrespondenceOptions& options) {
  std::string error;
  if (!options.Check(&error)) throw InputError("", 0, "correspondence options", error);
  const int n = static_cast<int>(candidates.size());
  if (n != static_cast<int>(rig.cameras.size())) {
    throw InputError("", 0, "candidates", "one candidate list per rig camera expected");
  }
  std::vector<int> count(n);
  for (int k = 0; k < n; ++k) {
    count[k] = std::min<int>(options.max_candidates, candidates[k].size());
    for (int i = 0; i < count[k]; ++i) {
      if (candidates[k][i].camera != k) {
        throw InputError("", 0, "candidates", "candidate of list " + std::to_string(k) +
                                                  " names camera " +
                                                  std::to_string(candidates[k][i].camera));
      }
    }
  }
  CorrespondenceResult best;
  // Pairwise compatibility, indexed [a][b][i * kMax + j].
  const int kMax = options.max_candidates;
  std::vector<std::vector<std::vector<char>>> ok(n, std::vector<std::vector<char>>(n));
  for (int a = 0; a < n; ++a) {
    for (int b = a + 1; b < n; ++b) {
      ok[a][b].assign(kMax * kMax, 0);
      for (int i = 0; i < count[a]; ++i) {
        for (int j = 0; j < count[b]; ++j) {
          ++best.num_pairs_tested;
          ok[a][b][i * kMax + j] = Test(rig, {&candidates[a][i], &candidates[b][j]}, options).ok;
        }
      }
    }
  }
  // Depth-first over cameras: choice -1 (none) or a candidate compatible with every earlier
  // choice. Sets of three or more are confirmed by a joint test.
  std::vector<int> choice(n, -1);
  int best_size = 1;
  double best_score = -1e300;
  std::vector<int> best_choice;
  std::function<void(int, int, double)> search = [&](int k, int size, double score) {
    if (k == n) {
      if (size < 2 || size < best_size || (size == best_size && score <= best_score)) return;
      std::vector<const CameraMatch*> set;
      for (int c = 0; c < n; ++c) {
        if (choice[c] >= 0) set.push_back(&candidates[c][choice[c]]);
      }
      const Tested t = Test(rig, set, options);
      if (!t.ok) return;
      best_size = size;
      best_score = score;
      best_choice = choice;
      best.point = t.point;
      best.sigma0 = t.sigma0;
      return;
    }
    // Bound: even choosing every remaining camera cannot beat the best size.
    if (size + (n - k) < best_size) return;
    for (int i = 0; i < count[k]; ++i) {
      bool compatible = true;
      for (int c = 0; c < k && compatible; ++c) {
        if (choice[c] >= 0) compatible = ok[c][k][choice[c] * kMax + i];
      }
      if (!compatible) continue;
      choice[k] = i;
      search(k + 1, size + 1, score + candidates[k][i].score);
    }
    choice[k] = -1;
    search(k + 1, size, score);
  };
  search(0, 0, 0.0);
  for (int c = 0; c < static_cast<int>(best_choice.size()); ++c) {
    if (best_choice[c] >= 0) best.matches.push_back(candidates[c][best_choice[c]]);
  }
  return best;
}

}  // namespace collinear
