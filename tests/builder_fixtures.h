// Synthetic networks with known truth for the problem builder's tests and benchmarks: the room
// rig of the dissertation (Tables 3.1, 3.2; values of configs/room_rig.yaml) looking at the room
// volume, and a ring of photos of one camera around a 3D control field. Header-only so that
// tests and benchmarks share it without a library. (Engineer "camera" adds RoomRig() to
// tests/test_support later; these fixtures then can use it.)
#ifndef COLLINEAR_TESTS_BUILDER_FIXTURES_H_
#define COLLINEAR_TESTS_BUILDER_FIXTURES_H_

#include <cmath>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "estimation/camera.h"
#include "estimation/network.h"
#include "estimation/resection.h"

namespace collinear {
namespace testing {

inline Camera MakeCamera(const std::string& name,
                         std::array<double, kNumIop> iop_values,
                         std::array<double, kNumEop> eop_values) {
  Iop iop;
  iop.v = iop_values;
  Eop eop;
  eop.v = eop_values;
  return Camera(name, iop, eop, ImageSize{1292, 964}, 0.0035);
}

// CAM0..CAM3 of configs/room_rig.yaml (Tables 3.1 and 3.2).
inline std::vector<Camera> RoomCameras() {
  return {
      MakeCamera("CAM0",
                 {4.9793, 3.1983e-2, -3.8755e-3, 2.7250e-3, -2.1683e-4, 4.0233e-6, 1.7749e-4,
                  -8.3384e-5, 0.0},
                 {4.31663518, -2.14026551, 5.95115813, 146.87357, 244.74934, 352.28108}),
      MakeCamera("CAM1",
                 {4.9987, -1.1360e-1, 5.9029e-2, 3.3587e-3, -3.8075e-4, 1.9075e-5, 5.5350e-4,
                  -8.5702e-5, 0.0},
                 {5.07830736, -1.09497969, 6.60946182, 146.88154, 248.34611, 352.28016}),
      MakeCamera("CAM2",
                 {4.9712, 7.1858e-2, 5.4991e-2, 2.4753e-3, -1.7631e-4, -2.7181e-8, -9.3139e-5,
                  -5.6447e-5, 0.0},
                 {5.17328518, 1.11721326, -6.7088436, 152.77997, 248.35717, 352.27812}),
      MakeCamera("CAM3",
                 {5.0872, -3.2459e-2, -3.1969e-2, 2.8160e-3, -2.6553e-4, 7.0613e-6, 2.2295e-4,
                  -5.7827e-5, 0.0},
                 {4.53375784, 2.23444908, -6.07571915, 152.83557, 244.11397, 352.29473}),
  };
}

// Uniform points in the room volume seen by all four cameras (equations.md).
inline std::vector<Eigen::Vector3d> RoomVolumePoints(int n, std::mt19937* rng) {
  std::uniform_real_distribution<double> ux(148.4, 151.3), uy(245.2, 248.3), uz(350.5, 352.3);
  std::vector<Eigen::Vector3d> pts;
  for (int i = 0; i < n; ++i) pts.emplace_back(ux(*rng), uy(*rng), uz(*rng));
  return pts;
}

// EOP of a camera at `center` looking at `target`, rolled by roll_rad about its axis; the image
// y axis as close to world +Z as the roll allows.
inline Eop LookAt(const Eigen::Vector3d& center, const Eigen::Vector3d& target, double roll_rad) {
  const Eigen::Vector3d back = (center - target).normalized();  // photo +z (q < 0 in front)
  Eigen::Vector3d right = Eigen::Vector3d::UnitZ().cross(back);
  if (right.norm() < 1e-6) right = Eigen::Vector3d::UnitX();
  right.normalize();
  Eigen::Vector3d up = back.cross(right);
  const Eigen::Vector3d x = std::cos(roll_rad) * right + std::sin(roll_rad) * up;
  const Eigen::Vector3d y = back.cross(x);
  Eigen::Matrix3d m;
  m.row(0) = x.transpose();
  m.row(1) = y.transpose();
  m.row(2) = back.transpose();
  const Eigen::Vector3d a = OpkFromRotation(m);
  Eop eop;
  eop.v = {a[0], a[1], a[2], center.x(), center.y(), center.z()};
  return eop;
}

// Observations of every point in every photo where it projects inside the image, with Gaussian
// noise of sigma_px on the measured pixel coordinates (sigma_px = 0: exact).
inline void Observe(Network* net, double sigma_px, std::mt19937* rng) {
  std::normal_distribution<double> noise(0.0, 1.0);
  for (size_t p = 0; p < net->photos.size(); ++p) {
    const Camera& cam = net->photos[p];
    for (size_t j = 0; j < net->points.size(); ++j) {
      PixelPoint px;
      if (cam.ProjectToPixel(net->points[j].xyz, &px) != ProjectionStatus::kOk) continue;
      if (!cam.InImage(px)) continue;
      px.c += sigma_px * noise(*rng);
      px.r += sigma_px * noise(*rng);
      NetworkObservation obs;
      obs.photo = static_cast<int>(p);
      obs.point = static_cast<int>(j);
      obs.measured = cam.PixelToPhoto(px);
      obs.sigma_mm = std::max(sigma_px, 0.1) * cam.pixel_size_mm();
      net->observations.push_back(obs);
    }
  }
}

inline std::vector<NetworkPoint> MakePoints(const std::vector<Eigen::Vector3d>& xyz,
                                            NetworkPoint::Kind kind) {
  std::vector<NetworkPoint> pts;
  for (size_t j = 0; j < xyz.size(); ++j) {
    NetworkPoint p;
    p.name = "P" + std::to_string(j);
    p.xyz = xyz[j];
    p.kind = kind;
    pts.push_back(p);
  }
  return pts;
}

// The room survey: CAM0..CAM3 observing n control points of the room volume (fixed control).
inline Network RoomSurvey(int n_points, double sigma_px, unsigned seed) {
  std::mt19937 rng(seed);
  Network net;
  net.photos = RoomCameras();
  net.points = MakePoints(RoomVolumePoints(n_points, &rng), NetworkPoint::Kind::kFixedControl);
  Observe(&net, sigma_px, &rng);
  return net;
}

// One physical camera (CAM0's IOP) photographing a 3D control field (X, Y in [0, 4] m, Z in
// [0, 1.5] m) from n_photos stations on a ring of radius 6 m, 4 m above the field, looking at its
// centre, rolled alternately by 0 and 90 degrees (which decorrelates the principal point from the
// angles). All photos are one camera group.
inline Network CalibrationRing(int n_photos, int n_points, double sigma_px, unsigned seed) {
  std::mt19937 rng(seed);
  Network net;
  const Camera cam0 = RoomCameras()[0];
  const Eigen::Vector3d centre(2.0, 2.0, 0.5);
  for (int i = 0; i < n_photos; ++i) {
    const double a = 2.0 * M_PI * i / n_photos;
    const Eigen::Vector3d c = centre + Eigen::Vector3d(6.0 * std::cos(a), 6.0 * std::sin(a), 4.0);
    const double roll = (i % 2 == 0) ? 0.0 : M_PI / 2.0;
    net.photos.emplace_back("S" + std::to_string(i), cam0.iop(), LookAt(c, centre, roll),
                            cam0.image_size(), cam0.pixel_size_mm());
    net.photo_camera_group.push_back(0);
  }
  std::uniform_real_distribution<double> uxy(0.0, 4.0), uz(0.0, 1.5);
  std::vector<Eigen::Vector3d> xyz;
  for (int j = 0; j < n_points; ++j) xyz.emplace_back(uxy(rng), uxy(rng), uz(rng));
  net.points = MakePoints(xyz, NetworkPoint::Kind::kFixedControl);
  Observe(&net, sigma_px, &rng);
  return net;
}

}  // namespace testing
}  // namespace collinear

#endif  // COLLINEAR_TESTS_BUILDER_FIXTURES_H_
