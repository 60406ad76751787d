// The survey-style job of `collinear demo` (the `make demo` job until the tracker exists): the
// dissertation's room (section 3.1.2) simulated around the room rig, its EOP (Table 3.2) as the
// truth.
//
//   1. The room: 8 x 5 x 2.5 m (X x Y x Z, Z up), centred in X and Y on the four cameras'
//      perspective centres, its ceiling ceiling_above_cameras_m above their mean ZL (the cameras
//      sit at the upper corners).
//   2. 82 control targets on the four walls and the floor (area-weighted, seeded), each kept when
//      it lands at least min_target_spacing_m from the others and projects inside the image
//      (image_margin_px from the border) of at least min_views_per_target cameras, as in Figure
//      3.4. (With the cameras' 48 x 37 degree views, no part of the long wall Y = min is seen by
//      two cameras, so requiring two would leave it bare.)
//   3. Observations: every target that projects inside a camera's image, with Gaussian noise of
//      sigma_px on c and on r (the same sigma is their a priori sigma).
//   4. Each camera resected from its noisy control observations with no initial EOP (LESS).
//   5. Check points: random points of the tracking volume all four cameras see (X 148.4-151.3,
//      Y 245.2-248.3, Z 350.5-352.3 m, equations.md), observed with the same noise by every
//      camera they project into, intersected with the resected rig (and, for reference, with the
//      true rig). Their sigmas with the resected rig are given twice: from the observations only
//      (what `collinear intersect` reports) and with the resected EOP's covariance propagated
//      (numeric Jacobian of the intersected point with respect to each camera's EOP).
#ifndef COLLINEAR_APPS_ROOM_SURVEY_H_
#define COLLINEAR_APPS_ROOM_SURVEY_H_

#include <ostream>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "apps/common_flags.h"
#include "estimation/camera.h"
#include "estimation/intersection.h"
#include "estimation/observations_io.h"
#include "estimation/resection.h"

namespace collinear {
namespace apps {

struct RoomSurveyOptions {
  int seed = 1;                        // seed of the target layout, noise and check points
  double sigma_px = 0.5;               // image noise (and a priori sigma) of c and of r, pixels
  int num_targets = 82;                // control targets (section 3.1.2)
  int num_check_points = 200;          // intersected check points
  double room_x_m = 8.0;               // room length along X, m
  double room_y_m = 5.0;               // room width along Y, m
  double room_z_m = 2.5;               // room height, m
  double ceiling_above_cameras_m = 0.2;  // ceiling above the cameras' mean ZL, m
  double min_target_spacing_m = 0.25;  // targets at least this far apart, m
  int min_views_per_target = 1;        // a target is kept when this many cameras see it
  double image_margin_px = 2.0;        // observed only this far inside the image border, pixels
  Eigen::Vector3d check_min{148.4, 245.2, 350.5};  // tracking volume, m (equations.md)
  Eigen::Vector3d check_max{151.3, 248.3, 352.3};
  WeightModel weight_model = WeightModel::kPropagated;  // observation weights (network.h)

  bool Check(std::string* error) const;
};

struct RoomSurveyCamera {
  int num_observations = 0;        // control targets it observes
  ResectionResult resection;       // as the solver returns it
  Eop estimate;                    // resection.eop in the angle branch nearest the truth
  Eop sigma;                       // sqrt(diag(resection.covariance)), a priori sigma0 = 1
  Eop truth;                       // the room rig's EOP
};

struct RoomSurveyCheckPoint {
  std::string name;
  Eigen::Vector3d truth = Eigen::Vector3d::Zero();
  IntersectionResult resected;            // with the resected rig; covariance from observations
  Eigen::Matrix3d covariance_with_eop = Eigen::Matrix3d::Zero();  // + propagated EOP covariance
  IntersectionResult true_rig;            // the same observations with the true rig
};

struct RoomSurveyResult {
  RoomSurveyOptions options;
  std::string rig_path;
  Eigen::Vector3d room_min = Eigen::Vector3d::Zero(), room_max = Eigen::Vector3d::Zero();  // m
  Rig truth_rig;
  Rig resected_rig;  // truth_rig with the resected EOP and their sigmas
  std::vector<ControlPoint> control;                // the targets (fixed control)
  std::vector<Observation> control_observations;    // noisy, of the targets
  std::vector<Observation> check_observations;      // noisy, of the check points
  std::vector<ObservationGroup> check_groups;       // check_observations by point
  std::vector<RoomSurveyCamera> cameras;            // in rig order
  std::vector<RoomSurveyCheckPoint> check_points;   // in check_groups order
  double seconds = 0.0;                             // wall time of the job
};

// Accuracy of intersected check points against the truth, for one choice of rig and covariance.
struct CheckPointStats {
  Eigen::Vector3d rmse_m = Eigen::Vector3d::Zero();       // per axis, m
  double rmse_3d_m = 0.0;                                  // sqrt(mean |error|^2), m
  Eigen::Vector3d rms_sigma_m = Eigen::Vector3d::Zero();  // sqrt(mean sigma^2) per axis, m
  double rms_sigma_3d_m = 0.0;                             // sqrt(mean trace(C)), m
  double mean_chi2_per_dof = 0.0;  // mean of error^T C^-1 error / 3 (1 when sigmas fit)
};

struct RoomSurveySummary {
  double eop_z_rms = 0.0;  // rms of (estimate - truth) / sigma over every camera's 6 EOP
  double eop_z_max = 0.0;  // largest |(estimate - truth) / sigma|
  double resection_sigma0_rms = 0.0;  // rms of the cameras' estimated sigma0
  double check_sigma0_rms = 0.0;      // rms of the check points' estimated sigma0 (resected rig)
  double true_rig_check_sigma0_rms = 0.0;  // the same with the true rig
  CheckPointStats true_rig;           // observation noise only
  CheckPointStats resected;           // resected rig, sigmas from the observations only
  CheckPointStats resected_with_eop;  // resected rig, sigmas including the EOP covariance
};
RoomSurveySummary Summarize(const RoomSurveyResult& result);

// Runs the whole job in memory. Throws InputError for bad options or rig, GeometryError when the
// simulated geometry is degenerate (e.g. a camera seeing too few targets).
RoomSurveyResult RunRoomSurvey(const Rig& truth_rig, const RoomSurveyOptions& options);

// The Table 3.2-shaped report and the intersection accuracy.
void PrintRoomSurveyReport(std::ostream& out, const RoomSurveyResult& result);

// Writes control.csv, observations.csv (of the targets), check_observations.csv,
// check_truth.csv (point,X,Y,Z), rig.yaml (resected) and points.csv (intersect's format, the
// resected rig) into dir, each atomically; creates dir when missing. Returns the paths.
std::vector<std::string> WriteRoomSurveyFiles(const std::string& dir,
                                              const RoomSurveyResult& result);

}  // namespace apps
}  // namespace collinear

#endif  // COLLINEAR_APPS_ROOM_SURVEY_H_
