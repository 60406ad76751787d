// Small datasets for the `collinear track` app tests: the room rig's four cameras with seeded
// noise images (no rendering: these tests are about the app's handling of its input, output and
// signals, not about detection), written as the renderer lays a dataset out.
#ifndef COLLINEAR_TESTS_TRACK_FIXTURES_H_
#define COLLINEAR_TESTS_TRACK_FIXTURES_H_

#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "tests/gige_test_util.h"
#include "tests/test_support.h"

namespace collinear {
namespace testing {

// DIR with dataset.yaml (Mono8, 10 Hz), rig.yaml (configs/room_rig.yaml), frames.csv and
// CAMk/NNNNNN.png of width x height (the rig's 1292 x 964 by default).
inline std::string WriteTrackDataset(const std::string& prefix, int frames, int width = 1292,
                                     int height = 964) {
  const std::string dir = MakeTempDir(prefix);
  WriteDataset(dir, 4, frames, width, height, /*colour=*/false);
  std::filesystem::copy_file(ConfigPath("room_rig.yaml"), dir + "/rig.yaml",
                             std::filesystem::copy_options::overwrite_existing);
  std::ofstream(dir + "/dataset.yaml") << "pixel_format: Mono8\nframe_rate_hz: 10\nframes: "
                                       << frames << "\ncameras: [CAM0, CAM1, CAM2, CAM3]\n";
  return dir;
}

inline std::string ReadText(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

inline std::vector<std::string> Lines(const std::string& text) {
  std::vector<std::string> out;
  std::stringstream ss(text);
  std::string line;
  while (std::getline(ss, line)) out.push_back(line);
  return out;
}

}  // namespace testing
}  // namespace collinear

#endif  // COLLINEAR_TESTS_TRACK_FIXTURES_H_
