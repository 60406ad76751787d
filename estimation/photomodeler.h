// PhotoModeler text exports (the "Bundle Soln" export DBAT reads, issue 3 §3) and their
// conversion into this project's rig, observations and control points.
//
// Conversion (derived and verified in docs/photomodeler.md; tested in photomodeler_test.cc):
//
//   Image geometry. Line 2 holds the image size W x H in pixels; the camera line holds the format
//   width and height in mm. pixel_size_mm = format_width / W (= format_height / H; non-square
//   pixels are refused).
//
//   Marked points. PhotoModeler's pixel coordinates (x, y) are column and row from the top-left,
//   row down, on the same pixel grid as ours: they are written unchanged as (c, r). Its photo
//   coordinates in mm are x_pm = c PS, y_pm = r PS, origin at the top-left corner of the format.
//   Shifting either by half a pixel raises the RMS residual at PhotoModeler's own solution from
//   0.24 px to 0.76 px or more.
//
//   Principal point. xp, yp are measured from the top-left corner of the format, x right and y
//   DOWN (yp = 2.6087 mm is above the centre 2.72 mm of a 5.4399 mm format). Ours is measured
//   from the image centre, y up (Eq. 2.14):  xo = xp - (W/2) PS,  yo = (H/2) PS - yp.
//
//   Lens distortion. PhotoModeler corrects measured coordinates about the principal point in a
//   frame with x right and y UP (the y of its collinearity frame, not of its pixel rows):
//     x_ideal = xb + xb (K1 r^2 + K2 r^4 + K3 r^6) + P1 (r^2 + 2 xb^2) + 2 P2 xb yb
//     y_ideal = yb + yb (K1 r^2 + K2 r^4 + K3 r^6) + P2 (r^2 + 2 yb^2) + 2 P1 xb yb
//   with xb = x_pm - xp, yb = yp - y_pm. That is exactly Eq. 2.16-2.18 of the dissertation:
//     k1 = K1 (mm^-2), k2 = K2 (mm^-4), k3 = K3 (mm^-6), p1 = P1, p2 = P2 (mm^-1), p3 = 0.
//   The alternatives (decentering in the y-down frame, i.e. p2 = -P2; the correction subtracted)
//   give 0.31 px and 35 px RMS against 0.24 px.
//
//   Exterior orientation. The export writes X, Y, Z (m) then kappa, phi, omega (degrees, in that
//   order). PhotoModeler's rotation and camera axes are the dissertation's: M = R3(kappa) R2(phi)
//   R1(omega), object to camera, x right, y up, the camera looking along -z. So omega, phi, kappa
//   convert by degrees -> radians only, and (XL, YL, ZL) = (X, Y, Z). kappa + 180 degrees (the
//   y-down alternative) gives 1300 px RMS.
//
//   Object frame. PhotoModeler's (and DBAT's) bundle frame is the export's own: the Prague
//   control points sit at (+-0.5, +-0.5, 0) there, while ctrlpts-*.txt lists them at (0..1, 0..1,
//   0). The importer keeps the export's frame; a control file in another frame is moved into it by
//   the mean offset of the common points, as DBAT does.
//
//   Sigmas. The marked points' sx, sy are pixels (0.1 px here), written as sigma_px. Control
//   points: the export lists each control point's position with a sigma; a non-positive sigma
//   (PhotoModeler writes -sigma0 for fixed points) means fixed. For weighted control the export
//   holds a posteriori positions and sigmas, so the a priori ones must come from a control file
//   (PhotoModelerImportOptions::control_path).
#ifndef COLLINEAR_ESTIMATION_PHOTOMODELER_H_
#define COLLINEAR_ESTIMATION_PHOTOMODELER_H_

#include <array>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "estimation/camera.h"
#include "estimation/observations_io.h"

