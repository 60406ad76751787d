// Bad input to the subcommands (issue 2 §6), through the real binary: every case exits with
// status 2, names the file, the line and the field, and leaves no output file (and an existing
// one untouched).
#include <gtest/gtest.h>

#include "tests/apps_fixtures.h"

namespace collinear {
namespace testing {
namespace {

class AppsBadInput : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = MakeTempDir("bad_input_");
    rig_ = ConfigPath("room_rig.yaml");
    // Two good rows first, so that a bad line is never line 2 by accident.
    good_obs_ = WriteText(dir_, "good.csv",
                          "camera,point,c,r\n"
                          "CAM0,A,600,400\n"
                          "CAM1,A,610,420\n");
    control_ = WriteText(dir_, "control.csv",
                         "point,X,Y,Z\nA,150,246,351\nB,150.5,246.5,351\nC,149.5,247,350.8\n");
  }

  // Runs the subcommand with the flags; expects exit 2, a message containing every one of
  // `expected`, and no file at the output path.
  void ExpectBadInput(const std::string& args, const std::vector<std::string>& expected) {
    const std::string out = dir_ + "/out_" + std::to_string(++runs_);
    std::string output;
    EXPECT_EQ(RunCollinear(args + " --output=" + out, &output), 2) << args << "\n" << output;
    for (const std::string& e : expected) {
      EXPECT_NE(output.find(e), std::string::npos) << "'" << e << "' missing from: " << output;
    }
    EXPECT_FALSE(FileExists(out)) << args;
  }

  void ExpectIntersectRejects(const std::string& obs_text, const std::vector<std::string>& where) {
    const std::string obs = WriteText(dir_, "obs_" + std::to_string(runs_ + 1) + ".csv", obs_text);
    std::vector<std::string> expected = where;
    expected.push_back(obs);
    ExpectBadInput("intersect --rig=" + rig_ + " --observations=" + obs, expected);
  }

