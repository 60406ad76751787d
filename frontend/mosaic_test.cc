// The live mosaic: tiles, class colours where the match is, and the file sinks.
#include <gtest/gtest.h>

#include <filesystem>

#include "frontend/mosaic.h"
#include "tests/test_support.h"

namespace collinear {
namespace {

FrameSet Grey(int n) {
  FrameSet set;
  set.index = 3;
  for (int k = 0; k < n; ++k) {
    Frame f;
    f.camera = "CAM" + std::to_string(k);
    f.image = cv::Mat(964, 1292, CV_8UC1, cv::Scalar(128));
    set.frames.push_back(f);
  }
  return set;
}

TEST(Mosaic, DrawsEachCameraWithTheMatchInItsClassColour) {
  const FrameSet set = Grey(4);
  TrackRecord rec;
  rec.has_fix = true;
  rec.cameras.resize(4);
  for (int k = 0; k < 4; ++k) rec.cameras[k].camera = set.frames[k].camera;
  rec.cameras[3].c = 646.0;
  rec.cameras[3].r = 482.0;
  rec.cameras[3].class_index = 1;  // tracking: blue
  const cv::Mat m = ComposeMosaic(set, rec, 646);
  ASSERT_EQ(m.cols, 2 * 646);
  ASSERT_EQ(m.rows, 2 * 482);
  // CAM3 is the bottom-right tile, scale 0.5: the match at (323, 241) in the tile, its box edge
  // 14 px to the left.
  const cv::Vec3b edge = m.at<cv::Vec3b>(482 + 241, 646 + 323 - 14);
  EXPECT_GT(edge[0], 200);
  EXPECT_LT(edge[2], 60);
  const cv::Vec3b centre = m.at<cv::Vec3b>(482 + 241, 646 + 323);
  EXPECT_EQ(centre[0], 128);
}

TEST(Mosaic, SinksWriteSnapshotsAndVideoAndRejectBadSpecs) {
  const std::string dir = testing::MakeTempDir("mosaic");
  const FrameSet set = Grey(2);
  TrackRecord rec;
  {
    MosaicSink png("png:" + dir + "/snap", 10.0, 1);
    png.Show(set, rec);
  }
  EXPECT_TRUE(std::filesystem::exists(dir + "/snap/mosaic_000003.png"));
  {
    MosaicSink video("video:" + dir + "/m.avi", 10.0);
    for (int i = 0; i < 3; ++i) video.Show(set, rec);
  }
  EXPECT_GT(std::filesystem::file_size(dir + "/m.avi"), 1000u);
  EXPECT_THROW(MosaicSink("screen", 10.0), std::exception);
  EXPECT_FALSE(MosaicSink("none", 10.0).enabled());
}

}  // namespace
}  // namespace collinear
