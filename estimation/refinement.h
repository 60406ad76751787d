// The refinement stage of the real-time tracker (section 3.2.4, Figure 3.9, Table 3.3): the
// statistics of multi-camera intersections decide which per-camera matches are right, find the
// target again in cameras that lost it, and classify every match.
//
//  1. Matches with a good matching score (NCC >= good_score) are intersected. When the square
//     root of the estimated reference variance, in pixels, is at most max_sigma0_px (5 px in the
//     dissertation), the current frame's geometry is good.
//  2. Otherwise, with more than two good matches, subsets are re-adjusted: the largest subset
//     whose sigma0 passes wins, and among subsets of that size the one with the lowest sigma0
//     (the dissertation's "set with the lowest reference variance"). Preferring the largest
//     passing subset keeps a two-camera subset (redundancy 1) from beating a consistent
//     three-camera one by chance.
//  3. Cameras outside the chosen set (no match, a poor score, or rejected in step 2) are searched
//     again in a small window around the projection of the 3D result; re-found matches join the
//     adjustment when they keep sigma0 within the threshold.
//  4. When the current frame gives no good geometry (fewer than two good matches, or no passing
//     subset), the previous frame's 3D result, when there is one, is projected instead, and the
//     re-found matches are adjusted as in steps 1-2.
// The sigma0 test uses a priori sigmas of max(1 px, the match's sigma_px): with sigma_px <= 1 the
// statistic is the dissertation's "square root of the reference variance in pixels"; a coarser
// detection is tested against its own, larger sigma.
#ifndef COLLINEAR_ESTIMATION_REFINEMENT_H_
#define COLLINEAR_ESTIMATION_REFINEMENT_H_

#include <functional>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "estimation/camera.h"

namespace collinear {

struct CameraMatch {
  int camera = -1;         // index into the rig
  PixelPoint pixel;        // px
  double score = 0.0;      // matching score (NCC, -1..1)
  double sigma_px = 1.0;   // a priori sigma of c and r, px
  bool from_tracking = false;  // the frontend's mode: tracking (true) or detection (false)
};

// Table 3.3 of the dissertation, index in the comment.
enum class MatchClass {
  kNone,                         // no usable match in this camera this frame
  kDetection,                    // 0: good-score detection, used as it is
  kTracking,                     // 1: good-score tracking, used as it is
  kRefinedLargeResidual,         // 2: good score but a large residual, #good > 2, current geometry
  kRefinedCurrentMoreThanTwo,    // 3: not-good score, #good > 2, current frame's geometry
  kRefinedCurrentTwo,            // 4: not-good score, #good == 2, current frame's geometry
  kRefinedPreviousLessThanTwo,   // 5: not-good score, #good < 2, previous frame's geometry
  kRefinedPreviousTwo,           // 6: not-good score, #good >= 2 but failing, previous geometry
  kUnrefined,                    // 7: not-good score and no geometry to refine it with
};
const char* MatchClassName(MatchClass c);
// The Table 3.3 index (0..7), or -1 for kNone.
int MatchClassIndex(MatchClass c);

enum class GeometrySource { kNone, kCurrent, kPrevious };
const char* GeometrySourceName(GeometrySource s);

struct RefinementOptions {
  double good_score = 0.8;      // NCC at or above this is a good matching score
  double max_sigma0_px = 5.0;   // threshold on the square root of the reference variance, px
  // A re-found match must itself score at least this to be considered (NCC).
  double min_research_score = 0.6;

  bool Check(std::string* error) const;
};

// Searches camera `camera` near `predicted` (px); returns true and fills `found` when the target
// is found there. Supplied by the frontend.
using ResearchFunction =
    std::function<bool(int camera, const PixelPoint& predicted, CameraMatch* found)>;

// One re-search of a batch: the camera and the projection to search near (px).
struct ResearchRequest {
  int camera = -1;
  PixelPoint predicted;
};
// The re-searches of one refinement step together (each camera at most once), so that the
// frontend may run them in parallel: fills (*found)[i] (sized like requests, all empty on entry)
// when request i's camera found the target. The refinement consumes the results in camera order,
// so the result does not depend on the order or the threads they ran in.
using ResearchBatchFunction = std::function<void(const std::vector<ResearchRequest>& requests,
                                                 std::vector<std::optional<CameraMatch>>* found)>;

struct CameraRefinement {
  MatchClass match_class = MatchClass::kNone;
  bool used = false;                         // in the final adjustment
  std::optional<PixelPoint> pixel;           // the final match (px), when any
  std::optional<PixelPoint> predicted;       // projection used for a re-search, when any
  double residual_px = 0.0;                  // |residual| in the final adjustment, px
  double sigma_px = 0.0;                     // a priori sigma of the final match, px (when used)
};

struct RefinementResult {
  bool has_fix = false;
  GeometrySource geometry = GeometrySource::kNone;
  Eigen::Vector3d point = Eigen::Vector3d::Zero();          // m
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();     // a priori (sigma0 = 1), m^2
  double sigma0_px = 0.0;  // sqrt of the reference variance of the final adjustment, px (NaN: r=0)
  int redundancy = 0;
  int num_adjustments = 0;  // intersections run, for timing statistics
  std::vector<CameraRefinement> cameras;  // one per rig camera
};

// matches: at most one per camera (the frontend's best), any order. previous: the previous frame's
// 3D result when it was a fix. research may be empty (no re-search).
RefinementResult RefineMatches(const Rig& rig,
                               const std::vector<CameraMatch>& matches,
                               const std::optional<Eigen::Vector3d>& previous,
                               const ResearchFunction& research,
                               const RefinementOptions& options);

// The same with the re-searches of a step handed over as one batch (research may be empty).
// RefineMatches is this with `research` called request by request, in camera order.
RefinementResult RefineMatchesBatched(const Rig& rig,
                                      const std::vector<CameraMatch>& matches,
                                      const std::optional<Eigen::Vector3d>& previous,
                                      const ResearchBatchFunction& research,
                                      const RefinementOptions& options);

}  // namespace collinear

#endif  // COLLINEAR_ESTIMATION_REFINEMENT_H_
