// End-to-end test of `collinear motion-sim` (Table 4.3): the CSV's shape and contents against
// the truth of the line, and bad flags refused with exit status 2 and no output file.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

#include "tests/test_support.h"

namespace collinear {
namespace {

using testing::CollinearBinary;
using testing::ConfigPath;
using testing::MakeTempDir;
using testing::RunCommand;

std::vector<std::vector<double>> ReadRows(const std::string& path, std::string* header) {
  std::ifstream in(path);
  std::getline(in, *header);
  std::vector<std::vector<double>> rows;
  std::string line;
  while (std::getline(in, line)) {
    std::vector<double> row;
    std::stringstream s(line);
    std::string cell;
    while (std::getline(s, cell, ',')) row.push_back(std::stod(cell));
    rows.push_back(row);
  }
  return rows;
}

TEST(MotionSimAppTest, Table43LineOnTheStereoRig) {
  const std::string dir = MakeTempDir("motion_sim_");
  const std::string out = dir + "/sim.csv";
  std::string log;
  ASSERT_EQ(RunCommand(CollinearBinary() + " motion-sim --rig=" + ConfigPath("stereo_rig.yaml") +
                           " --from=140,249,352 --to=144,245.5,350.5 --frames=553 --output=" + out,
                       &log),
            0)
      << log;
  std::string header;
  const auto rows = ReadRows(out, &header);
  EXPECT_EQ(header, "frame,X,Y,Z,X_est,Y_est,Z_est,motion_error_m,position_error_m");
  ASSERT_EQ(rows.size(), 553u);
  for (size_t k = 0; k < rows.size(); ++k) {
    ASSERT_EQ(rows[k].size(), 9u);
    EXPECT_EQ(rows[k][0], static_cast<double>(k));
    // The truth: a straight line at constant speed.
    const double t = k / 552.0;
    EXPECT_NEAR(rows[k][1], 140.0 + 4.0 * t, 1e-11);
    EXPECT_NEAR(rows[k][2], 249.0 - 3.5 * t, 1e-11);
    EXPECT_NEAR(rows[k][3], 352.0 - 1.5 * t, 1e-11);
    EXPECT_LT(rows[k][7], 1e-12);
    EXPECT_LT(rows[k][8], 1e-6);
    EXPECT_NEAR(
        std::hypot(rows[k][4] - rows[k][1], rows[k][5] - rows[k][2], rows[k][6] - rows[k][3]),
        rows[k][8], 2e-12);
  }
  EXPECT_NE(log.find("553 frames"), std::string::npos) << log;
}

TEST(MotionSimAppTest, NoiseIsReproducibleBySeed) {
  const std::string dir = MakeTempDir("motion_sim_");
  std::string log, h1, h2;
  const std::string base = CollinearBinary() +
                           " motion-sim --rig=" + ConfigPath("stereo_rig.yaml") +
                           " --frames=100 --noise_px=0.05 --seed=7 --output=";
  ASSERT_EQ(RunCommand(base + dir + "/a.csv", &log), 0) << log;
  ASSERT_EQ(RunCommand(base + dir + "/b.csv --plot=" + dir + "/b.png", &log), 0) << log;
  std::ifstream png(dir + "/b.png", std::ios::binary);
  char magic[8] = {};
  png.read(magic, 8);
  EXPECT_EQ(std::string(magic + 1, 3), "PNG");
  const auto a = ReadRows(dir + "/a.csv", &h1), b = ReadRows(dir + "/b.csv", &h2);
  ASSERT_EQ(a.size(), 100u);
  EXPECT_EQ(a, b);
  EXPECT_GT(a.back()[8], 1e-6);  // the noise shows
}

TEST(MotionSimAppTest, BadFlagsExitWithStatus2AndWriteNothing) {
  const std::string dir = MakeTempDir("motion_sim_");
  const std::string out = dir + "/sim.csv";
  const std::string rig = " --rig=" + ConfigPath("stereo_rig.yaml");
  const std::vector<std::pair<std::string, std::string>> cases = {
      {rig + " --from=140,249", "--from"},
      {rig + " --to=144,x,350.5", "--to"},
      {rig + " --frames=1", "frames"},
      {rig + " --noise_px=-1", "noise_px"},
      {" --rig=" + dir + "/missing.yaml", "missing.yaml"},
      {"", "--rig"},
      // The line passes behind the cameras: too few cameras see it.
      {rig + " --from=150,246,351 --to=160,246,351", "camera"},
  };
  for (const auto& [flags, expected] : cases) {
    std::string log;
    EXPECT_EQ(RunCommand(CollinearBinary() + " motion-sim" + flags + " --output=" + out, &log), 2)
        << flags << "\n"
        << log;
    EXPECT_NE(log.find(expected), std::string::npos) << flags << "\n" << log;
    EXPECT_FALSE(std::filesystem::exists(out)) << flags;
  }
}

}  // namespace
}  // namespace collinear
