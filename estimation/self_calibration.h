// Self-calibrating bundle adjustment (issue 3 §2, `collinear calibrate`): the IOP of the
// dissertation's camera model (f, xo, yo, k1..k3, p1..p3; Eq. 2.9, 2.16-2.18) estimated together
// with the EOP of every photo from observations of fixed control (a planar target or a 3D
// control field), by the Ceres problem builder (problem_builder.h).
//
// The datum is the control itself (fixed points); the IOP blocks are the network's camera groups
// (Network::photo_camera_group: one group for every photo of a moved camera, one per camera for
// an installation). Results: the IOP with a priori (sigma0 = 1) and a posteriori (sigma0_hat)
// sigmas, the correlation matrix of the IOP with a list of |r| above the warning threshold (the
// dissertation's concern with self-calibration: k1, k2, k3 are nearly always above 0.95), and
// reprojection RMS in pixels per photo and overall.
//
// RMS convention (as OpenCV's calibrateCamera reports it): rms_px = sqrt(sum |d|^2 / n), d the 2D
// reprojection error of an observation in pixels (the adjusted point projected through the
// adjusted camera, DistortPhoto included, minus the measured pixel), n the observations. With
// independent noise of sigma_px per coordinate, E[rms_px^2] = 2 sigma_px^2 (redundancy / 2n).
#ifndef COLLINEAR_ESTIMATION_SELF_CALIBRATION_H_
#define COLLINEAR_ESTIMATION_SELF_CALIBRATION_H_

#include <Eigen/Core>
#include <array>
#include <string>
#include <vector>

#include "estimation/network.h"
#include "estimation/problem_builder.h"

namespace collinear {

struct SelfCalibrationOptions {
  // IOP estimated for every camera group; p3 stays fixed (0 in every table of the dissertation).
  IopMask free_iop = IopMaskFromNames("f,xo,yo,k1,k2,k3,p1,p2");
  SolveOptions solve;  // how to solve; its correlation_warning_threshold applies to the IOP list
  bool Check(std::string* error) const;
};

// One calibrated IOP block (a camera group).
struct CalibratedIop {
  int group = -1;
  std::vector<int> photos;  // photos of the group, network order
  std::string name;         // the first photo's camera name
  IopMask free_iop;         // the components estimated
  Iop iop;                  // adjusted
  Iop sigma_a_priori;       // sigma0 = 1, 0 for held components
  Iop sigma_a_posteriori;   // sigma0_hat
  Eigen::Matrix<double, kNumIop, kNumIop> correlation =
      Eigen::Matrix<double, kNumIop, kNumIop>::Identity();  // held rows: 0, diagonal 1
  // "k1,k2,-0.9871" style entries: IOP pairs with |r| above the threshold.
  std::vector<std::string> correlation_warnings;
  double rms_px = 0.0;  // over the observations of its photos
};

struct SelfCalibrationResult {
  AdjustmentResult adjustment;
  std::vector<CalibratedIop> iop_blocks;
  std::vector<double> photo_rms_px;     // per photo (0 when it has no observation)
  std::vector<int> photo_observations;  // per photo
  double rms_px = 0.0;                  // overall, see the top of this file
  double max_error_px = 0.0;            // largest 2D reprojection error
  double correlation_threshold = 0.95;  // of the correlation warnings
};

// Runs the self-calibration. Every photo must have image geometry (the RMS is in pixels). Throws
// InputError for a bad option or network, GeometryError as Adjust() does (no datum, a failed solve,
// a rank-deficient normal matrix: e.g. too few photos for the free IOP).
SelfCalibrationResult RunSelfCalibration(const Network& network,
                                         const SelfCalibrationOptions& options);

// The OpenCV pinhole + Brown model (camera_matrix; distortion_coefficients k1 k2 p1 p2 k3)
// fitted to a camera of this model over its whole frame: a grid of pixels is mapped to ideal rays
// by our correction (measured -> ideal, Eq. 2.18), and OpenCV's forward model (normalised ideal
// -> distorted pixel) is fitted to reproduce those pixels by least squares (Ceres, fx = fy since
// our model has square pixels). The fit's error says how far the two models disagree.
struct OpenCvModelFit {
  double fx = 0.0, fy = 0.0, cx = 0.0, cy = 0.0;  // pixels
  std::array<double, 5> distortion{};             // k1, k2, p1, p2, k3 (OpenCV order)
  double rms_px = 0.0;                            // RMS 2D error over the grid, pixels
  double max_px = 0.0;                            // largest error over the grid, pixels
  int samples = 0;
};
// grid_cols x grid_rows pixels evenly spaced over [-0.5, cols - 0.5] x [-0.5, rows - 0.5].
// Requires camera.has_image_geometry(); throws GeometryError when the fit fails.
OpenCvModelFit FitOpenCvModel(const Camera& camera, int grid_cols = 41, int grid_rows = 31);

// Names of kept/skipped inputs for the output file.
struct CalibrationFileInfo {
  std::string mode;  // "images" or "control field"
  // Name of the single IOP block (images mode: "camera"); empty: the first photo's camera name.
  std::string camera_name;
  std::vector<std::string> photo_names;  // per photo (image file or camera name)
  std::vector<std::pair<std::string, std::string>> skipped;  // (image, reason)
  std::vector<std::string> board;              // e.g. {"pattern: chessboard", ...}, free text lines
  const OpenCvModelFit* opencv_fit = nullptr;  // when an OpenCV export was fitted
};

// The calib.yaml text: cameras (name, image_size, pixel_size_mm, iop, iop_sigma (a posteriori),
// iop_sigma_a_priori, free_iop, correlation {names, matrix}, correlation_warnings, rms_px), then
// sigma0_a_priori, sigma0, redundancy, num_observations, num_parameters, iterations, converged,
// rms_px (overall), max_error_px, images [{name, rms_px, n, eop, eop_sigma (a posteriori; board
// frame for a planar target)}], skipped [{image, reason}].
std::string CalibrationYaml(const Network& network,
                            const SelfCalibrationResult& result,
                            const CalibrationFileInfo& info);

// A readable report of the same.
std::string CalibrationReport(const Network& network,
                              const SelfCalibrationResult& result,
                              const CalibrationFileInfo& info);

}  // namespace collinear

#endif  // COLLINEAR_ESTIMATION_SELF_CALIBRATION_H_
