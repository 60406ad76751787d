#include "tests/test_support.h"

#include <sys/stat.h>
#include <sys/wait.h>

#include <array>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <mutex>
#include <vector>

namespace collinear {
namespace testing {
namespace {
std::vector<std::string>& TempDirs() {
  static std::vector<std::string>* dirs = [] {
    auto* d = new std::vector<std::string>();
    std::atexit([] {
      for (const std::string& p : TempDirs()) {
        std::error_code ec;
        std::filesystem::remove_all(p, ec);
      }
    });
    return d;
  }();
  return *dirs;
}
}  // namespace

std::string ConfigPath(const std::string& name) {
  return std::string(COLLINEAR_SOURCE_DIR) + "/configs/" + name;
}

std::string SharedDataDir() {
  const std::string dir = COLLINEAR_SHARED_DATA_DIR;
  struct stat st;
  if (stat(dir.c_str(), &st) == 0 && S_ISDIR(st.st_mode)) return dir;
  return "";
}

std::string CollinearBinary() { return std::string(COLLINEAR_BINARY_DIR) + "/bin/collinear"; }

std::string MakeTempDir(const std::string& prefix) {
  std::string pattern = (std::filesystem::temp_directory_path() / (prefix + "XXXXXX")).string();
  std::vector<char> buf(pattern.begin(), pattern.end());
  buf.push_back('\0');
  const char* dir = mkdtemp(buf.data());
  if (dir == nullptr) return "";
  static std::mutex mu;
  std::lock_guard<std::mutex> lock(mu);
  TempDirs().push_back(dir);
  return dir;
}

int RunCommand(const std::string& command, std::string* output) {
  FILE* pipe = popen((command + " 2>&1").c_str(), "r");
  if (pipe == nullptr) return -1;
  std::array<char, 4096> buf;
  std::string out;
  size_t n;
  while ((n = fread(buf.data(), 1, buf.size(), pipe)) > 0) out.append(buf.data(), n);
  const int status = pclose(pipe);
  if (output != nullptr) *output = out;
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

namespace {
// One camera of a rig table: iop {f, xo, yo, k1, k2, k3, p1, p2} (p3 = 0), eop
// {omega, phi, kappa, XL, YL, ZL} and its sigmas; 1292 x 964 pixels of 0.0035 mm.
Camera TableCamera(const std::string& name,
                   const std::array<double, 8>& iop8,
                   const std::array<double, 6>& eop6,
                   const std::array<double, 6>& eop_sigma6) {
  Iop iop;
  for (int i = 0; i < 8; ++i) iop[i] = iop8[i];
  iop[kIopP3] = 0.0;
  Eop eop, eop_sigma;
  for (int i = 0; i < 6; ++i) {
    eop[i] = eop6[i];
    eop_sigma[i] = eop_sigma6[i];
  }
  Camera camera(name, iop, eop, ImageSize{1292, 964}, 0.0035);
  camera.set_eop_sigma(eop_sigma);
  return camera;
}
}  // namespace

Rig RoomRig() {
  Rig rig;
  rig.cameras.push_back(TableCamera(
      "CAM0",
      {4.9793, 3.1983e-2, -3.8755e-3, 2.7250e-3, -2.1683e-4, 4.0233e-6, 1.7749e-4, -8.3384e-5},
      {4.31663518, -2.14026551, 5.95115813, 146.87357, 244.74934, 352.28108},
      {0.00101515, 0.00061101, 0.00067409, 0.00132, 0.00444, 0.00311}));
  rig.cameras.push_back(TableCamera(
      "CAM1",
      {4.9987, -1.1360e-1, 5.9029e-2, 3.3587e-3, -3.8075e-4, 1.9075e-5, 5.5350e-4, -8.5702e-5},
      {5.07830736, -1.09497969, 6.60946182, 146.88154, 248.34611, 352.28016},
      {0.00144354, 0.00112015, 0.00122208, 0.00244, 0.00774, 0.00428}));
  rig.cameras.push_back(TableCamera(
      "CAM2",
      {4.9712, 7.1858e-2, 5.4991e-2, 2.4753e-3, -1.7631e-4, -2.7181e-8, -9.3139e-5, -5.6447e-5},
      {5.17328518, 1.11721326, -6.7088436, 152.77997, 248.35717, 352.27812},
      {0.00145738, 0.00095071, 0.00129988, 0.00242, 0.00677, 0.00402}));
  rig.cameras.push_back(TableCamera(
      "CAM3",
      {5.0872, -3.2459e-2, -3.1969e-2, 2.8160e-3, -2.6553e-4, 7.0613e-6, 2.2295e-4, -5.7827e-5},
      {4.53375784, 2.23444908, -6.07571915, 152.83557, 244.11397, 352.29473},
      {0.00095651, 0.00077702, 0.00057485, 0.00216, 0.00539, 0.00379}));
  return rig;
}

Camera WithHeavyDistortion(Camera camera) {
  Iop iop = camera.iop();
  iop[kIopK1] = 0.05;
  iop[kIopK2] = 1e-3;
  iop[kIopP1] = 2e-4;
  camera.set_iop(iop);
  return camera;
}

Rig StereoRig() {
  Rig rig;
  rig.cameras.push_back(TableCamera(
      "CAM4",
      {4.5495, 3.5011e-2, 4.4867e-2, 1.4883e-2, 3.6041e-4, -1.0829e-6, -1.4092e-4, 3.1624e-6},
      {-1.54878322, 1.83223519, -3.14326051, 148.93574, 245.67864, 351.23461},
      {0.00330527, 0.00052720, 0.00338112, 0.00074, 0.00174, 0.00273}));
  rig.cameras.push_back(TableCamera(
      "CAM5",
      {4.6224, 8.9037e-3, 2.1558e-2, 1.5694e-2, 2.0851e-4, 9.9868e-6, -2.4110e-4, -9.7042e-5},
      {-1.43827898, 1.65302810, -3.24801353, 149.08220, 246.37230, 351.24961},
      {0.01054644, 0.00051742, 0.01058512, 0.00051, 0.00188, 0.00278}));
  return rig;
}

std::vector<Camera> AllRigCameras() {
  std::vector<Camera> all = RoomRig().cameras;
  for (const Camera& c : StereoRig().cameras) all.push_back(c);
  return all;
}

Eigen::MatrixXd NumericJacobian(const std::function<Eigen::VectorXd(const Eigen::VectorXd&)>& f,
                                const Eigen::VectorXd& x,
                                double h) {
  const Eigen::VectorXd f0 = f(x);
  Eigen::MatrixXd j(f0.size(), x.size());
  for (int i = 0; i < x.size(); ++i) {
    const double step = h * std::max(1.0, std::abs(x[i]));
    Eigen::VectorXd xp = x, xm = x;
    xp[i] += step;
    xm[i] -= step;
    j.col(i) = (f(xp) - f(xm)) / (2.0 * step);
  }
  return j;
}

}  // namespace testing
}  // namespace collinear
