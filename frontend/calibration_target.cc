#include "frontend/calibration_target.h"

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "estimation/camera.h"
#include "estimation/errors.h"
#include "estimation/resection.h"

namespace collinear {

const char* TargetPatternName(TargetPattern pattern) {
  return pattern == TargetPattern::kChessboard ? "chessboard" : "circles";
}

TargetPattern TargetPatternFromName(const std::string& name) {
  if (name == "chessboard") return TargetPattern::kChessboard;
  if (name == "circles") return TargetPattern::kCircles;
  throw InputError("", 0, "--pattern", "'" + name + "': expected chessboard or circles");
}

bool TargetOptions::Check(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  if (cols < 2 || rows < 2 || cols > 100 || rows > 100)
    return fail("board: cols and rows in 2..100");
  if (cols * rows < 6) return fail("board: fewer than 6 points cannot calibrate");
  if (!(square_m > 0.0) || !std::isfinite(square_m)) return fail("square: must be positive, m");
  return true;
}

void ParseBoard(const std::string& text, int* cols, int* rows) {
  int c = 0, r = 0;
  char x = 0, extra = 0;
  if (std::sscanf(text.c_str(), "%d%c%d%c", &c, &x, &r, &extra) != 3 || (x != 'x' && x != 'X') ||
      c < 2 || r < 2 || c > 100 || r > 100) {
    throw InputError("", 0, "--board",
                     "'" + text + "': expected COLSxROWS of inner corners, e.g. 9x6 (each 2..100)");
  }
  *cols = c;
  *rows = r;
}

std::vector<Eigen::Vector3d> BoardPoints(const TargetOptions& options) {
  std::vector<Eigen::Vector3d> points;
  for (int j = 0; j < options.rows; ++j) {
    for (int i = 0; i < options.cols; ++i) {
      points.emplace_back((i - 0.5 * (options.cols - 1)) * options.square_m,
                          (j - 0.5 * (options.rows - 1)) * options.square_m, 0.0);
    }
  }
  return points;
}

std::string BoardPointName(int k) { return "B" + std::to_string(k); }

TargetDetection DetectTarget(const std::string& path, const TargetOptions& options) {
  TargetDetection d;
  d.path = path;
  const cv::Mat gray = cv::imread(path, cv::IMREAD_GRAYSCALE);
  if (gray.empty()) {
    d.reason = "cannot read the image";
    return d;
  }
  d.size = {gray.cols, gray.rows};
  const cv::Size pattern(options.cols, options.rows);
  std::vector<cv::Point2f> corners;
  if (options.pattern == TargetPattern::kChessboard) {
    d.found = cv::findChessboardCorners(
        gray, pattern, corners,
        // FAST_CHECK rejects an image without a board quickly (a noise image otherwise takes
        // seconds).
        cv::CALIB_CB_ADAPTIVE_THRESH | cv::CALIB_CB_NORMALIZE_IMAGE | cv::CALIB_CB_FAST_CHECK);
    if (d.found) {
      // Subpixel window: 40% of the smallest corner spacing, so that it never reaches a
      // neighbouring corner, between 2 and 11 pixels (half-size).
      double spacing = 1e9;
      for (int j = 0; j < options.rows; ++j) {
        for (int i = 0; i + 1 < options.cols; ++i) {
          spacing = std::min(
              spacing, cv::norm(corners[j * options.cols + i + 1] - corners[j * options.cols + i]));
        }
      }
      const int half = std::clamp(static_cast<int>(0.4 * spacing), 2, 11);
      cv::cornerSubPix(
          gray, corners, cv::Size(half, half), cv::Size(-1, -1),
          cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 100, 1e-4));
    }
  } else {
    d.found = cv::findCirclesGrid(gray, pattern, corners, cv::CALIB_CB_SYMMETRIC_GRID);
  }
  if (!d.found) {
    d.reason = std::string("no ") + std::to_string(options.cols) + "x" +
               std::to_string(options.rows) + " " + TargetPatternName(options.pattern) + " found";
    return d;
  }
  for (const cv::Point2f& p : corners) d.points.push_back({p.x, p.y});
  return d;
}

double DefaultPixelSizeMm(ImageSize size) { return 3.0 / (0.5 * std::hypot(size.cols, size.rows)); }

