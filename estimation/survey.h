// The survey job (issue 3 §2): exterior orientation of installed cameras from surveyed control
// points and optional tie points, by a bundle adjustment with the IOP held.
//
//   1. Initial EOP from the rig where it has them, else a LESS resection of the camera from the
//      control points it observes (resection.h; no initial value needed).
//   2. Tie points (observed, not control) start from a LESS intersection of their rays; a tie
//      point seen by one camera only cannot be determined and its observation is left out (counted
//      and reported).
//   3. The network (network.h) is adjusted by the Ceres problem builder (problem_builder.h), with
//      an optional robust loss and, optionally, Baarda's data snooping (robust.h), which rejects
//      blunders one at a time and re-solves.
//   4. The result: EOP with a posteriori sigmas (sigma0_hat^2 Q), sigma0, redundancy, residuals,
//      the rejected observations with their statistic.
#ifndef COLLINEAR_ESTIMATION_SURVEY_H_
#define COLLINEAR_ESTIMATION_SURVEY_H_

#include <functional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "estimation/camera.h"
#include "estimation/network.h"
#include "estimation/observations_io.h"
#include "estimation/problem_builder.h"
#include "estimation/robust.h"

namespace collinear {

enum class SurveySolver { kCeres, kLess };
const char* SurveySolverName(SurveySolver solver);  // "ceres", "less"
SurveySolver SurveySolverFromName(const std::string& name);  // throws InputError

struct SurveyOptions {
  // The adjustment engine: the Ceres problem builder or the LESS bundle adjustment (bundle_less.h).
  SurveySolver solver = SurveySolver::kCeres;
  // Robust loss on each observation during the solve (Ceres only). sigma0 and the sigmas are then
  // those of the non-robustified residuals at the robust solution; with snooping, of the final
  // least-squares solve without the rejected observations.
  LossKind loss = LossKind::kNone;
  // Loss scale, in sigmas of the whitened residual.
  double loss_scale_sigma = 3.0;
  // Baarda's data snooping after the solve: reject the worst, re-solve, repeat (Ceres only).
  bool snooping = false;
  SnoopingOptions snooping_options;
  // How the a priori sigma of a measured coordinate becomes the residual's weight (network.h).
  // kIsotropic is the PhotoModeler / DBAT convention.
  WeightModel weight_model = WeightModel::kPropagated;
  int num_threads = 2;
  int max_iterations = 100;
  // Progress per iteration (cost, step, time); may be empty.
  std::function<void(const IterationProgress&)> progress;

  bool Check(std::string* error) const;
};

struct SurveyInput {
  Rig rig;                      // IOP of every camera; EOP where has_eop says so
  std::vector<bool> has_eop;    // per camera; empty means every camera has EOP
  std::vector<ControlPoint> control;
  std::vector<Observation> observations;
  std::string observations_path;  // for messages
};

struct SurveyResidual {
  std::string camera;
  std::string point;
  Eigen::Vector2d e_px = Eigen::Vector2d::Zero();  // corrected measured - model, in pixels of
                                                    // the photo frame (x right, y up)
  Eigen::Vector2d measured_px = Eigen::Vector2d::Zero();  // (c, r) of the observation
  double normalized = 0.0;  // |W e|, sigma units
};

struct SurveyRejected {
  std::string camera;
  std::string point;
  double statistic = 0.0;  // the snooping test's statistic at rejection (sigma units)
  int line = 0;            // line of the observations file
};

struct SurveyResult {
  Rig rig;                       // input rig with adjusted EOP and a posteriori eop_sigma
  std::vector<bool> resected;    // per camera: initial EOP computed by resection
  std::vector<Eop> initial_eop;  // per camera, as the adjustment started
  double sigma0 = 0.0;           // a posteriori reference standard deviation
  int redundancy = 0;
  int num_observations = 0;      // 2D observations in the final adjustment
  int num_parameters = 0;
  int num_control = 0;
  int num_tie_points = 0;
  int num_single_ray_dropped = 0;  // observations of tie points seen by one camera
  int iterations = 0;
  double solve_time_s = 0.0;
  std::string solver;            // e.g. "ceres SPARSE_SCHUR"
  std::vector<std::string> point_names;
  std::vector<Eigen::Vector3d> points;       // adjusted, m
  std::vector<Eigen::Vector3d> point_sigma;  // a posteriori, m (0 for fixed control)
  std::vector<SurveyResidual> residuals;     // every observation of the final adjustment
  std::vector<SurveyRejected> rejected;
  std::vector<std::string> warnings;
};

// Builds the network of step 1-2 (exposed for tests). Throws InputError for an observation of
// an unknown camera, GeometryError for a camera without EOP that sees fewer than three control
// points, or a degenerate resection / intersection (naming the camera or point).
Network BuildSurveyNetwork(const SurveyInput& input,
                           const SurveyOptions& options,
                           std::vector<bool>* resected,
                           int* single_ray_dropped);

// Runs the whole survey. Throws InputError / GeometryError as BuildSurveyNetwork and Adjust do.
SurveyResult RunSurvey(const SurveyInput& input, const SurveyOptions& options);

// The output rig: the cameras with eop and eop_sigma, then top-level `sigma0`, `redundancy` and
// `rejected: [{camera, point, statistic}]`. Written atomically.
void WriteSurveyRig(const std::string& path, const SurveyResult& result);

// The report: the dissertation's Table 3.2 shape (EOP rows, camera columns, each value over its
// +- sigma), sigma0, redundancy, the largest residuals and every rejected observation.
std::string SurveyReport(const SurveyResult& result, int largest_residuals = 10);

}  // namespace collinear

#endif  // COLLINEAR_ESTIMATION_SURVEY_H_