namespace collinear {

// PhotoModeler's camera line: f, xp, yp, format width, format height (mm), K1, K2, K3, P1, P2.
constexpr int kPmCameraSize = 10;
using PmCamera = std::array<double, kPmCameraSize>;

struct PmPhoto {
  int number = -1;         // PhotoModeler's photo number (0-based in the export)
  std::string image_path;  // as written, e.g. data/prague2016/cam/images/P8250021.JPG
  std::array<double, 6> outer{};        // X, Y, Z (m), kappa, phi, omega (deg)
  std::array<double, 6> outer_sigma{};  // their a posteriori sigmas
  PmCamera inner{};                     // this photo's camera
  PmCamera inner_sigma{};
  int line = 0;  // line of the photo's first line
};

struct PmPoint {
  int id = -1;
  Eigen::Vector3d xyz = Eigen::Vector3d::Zero();    // m
  Eigen::Vector3d sigma = Eigen::Vector3d::Zero();  // m; <= 0 means fixed (control)
  int line = 0;
};

struct PmMark {
  int photo = -1;  // photo number
  int point = -1;  // point id
  double x_px = 0.0, y_px = 0.0;        // column, row from the top-left, row down
  double sx_px = 0.0, sy_px = 0.0;      // marking precision
  int line = 0;
};

struct PhotoModelerExport {
  std::string path;
  std::string title;
  double tolerance = 0.0;
  int max_iterations = 0;
  ImageSize image_size;                 // {0, 0} when line 2 does not give it
  std::array<double, 9> default_sigmas{};  // photo coords, control, object, camera x y z, angles
  PmCamera default_camera{};
  int default_camera_line = 4;
  std::vector<int> default_camera_decimals;  // printed decimals of each default camera value
  PmCamera default_camera_sigma{};
  std::vector<PmPhoto> photos;
  std::vector<std::vector<int>> photo_inner_decimals;  // per photo, printed decimals of inner
  std::vector<PmPoint> control;
  std::vector<PmPoint> object;  // includes the control points again, as PhotoModeler writes it
  std::vector<PmMark> marks;
};

// Reads a PhotoModeler text export. Throws InputError (file, line, field) for an unreadable,
// truncated or malformed file: a missing section, a line with the wrong number of fields, a
// non-numeric, NaN or infinite value, a photo number out of sequence, a mark of an unknown photo
// or point.
PhotoModelerExport ReadPhotoModelerExport(const std::string& path);

// PhotoModeler camera (inner orientation) -> this project's Iop, and the pixel size. Throws
// InputError (naming `where`) for a missing image size or non-square pixels.
Iop IopFromPhotoModeler(const PmCamera& inner,
                        const ImageSize& image_size,
                        double* pixel_size_mm,
                        const std::string& where = "");
// PhotoModeler {X, Y, Z, kappa, phi, omega (deg)} -> Eop {omega, phi, kappa (rad), XL, YL, ZL}.
Eop EopFromPhotoModeler(const std::array<double, 6>& outer);
// The inverse conversions, for reports that compare with PhotoModeler: angles in degrees.
void EopToPhotoModelerDegrees(const Eop& eop, double* omega_deg, double* phi_deg, double* kappa_deg);

struct PhotoModelerImportOptions {
  // Optional control-point file with the a priori values (DBAT's ctrlpts format: lines
  // "id, name, X, Y, Z[, sX, sY, sZ]" in m, '#' comments). Empty: control points as the export
  // gives them (fixed when their sigma is <= 0, else weighted by the export's sigmas).
  std::string control_path;
  // Largest spread (m) of the offsets between the control file and the export over the common
  // points, beyond the control sigmas, before the frames are declared different.
  double max_offset_spread_m = 0.01;
};

struct PhotoModelerImport {
  Rig rig;                                // one camera per photo, in photo order
  std::vector<Observation> observations;  // pixels, sigma from the marking precision
  std::vector<ControlPoint> control;
  std::vector<ControlPoint> object_points;  // PhotoModeler's adjusted object points (not control)
  Eigen::Vector3d control_offset_m = Eigen::Vector3d::Zero();  // added to the control file's points
};

// Converts an export. Throws InputError for an inconsistent export (a photo without image size,
// a repeated camera name, a control file missing a control point, frames that disagree).
PhotoModelerImport ConvertPhotoModelerExport(const PhotoModelerExport& pm,
                                             const PhotoModelerImportOptions& options = {});

// Writes D/rig.yaml, D/observations.csv and D/control.csv (each atomically; D is created).
void WritePhotoModelerImport(const PhotoModelerImport& import, const std::string& output_dir);

// Reads a control-point file of DBAT's format (see PhotoModelerImportOptions::control_path).
std::vector<ControlPoint> ReadPhotoModelerControlFile(const std::string& path);

// The published answer: PhotoModeler's status report (*-pmreport.txt), the part that a survey is
// compared with.
struct PmReportPhoto {
  int number = 0;        // 1-based, as the report counts
  std::string name;      // image file name without extension
  double omega_deg = 0.0, phi_deg = 0.0, kappa_deg = 0.0;
  double x = 0.0, y = 0.0, z = 0.0;  // perspective centre, m
  double sigma_omega_deg = 0.0, sigma_phi_deg = 0.0, sigma_kappa_deg = 0.0;
  double sigma_x = 0.0, sigma_y = 0.0, sigma_z = 0.0;
};
struct PmReport {
  double last_error = 0.0;  // "Last Error": the reference standard deviation sigma0
  double overall_rms_px = 0.0;  // "Point Marking Residuals / Overall RMS"
  std::vector<PmReportPhoto> photos;
};
// Reads the photo standard deviations block and the totals of a PhotoModeler report. Throws
// InputError (file, line) when a value is missing or malformed.
PmReport ReadPhotoModelerReport(const std::string& path);

}  // namespace collinear

#endif  // COLLINEAR_ESTIMATION_PHOTOMODELER_H_
