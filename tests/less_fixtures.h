// Synthetic scenes for the LESS solver tests: the room rig of configs/room_rig.yaml (Tables 3.1,
// 3.2, values copied here so that the tests do not depend on the rig reader), extra cameras
// looking at the room volume, and points in that volume.
#ifndef COLLINEAR_TESTS_LESS_FIXTURES_H_
#define COLLINEAR_TESTS_LESS_FIXTURES_H_

#include <array>
#include <random>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "estimation/camera.h"

namespace collinear {
namespace testing {

inline Camera MakeCamera(const std::string& name,
                         const std::array<double, 8>& iop8,
                         const std::array<double, 6>& eop6) {
  Iop iop;
  for (int i = 0; i < 8; ++i) iop[i] = iop8[i];
  Eop eop;
  for (int i = 0; i < 6; ++i) eop[i] = eop6[i];
  return Camera(name, iop, eop, {1292, 964}, 0.0035);
}

// CAM0..CAM3 exactly as configs/room_rig.yaml.
inline Rig LessRoomRig() {
  Rig rig;
  rig.cameras.push_back(MakeCamera(
      "CAM0", {4.9793, 3.1983e-2, -3.8755e-3, 2.7250e-3, -2.1683e-4, 4.0233e-6, 1.7749e-4, -8.3384e-5},
      {4.31663518, -2.14026551, 5.95115813, 146.87357, 244.74934, 352.28108}));
  rig.cameras.push_back(MakeCamera(
      "CAM1", {4.9987, -1.1360e-1, 5.9029e-2, 3.3587e-3, -3.8075e-4, 1.9075e-5, 5.5350e-4, -8.5702e-5},
      {5.07830736, -1.09497969, 6.60946182, 146.88154, 248.34611, 352.28016}));
  rig.cameras.push_back(MakeCamera(
      "CAM2", {4.9712, 7.1858e-2, 5.4991e-2, 2.4753e-3, -1.7631e-4, -2.7181e-8, -9.3139e-5, -5.6447e-5},
      {5.17328518, 1.11721326, -6.7088436, 152.77997, 248.35717, 352.27812}));
  rig.cameras.push_back(MakeCamera(
      "CAM3", {5.0872, -3.2459e-2, -3.1969e-2, 2.8160e-3, -2.6553e-4, 7.0613e-6, 2.2295e-4, -5.7827e-5},
      {4.53375784, 2.23444908, -6.07571915, 152.83557, 244.11397, 352.29473}));
  return rig;
}

// The photo-frame rotation of a camera at `center` looking at `target` with world Z up in the
// image: rows are the photo x (right), y (up) and z (backward) axes in the object frame.
inline Eigen::Matrix3d LookAtRotation(const Eigen::Vector3d& center, const Eigen::Vector3d& target) {
  const Eigen::Vector3d fwd = (target - center).normalized();
  const Eigen::Vector3d right = fwd.cross(Eigen::Vector3d::UnitZ()).normalized();
  const Eigen::Vector3d up = right.cross(fwd);
  Eigen::Matrix3d m;
  m.row(0) = right;
  m.row(1) = up;
  m.row(2) = -fwd;
  return m;
}

// omega, phi, kappa of a rotation by an independent route (Eigen's Euler angles of M^T =
// R1(-omega) R2(-phi) R3(-kappa)).
inline Eop EopFromRotation(const Eigen::Matrix3d& m, const Eigen::Vector3d& center) {
  const Eigen::Vector3d a = m.transpose().eulerAngles(0, 1, 2);  // M^T = Rx(a0) Ry(a1) Rz(a2)
  // R1(omega) is the passive rotation Rx(-omega) (camera_model.h), so M^T = Rx(omega) Ry(phi)
  // Rz(kappa).
  Eop eop;
  eop.omega() = a[0];
  eop.phi() = a[1];
  eop.kappa() = a[2];
  for (int k = 0; k < 3; ++k) eop[kEopXL + k] = center[k];
  return eop;
}

// The room rig plus cameras about 4 m from the volume centre, all looking at the volume centre: up to
// 8 cameras.
inline Rig LessRigWithCameras(int n) {
  Rig room = LessRoomRig();
  Rig rig;
  const Eigen::Vector3d target(149.85, 246.75, 351.4);
  const Eigen::Vector3d extra[4] = {{145.5, 246.7, 351.8}, {154.2, 246.8, 351.6},
                                    {149.9, 242.5, 352.0}, {149.8, 251.0, 351.2}};
  for (int i = 0; i < n; ++i) {
    if (i < 4) {
      rig.cameras.push_back(room.cameras[i]);
    } else {
      const Camera& like = room.cameras[i - 4];
      rig.cameras.emplace_back("WALL" + std::to_string(i), like.iop(),
                               EopFromRotation(LookAtRotation(extra[i - 4], target), extra[i - 4]),
                               like.image_size(), like.pixel_size_mm());
    }
  }
  return rig;
}

// A point uniformly in the room volume X 148.4-151.3, Y 245.2-248.3, Z 350.5-352.3 (m), shrunk
// by `margin` m on every side.
inline Eigen::Vector3d RandomRoomPoint(std::mt19937* rng, double margin = 0.3) {
  std::uniform_real_distribution<double> ux(148.4 + margin, 151.3 - margin);
  std::uniform_real_distribution<double> uy(245.2 + margin, 248.3 - margin);
  std::uniform_real_distribution<double> uz(350.5 + margin, 352.3 - margin);
  return {ux(*rng), uy(*rng), uz(*rng)};
}

}  // namespace testing
}  // namespace collinear

#endif  // COLLINEAR_TESTS_LESS_FIXTURES_H_
