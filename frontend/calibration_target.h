// Planar calibration targets in images (`collinear calibrate --images`): detection of a
// chessboard's inner corners (cv::findChessboardCorners + cv::cornerSubPix) or a symmetric circle
// grid's centres (cv::findCirclesGrid), and the start of the self-calibration (initial IOP and
// EOP, estimation/self_calibration.h) from cv::calibrateCamera, converted to this project's model.
//
// Board frame: the plane Z = 0, point k = j cols + i (row j, column i, OpenCV's order) at
// X = (i - (cols - 1)/2) square, Y = (j - (rows - 1)/2) square, named "B<k>" - the layout of the
// rendered calibration imagery (frontend/dataset.h), so its files compare directly. OpenCV may
// number a symmetric board from any corner: rows running the other way are relabelled so that
// every camera is on the board's +Z side (see PlanarTargetNetwork); a board numbered from the
// opposite corner (a rotation of the board frame about Z by 180 degrees) cannot be told apart
// and changes the EOP, not the IOP.
//
// Conversion from OpenCV (x right, y down, z forward; X_cam = R X + t, u = fx X/Z + cx) to the
// photo frame (x right, y up, z backward, Eq. 2.9): M = diag(1, -1, -1) R, (XL, YL, ZL) = -R^T t,
// f = fx PS, xo = (cx - nCols/2) PS, yo = (nRows/2 - cy) PS (Eq. 2.14); the distortion terms are
// the least-squares fit of the correction polynomial (Eq. 2.16-2.17, linear in k1..p2 for a given
// principal point) to OpenCV's undistortion over a grid of the frame.
#ifndef COLLINEAR_FRONTEND_CALIBRATION_TARGET_H_
#define COLLINEAR_FRONTEND_CALIBRATION_TARGET_H_

#include <Eigen/Core>
#include <string>
#include <vector>

#include "estimation/network.h"
#include "estimation/types.h"

namespace collinear {

enum class TargetPattern { kChessboard, kCircles };
const char* TargetPatternName(TargetPattern pattern);          // "chessboard", "circles"
TargetPattern TargetPatternFromName(const std::string& name);  // throws InputError

struct TargetOptions {
  TargetPattern pattern = TargetPattern::kChessboard;
  int cols = 9;            // inner corners (circles) across, as OpenCV counts them
  int rows = 6;            // inner corners (circles) down
  double square_m = 0.04;  // square size or circle spacing, m
  bool Check(std::string* error) const;
};
// "9x6" -> cols 9, rows 6; throws InputError naming --board for anything else (each >= 2).
void ParseBoard(const std::string& text, int* cols, int* rows);

// The board's points in its own frame (see the top of this file), in OpenCV's order.
std::vector<Eigen::Vector3d> BoardPoints(const TargetOptions& options);
std::string BoardPointName(int k);  // "B<k>"

struct TargetDetection {
  std::string path;
  bool found = false;
  std::string reason;  // why not found (unreadable, size differs, not found)
  ImageSize size;
  std::vector<PixelPoint> points;  // OpenCV's order, pixel centres at integers
};

// Reads an image and looks for the target. Never throws for an unreadable or blank image: the
// detection says why.
TargetDetection DetectTarget(const std::string& path, const TargetOptions& options);

// The network of a planar-target self-calibration from the images where the target was found:
// one photo per detection (named name_of_photo[i]), all in camera group 0, the board points as
// fixed control, observations with sigma corner_sigma_px. Initial IOP and EOP from
// cv::calibrateCamera (see the top of this file). Throws GeometryError when OpenCV's calibration
// fails or gives a non-finite start.
Network PlanarTargetNetwork(const std::vector<TargetDetection>& detections,
                            const std::vector<std::string>& photo_names,
                            const TargetOptions& options,
                            double pixel_size_mm,
                            double corner_sigma_px,
                            double* opencv_rms_px);

// The default pixel size: the frame's half-diagonal becomes 3 mm (that of a typical 1/2.5-inch
// machine-vision sensor; the dissertation's 1292 x 964 cameras at 3.5 um: 2.82 mm), so that
// rr is O(1-10) mm^2 and k1, k2, k3 multiply numbers of similar size.
double DefaultPixelSizeMm(ImageSize size);

}  // namespace collinear

#endif  // COLLINEAR_FRONTEND_CALIBRATION_TARGET_H_
