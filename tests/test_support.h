// Shared fixtures for the test suites: the dissertation's rigs, paths to configs and to the
// external data, numeric differentiation, and temporary folders.
#ifndef COLLINEAR_TESTS_TEST_SUPPORT_H_
#define COLLINEAR_TESTS_TEST_SUPPORT_H_

#include <Eigen/Core>
#include <functional>
#include <string>
#include <vector>

#include "estimation/camera.h"

namespace collinear {
namespace testing {

// <source>/configs/<name>
std::string ConfigPath(const std::string& name);
// The external data folder (COLLINEAR_SHARED_DATA_DIR), "" when absent.
std::string SharedDataDir();
// <build>/bin/collinear
std::string CollinearBinary();
// A fresh empty folder under the system temp dir, removed at exit.
std::string MakeTempDir(const std::string& prefix);
// Runs a shell command, returns its exit status; stdout+stderr captured into *output if given.
int RunCommand(const std::string& command, std::string* output = nullptr);

// The dissertation's rigs as code, values exactly as in configs/room_rig.yaml (Tables 3.1, 3.2:
// CAM0..CAM3 with eop_sigma) and configs/stereo_rig.yaml (Tables 4.1, 4.2: CAM4, CAM5 with
// eop_sigma). Independent of the rig file reader, so that the two can be cross-checked.
Rig RoomRig();
Rig StereoRig();
// CAM0..CAM5: the cameras of both rigs.
std::vector<Camera> AllRigCameras();
// The camera with heavy lens distortion (K1 = 0.05, K2 = 1e-3, P1 = 2e-4: about 40 % radial
// distortion at the corners of the stereo cameras' images), for tests of distortion handling.
Camera WithHeavyDistortion(Camera camera);

// Central-difference Jacobian of f: R^n -> R^m at x, step h * max(1, |x_i|).
Eigen::MatrixXd NumericJacobian(const std::function<Eigen::VectorXd(const Eigen::VectorXd&)>& f,
                                const Eigen::VectorXd& x,
                                double h = 1e-6);

}  // namespace testing
}  // namespace collinear

#endif  // COLLINEAR_TESTS_TEST_SUPPORT_H_