  std::string dir_, rig_, good_obs_, control_;
  int runs_ = 0;
};

TEST_F(AppsBadInput, TruncatedObservationLine) {
  ExpectIntersectRejects("camera,point,c,r\nCAM0,A,600,400\nCAM1,A,610\n", {":3", "fields"});
}

TEST_F(AppsBadInput, MissingColumn) {
  ExpectIntersectRejects("camera,point,c\nCAM0,A,600\nCAM1,A,610\n", {":1", "'r'", "missing"});
}

TEST_F(AppsBadInput, NonNumericField) {
  ExpectIntersectRejects("camera,point,c,r\nCAM0,A,600,400\nCAM1,A,abc,420\n",
                         {":3", "'c'", "abc"});
}

TEST_F(AppsBadInput, EmptyField) {
  ExpectIntersectRejects("camera,point,c,r\nCAM0,A,600,400\nCAM1,A,610,\n", {":3", "'r'"});
}

TEST_F(AppsBadInput, NanAndInfinity) {
  ExpectIntersectRejects("camera,point,c,r\nCAM0,A,600,400\nCAM1,A,nan,420\n", {":3", "'c'"});
  ExpectIntersectRejects("camera,point,c,r\nCAM0,A,600,400\nCAM1,A,610,inf\n", {":3", "'r'"});
  ExpectIntersectRejects("camera,point,c,r\nCAM0,A,600,400\nCAM1,A,610,-Infinity\n",
                         {":3", "'r'"});
}

TEST_F(AppsBadInput, UnknownCameraName) {
  ExpectIntersectRejects("camera,point,c,r\nCAM0,A,600,400\nCAM9,A,610,420\n",
                         {":3", "'camera'", "CAM9"});
}

TEST_F(AppsBadInput, ObservationWithNoPartner) {
  ExpectIntersectRejects("frame,camera,point,c,r\n0,CAM0,A,600,400\n0,CAM1,A,610,420\n"
                         "1,CAM0,A,600,400\n0,CAM2,B,500,500\n0,CAM3,B,510,490\n",
                         {":4", "'point'", "'A'", "frame 1", "CAM0 only"});
}

TEST_F(AppsBadInput, EmptyAndHeaderOnlyFiles) {
  ExpectIntersectRejects("", {"obs_"});
  ExpectIntersectRejects("camera,point,c,r\n", {"no observations"});
}

TEST_F(AppsBadInput, UnreadablePaths) {
  ExpectBadInput("intersect --rig=" + dir_ + "/no_such_rig.yaml --observations=" + good_obs_,
                 {dir_ + "/no_such_rig.yaml"});
  ExpectBadInput("intersect --rig=" + rig_ + " --observations=" + dir_ + "/missing.csv",
                 {dir_ + "/missing.csv"});
  // A folder where a file is expected.
  ExpectBadInput("intersect --rig=" + rig_ + " --observations=" + dir_, {dir_});
}

TEST_F(AppsBadInput, UnwritableOutputFolder) {
  std::string output;
  EXPECT_EQ(RunCollinear("intersect --rig=" + rig_ + " --observations=" + good_obs_ +
                             " --output=" + dir_ + "/no/such/folder/p.csv",
                         &output),
            2)
      << output;
  EXPECT_NE(output.find(dir_ + "/no/such/folder/p.csv"), std::string::npos) << output;
}

TEST_F(AppsBadInput, MalformedRigFiles) {
  // Truncated YAML (an unclosed flow map) and a non-numeric IOP value: file, line and key.
  std::string text = ReadText(rig_);
  const std::string truncated = WriteText(dir_, "truncated.yaml", text.substr(0, text.find(
                                                                      "k3: 4.0233e-6")));
  ExpectBadInput("intersect --rig=" + truncated + " --observations=" + good_obs_,
                 {truncated, ":"});
  std::string bad = text;
  bad.replace(bad.find("f: 4.9987"), 9, "f: 4.99x7");
  const std::string bad_rig = WriteText(dir_, "bad_f.yaml", bad);
  ExpectBadInput("intersect --rig=" + bad_rig + " --observations=" + good_obs_,
                 {bad_rig, ":17", "f", "4.99x7"});
}

TEST_F(AppsBadInput, BadControlFile) {
  const std::string control = WriteText(dir_, "bad_control.csv",
                                        "point,X,Y,Z\nA,150,246,351\nB,150.5,x,351\n");
  ExpectBadInput("resect --rig=" + rig_ + " --camera=CAM0 --control=" + control +
                     " --observations=" + good_obs_,
                 {control, ":3", "'Y'"});
}

TEST_F(AppsBadInput, UnknownCameraFlag) {
  ExpectBadInput("resect --rig=" + rig_ + " --camera=CAM7 --control=" + control_ +
                     " --observations=" + good_obs_,
                 {rig_, "--camera", "CAM7", "CAM0, CAM1, CAM2, CAM3"});
}

TEST_F(AppsBadInput, TooFewControlPointsIsDegenerate) {
  // Two control points observed: the resection is underdetermined (GeometryError, exit 2).
  const std::string obs = WriteText(dir_, "two.csv", "camera,point,c,r\nCAM0,A,600,400\n"
                                                     "CAM0,B,700,420\n");
  ExpectBadInput("resect --rig=" + rig_ + " --camera=CAM0 --control=" + control_ +
                     " --observations=" + obs,
                 {"CAM0"});
}

TEST_F(AppsBadInput, UnknownFlagAndMissingRequiredFlag) {
  ExpectBadInput("intersect --rig=" + rig_ + " --observations=" + good_obs_ + " --bogus=1",
                 {"unknown flag --bogus"});
  // --camera is not an intersect flag.
  ExpectBadInput("intersect --rig=" + rig_ + " --observations=" + good_obs_ + " --camera=CAM0",
                 {"unknown flag --camera"});
  ExpectBadInput("intersect --rig=" + rig_, {"--observations", "required"});
  ExpectBadInput("resect --rig=" + rig_ + " --control=" + control_ + " --observations=" +
                     good_obs_,
                 {"--camera", "required"});
  std::string output;
  EXPECT_EQ(RunCollinear("intersect --rig=" + rig_ + " --observations=" + good_obs_, &output), 2);
  EXPECT_NE(output.find("--output"), std::string::npos) << output;
  ExpectBadInput("intersect --rig=" + rig_ + " --observations=" + good_obs_ + " --solver=magic",
                 {"--solver", "magic"});
  ExpectBadInput("intersect --rig=" + rig_ + " --observations=" + good_obs_ + " --sigma_px=-1",
                 {"--sigma_px"});
  EXPECT_EQ(RunCollinear("demo --sigma_px=0 --output_dir=" + dir_ + "/demo_out", &output), 2);
  EXPECT_NE(output.find("--sigma_px"), std::string::npos) << output;
  EXPECT_FALSE(FileExists(dir_ + "/demo_out/control.csv"));
}

TEST_F(AppsBadInput, AnExistingOutputIsLeftUntouched) {
  const std::string out = WriteText(dir_, "points.csv", "precious\n");
  const std::string obs = WriteText(dir_, "nan.csv", "camera,point,c,r\nCAM0,A,600,400\n"
                                                     "CAM1,A,nan,420\n");
  std::string output;
  EXPECT_EQ(RunCollinear("intersect --rig=" + rig_ + " --observations=" + obs + " --output=" + out,
                         &output),
            2);
  EXPECT_EQ(ReadText(out), "precious\n");
  const std::string yaml = WriteText(dir_, "cam.yaml", "precious\n");
  EXPECT_EQ(RunCollinear("resect --rig=" + rig_ + " --camera=CAM0 --control=" + control_ +
                             " --observations=" + obs + " --output=" + yaml,
                         &output),
            2);
  EXPECT_EQ(ReadText(yaml), "precious\n");
  // And no temporary file is left beside it.
  std::string listing;
  RunCommand("ls -A " + dir_, &listing);
  EXPECT_EQ(listing.find(".tmp"), std::string::npos) << listing;
}

}  // namespace
}  // namespace testing
}  // namespace collinear
