// The drill-bit tip (section 3.3.2, Figure 3.20). The tip lies on the sphere of radius equal to
// the bit length around the BWB stripe centre; the bit's direction, seen as a 2D line in at least
// two images and back-projected, meets that sphere at the tip.
//
// Each camera's image of the bit (the BWB centre pixel and a second pixel along the bit, e.g.
// its far end) back-projects, through the exact lens correction, to a plane through the
// perspective centre. The 3D bit direction d lies in every such plane: d is the least-squares
// null vector of the stacked plane normals, its sign chosen so that it points the way the bit
// points in the images, and the tip is X_bwb + L d.
#ifndef COLLINEAR_ESTIMATION_TIP_H_
#define COLLINEAR_ESTIMATION_TIP_H_

#include <string>
#include <vector>

#include <Eigen/Core>

#include "estimation/camera.h"

namespace collinear {

struct BitObservation {
  int camera = -1;       // index into the rig
  PixelPoint bwb;        // image of the BWB centre, px
  PixelPoint along;      // a second image point on the bit, towards the tip, px
  double sigma_px = 1.0;  // a priori sigma of each coordinate of `along` and `bwb`, px
};

struct TipOptions {
  double bit_length_m = 0.15;  // distance from the BWB centre to the tip, m
  // The planes must not be nearly parallel: the ratio of the middle to the largest singular
  // value of the stacked unit normals must exceed this (dimensionless; 0.05 ~ 3 degrees).
  double min_plane_angle_ratio = 0.05;
  // The 2D bit must be at least this long in an image to define a plane, px.
  double min_image_length_px = 3.0;

  bool Check(std::string* error) const;
};

struct TipResult {
  Eigen::Vector3d tip = Eigen::Vector3d::Zero();        // m
  Eigen::Vector3d direction = Eigen::Vector3d::Zero();  // unit, from the BWB centre to the tip
  // First-order covariance of the tip, m^2: the BWB centre's covariance plus the direction's,
  // propagated from the pixel sigmas by numeric differentiation.
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();
  int num_cameras = 0;
};

// The bit's 3D direction alone (unit): the least-squares null vector of the back-projected
// planes, oriented as the bit points in the images from bwb_center. Throws GeometryError as
// EstimateTip. The BWB model (bwb_model.h) uses it for the chuck axis before the centre is known.
Eigen::Vector3d EstimateBitDirection(const Rig& rig,
                                     const Eigen::Vector3d& bwb_center,
                                     const std::vector<BitObservation>& observations,
                                     const TipOptions& options);

// Throws GeometryError when fewer than two cameras give a usable bit line or the planes are
// nearly parallel (the bit lies in an epipolar plane), naming the cameras.
TipResult EstimateTip(const Rig& rig,
                      const Eigen::Vector3d& bwb_center,
                      const Eigen::Matrix3d& bwb_covariance,
                      const std::vector<BitObservation>& observations,
                      const TipOptions& options);

}  // namespace collinear

#endif  // COLLINEAR_ESTIMATION_TIP_H_
