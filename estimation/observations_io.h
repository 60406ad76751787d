// Observation and control-point files (CSV with a header), the public contract of issue 2 §3.
//
// Observations: `camera,point` and either `c,r` (pixels) or `x_mm,y_mm` (photo coordinates);
//   optional `frame` (integer) and `sigma_px` or `sigma_mm` (a priori sigma of each coordinate).
// Control points: `point,X,Y,Z` (m), optional `sX,sY,sZ` (m); no sigma means fixed.
#ifndef COLLINEAR_ESTIMATION_OBSERVATIONS_IO_H_
#define COLLINEAR_ESTIMATION_OBSERVATIONS_IO_H_

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "estimation/camera.h"

namespace collinear {

struct Observation {
  int64_t frame = -1;      // -1 when the file has no frame column
  int camera = -1;         // index into the rig
  std::string point;       // point name
  PhotoPoint measured;     // measured photo coordinates, mm (converted from pixels when needed)
  double sigma_mm = 0.0;   // a priori sigma of x and of y, mm
  int line = 0;            // line in the file, for messages
};

struct ObservationReadOptions {
  // Sigma used when the file has no sigma column, in pixels (converted with the camera's pixel
  // size) ...
  double default_sigma_px = 1.0;
  // ... or in mm for cameras without image geometry (photo-coordinate files); <= 0 means such a
  // file must carry sigma_mm.
  double default_sigma_mm = 0.0;
};

// Reads observations of the cameras of rig. Throws InputError (file, line, field) for a missing
// column, a non-numeric, NaN or infinite field, an unknown camera name, pixel coordinates for a
// camera without image geometry, a non-positive sigma, or a repeated (frame, camera, point).
std::vector<Observation> ReadObservations(const std::string& path,
                                          const Rig& rig,
                                          const ObservationReadOptions& options = {});

struct ControlPoint {
  std::string name;
  Eigen::Vector3d xyz = Eigen::Vector3d::Zero();  // m
  std::optional<Eigen::Vector3d> sigma_m;         // a priori sigmas of X, Y, Z; none = fixed
  int line = 0;
};

// Reads control points. Throws InputError for a missing column, a bad number, a repeated point,
// a partial or non-positive sigma triple.
std::vector<ControlPoint> ReadControlPoints(const std::string& path);

// Index of control points by name.
std::map<std::string, int> IndexByName(const std::vector<ControlPoint>& points);

// Writes observations (header camera,point,[frame,]c,r,sigma_px when every camera has image
// geometry, else camera,point,[frame,]x_mm,y_mm,sigma_mm), atomically.
void WriteObservations(const std::string& path,
                       const Rig& rig,
                       const std::vector<Observation>& observations);
// Writes control points (sigmas written when any point has them), atomically.
void WriteControlPoints(const std::string& path, const std::vector<ControlPoint>& points);

}  // namespace collinear

#endif  // COLLINEAR_ESTIMATION_OBSERVATIONS_IO_H_
