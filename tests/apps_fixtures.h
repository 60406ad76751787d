// Fixtures of the subcommand suites (apps_*_test.cc): synthetic scenes on the dissertation's room
// rig, files written at full precision, and the real `collinear` binary.
#ifndef COLLINEAR_TESTS_APPS_FIXTURES_H_
#define COLLINEAR_TESTS_APPS_FIXTURES_H_

#include <cstdio>
#include <fstream>
#include <random>
#include <sstream>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Dense>

#include "estimation/camera.h"
#include "estimation/rig_io.h"
#include "tests/test_support.h"

namespace collinear {
namespace testing {

inline Rig RoomRig() { return ReadRig(ConfigPath("room_rig.yaml")); }

inline std::string ReadText(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

inline std::string FirstLine(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  std::getline(in, line);
  return line;
}

inline bool FileExists(const std::string& path) { return std::ifstream(path).good(); }

inline std::string WriteText(const std::string& dir, const std::string& name,
                             const std::string& text) {
  const std::string path = dir + "/" + name;
  std::ofstream(path) << text;
  return path;
}

// Runs `collinear ARGS` (the built binary), stdout and stderr into *output.
inline int RunCollinear(const std::string& args, std::string* output = nullptr) {
  return RunCommand(CollinearBinary() + " " + args, output);
}

// Noise-free pixel of a point in a camera, when it projects inside the image.
inline bool ExactPixel(const Camera& camera, const Eigen::Vector3d& point, PixelPoint* pixel) {
  return camera.ProjectToPixel(point, pixel) == ProjectionStatus::kOk && camera.InImage(*pixel);
}

// Random points of the volume the four room cameras see (equations.md), each with the cameras
// it projects into (at least two).
struct SeenPoint {
  std::string name;
  Eigen::Vector3d xyz;
  std::vector<int> cameras;
  std::vector<PixelPoint> pixels;
};
inline std::vector<SeenPoint> RandomSeenPoints(const Rig& rig, int n, uint64_t seed,
                                               const Eigen::Vector3d& lo = {148.4, 245.2, 350.5},
                                               const Eigen::Vector3d& hi = {151.3, 248.3, 352.3}) {
  std::mt19937_64 rng(seed);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  std::vector<SeenPoint> out;
  while (static_cast<int>(out.size()) < n) {
    SeenPoint p;
    p.name = "P" + std::to_string(out.size() + 1);
    for (int i = 0; i < 3; ++i) p.xyz[i] = lo[i] + u(rng) * (hi[i] - lo[i]);
    for (int k = 0; k < static_cast<int>(rig.cameras.size()); ++k) {
      PixelPoint px;
      if (ExactPixel(rig.cameras[k], p.xyz, &px)) {
        p.cameras.push_back(k);
        p.pixels.push_back(px);
      }
    }
    if (p.cameras.size() >= 2) out.push_back(p);
  }
  return out;
}

inline std::string Num17(double v) {
  char buf[64];
  std::snprintf(buf, sizeof(buf), "%.17g", v);
  return buf;
}

// sqrt(diag(N^-1)) with N = sum J^T J / sigma^2 over the rows of J (measured photo coordinates
// in mm against the parameters): the a priori (sigma0 = 1) sigmas of a least-squares estimate,
// computed independently of the solvers.
inline Eigen::VectorXd SigmasFromJacobian(const Eigen::MatrixXd& j_mm, double sigma_mm) {
  const Eigen::MatrixXd n = j_mm.transpose() * j_mm / (sigma_mm * sigma_mm);
  return n.inverse().diagonal().cwiseSqrt();
}

}  // namespace testing
}  // namespace collinear

#endif  // COLLINEAR_TESTS_APPS_FIXTURES_H_