Network PlanarTargetNetwork(const std::vector<TargetDetection>& detections,
                            const std::vector<std::string>& photo_names,
                            const TargetOptions& options,
                            double pixel_size_mm,
                            double corner_sigma_px,
                            double* opencv_rms_px) {
  if (detections.empty()) throw GeometryError("no image with the target");
  const ImageSize size = detections.front().size;
  const double ps = pixel_size_mm;
  const std::vector<Eigen::Vector3d> board = BoardPoints(options);
  std::vector<std::vector<cv::Point3f>> object(detections.size());
  std::vector<std::vector<cv::Point2f>> image(detections.size());
  for (size_t i = 0; i < detections.size(); ++i) {
    for (size_t k = 0; k < board.size(); ++k) {
      object[i].emplace_back(board[k].x(), board[k].y(), board[k].z());
      image[i].emplace_back(detections[i].points[k].c, detections[i].points[k].r);
    }
  }
  cv::Mat k = cv::Mat::eye(3, 3, CV_64F), dist;
  std::vector<cv::Mat> rvecs, tvecs;
  const double rms =
      cv::calibrateCamera(object, image, cv::Size(size.cols, size.rows), k, dist, rvecs, tvecs,
                          cv::CALIB_FIX_ASPECT_RATIO | cv::CALIB_FIX_K3);
  if (opencv_rms_px) *opencv_rms_px = rms;
  if (!std::isfinite(rms) || !(k.at<double>(0, 0) > 0.0)) {
    throw GeometryError("OpenCV's calibrateCamera gave no usable start (rms " +
                        std::to_string(rms) + ")");
  }
  Iop iop;
  iop.f() = k.at<double>(0, 0) * ps;
  iop.xo() = (k.at<double>(0, 2) - size.cols / 2.0) * ps;
  iop.yo() = (size.rows / 2.0 - k.at<double>(1, 2)) * ps;
  {
    // Distortion start: the correction polynomial (linear in k1, k2, k3, p1, p2) fitted to
    // OpenCV's undistortion on a grid over the frame.
    std::vector<cv::Point2f> px;
    for (int j = 0; j <= 15; ++j) {
      for (int i = 0; i <= 20; ++i) {
        px.emplace_back(-0.5 + size.cols * i / 20.0, -0.5 + size.rows * j / 15.0);
      }
    }
    std::vector<cv::Point2f> norm;
    cv::undistortPoints(px, norm, k, dist);
    Eigen::MatrixXd a(2 * px.size(), 5);
    Eigen::VectorXd b(2 * px.size());
    for (size_t i = 0; i < px.size(); ++i) {
      const double xm = (px[i].x - size.cols / 2.0) * ps, ym = (size.rows / 2.0 - px[i].y) * ps;
      const double xi = iop.xo() + iop.f() * norm[i].x, yi = iop.yo() - iop.f() * norm[i].y;
      const double xb = xm - iop.xo(), yb = ym - iop.yo(), rr = xb * xb + yb * yb;
      a.row(2 * i) << xb * rr, xb * rr * rr, xb * rr * rr * rr, 3 * xb * xb + yb * yb, 2 * xb * yb;
      a.row(2 * i + 1) << yb * rr, yb * rr * rr, yb * rr * rr * rr, 2 * xb * yb,
          xb * xb + 3 * yb * yb;
      b(2 * i) = xi - xm;
      b(2 * i + 1) = yi - ym;
    }
    const Eigen::VectorXd scale = a.colwise().norm().transpose().cwiseMax(1e-300);
    const Eigen::VectorXd x =
        (a * scale.cwiseInverse().asDiagonal()).colPivHouseholderQr().solve(b).cwiseQuotient(scale);
    if (x.allFinite()) {
      iop[kIopK1] = x(0);
      iop[kIopK2] = x(1);
      iop[kIopK3] = x(2);
      iop[kIopP1] = x(3);
      iop[kIopP2] = x(4);
    }
  }
  Network net;
  for (int kk = 0; kk < static_cast<int>(board.size()); ++kk) {
    NetworkPoint p;
    p.name = BoardPointName(kk);
    p.xyz = board[kk];
    p.kind = NetworkPoint::Kind::kFixedControl;
    net.points.push_back(p);
  }
  const Eigen::Matrix3d flip = Eigen::Vector3d(1.0, -1.0, -1.0).asDiagonal();
  for (size_t i = 0; i < detections.size(); ++i) {
    cv::Mat rmat;
    cv::Rodrigues(rvecs[i], rmat);
    Eigen::Matrix3d r;
    Eigen::Vector3d t;
    for (int a = 0; a < 3; ++a) {
      t(a) = tvecs[i].at<double>(a);
      for (int b = 0; b < 3; ++b) r(a, b) = rmat.at<double>(a, b);
    }
    Eigen::Matrix3d m = flip * r;
    Eigen::Vector3d c = -r.transpose() * t;
    // OpenCV numbers the rows of a symmetric board from either end, so the camera may come out
    // behind the board (Z < 0). Then row j is relabelled rows - 1 - j, which maps the board onto
    // itself with Y -> -Y; with Z -> -Z this is a rotation about X by 180 degrees, applied to the
    // pose as well: every camera ends up on the +Z side, as in the rendered imagery.
    std::vector<int> label(board.size());
    for (size_t kk = 0; kk < board.size(); ++kk) label[kk] = static_cast<int>(kk);
    if (c.z() < 0.0) {
      m = m * flip;
      c = flip * c;
      for (int j = 0; j < options.rows; ++j) {
        for (int ii = 0; ii < options.cols; ++ii) {
          label[j * options.cols + ii] = (options.rows - 1 - j) * options.cols + ii;
        }
      }
    }
    const Eigen::Vector3d opk = OpkFromRotation(m);
    Eop eop;
    eop.omega() = opk(0);
    eop.phi() = opk(1);
    eop.kappa() = opk(2);
    eop[kEopXL] = c.x();
    eop[kEopYL] = c.y();
    eop[kEopZL] = c.z();
    if (!c.allFinite() || !opk.allFinite()) {
      throw GeometryError(detections[i].path + ": OpenCV's pose of the board is not finite");
    }
    const Camera cam(photo_names[i], iop, eop, size, ps);
    const int photo = static_cast<int>(net.photos.size());
    net.photos.push_back(cam);
    net.photo_camera_group.push_back(0);
    for (size_t kk = 0; kk < board.size(); ++kk) {
      NetworkObservation o;
      o.photo = photo;
      o.point = label[kk];
      o.measured = cam.PixelToPhoto(detections[i].points[kk]);
      o.sigma_mm = corner_sigma_px * ps;
      net.observations.push_back(o);
    }
  }
  return net;
}

}  // namespace collinear
