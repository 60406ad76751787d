// The virtual rig's parts that need no network: fault specs, options, dataset layout, formats.
#include "frontend/virtual_rig.h"

#include <gtest/gtest.h>

#include <opencv2/imgcodecs.hpp>

#include "estimation/errors.h"
#include "tests/gige_test_util.h"
#include "tests/test_support.h"

namespace collinear {
namespace {

TEST(ParseStallFault, ReadsCameraDurationAndStart) {
  const StallFault f = ParseStallFault("CAM2:5s@10s");
  EXPECT_EQ(f.camera, "CAM2");
  EXPECT_DOUBLE_EQ(f.duration_s, 5.0);
  EXPECT_DOUBLE_EQ(f.start_s, 10.0);
  const StallFault g = ParseStallFault("CAM0:500ms@2.5");
  EXPECT_DOUBLE_EQ(g.duration_s, 0.5);
  EXPECT_DOUBLE_EQ(g.start_s, 2.5);
}

TEST(ParseStallFault, RejectsMalformed) {
  for (const char* bad : {"CAM2", "CAM2:5s", ":5s@1s", "CAM2:@1s", "CAM2:xs@1s", "CAM2:0s@1s",
                          "CAM2:-1s@1s", "CAM2:1s@"}) {
    EXPECT_THROW(ParseStallFault(bad), InputError) << bad;
  }
}

TEST(ParseLagFault, ReadsAndRejects) {
  const LagFault f = ParseLagFault("CAM1:2");
  EXPECT_EQ(f.camera, "CAM1");
  EXPECT_EQ(f.frames, 2);
  for (const char* bad : {"CAM1", "CAM1:", ":1", "CAM1:-1", "CAM1:1x"}) {
    EXPECT_THROW(ParseLagFault(bad), InputError) << bad;
  }
}

TEST(VirtualRigOptions, CheckNamesTheField) {
  VirtualRigOptions o;
  o.dataset_dir = "/tmp";
  std::string error;
  EXPECT_TRUE(o.Check(&error)) << error;
  o.first_address = "10.0.0.5";  // not loopback: refused, the rig binds only to loopback
  EXPECT_FALSE(o.Check(&error));
  EXPECT_EQ(error.rfind("first_address", 0), 0u) << error;
  o.first_address = "127.0.0.10";
  o.fps = 0.0;
  EXPECT_FALSE(o.Check(&error));
  EXPECT_EQ(error.rfind("fps", 0), 0u) << error;
  o.fps = 10.0;
  o.lost_packet_ratio = 1.5;
  EXPECT_FALSE(o.Check(&error));
  EXPECT_EQ(error.rfind("lost_packet_ratio", 0), 0u) << error;
  o.lost_packet_ratio = 0.0;
  o.pixel_format = PixelFormat::kRgb8;
  EXPECT_FALSE(o.Check(&error));
  EXPECT_EQ(error.rfind("pixel_format", 0), 0u) << error;
}

TEST(Dataset, CameraNamesAreSortedSubfoldersWithFrames) {
  const std::string dir = testing::MakeTempDir("collinear_vrig_");
  testing::WriteDataset(dir, 3, 4, 16, 8, false);
  std::system(("mkdir -p " + dir + "/AAA_empty").c_str());  // no 000000.png: not a camera
  const std::vector<std::string> names = DatasetCameraNames(dir);
  EXPECT_EQ(names, (std::vector<std::string>{"CAM0", "CAM1", "CAM2"}));
  EXPECT_EQ(DatasetFrameCount(dir, "CAM1"), 4);
  EXPECT_EQ(DatasetFramePath(dir, "CAM1", 12), dir + "/CAM1/000012.png");
  EXPECT_THROW(DatasetCameraNames(dir + "/nonexistent"), InputError);
  EXPECT_THROW(DatasetFrameCount(dir, "AAA_empty"), InputError);
}

TEST(Dataset, RigRejectsUnknownFaultCameraAndSizeMismatch) {
  const std::string dir = testing::MakeTempDir("collinear_vrig_");
  testing::WriteDataset(dir, 2, 3, 16, 8, false);
  VirtualRigOptions o;
  o.dataset_dir = dir;
  o.stalls.push_back(ParseStallFault("CAM7:1s@1s"));
  EXPECT_THROW(VirtualRig rig(o), InputError);
  o.stalls.clear();
  o.lags.push_back(ParseLagFault("CAM9:1"));
  EXPECT_THROW(VirtualRig rig(o), InputError);
  o.lags.clear();
  cv::imwrite(DatasetFramePath(dir, "CAM1", 2), cv::Mat(9, 16, CV_8UC1, cv::Scalar(1)));
  try {
    VirtualRig rig(o);
    FAIL() << "a frame of another size was accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("000002.png"), std::string::npos) << e.what();
  }
}

TEST(ToSensorFormat, BayerRg8IsAnRggbMosaicOfTheColourImage) {
  cv::Mat bgr(4, 6, CV_8UC3);
  for (int r = 0; r < bgr.rows; ++r) {
    for (int c = 0; c < bgr.cols; ++c) {
      bgr.at<cv::Vec3b>(r, c) = cv::Vec3b(10 * r + c, 100 + 10 * r + c, 200 + r + c);  // B, G, R
    }
  }
  const cv::Mat bayer = ToSensorFormat(bgr, PixelFormat::kBayerRg8);
  ASSERT_EQ(bayer.type(), CV_8UC1);
  for (int r = 0; r < bgr.rows; ++r) {
    for (int c = 0; c < bgr.cols; ++c) {
      const cv::Vec3b px = bgr.at<cv::Vec3b>(r, c);
      const uint8_t expected = (r % 2 == 0 && c % 2 == 0)   ? px[2]   // R
                               : (r % 2 == 1 && c % 2 == 1) ? px[0]   // B
                                                            : px[1];  // G
      EXPECT_EQ(bayer.at<uint8_t>(r, c), expected) << r << "," << c;
    }
  }
  const cv::Mat grey = ToSensorFormat(bgr, PixelFormat::kMono8);
  ASSERT_EQ(grey.type(), CV_8UC1);
  // OpenCV's BT.601 weights, rounded: independent of the code under test.
  const cv::Vec3b p = bgr.at<cv::Vec3b>(1, 2);
  EXPECT_NEAR(grey.at<uint8_t>(1, 2), 0.114 * p[0] + 0.587 * p[1] + 0.299 * p[2], 0.51);
}

}  // namespace
}  // namespace collinear
