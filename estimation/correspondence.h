// Choosing the right detection candidate in every camera by epipolar correspondence (section
// 3.2.2, Figure 3.8). Each camera offers its top candidates (five in the dissertation). Two
// candidates in two cameras correspond when the point one sees lies within a buffer of the other's
// epipolar curve and between the nearest and farthest depth of the working volume (the vertical
// line locus). The buffer is the two candidates' own position sigmas, scaled by a chi-square
// bound: a close target has a larger template and a larger position uncertainty in pixels, so the
// buffer widens with the candidate's scale, as the dissertation widened it with distance.
//
// The two-camera residual used for the test is the reprojection residual of the two-ray
// intersection, which for two cameras is the distance to the epipolar curve split between the two
// images; with lens distortion it is the exact model's, not a straight-line approximation.
//
// The chosen set maximises the number of cameras (a set of three or more must also pass a joint
// intersection test), then the sum of matching scores.
#ifndef COLLINEAR_ESTIMATION_CORRESPONDENCE_H_
#define COLLINEAR_ESTIMATION_CORRESPONDENCE_H_

#include <string>
#include <vector>

#include <Eigen/Core>

#include "estimation/camera.h"
#include "estimation/refinement.h"

namespace collinear {

struct CorrespondenceOptions {
  // Pair and set test: the whitened residual's square root of the reference variance must be at
  // most this (dimensionless; with sigmas honest, 3 rejects ~0.3% of right pairs).
  double max_sigma0 = 3.0;
  // Working volume along each ray (the vertical line locus): depth from the camera, m.
  double min_depth_m = 0.3;
  double max_depth_m = 15.0;
  // Optional working-volume box (m); ignored when lo > hi in any axis.
  Eigen::Vector3d volume_lo = Eigen::Vector3d::Constant(1.0);
  Eigen::Vector3d volume_hi = Eigen::Vector3d::Constant(-1.0);
  // At most this many candidates per camera are considered.
  int max_candidates = 5;

  bool Check(std::string* error) const;
};

struct CorrespondenceResult {
  std::vector<CameraMatch> matches;  // the chosen candidate per camera in the set
  Eigen::Vector3d point = Eigen::Vector3d::Zero();
  double sigma0 = 0.0;
  int num_pairs_tested = 0;
};

// candidates[k]: the candidates of rig camera k (CameraMatch::camera must be k), best first.
// Returns an empty set when no two cameras correspond.
CorrespondenceResult ChooseByEpipolarCorrespondence(
    const Rig& rig,
    const std::vector<std::vector<CameraMatch>>& candidates,
    const CorrespondenceOptions& options);

}  // namespace collinear

#endif  // COLLINEAR_ESTIMATION_CORRESPONDENCE_H_
