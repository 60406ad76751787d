// Test helpers shared by the virtual-rig and GigE tests: small datasets written with OpenCV, and a
// private network namespace so that the GigE traffic never leaves this test process's loopback.
#ifndef COLLINEAR_TESTS_GIGE_TEST_UTIL_H_
#define COLLINEAR_TESTS_GIGE_TEST_UTIL_H_

#include <sched.h>

#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <string>
#include <vector>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>

#include "frontend/virtual_rig.h"

namespace collinear {
namespace testing {

// Moves the (still single-threaded) test process into a fresh network namespace with only `lo`
// up, when it may (root). Everything it starts (Aravis threads, subprocesses) inherits it.
inline bool EnterPrivateNetwork() {
  static const bool isolated = [] {
    if (unshare(CLONE_NEWNET) != 0) return false;
    return std::system("ip link set lo up") == 0;
  }();
  return isolated;
}

// A dataset folder as the renderer writes it: rig.yaml, frames.csv, CAMk/NNNNNN.png. Images are
// seeded noise (colour when `colour`), distinct for every camera and frame.
inline void WriteDataset(const std::string& dir,
                         int n_cameras,
                         int n_frames,
                         int width,
                         int height,
                         bool colour) {
  std::ofstream rig(dir + "/rig.yaml");
  rig << "cameras:\n";
  for (int c = 0; c < n_cameras; ++c) rig << "  - name: CAM" << c << "\n";
  std::ofstream frames(dir + "/frames.csv");
  frames << "frame,t_ns\n";
  for (int f = 0; f < n_frames; ++f) frames << f << "," << f * 100000000LL << "\n";
  for (int c = 0; c < n_cameras; ++c) {
    const std::string cam = "CAM" + std::to_string(c);
    std::system(("mkdir -p " + dir + "/" + cam).c_str());
    for (int f = 0; f < n_frames; ++f) {
      cv::Mat image(height, width, colour ? CV_8UC3 : CV_8UC1);
      cv::RNG rng(1000 * c + f + 1);
      rng.fill(image, cv::RNG::UNIFORM, 0, 256);
      cv::imwrite(DatasetFramePath(dir, cam, f), image);
    }
  }
}

inline bool SameImage(const cv::Mat& a, const cv::Mat& b) {
  if (a.size() != b.size() || a.type() != b.type()) return false;
  cv::Mat diff;
  cv::compare(a, b, diff, cv::CMP_NE);
  return cv::countNonZero(diff.reshape(1)) == 0;
}

// The dataset frame (0..FrameCount-1) whose served image equals `image`, -1 when none does.
inline int SceneFrameOf(const VirtualRig& rig, int camera, const cv::Mat& image) {
  for (int f = 0; f < rig.FrameCount(); ++f) {
    if (SameImage(image, rig.ExpectedImage(camera, f))) return f;
  }
  return -1;
}

}  // namespace testing
}  // namespace collinear

#endif  // COLLINEAR_TESTS_GIGE_TEST_UTIL_H_
