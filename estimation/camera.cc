#include "estimation/camera.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace collinear {

const char* IopName(int index) {
  static const char* kNames[kNumIop] = {"f", "xo", "yo", "k1", "k2", "k3", "p1", "p2", "p3"};
  return (index >= 0 && index < kNumIop) ? kNames[index] : "?";
}

const char* EopName(int index) {
  static const char* kNames[kNumEop] = {"omega", "phi", "kappa", "XL", "YL", "ZL"};
  return (index >= 0 && index < kNumEop) ? kNames[index] : "?";
}

const char* ProjectionStatusName(ProjectionStatus status) {
  switch (status) {
    case ProjectionStatus::kOk:
      return "ok";
    case ProjectionStatus::kBehindCamera:
      return "behind camera";
    case ProjectionStatus::kOutsideDistortionDomain:
      return "outside the distortion domain";
  }
  return "?";
}

Camera::Camera(
    std::string name, const Iop& iop, const Eop& eop, ImageSize image_size, double pixel_size_mm)
    : name_(std::move(name)), iop_(iop), image_size_(image_size), pixel_size_mm_(pixel_size_mm) {
  set_eop(eop);
  UpdateDomain();
}

void Camera::set_iop(const Iop& iop) {
  iop_ = iop;
  UpdateDomain();
}

void Camera::set_eop(const Eop& eop) {
  eop_ = eop;
  rotation_ = RotationMatrix(eop_.omega(), eop_.phi(), eop_.kappa());
}

// The domain is the disc rr <= domain_rr_mm2_ about the principal point in measured coordinates.
// Its radius is the smaller of (a) the first radius where the radial part of the correction stops
// increasing, d/drho [rho (1 + k1 rho^2 + k2 rho^4 + k3 rho^6)] = 0, found by a fine scan, with a
// 5% margin for the decentering terms, and (b) twice the frame's half-diagonal plus the principal
// point offset (or 10 f for a camera without image geometry). DistortPhoto also rejects any point
// where the full 2x2 Jacobian is not positive.
//
// max_ideal_rr_mm2_ bounds the squared ideal radius of every measured point of the domain: the
// radial part |rho (1 + k1 u + k2 u^2 + k3 u^3)| at its largest over the scan, plus a bound on
// the decentering part, |(xd, yd)| <= 3 sqrt(2) (|p1| + |p2|) (1 + |p3| u) u, with u = rho^2.
// An ideal point beyond it has no preimage in the domain, so projection rejects it at once.
void Camera::UpdateDomain() {
  double cap_mm;
  if (has_image_geometry()) {
    const double hw = 0.5 * image_size_.cols * pixel_size_mm_;
    const double hh = 0.5 * image_size_.rows * pixel_size_mm_;
    cap_mm = 2.0 * std::hypot(hw, hh) + std::hypot(iop_.xo(), iop_.yo());
  } else {
    cap_mm = 10.0 * std::max(std::abs(iop_.f()), 1.0);
  }
  const double k1 = iop_[kIopK1], k2 = iop_[kIopK2], k3 = iop_[kIopK3];
  double fold_mm = std::numeric_limits<double>::infinity();
  const int kSteps = 20000;
  for (int i = 1; i <= kSteps; ++i) {
    const double rho = cap_mm * i / kSteps;
    const double u = rho * rho;
    const double slope = 1.0 + 3.0 * k1 * u + 5.0 * k2 * u * u + 7.0 * k3 * u * u * u;
    if (slope <= 0.0) {
      fold_mm = 0.95 * rho;
      break;
    }
  }
  const double radius = std::min(cap_mm, fold_mm);
  domain_rr_mm2_ = radius * radius;
  const double p_sum = std::abs(iop_[kIopP1]) + std::abs(iop_[kIopP2]);
  double max_ideal_mm = 0.0;
  for (int i = 1; i <= kSteps; ++i) {
    const double rho = radius * i / kSteps;
    const double u = rho * rho;
    const double radial = std::abs(rho * (1.0 + u * (k1 + u * (k2 + u * k3))));
    const double decentering =
        3.0 * std::sqrt(2.0) * p_sum * (1.0 + std::abs(iop_[kIopP3]) * u) * u;
    max_ideal_mm = std::max(max_ideal_mm, radial + decentering);
  }
  // 1% for the scan's step.
  max_ideal_rr_mm2_ = 1.0201 * max_ideal_mm * max_ideal_mm;
}

