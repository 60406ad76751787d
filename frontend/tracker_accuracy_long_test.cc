// Issue 5 section 3's accuracy targets on a freshly rendered room sequence (label long): `collinear
// render` (room.yaml, random walk, RGB8, seed 1: the first frames of the shared room1022
// sequence, rendered here) then `collinear track` with the drill
// model (the default), the CSV compared with the renderer's truth.csv here, independently of the
// tracker's own report: the fix rate, the BWB centre's and the tip's 3D RMSE, and every axis'
// rms(error / reported sigma).
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <iostream>
#include <map>
#include <sstream>
#include <string>
#include <vector>

#include "tests/test_support.h"

namespace collinear {
namespace {

std::vector<std::string> SplitCsv(const std::string& line) {
  std::vector<std::string> out;
  std::stringstream ss(line);
  std::string item;
  while (std::getline(ss, item, ',')) out.push_back(item);
  if (!line.empty() && line.back() == ',') out.push_back("");
  return out;
}

// Rows of a CSV file keyed by its "frame" column, each as column name -> text.
std::map<long, std::map<std::string, std::string>> ReadCsv(const std::string& path) {
  std::ifstream in(path);
  std::string line;
  std::map<long, std::map<std::string, std::string>> rows;
  if (!std::getline(in, line)) return rows;
  const std::vector<std::string> header = SplitCsv(line);
  while (std::getline(in, line)) {
    const std::vector<std::string> cells = SplitCsv(line);
    std::map<std::string, std::string> row;
    for (size_t i = 0; i < header.size() && i < cells.size(); ++i) row[header[i]] = cells[i];
    rows[std::stol(row.at("frame"))] = row;
  }
  return rows;
}

// Issue 5 section 3: BWB centre 3D RMSE <= 1 mm, tip <= 2 mm, every sigma within 20 % of the
// scatter.
constexpr double kBwbRmseBoundMm = 1.0;
constexpr double kTipRmseBoundMm = 2.0;
constexpr double kMinSigmaRatio = 0.8;
constexpr double kMaxSigmaRatio = 1.2;

TEST(TrackerAccuracyLong, RenderedRoomSequenceMeetsTheIssueTargets) {
  const int kFrames = 150;
  const std::string dir = testing::MakeTempDir("tracker_accuracy");
  const std::string data = dir + "/room";
  std::string out;
  ASSERT_EQ(testing::RunCommand(testing::CollinearBinary() +
                                    " render --scene=configs/scenes/room.yaml "
                                    "--trajectory=random_walk --format=RGB8 --seed=1 --frames=" +
                                    std::to_string(kFrames) + " --output=" + data,
                                &out),
            0)
      << out;
  ASSERT_EQ(testing::RunCommand(testing::CollinearBinary() + " track --source=dataset:" + data +
                                    " --output=" + dir + "/track.csv --quiet",
                                &out),
            0)
      << out;
  const auto truth = ReadCsv(data + "/truth.csv");
  const auto track = ReadCsv(dir + "/track.csv");
  ASSERT_EQ(static_cast<int>(truth.size()), kFrames);
  ASSERT_EQ(static_cast<int>(track.size()), kFrames);
  int fixes = 0, tips = 0;
  double ss = 0.0, ss_tip = 0.0, z2[3] = {0, 0, 0};
  const char* axes[3] = {"X", "Y", "Z"};
  for (const auto& [frame, row] : track) {
    if (row.at("X").empty()) continue;
    ++fixes;
    const auto& t = truth.at(frame);
    for (int i = 0; i < 3; ++i) {
      const double e = std::stod(row.at(axes[i])) - std::stod(t.at(axes[i]));
      const double s = std::stod(row.at(std::string("s") + axes[i]));
      ss += e * e;
      z2[i] += (e / s) * (e / s);
    }
    if (!row.at("tip_X").empty()) {
      ++tips;
      for (int i = 0; i < 3; ++i) {
        const double e = std::stod(row.at(std::string("tip_") + axes[i])) -
                         std::stod(t.at(std::string("tip_") + axes[i]));
        ss_tip += e * e;
      }
    }
  }
  ASSERT_GT(fixes, 0);
  const double rmse_mm = 1e3 * std::sqrt(ss / fixes);
  const double tip_rmse_mm = tips > 0 ? 1e3 * std::sqrt(ss_tip / tips) : 1e9;
  double z[3];
  for (int i = 0; i < 3; ++i) z[i] = std::sqrt(z2[i] / fixes);
  std::cerr << "fixes " << fixes << " of " << kFrames << ", BWB RMSE " << rmse_mm
            << " mm, tip RMSE " << tip_rmse_mm << " mm (" << tips << " tips), rms(err/sigma) "
            << z[0] << " / " << z[1] << " / " << z[2] << "\n";
  // Issue 5 section 3: a fix in >= 99 % of the frames.
  EXPECT_GE(fixes, static_cast<int>(std::ceil(0.99 * kFrames)));
  EXPECT_LT(rmse_mm, kBwbRmseBoundMm);
  EXPECT_LT(tip_rmse_mm, kTipRmseBoundMm);
  for (int i = 0; i < 3; ++i) {
    EXPECT_GT(z[i], kMinSigmaRatio) << axes[i];
    EXPECT_LT(z[i], kMaxSigmaRatio) << axes[i];
  }
}

}  // namespace
}  // namespace collinear
