// Files of the public contract: rig YAML, observations and control CSV, atomic outputs. Each
// bad-input case must raise InputError naming the file, the line and the field.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>

#include "estimation/atomic_file.h"
#include "estimation/csv.h"
#include "estimation/errors.h"
#include "estimation/observations_io.h"
#include "estimation/rig_io.h"
#include "tests/test_support.h"

namespace collinear {
namespace {

std::string Write(const std::string& dir, const std::string& name, const std::string& text) {
  const std::string path = dir + "/" + name;
  std::ofstream(path) << text;
  return path;
}

// Expects InputError whose message contains every fragment.
template <typename F>
void ExpectInputError(F f, std::initializer_list<std::string> fragments) {
  try {
    f();
    ADD_FAILURE() << "no InputError";
  } catch (const InputError& e) {
    for (const std::string& s : fragments) {
      EXPECT_NE(std::string(e.what()).find(s), std::string::npos)
          << "message '" << e.what() << "' lacks '" << s << "'";
    }
  }
}

const char* kGoodRig = R"(cameras:
  - name: A
    image_size: [100, 80]
    pixel_size_mm: 0.01
    iop: {f: 5.0, xo: 0.01, yo: -0.02, k1: 1e-3}
    eop: {omega: 0.1, phi: -0.2, kappa: 6.6, XL: 1, YL: 2, ZL: 3}
  - name: B
    iop: {f: 4.0}
    eop: {omega: 0, phi: 0, kappa: 0, XL: 0, YL: 0, ZL: 10}
)";

TEST(RigIo, ReadsTheDissertationRigsExactlyAsPrinted) {
  const Rig room = ReadRig(testing::ConfigPath("room_rig.yaml"));
  ASSERT_EQ(room.cameras.size(), 4u);
  const Camera& cam0 = room.cameras[0];
  EXPECT_EQ(cam0.name(), "CAM0");
  EXPECT_EQ(cam0.image_size().cols, 1292);
  EXPECT_EQ(cam0.image_size().rows, 964);
  EXPECT_EQ(cam0.pixel_size_mm(), 0.0035);
  // Table 3.1 and 3.2, CAM0 and CAM3.
  EXPECT_EQ(cam0.iop().f(), 4.9793);
  EXPECT_EQ(cam0.iop()[kIopK2], -2.1683e-4);
  EXPECT_EQ(cam0.iop()[kIopP3], 0.0);
  EXPECT_EQ(cam0.eop().omega(), 4.31663518);
  EXPECT_EQ(cam0.eop()[kEopZL], 352.28108);
  ASSERT_TRUE(cam0.eop_sigma().has_value());
  EXPECT_EQ((*cam0.eop_sigma())[kEopYL], 0.00444);
  EXPECT_EQ(room.cameras[3].eop().kappa(), -6.07571915);
  EXPECT_EQ(room.cameras[3].iop()[kIopK3], 7.0613e-6);
  const Rig stereo = ReadRig(testing::ConfigPath("stereo_rig.yaml"));
  ASSERT_EQ(stereo.cameras.size(), 2u);
  EXPECT_EQ(stereo.cameras[1].name(), "CAM5");
  EXPECT_EQ(stereo.cameras[1].iop()[kIopK1], 1.5694e-2);
  EXPECT_EQ(stereo.cameras[0].eop()[kEopXL], 148.93574);
  // Baseline 0.7091 m (section 4.3.1), an independent check of the EOP transcription.
  EXPECT_NEAR((stereo.cameras[0].center() - stereo.cameras[1].center()).norm(), 0.7091, 5e-4);
}

TEST(RigIo, WriteThenReadRoundTripsEveryValue) {
  const std::string dir = testing::MakeTempDir("rigio");
  const Rig room = ReadRig(testing::ConfigPath("room_rig.yaml"));
  const std::string out = dir + "/rig.yaml";
  WriteRig(out, room);
  const Rig back = ReadRig(out);
  ASSERT_EQ(back.cameras.size(), room.cameras.size());
  for (size_t i = 0; i < room.cameras.size(); ++i) {
    for (int k = 0; k < kNumIop; ++k) EXPECT_EQ(back.cameras[i].iop()[k], room.cameras[i].iop()[k]);
    for (int k = 0; k < kNumEop; ++k) EXPECT_EQ(back.cameras[i].eop()[k], room.cameras[i].eop()[k]);
    EXPECT_EQ((*back.cameras[i].eop_sigma())[kEopXL], (*room.cameras[i].eop_sigma())[kEopXL]);
  }
}

TEST(RigIo, BadRigFilesNameFileLineAndField) {
  const std::string dir = testing::MakeTempDir("rigbad");
  EXPECT_NO_THROW(ReadRig(Write(dir, "good.yaml", kGoodRig)));
  ExpectInputError([&] { ReadRig(dir + "/absent.yaml"); }, {"absent.yaml", "cannot open"});
  ExpectInputError([&] { ReadRig(Write(dir, "a.yaml", "cameras: [ {name: A\n")); },
                   {"a.yaml", "malformed YAML"});
  ExpectInputError([&] { ReadRig(Write(dir, "b.yaml", "foo: 1\n")); }, {"b.yaml", "cameras"});
  std::string s = kGoodRig;
  ExpectInputError(
      [&] { ReadRig(Write(dir, "c.yaml", std::string(s).replace(s.find("f: 5.0"), 6, "f: abc"))); },
      {"c.yaml:5", "camera A.iop.f", "not a number"});
  ExpectInputError(
      [&] { ReadRig(Write(dir, "d.yaml", std::string(s).replace(s.find("f: 5.0"), 6, "f: .nan"))); },
      {"d.yaml:5", "iop.f", "finite"});
  ExpectInputError(
      [&] { ReadRig(Write(dir, "e.yaml", std::string(s).replace(s.find("k1:"), 3, "k9:"))); },
      {"e.yaml:5", "iop.k9", "unknown key"});
  ExpectInputError(
      [&] { ReadRig(Write(dir, "f.yaml", std::string(s).replace(s.find("ZL: 3"), 5, "Q: 3"))); },
      {"f.yaml:6", "eop.Q"});
  ExpectInputError(
      [&] { ReadRig(Write(dir, "g.yaml", std::string(s).replace(s.find("name: B"), 7, "name: A"))); },
      {"g.yaml:7", "appears twice"});
  ExpectInputError(
      [&] {
        ReadRig(Write(dir, "h.yaml", std::string(s).replace(s.find("[100, 80]"), 9, "[100.5, 80]")));
      },
      {"h.yaml:3", "image_size", "integers"});
  ExpectInputError(
      [&] {
        ReadRig(Write(dir, "i.yaml",
                      std::string(s).replace(s.find("pixel_size_mm: 0.01"), 19, "pixel_size_mm: -1")));
      },
      {"i.yaml:4", "pixel_size_mm"});
  ExpectInputError(
      [&] {
        ReadRig(Write(dir, "j.yaml", std::string(s).replace(s.find("    eop: {omega: 0,"), 4, "    #")));
      },
      {"j.yaml", "camera B.eop", "missing"});
  // A rig without eop is fine for jobs that compute it.
  RigReadOptions no_eop;
  no_eop.require_eop = false;
  const RigFile rf = ReadRigFile(
      Write(dir, "k.yaml", std::string(s).replace(s.find("    eop: {omega: 0,"), 4, "    #")), no_eop);
  EXPECT_TRUE(rf.has_eop[0]);
  EXPECT_FALSE(rf.has_eop[1]);
  // Truncated file: the second camera cut in the middle of its iop map.
  ExpectInputError([&] { ReadRig(Write(dir, "t.yaml", s.substr(0, s.find("f: 4.0") + 4))); },
                   {"t.yaml"});
}

Rig TwoCameraRig(const std::string& dir) { return ReadRig(Write(dir, "rig.yaml", kGoodRig)); }

TEST(ObservationsIo, ReadsPixelsAndPhotoCoordinates) {
  const std::string dir = testing::MakeTempDir("obs");
  const Rig rig = TwoCameraRig(dir);
  const auto px = ReadObservations(
      Write(dir, "o.csv", "# comment\ncamera,point,frame,c,r,sigma_px\nA,P1,3,50,40,0.5\r\nA,P2,3,0,0,2\n"),
      rig);
  ASSERT_EQ(px.size(), 2u);
  EXPECT_EQ(px[0].frame, 3);
  EXPECT_EQ(px[0].line, 3);
  // Eq. 2.14: x' = (c - nCols/2) PS, y' = (nRows/2 - r) PS.
  EXPECT_DOUBLE_EQ(px[0].measured.x, 0.0);
  EXPECT_DOUBLE_EQ(px[0].measured.y, 0.0);
  EXPECT_DOUBLE_EQ(px[1].measured.x, -0.5);
  EXPECT_DOUBLE_EQ(px[1].measured.y, 0.4);
  EXPECT_DOUBLE_EQ(px[0].sigma_mm, 0.005);
  EXPECT_DOUBLE_EQ(px[1].sigma_mm, 0.02);
  const auto mm =
      ReadObservations(Write(dir, "m.csv", "camera,point,x_mm,y_mm,sigma_mm\nB,P1,0.1,-0.2,0.001\n"), rig);
  EXPECT_EQ(mm[0].camera, 1);
  EXPECT_EQ(mm[0].frame, -1);
  EXPECT_DOUBLE_EQ(mm[0].measured.y, -0.2);
  EXPECT_DOUBLE_EQ(mm[0].sigma_mm, 0.001);
}

TEST(ObservationsIo, BadObservationFiles) {
  const std::string dir = testing::MakeTempDir("obsbad");
  const Rig rig = TwoCameraRig(dir);
  ExpectInputError([&] { ReadObservations(dir + "/none.csv", rig); }, {"none.csv", "cannot open"});
  ExpectInputError([&] { ReadObservations(Write(dir, "e.csv", ""), rig); }, {"e.csv", "empty"});
  ExpectInputError([&] { ReadObservations(Write(dir, "h.csv", "camera,point,c\nA,P,1\n"), rig); },
                   {"h.csv", "'r'", "missing column"});
  ExpectInputError(
      [&] { ReadObservations(Write(dir, "t.csv", "camera,point,c,r\nA,P,1,2\nA,Q,3\n"), rig); },
      {"t.csv:3", "expected 4 fields, found 3"});
  ExpectInputError(
      [&] { ReadObservations(Write(dir, "n.csv", "camera,point,c,r\nA,P,1,x2\n"), rig); },
      {"n.csv:2", "field 'r'", "not a finite number"});
  ExpectInputError(
      [&] { ReadObservations(Write(dir, "nan.csv", "camera,point,c,r\nA,P,nan,2\n"), rig); },
      {"nan.csv:2", "field 'c'"});
  ExpectInputError(
      [&] { ReadObservations(Write(dir, "inf.csv", "camera,point,c,r\nA,P,1,inf\n"), rig); },
      {"inf.csv:2", "field 'r'"});
  ExpectInputError(
      [&] { ReadObservations(Write(dir, "u.csv", "camera,point,c,r\nA,P,1,2\nCAM9,P,1,2\n"), rig); },
      {"u.csv:3", "field 'camera'", "unknown camera 'CAM9'"});
  ExpectInputError(
      [&] { ReadObservations(Write(dir, "g.csv", "camera,point,c,r\nB,P,1,2\n"), rig); },
      {"g.csv:2", "camera B has no image_size"});
  ExpectInputError(
      [&] { ReadObservations(Write(dir, "s.csv", "camera,point,c,r,sigma_px\nA,P,1,2,0\n"), rig); },
      {"s.csv:2", "sigma_px", "> 0"});
  ExpectInputError(
      [&] { ReadObservations(Write(dir, "d.csv", "camera,point,c,r\nA,P,1,2\nA,P,1,2\n"), rig); },
      {"d.csv:3", "observed twice"});
  ExpectInputError(
      [&] { ReadObservations(Write(dir, "f.csv", "camera,point,frame,c,r\nA,P,1.5,1,2\n"), rig); },
      {"f.csv:2", "field 'frame'", "not an integer"});
  ExpectInputError([&] { ReadObservations(Write(dir, "z.csv", "camera,point,c,r\n"), rig); },
                   {"z.csv", "no observations"});
  ExpectInputError(
      [&] { ReadObservations(Write(dir, "b.csv", "camera,point,c,r,x_mm,y_mm\nA,P,1,2,3,4\n"), rig); },
      {"b.csv", "either c,r"});
}

TEST(ControlIo, ReadsFixedAndWeightedPointsAndRejectsBadOnes) {
  const std::string dir = testing::MakeTempDir("ctl");
  const auto pts = ReadControlPoints(
      Write(dir, "c.csv", "point,X,Y,Z,sX,sY,sZ\n1,150.1,246.2,351.3,0.001,0.001,0.002\n2,1,2,3,,,\n"));
  ASSERT_EQ(pts.size(), 2u);
  ASSERT_TRUE(pts[0].sigma_m.has_value());
  EXPECT_DOUBLE_EQ(pts[0].sigma_m->z(), 0.002);
  EXPECT_FALSE(pts[1].sigma_m.has_value());
  EXPECT_DOUBLE_EQ(pts[0].xyz.x(), 150.1);
  ExpectInputError([&] { ReadControlPoints(Write(dir, "a.csv", "point,X,Y\n1,2,3\n")); },
                   {"a.csv", "'Z'"});
  ExpectInputError(
      [&] { ReadControlPoints(Write(dir, "b.csv", "point,X,Y,Z,sX,sY,sZ\n1,1,2,3,0.1,,\n")); },
      {"b.csv:2", "sX,sY,sZ"});
  ExpectInputError([&] { ReadControlPoints(Write(dir, "d.csv", "point,X,Y,Z\n1,1,2,3\n1,1,2,3\n")); },
                   {"d.csv:3", "appears twice"});
  ExpectInputError([&] { ReadControlPoints(Write(dir, "e.csv", "point,X,Y,Z,sX\n1,1,2,3,1\n")); },
                   {"e.csv", "all of sX,sY,sZ"});
}

TEST(ObservationsIo, WriteThenReadRoundTrips) {
  const std::string dir = testing::MakeTempDir("obsrt");
  const Rig rig = TwoCameraRig(dir);
  std::vector<Observation> obs(1);
  obs[0].camera = 0;
  obs[0].point = "P7";
  obs[0].frame = 12;
  obs[0].measured = {0.123456789012, -0.0987654321};
  obs[0].sigma_mm = 0.0035;
  WriteObservations(dir + "/w.csv", rig, obs);
  const auto back = ReadObservations(dir + "/w.csv", rig);
  ASSERT_EQ(back.size(), 1u);
  EXPECT_NEAR(back[0].measured.x, obs[0].measured.x, 1e-12);
  EXPECT_NEAR(back[0].measured.y, obs[0].measured.y, 1e-12);
  EXPECT_NEAR(back[0].sigma_mm, 0.0035, 1e-12);
  EXPECT_EQ(back[0].frame, 12);
}

TEST(AtomicFile, NothingIsWrittenUnlessCommitted) {
  const std::string dir = testing::MakeTempDir("atomic");
  const std::string path = dir + "/out.csv";
  {
    AtomicFile f(path);
    f.stream() << "partial";
    // Destroyed without Commit, as when a job throws half way.
  }
  EXPECT_FALSE(std::filesystem::exists(path));
  EXPECT_TRUE(std::filesystem::is_empty(dir));  // no temporary left behind
  WriteFileAtomic(path, "old");
  {
    AtomicFile f(path);
    f.stream() << "new but failed";
  }
  std::ifstream in(path);
  std::string text;
  std::getline(in, text);
  EXPECT_EQ(text, "old");
  ExpectInputError([&] { AtomicFile f(dir + "/no/such/dir/x.csv"); }, {"does not exist"});
}

}  // namespace
}  // namespace collinear