DistortOptions Camera::distort_options() const {
  DistortOptions options;
  options.max_rr_mm2 = domain_rr_mm2_;
  return options;
}

PhotoPoint Camera::PixelToPhoto(const PixelPoint& p) const {
  return {(p.c - 0.5 * image_size_.cols) * pixel_size_mm_,
          (0.5 * image_size_.rows - p.r) * pixel_size_mm_};
}

PixelPoint Camera::PhotoToPixel(const PhotoPoint& p) const {
  return {p.x / pixel_size_mm_ + 0.5 * image_size_.cols,
          0.5 * image_size_.rows - p.y / pixel_size_mm_};
}

bool Camera::InImage(const PixelPoint& p) const {
  return p.c >= -0.5 && p.r >= -0.5 && p.c <= image_size_.cols - 0.5 &&
         p.r <= image_size_.rows - 0.5;
}

PhotoPoint Camera::CorrectPhoto(const PhotoPoint& measured) const {
  const double m[2] = {measured.x, measured.y};
  double ideal[2];
  collinear::CorrectPhoto(iop_.data(), m, ideal);
  return {ideal[0], ideal[1]};
}

Eigen::Matrix2d Camera::CorrectPhotoJacobian(const PhotoPoint& measured) const {
  double j[4];
  collinear::CorrectPhotoJacobian(iop_.data(), measured.x, measured.y, j);
  Eigen::Matrix2d out;
  out << j[0], j[1], j[2], j[3];
  return out;
}

bool Camera::DistortPhoto(const PhotoPoint& ideal, PhotoPoint* measured, int* iterations) const {
  const double in[2] = {ideal.x, ideal.y};
  double out[2];
  if (!collinear::DistortPhoto(iop_.data(), in, out, distort_options(), iterations)) return false;
  measured->x = out[0];
  measured->y = out[1];
  return true;
}

ProjectionStatus Camera::ProjectToPhoto(const Eigen::Vector3d& point_in_world,
                                        PhotoPoint* measured) const {
  return ProjectPhotoFrameToPhoto(PointInPhotoFrame(rotation_, eop_.data(), point_in_world.data()),
                                  measured);
}

ProjectionStatus Camera::ProjectPhotoFrameToPhoto(const Eigen::Vector3d& rsq,
                                                  PhotoPoint* measured) const {
  // A non-finite point is "behind the camera": it is in front of nothing (camera.h).
  if (!(rsq[2] < 0.0) || !rsq.allFinite()) return ProjectionStatus::kBehindCamera;
  double ideal[2];
  CollinearityPhoto(iop_.data(), rsq, ideal);
  // Ideal points beyond the image of the domain have no preimage in it: no iteration needed.
  const double xb = ideal[0] - iop_.xo(), yb = ideal[1] - iop_.yo();
  if (!(xb * xb + yb * yb <= max_ideal_rr_mm2_)) {
    return ProjectionStatus::kOutsideDistortionDomain;
  }
  if (!DistortPhoto({ideal[0], ideal[1]}, measured)) {
    return ProjectionStatus::kOutsideDistortionDomain;
  }
  return ProjectionStatus::kOk;
}

ProjectionStatus Camera::ProjectToPixel(const Eigen::Vector3d& point_in_world,
                                        PixelPoint* pixel) const {
  PhotoPoint photo;
  const ProjectionStatus status = ProjectToPhoto(point_in_world, &photo);
  if (status == ProjectionStatus::kOk) *pixel = PhotoToPixel(photo);
  return status;
}

Eigen::Vector3d Camera::RayDirection(const PhotoPoint& measured) const {
  const PhotoPoint ideal = CorrectPhoto(measured);
  // In the photo frame the ray runs from the perspective centre towards (x - xo, y - yo, -f).
  const Eigen::Vector3d in_photo(ideal.x - iop_.xo(), ideal.y - iop_.yo(), -iop_.f());
  return (rotation_.transpose() * in_photo).normalized();
}

int Rig::FindCamera(const std::string& name) const {
  for (size_t i = 0; i < cameras.size(); ++i) {
    if (cameras[i].name() == name) return static_cast<int>(i);
  }
  return -1;
}

}  // namespace collinear
