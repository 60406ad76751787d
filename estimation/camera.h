// A calibrated, oriented camera: IOP, EOP, image geometry, and the operations every layer needs
// (pixel <-> photo, lens correction and its inverse, projection, back-projection).
//
// Projection policy (one for the whole project): a point projects when
//   1. it is in front of the camera (q < 0, Eq. 2.9), else kBehindCamera;
//   2. its ideal photo point has a preimage under the lens correction inside the distortion
//      domain, the disc around the principal point where the correction is invertible (its radial
//      polynomial increasing, its Jacobian positive) and no wider than twice the frame's
//      half-diagonal, since the calibration says nothing beyond; else kOutsideDistortionDomain.
//      The polynomial folds over far outside the frame (CAM0 has k2 < 0): a folded-back pixel is
//      never returned.
//      DistortPhoto keeps its Newton iterates inside that disc, so it cannot converge to a
//      preimage beyond the fold (tested with a strongly negative k2 in camera_test).
// Whether the pixel lies inside the image is a separate question (InImage). A point with a NaN or
// infinite coordinate is reported as kBehindCamera.
//
// Pixel convention (Eq. 2.14, 2.15): pixel centres sit at integer (c, r), as in OpenCV; pixel
// (0, 0) covers [-0.5, 0.5]^2 and the sensor [-0.5, nCols - 0.5] x [-0.5, nRows - 0.5]. The photo
// origin is at (c, r) = (nCols/2, nRows/2), i.e. the centre of pixel (646, 482) on a 1292 x 964
// sensor, half a pixel right and down of the sensor's geometric centre (645.5, 481.5); the
// principal point offset (xo, yo) is measured from there. x = (c - nCols/2) PS, y = (nRows/2 - r) PS.
#ifndef COLLINEAR_ESTIMATION_CAMERA_H_
#define COLLINEAR_ESTIMATION_CAMERA_H_

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include "estimation/types.h"

namespace collinear {

enum class ProjectionStatus {
  kOk = 0,
  kBehindCamera,
  kOutsideDistortionDomain,
};
const char* ProjectionStatusName(ProjectionStatus status);

class Camera {
 public:
  Camera() = default;
  // image_size and pixel_size_mm may be zero for a camera observed in photo coordinates only.
  Camera(
      std::string name, const Iop& iop, const Eop& eop, ImageSize image_size, double pixel_size_mm);

  const std::string& name() const { return name_; }
  void set_name(std::string name) { name_ = std::move(name); }
  const Iop& iop() const { return iop_; }
  void set_iop(const Iop& iop);
  const Eop& eop() const { return eop_; }
  void set_eop(const Eop& eop);
  // M(omega, phi, kappa), object frame -> photo frame.
  const Eigen::Matrix3d& rotation() const { return rotation_; }
  // The perspective centre (XL, YL, ZL), m.
  Eigen::Vector3d center() const { return {eop_[kEopXL], eop_[kEopYL], eop_[kEopZL]}; }

  bool has_image_geometry() const { return pixel_size_mm_ > 0.0 && image_size_.cols > 0; }
  const ImageSize& image_size() const { return image_size_; }
  double pixel_size_mm() const { return pixel_size_mm_; }

  // A priori sigmas from the rig file, when given.
  const std::optional<Iop>& iop_sigma() const { return iop_sigma_; }
  void set_iop_sigma(std::optional<Iop> s) { iop_sigma_ = s; }
  const std::optional<Eop>& eop_sigma() const { return eop_sigma_; }
  void set_eop_sigma(std::optional<Eop> s) { eop_sigma_ = s; }

  // Eq. 2.14 / 2.15. Require has_image_geometry().
  PhotoPoint PixelToPhoto(const PixelPoint& p) const;
  PixelPoint PhotoToPixel(const PhotoPoint& p) const;
  // True when the pixel lies on the sensor, [-0.5, cols - 0.5] x [-0.5, rows - 0.5].
  bool InImage(const PixelPoint& p) const;

  // Measured -> ideal photo coordinates (Eq. 2.18, left side).
  PhotoPoint CorrectPhoto(const PhotoPoint& measured) const;
  // d(ideal)/d(measured) at a measured point, row-major 2x2.
  Eigen::Matrix2d CorrectPhotoJacobian(const PhotoPoint& measured) const;
  // Ideal -> measured photo coordinates; false when the ideal point has no preimage inside the
  // distortion domain. *iterations, when given, receives the Newton steps taken.
  bool DistortPhoto(const PhotoPoint& ideal, PhotoPoint* measured, int* iterations = nullptr) const;
  // Squared radius (mm^2, about the principal point, measured coordinates) of the distortion
  // domain.
  double distortion_domain_rr_mm2() const { return domain_rr_mm2_; }
  // A bound (mm^2) on the squared ideal radius of every measured point of the domain.
  double max_ideal_rr_mm2() const { return max_ideal_rr_mm2_; }
  // The options DistortPhoto uses (the domain of this camera), for the templated DistortPhoto
  // on Jets in cost functions.
  DistortOptions distort_options() const;

  // Object point -> measured photo coordinates / pixel, following the projection policy above.
  ProjectionStatus ProjectToPhoto(const Eigen::Vector3d& point_in_world,
                                  PhotoPoint* measured) const;
  ProjectionStatus ProjectToPixel(const Eigen::Vector3d& point_in_world, PixelPoint* pixel) const;
  // The same for a vector (r, s, q) already in the photo frame, M (X - XL) up to a positive
  // factor (Eq. 2.9); with a direction it gives the vanishing point of that direction.
  ProjectionStatus ProjectPhotoFrameToPhoto(const Eigen::Vector3d& rsq, PhotoPoint* measured) const;

  // The unit direction, in the object frame, of the ray from the perspective centre through a
  // measured photo point (lens correction applied).
  Eigen::Vector3d RayDirection(const PhotoPoint& measured) const;
  Eigen::Vector3d RayDirection(const PixelPoint& pixel) const {
    return RayDirection(PixelToPhoto(pixel));
  }

 private:
  void UpdateDomain();

  std::string name_;
  Iop iop_;
  Eop eop_;
  ImageSize image_size_;
  double pixel_size_mm_ = 0.0;
  std::optional<Iop> iop_sigma_;
  std::optional<Eop> eop_sigma_;
  Eigen::Matrix3d rotation_ = Eigen::Matrix3d::Identity();
  double domain_rr_mm2_ = 0.0;
  double max_ideal_rr_mm2_ = 0.0;
};

// The cameras of an installation, in file order.
struct Rig {
  std::vector<Camera> cameras;

  // Index of the camera with that name, or -1.
  int FindCamera(const std::string& name) const;
};

}  // namespace collinear

#endif  // COLLINEAR_ESTIMATION_CAMERA_H_
