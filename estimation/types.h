// Small value types shared by every layer. Names carry their units and frames.
#ifndef COLLINEAR_ESTIMATION_TYPES_H_
#define COLLINEAR_ESTIMATION_TYPES_H_

#include <array>
#include <cstdint>
#include <string>

#include "estimation/camera_model.h"

namespace collinear {

// Image coordinates in pixels: column c, row r, origin at the top-left pixel, r down. Pixel
// centres sit at integer (c, r), as in OpenCV: pixel (0, 0) covers [-0.5, 0.5] x [-0.5, 0.5].
struct PixelPoint {
  double c = 0.0;
  double r = 0.0;
};

// Photo coordinates in millimetres: origin at the image centre, x right, y up (Eq. 2.14).
struct PhotoPoint {
  double x = 0.0;
  double y = 0.0;
};

// Interior orientation, in the order of IopIndex (camera_model.h).
struct Iop {
  std::array<double, kNumIop> v{};  // {f, xo, yo, k1, k2, k3, p1, p2, p3}, units in camera_model.h

  double& f() { return v[kIopF]; }
  double f() const { return v[kIopF]; }
  double& xo() { return v[kIopXo]; }
  double xo() const { return v[kIopXo]; }
  double& yo() { return v[kIopYo]; }
  double yo() const { return v[kIopYo]; }
  double* data() { return v.data(); }
  const double* data() const { return v.data(); }
  double& operator[](int i) { return v[i]; }
  double operator[](int i) const { return v[i]; }
};

// Exterior orientation, in the order of EopIndex: {omega, phi, kappa} rad, {XL, YL, ZL} m.
struct Eop {
  std::array<double, kNumEop> v{};

  double& omega() { return v[kEopOmega]; }
  double omega() const { return v[kEopOmega]; }
  double& phi() { return v[kEopPhi]; }
  double phi() const { return v[kEopPhi]; }
  double& kappa() { return v[kEopKappa]; }
  double kappa() const { return v[kEopKappa]; }
  double* data() { return v.data(); }
  const double* data() const { return v.data(); }
  double& operator[](int i) { return v[i]; }
  double operator[](int i) const { return v[i]; }
};

// Names of the parameters, for files, reports and messages ("f", "xo", ..., "omega", ...).
const char* IopName(int index);
const char* EopName(int index);

struct ImageSize {
  int cols = 0;  // nCols, pixels
  int rows = 0;  // nRows, pixels
};

}  // namespace collinear

#endif  // COLLINEAR_ESTIMATION_TYPES_H_
