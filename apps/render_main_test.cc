// collinear render end to end, in-process: exit status 2 with a located message for bad input and
// no dataset left behind; calibration imagery whose chessboard OpenCV finds where the truth says.
#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>
#include <opencv2/calib3d.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <yaml-cpp/yaml.h>

#include "apps/command.h"
#include "estimation/observations_io.h"
#include "estimation/rig_io.h"
#include "tests/test_support.h"

namespace collinear {
namespace {
namespace fs = std::filesystem;

int RunRender(std::vector<std::string> args, std::string* err) {
  args.insert(args.begin(), {"collinear", "render"});
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  ::testing::internal::CaptureStderr();
  const int status = apps::CollinearMain(static_cast<int>(argv.size()), argv.data());
  *err = ::testing::internal::GetCapturedStderr();
  return status;
}

TEST(RenderMainTest, BadInputExitsWith2AndLeavesNothing) {
  const std::string dir = testing::MakeTempDir("render_main_test");
  std::string err;
  const std::string bad = dir + "/bad.yaml";
  std::ofstream(bad) << "rig: ../room_rig.yaml\nroom: {min: [0, 0, 0], max: [1, 1, 1], walls: "
                        "{albedo: [0.5, 0.5, 2]}}\n";
  EXPECT_EQ(RunRender({"--scene=" + bad, "--trajectory=random_walk", "--frames=2", "--seed=1",
                 "--output=" + dir + "/a", "--quiet"},
                &err),
            2);
  EXPECT_NE(err.find(bad + ":2: field 'room.walls.albedo'"), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(dir + "/a"));

  EXPECT_EQ(RunRender({"--scene=" + testing::ConfigPath("scenes/room.yaml"), "--trajectory=line",
                 "--frames=2", "--seed=1", "--output=" + dir + "/b", "--quiet"},
                &err),
            2);
  EXPECT_NE(err.find("leaves every camera's view at frame 0"), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(dir + "/b"));

  EXPECT_EQ(RunRender({"--scene=" + testing::ConfigPath("scenes/room.yaml"),
                 "--trajectory=random_walk", "--frames=1", "--seed=1",
                 "--output=/proc/collinear_render_test", "--quiet"},
                &err),
            2);
  EXPECT_NE(err.find("/proc/collinear_render_test"), std::string::npos) << err;

  EXPECT_EQ(RunRender({"--scene=" + testing::ConfigPath("scenes/room.yaml"), "--trajectory=zigzag",
                 "--frames=1", "--output=" + dir + "/c", "--quiet"},
                &err),
            2);
  EXPECT_NE(err.find("--trajectory"), std::string::npos) << err;
  EXPECT_EQ(RunRender({"--scene=" + testing::ConfigPath("scenes/room.yaml"),
                 "--trajectory=random_walk", "--format=Mono16", "--frames=1",
                 "--output=" + dir + "/c", "--quiet"},
                &err),
            2);
  EXPECT_NE(err.find("Mono16"), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(dir + "/c"));
  for (const auto& e : fs::directory_iterator(dir)) {
    EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos) << e.path();
  }
}

TEST(RenderMainTest, CalibrationImageryMatchesItsTruth) {
  const std::string dir = testing::MakeTempDir("render_main_test");
  const std::string out = dir + "/calib";
  std::string err;
  ASSERT_EQ(RunRender({"--scene=calib", "--rig=" + testing::ConfigPath("room_rig.yaml"),
                 "--camera=CAM0", "--frames=2", "--seed=5", "--calib_board=9x6",
                 "--calib_square=0.04", "--calib_pattern=chessboard", "--output=" + out,
                 "--format=Mono8", "--noise_dn=0", "--shot_noise=0", "--quiet"},
                &err),
            0)
      << err;
  const YAML::Node truth = YAML::LoadFile(out + "/calib_truth.yaml");
  EXPECT_DOUBLE_EQ(truth["camera"]["iop"]["f"].as<double>(), 4.9793);  // Table 3.1, CAM0
  EXPECT_EQ(truth["stations"].size(), 2u);
  const Rig stations = ReadRig(out + "/rig.yaml");
  const auto obs = ReadObservations(out + "/board_observations.csv", stations);
  ASSERT_EQ(obs.size(), 2u * 54);
  for (int s = 0; s < 2; ++s) {
    char name[16];
    std::snprintf(name, sizeof(name), "%06d", s);
    const cv::Mat img = cv::imread(out + "/images/" + name + ".png", cv::IMREAD_GRAYSCALE);
    ASSERT_FALSE(img.empty());
    std::vector<cv::Point2f> corners;
    ASSERT_TRUE(cv::findChessboardCorners(img, cv::Size(9, 6), corners)) << "station " << s;
    cv::cornerSubPix(img, corners, cv::Size(5, 5), cv::Size(-1, -1),
                     cv::TermCriteria(cv::TermCriteria::EPS + cv::TermCriteria::COUNT, 100,
                                      1e-4));
    double sum2 = 0, worst = 0;
    for (const cv::Point2f& c : corners) {
      double best = 1e9;
      for (const Observation& o : obs) {
        if (o.camera != s) continue;
        const PixelPoint p = stations.cameras[s].PhotoToPixel(o.measured);
        best = std::min(best, std::hypot(p.c - c.x, p.r - c.y));
      }
      sum2 += best * best;
      worst = std::max(worst, best);
    }
    const double rms = std::sqrt(sum2 / corners.size());
    std::cout << "station " << s << ": OpenCV corners vs truth RMS " << rms << " px, max "
              << worst << " px\n";
    EXPECT_LT(rms, 0.15);  // cornerSubPix itself is good to about 0.1 px here
    EXPECT_LT(worst, 0.35);
  }
}

TEST(RenderMainTest, CircleGridImageryMatchesItsTruth) {
  const std::string dir = testing::MakeTempDir("render_main_test");
  const std::string out = dir + "/circles";
  std::string err;
  ASSERT_EQ(RunRender({"--scene=calib", "--rig=" + testing::ConfigPath("room_rig.yaml"),
                       "--camera=CAM1", "--frames=1", "--seed=9", "--calib_board=9x6",
                       "--calib_square=0.04", "--calib_pattern=circles", "--output=" + out,
                       "--format=Mono8", "--noise_dn=0", "--shot_noise=0", "--quiet"},
                      &err),
            0)
      << err;
  const Rig stations = ReadRig(out + "/rig.yaml");
  const auto obs = ReadObservations(out + "/board_observations.csv", stations);
  const cv::Mat img = cv::imread(out + "/images/000000.png", cv::IMREAD_GRAYSCALE);
  std::vector<cv::Point2f> centres;
  ASSERT_TRUE(cv::findCirclesGrid(img, cv::Size(9, 6), centres, cv::CALIB_CB_SYMMETRIC_GRID));
  double worst = 0;
  for (const cv::Point2f& c : centres) {
    double best = 1e9;
    for (const Observation& o : obs) {
      const PixelPoint p = stations.cameras[0].PhotoToPixel(o.measured);
      best = std::min(best, std::hypot(p.c - c.x, p.r - c.y));
    }
    worst = std::max(worst, best);
  }
  std::cout << "circle centres (OpenCV blobs) vs truth: max " << worst << " px\n";
  // Blob centroids carry the perspective eccentricity of 2 cm circles at about 1 m.
  EXPECT_LT(worst, 0.5);
}

}  // namespace
}  // namespace collinear
