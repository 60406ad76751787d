// `collinear lk` run as a program on images written here.
#include <gtest/gtest.h>

#include <fstream>
#include <opencv2/imgcodecs.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "estimation/csv.h"
#include "tests/synthetic_images.h"
#include "tests/test_support.h"

namespace collinear {
namespace {

using testing::CollinearBinary;
using testing::RunCommand;

class LkMainTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = testing::MakeTempDir("lk_main");
    const testing::SineTexture texture(31);
    ASSERT_TRUE(cv::imwrite(dir_ + "/a.png", texture.Render(320, 240)));
    ASSERT_TRUE(cv::imwrite(dir_ + "/b.png",
                            texture.Render(320, 240, cv::Matx22d::eye(), {3.2, -1.4}, 0.0, 1)));
    ASSERT_TRUE(cv::imwrite(dir_ + "/small.png", texture.Render(100, 80)));
  }
  void Write(const std::string& name, const std::string& text) {
    std::ofstream(dir_ + "/" + name) << text;
  }
  std::string Run(const std::string& args, int* status) {
    std::string output;
    *status = RunCommand(CollinearBinary() + " lk " + args, &output);
    return output;
  }
  std::string dir_;
};

TEST_F(LkMainTest, TracksKnownShiftAndWritesStatus) {
  Write("p.csv", "id,c,r\n# a comment\nA,100.5,80.25\nB,200,150\nedge,-50,10\n");
  int status = 0;
  const std::string out = Run("--prev=" + dir_ + "/a.png --next=" + dir_ +
                                  "/b.png --points=" + dir_ + "/p.csv --output=" + dir_ + "/f.csv",
                              &status);
  ASSERT_EQ(status, 0) << out;
  CsvReader reader(dir_ + "/f.csv");
  EXPECT_EQ(reader.columns(), (std::vector<std::string>{"id", "c", "r", "status", "error"}));
  const double expected[2][2] = {{103.7, 78.85}, {203.2, 148.6}};
  for (int i = 0; i < 2; ++i) {
    ASSERT_TRUE(reader.NextRow());
    EXPECT_EQ(reader.GetString("id"), i == 0 ? "A" : "B");
    EXPECT_EQ(reader.GetInt("status"), 1);
    EXPECT_NEAR(reader.GetDouble("c"), expected[i][0], 0.05);
    EXPECT_NEAR(reader.GetDouble("r"), expected[i][1], 0.05);
    EXPECT_LT(reader.GetDouble("error"), 2.0);
  }
  ASSERT_TRUE(reader.NextRow());
  EXPECT_EQ(reader.GetString("id"), "edge");
  EXPECT_EQ(reader.GetInt("status"), 0);
  EXPECT_TRUE(reader.IsEmpty("error"));
  EXPECT_FALSE(reader.NextRow());
}

TEST_F(LkMainTest, WindowAndLevelsFlagsAreUsed) {
  Write("p.csv", "id,c,r\n1,160,120\n");
  int status = 0;
  const std::string base = "--prev=" + dir_ + "/a.png --next=" + dir_ + "/b.png --points=" + dir_ +
                           "/p.csv --output=" + dir_ + "/f.csv";
  std::string out = Run(base + " --window=20", &status);
  EXPECT_EQ(status, 2) << out;
  EXPECT_NE(out.find("--window"), std::string::npos) << out;
  out = Run(base + " --window=11 --levels=0 --gradient=central", &status);
  ASSERT_EQ(status, 0) << out;
  CsvReader reader(dir_ + "/f.csv");
  ASSERT_TRUE(reader.NextRow());
  EXPECT_NEAR(reader.GetDouble("c"), 163.2, 0.05);
  out = Run(base + " --gradient=sobel", &status);
  EXPECT_EQ(status, 2) << out;
  EXPECT_NE(out.find("gradient"), std::string::npos) << out;
  out = Run(base + " --window=11 --levels=0 --lk_interpolation=catmull_rom", &status);
  ASSERT_EQ(status, 0) << out;
  CsvReader cubic(dir_ + "/f.csv");
  ASSERT_TRUE(cubic.NextRow());
  EXPECT_NEAR(cubic.GetDouble("c"), 163.2, 0.05);
  out = Run(base + " --lk_interpolation=cubic", &status);
  EXPECT_EQ(status, 2) << out;
  EXPECT_NE(out.find("lk_interpolation"), std::string::npos) << out;
}

TEST_F(LkMainTest, BadInputNamesFileLineFieldAndExitsTwo) {
  Write("bad.csv", "id,c,r\nA,1,2\nB,3,x\n");
  Write("nocol.csv", "id,c\nA,1\n");
  int status = 0;
  const std::string images = "--prev=" + dir_ + "/a.png --next=" + dir_ + "/b.png";
  std::string out =
      Run(images + " --points=" + dir_ + "/bad.csv --output=" + dir_ + "/f.csv", &status);
  EXPECT_EQ(status, 2);
  EXPECT_NE(out.find("bad.csv:3"), std::string::npos) << out;
  EXPECT_NE(out.find("'r'"), std::string::npos) << out;
  EXPECT_FALSE(std::ifstream(dir_ + "/f.csv").good()) << "no output after an error";

  out = Run(images + " --points=" + dir_ + "/nocol.csv --output=" + dir_ + "/f.csv", &status);
  EXPECT_EQ(status, 2);
  EXPECT_NE(out.find("nocol.csv"), std::string::npos) << out;
  EXPECT_NE(out.find("r"), std::string::npos) << out;

  Write("p.csv", "id,c,r\nA,1,2\n");
  out = Run("--prev=" + dir_ + "/a.png --next=" + dir_ + "/small.png --points=" + dir_ +
                "/p.csv --output=" + dir_ + "/f.csv",
            &status);
  EXPECT_EQ(status, 2);
  EXPECT_NE(out.find("small.png"), std::string::npos) << out;

  out = Run("--prev=" + dir_ + "/missing.png --next=" + dir_ + "/b.png --points=" + dir_ +
                "/p.csv --output=" + dir_ + "/f.csv",
            &status);
  EXPECT_EQ(status, 2);
  EXPECT_NE(out.find("missing.png"), std::string::npos) << out;

  out = Run(images + " --points=" + dir_ + "/p.csv", &status);
  EXPECT_EQ(status, 2);
  EXPECT_NE(out.find("--output"), std::string::npos) << out;
}

}  // namespace
}  // namespace collinear
