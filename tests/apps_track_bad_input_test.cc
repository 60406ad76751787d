// `collinear track` on bad input: exit status 2 and a message naming the thing (issue 5 section
// 4): a rig that does not match the source (camera count, names, image sizes), an unreachable
// GigE address, a dataset with a missing frame file, a malformed frames.csv.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <regex>

#include "tests/track_fixtures.h"

namespace collinear {
namespace {

namespace fs = std::filesystem;
using testing::ReadText;

// The unreachable-address case opens a GigE connection: keep it on a private loopback if we may.
const bool kIsolated = testing::EnterPrivateNetwork();

const std::string& Dataset() {
  static const std::string dir = testing::WriteTrackDataset("collinear_track_bad_", 2);
  return dir;
}

// Runs `collinear track ARGS`; returns the exit status, the output in *out.
int Track(const std::string& args, std::string* out) {
  return testing::RunCommand(
      testing::CollinearBinary() + " track --quiet --output=" + testing::MakeTempDir("t_") +
          "/track.csv " + args,
      out);
}

// The room rig with edits: the text of configs/room_rig.yaml, cut before camera `drop_from`
// (-1: all four) and with `from` replaced by `to`.
std::string RigVariant(int drop_from, const std::string& from = "", const std::string& to = "") {
  std::string text = ReadText(testing::ConfigPath("room_rig.yaml"));
  if (drop_from >= 0) text = text.substr(0, text.find("  - name: CAM" + std::to_string(drop_from)));
  if (!from.empty()) text = std::regex_replace(text, std::regex(from), to);
  const std::string path = testing::MakeTempDir("rig_") + "/rig.yaml";
  std::ofstream(path) << text;
  return path;
}

TEST(TrackBadInput, RigWithAnotherCameraCount) {
  const std::string rig = RigVariant(3);
  std::string out;
  EXPECT_EQ(Track("--source=dataset:" + Dataset() + " --rig=" + rig, &out), 2) << out;
  EXPECT_NE(out.find(rig), std::string::npos) << out;
  EXPECT_NE(out.find("the rig has 3 cameras but the source has 4"), std::string::npos) << out;
}

TEST(TrackBadInput, RigWithOtherCameraNames) {
  const std::string rig = RigVariant(-1, "name: CAM2", "name: CAMX");
  std::string out;
  EXPECT_EQ(Track("--source=dataset:" + Dataset() + " --rig=" + rig, &out), 2) << out;
  EXPECT_NE(out.find("cameras[2].name"), std::string::npos) << out;
  EXPECT_NE(out.find("rig camera 'CAMX' but the source's camera 2 is 'CAM2'"), std::string::npos)
      << out;
}

TEST(TrackBadInput, RigWithOtherImageSizes) {
  const std::string rig = RigVariant(-1, "image_size: \\[1292, 964\\]", "image_size: [1280, 960]");
  std::string out;
  EXPECT_EQ(Track("--source=dataset:" + Dataset() + " --rig=" + rig, &out), 2) << out;
  EXPECT_NE(out.find("cameras[0].image_size"), std::string::npos) << out;
  EXPECT_NE(out.find("rig camera 'CAM0' is 1280x960 pixels but the source's images are 1292x964"),
            std::string::npos)
      << out;
}

TEST(TrackBadInput, DatasetImagesOfAnotherSizeThanItsRig) {
  const std::string dir = testing::WriteTrackDataset("collinear_track_small_", 1, 320, 240);
  std::string out;
  EXPECT_EQ(Track("--source=dataset:" + dir, &out), 2) << out;
  EXPECT_NE(out.find(dir + "/CAM0/000000.png"), std::string::npos) << out;
  EXPECT_NE(out.find("does not match the rig's image size"), std::string::npos) << out;
}

TEST(TrackBadInput, DatasetWithAMissingFrameFile) {
  const std::string dir = testing::WriteTrackDataset("collinear_track_hole_", 3);
  fs::remove(dir + "/CAM2/000001.png");
  std::string out;
  const std::string csv = testing::MakeTempDir("t_") + "/track.csv";
  EXPECT_EQ(testing::RunCommand(testing::CollinearBinary() + " track --quiet --source=dataset:" +
                                    dir + " --output=" + csv,
                                &out),
            2)
      << out;
  EXPECT_NE(out.find(dir + "/CAM2/000001.png: missing frame file (camera CAM2, row 2 of "
                           "frames.csv)"),
            std::string::npos)
      << out;
  EXPECT_FALSE(fs::exists(csv)) << "found before any output was started";
}

TEST(TrackBadInput, MalformedFramesCsv) {
  const std::string dir = testing::WriteTrackDataset("collinear_track_csv_", 2);
  std::ofstream(dir + "/frames.csv") << "frame,t_ns\n0,0\n1,one hundred\n";
  std::string out;
  EXPECT_EQ(Track("--source=dataset:" + dir, &out), 2) << out;
  EXPECT_NE(out.find(dir + "/frames.csv:3"), std::string::npos) << out;
  EXPECT_NE(out.find("t_ns"), std::string::npos) << out;

  std::ofstream(dir + "/frames.csv") << "frame,time\n0,0\n";
  EXPECT_EQ(Track("--source=dataset:" + dir, &out), 2) << out;
  EXPECT_NE(out.find(dir + "/frames.csv"), std::string::npos) << out;
  EXPECT_NE(out.find("t_ns"), std::string::npos) << out;
}

TEST(TrackBadInput, UnreachableGigeAddress) {
  std::string out;
  // Nothing answers GVCP at 127.0.0.99 (a unicast on loopback: no discovery broadcast).
  EXPECT_EQ(Track("--source=gige:127.0.0.99 --rig=" + testing::ConfigPath("room_rig.yaml"), &out),
            2)
      << out;
  EXPECT_NE(out.find("GigE camera 127.0.0.99"), std::string::npos) << out;
}

TEST(TrackBadInput, UnknownSourceAndGigeWithoutRig) {
  std::string out;
  EXPECT_EQ(Track("--source=usb:0", &out), 2) << out;
  EXPECT_NE(out.find("expected gige:ADDR,..., virtual:DATASET or dataset:DIR, got 'usb:0'"),
            std::string::npos)
      << out;
  EXPECT_EQ(Track("--source=gige:127.0.0.99", &out), 2) << out;
  EXPECT_NE(out.find("--rig is required for gige sources"), std::string::npos) << out;
}

}  // namespace
}  // namespace collinear
