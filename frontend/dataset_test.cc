// Datasets: truth_2d.csv against an independent projection of truth.csv through rig.yaml, the
// bit-for-bit round trip through RecordedDatasetSource, the control observations, and the bad
// inputs (missing frame, unwritable folder, trajectory out of view) leaving no half-written
// dataset.
#include "frontend/dataset.h"

#include <filesystem>
#include <fstream>
#include <map>
#include <regex>
#include <sstream>

#include <Eigen/Dense>
#include <gtest/gtest.h>

#include "estimation/csv.h"
#include "estimation/errors.h"
#include "estimation/observations_io.h"
#include "estimation/rig_io.h"
#include "frontend/rendered_sets.h"
#include "tests/test_support.h"

namespace collinear {
namespace {
namespace fs = std::filesystem;

// A copy of a scene file whose rig is reduced to the named cameras (to keep tests short).
std::string SceneWithCameras(const std::string& dir, const std::string& scene_name,
                             const std::string& rig_name, const std::vector<std::string>& names) {
  const Rig full = ReadRig(testing::ConfigPath(rig_name));
  Rig rig;
  for (const std::string& n : names) rig.cameras.push_back(full.cameras.at(full.FindCamera(n)));
  std::string tag;
  for (const std::string& n : names) tag += "_" + n;
  const std::string rig_path = dir + "/rig" + tag + ".yaml";
  WriteRig(rig_path, rig);
  std::ifstream in(testing::ConfigPath("scenes/" + scene_name));
  std::stringstream text;
  text << in.rdbuf();
  const std::string scene =
      std::regex_replace(text.str(), std::regex("\nrig: [^\n]*"), "\nrig: " + rig_path);
  const std::string path = dir + "/scene" + tag + "_" + scene_name;
  std::ofstream(path) << scene;
  return path;
}

DatasetOptions SmallDataset(const std::string& scene, const std::string& output) {
  DatasetOptions o;
  o.scene_path = scene;
  o.output = output;
  o.trajectory.kind = TrajectoryKind::kRandomWalk;
  o.trajectory.frames = 3;
  o.trajectory.seed = 11;
  o.progress = false;
  return o;
}

class DatasetTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new std::string(testing::MakeTempDir("dataset_test"));
    scene_ = new std::string(
        SceneWithCameras(*dir_, "room.yaml", "room_rig.yaml", {"CAM1", "CAM3"}));
    DatasetOptions o = SmallDataset(*scene_, *dir_ + "/ds");
    o.render.format = PixelFormat::kBayerRg8;
    // Not the defaults, so that dataset.yaml shows them recorded (unused at psf_sigma_px 0).
    o.render.psf_samples = 3;
    o.render.psf_exact_edges = false;
    WriteDataset(o, nullptr);
  }
  static void TearDownTestSuite() {
    delete dir_;
    delete scene_;
  }
  static std::string* dir_;
  static std::string* scene_;
};
std::string* DatasetTest::dir_ = nullptr;
std::string* DatasetTest::scene_ = nullptr;

TEST_F(DatasetTest, FolderHasEveryFile) {
  const std::string ds = *dir_ + "/ds";
  for (const char* f : {"dataset.yaml", "rig.yaml", "frames.csv", "truth.csv", "truth_2d.csv",
                        "control.csv", "control_observations.csv",
                        "control_observations_noisy.csv", "CAM1/000000.png", "CAM1/000002.png",
                        "CAM3/000002.png"}) {
    EXPECT_TRUE(fs::is_regular_file(ds + "/" + f)) << f;
  }
  EXPECT_FALSE(fs::exists(ds + "/CAM1/000003.png"));
  // No temporary folder left beside it.
  for (const auto& e : fs::directory_iterator(*dir_)) {
    EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos) << e.path();
  }
  std::ifstream truth2d(ds + "/truth_2d.csv");
  std::string header;
  std::getline(truth2d, header);
  EXPECT_EQ(header, "frame,camera,c,r,tip_c,tip_r,visible");
  std::ifstream truth(ds + "/truth.csv");
  std::getline(truth, header);
  EXPECT_EQ(header, "frame,X,Y,Z,tip_X,tip_Y,tip_Z,dir_X,dir_Y,dir_Z");
}

TEST_F(DatasetTest, DescriptionRecordsTheLensBlurOptions) {
  std::ifstream in(*dir_ + "/ds/dataset.yaml");
  std::stringstream text;
  text << in.rdbuf();
  const std::string yaml = text.str();
  EXPECT_TRUE(std::regex_search(yaml, std::regex("(^|\\n)psf_sigma_px: 0\\n"))) << yaml;
  EXPECT_TRUE(std::regex_search(yaml, std::regex("(^|\\n)psf_samples: 3\\n"))) << yaml;
  EXPECT_TRUE(std::regex_search(yaml, std::regex("(^|\\n)psf_exact_edges: false\\n"))) << yaml;
  // The reader reads it back (it does not need these keys: older datasets lack them).
  const RecordedDatasetSource source(*dir_ + "/ds");
  EXPECT_EQ(source.CameraNames().size(), 2u);
}

TEST_F(DatasetTest, ReadsADescriptionWithoutTheLensBlurKeys) {
  const std::string dir = *dir_ + "/old";
  fs::create_directories(dir);
  fs::copy(*dir_ + "/ds", dir + "/ds", fs::copy_options::recursive);
  // dataset.yaml as written before psf_samples / psf_exact_edges were recorded.
  std::ifstream in(dir + "/ds/dataset.yaml");
  std::string line, old;
  while (std::getline(in, line)) {
    if (line.rfind("psf_samples:", 0) != 0 && line.rfind("psf_exact_edges:", 0) != 0) {
      old += line + "\n";
    }
  }
  in.close();
  ASSERT_EQ(old.find("psf_samples"), std::string::npos);
  std::ofstream(dir + "/ds/dataset.yaml") << old;
  const RecordedDatasetSource source(dir + "/ds");
  FrameSet set;
  source.Read(0, &set);
  ASSERT_EQ(set.frames.size(), 2u);
  EXPECT_EQ(set.frames[0].status, FrameStatus::kOk);
  EXPECT_EQ(set.frames[1].status, FrameStatus::kOk);
}

TEST_F(DatasetTest, Truth2dIsTheProjectionOfTheTruth) {
  const std::string ds = *dir_ + "/ds";
  const Rig rig = ReadRig(ds + "/rig.yaml");
  std::map<int64_t, std::array<Eigen::Vector3d, 3>> truth;
  CsvReader t(ds + "/truth.csv");
  while (t.NextRow()) {
    truth[t.GetInt("frame")] = {
        Eigen::Vector3d(t.GetDouble("X"), t.GetDouble("Y"), t.GetDouble("Z")),
        Eigen::Vector3d(t.GetDouble("tip_X"), t.GetDouble("tip_Y"), t.GetDouble("tip_Z")),
        Eigen::Vector3d(t.GetDouble("dir_X"), t.GetDouble("dir_Y"), t.GetDouble("dir_Z"))};
  }
  ASSERT_EQ(truth.size(), 3u);
  const double bit = 0.30;  // configs/scenes/room.yaml bit_length_m
  for (const auto& [f, v] : truth) {
    EXPECT_NEAR(v[2].norm(), 1.0, 1e-9);
    EXPECT_NEAR((v[1] - v[0] - bit * v[2]).norm(), 0.0, 1e-9) << "tip = BWB + bit * dir";
  }
  CsvReader r(ds + "/truth_2d.csv");
  int rows = 0, visible = 0;
  while (r.NextRow()) {
    const auto& v = truth.at(r.GetInt("frame"));
    const Camera& cam = rig.cameras.at(rig.FindCamera(r.GetString("camera")));
    // Independent projection: collinearity (Eq. 2.9) to ideal photo coordinates, then Newton on
    // the lens correction (Eq. 2.18) to the measured ones, then Eq. 2.15.
    for (int which = 0; which < 2; ++which) {
      const Eigen::Vector3d p = v[which];
      const Eigen::Vector3d d = cam.rotation() * (p - cam.center());
      ASSERT_LT(d.z(), 0.0);
      const double xi = cam.iop().xo() - cam.iop().f() * d.x() / d.z();
      const double yi = cam.iop().yo() - cam.iop().f() * d.y() / d.z();
      PhotoPoint m{xi, yi};
      for (int it = 0; it < 50; ++it) {
        const PhotoPoint c = cam.CorrectPhoto(m);
        const Eigen::Matrix2d j = cam.CorrectPhotoJacobian(m);
        const Eigen::Vector2d step = j.inverse() * Eigen::Vector2d(c.x - xi, c.y - yi);
        m.x -= step.x();
        m.y -= step.y();
      }
      const double c = m.x / cam.pixel_size_mm() + 0.5 * cam.image_size().cols;
      const double rr = 0.5 * cam.image_size().rows - m.y / cam.pixel_size_mm();
      EXPECT_NEAR(r.GetDouble(which == 0 ? "c" : "tip_c"), c, 1e-6);
      EXPECT_NEAR(r.GetDouble(which == 0 ? "r" : "tip_r"), rr, 1e-6);
    }
    visible += r.GetInt("visible");
    ++rows;
  }
  EXPECT_EQ(rows, 6);
  EXPECT_GE(visible, 1);
}

TEST_F(DatasetTest, RoundTripsBitForBit) {
  const std::string ds = *dir_ + "/ds";
  RecordedDatasetSource source(ds);
  EXPECT_EQ(source.CameraNames(), (std::vector<std::string>{"CAM1", "CAM3"}));
  EXPECT_EQ(source.format(), PixelFormat::kBayerRg8);
  EXPECT_EQ(source.num_frames(), 3);
  // Render the same frames again, independently of the files.
  const Scene scene = ReadScene(*scene_);
  const Rig rig = ReadRig(scene.rig_path);
  DatasetOptions o = SmallDataset(*scene_, "");
  o.render.format = PixelFormat::kBayerRg8;
  const auto traj = MakeTrajectory(scene, rig, o.trajectory);
  Renderer renderer(scene, rig, o.render);
  FrameSet set;
  for (int i = 0; i < 3; ++i) {
    ASSERT_TRUE(source.Next(&set));
    EXPECT_EQ(set.index, i);
    EXPECT_EQ(set.t_ns, traj[i].t_ns);
    EXPECT_EQ(set.t_ns, static_cast<int64_t>(i * 100000000LL));  // 10 Hz
    std::vector<cv::Mat> images;
    renderer.Render(StillSceneState(traj[i]), i, &images);
    ASSERT_EQ(set.frames.size(), 2u);
    for (int k = 0; k < 2; ++k) {
      const Frame& f = set.frames[k];
      EXPECT_EQ(f.status, FrameStatus::kOk);
      EXPECT_EQ(f.frame_id, i);
      EXPECT_EQ(f.t_ns, set.t_ns);
      EXPECT_EQ(f.format, PixelFormat::kBayerRg8);
      ASSERT_EQ(f.image.type(), CV_8UC1);
      ASSERT_EQ(f.image.size(), images[k].size());
      EXPECT_EQ(cv::countNonZero(f.image != images[k]), 0) << "frame " << i << " " << f.camera;
    }
  }
  EXPECT_FALSE(source.Next(&set));
}

TEST_F(DatasetTest, Rgb8RoundTripsInRgbOrder) {
  const std::string scene = SceneWithCameras(*dir_, "room.yaml", "room_rig.yaml", {"CAM2"});
  DatasetOptions o = SmallDataset(scene, *dir_ + "/ds_rgb");
  o.trajectory.kind = TrajectoryKind::kMockup;  // one camera: the random walk needs two
  o.trajectory.frames = 1;
  o.render.format = PixelFormat::kRgb8;
  WriteDataset(o, nullptr);
  RecordedDatasetSource source(*dir_ + "/ds_rgb");
  FrameSet set;
  ASSERT_TRUE(source.Next(&set));
  const Scene sc = ReadScene(scene);
  const Rig rig = ReadRig(sc.rig_path);
  SceneState state;
  state.target = MakeTrajectory(sc, rig, o.trajectory)[0].pose;
  state.target_end = state.target;
  std::vector<cv::Mat> images;
  Renderer(sc, rig, o.render).Render(state, 0, &images);
  ASSERT_EQ(set.frames[0].image.type(), CV_8UC3);
  cv::Mat diff;
  cv::absdiff(set.frames[0].image, images[0], diff);
  EXPECT_EQ(cv::countNonZero(diff.reshape(1)), 0);
}

TEST_F(DatasetTest, ControlObservationsAreTrueProjections) {
  const std::string ds = *dir_ + "/ds";
  const Rig rig = ReadRig(ds + "/rig.yaml");
  const std::vector<ControlPoint> control = ReadControlPoints(ds + "/control.csv");
  EXPECT_EQ(control.size(), 82u);
  const auto index = IndexByName(control);
  const auto truth = ReadObservations(ds + "/control_observations.csv", rig);
  const auto noisy = ReadObservations(ds + "/control_observations_noisy.csv", rig);
  ASSERT_EQ(truth.size(), noisy.size());
  EXPECT_GE(truth.size(), 20u);
  double sum2 = 0;
  for (size_t i = 0; i < truth.size(); ++i) {
    const Camera& cam = rig.cameras[truth[i].camera];
    PixelPoint p;
    ASSERT_EQ(cam.ProjectToPixel(control[index.at(truth[i].point)].xyz, &p),
              ProjectionStatus::kOk);
    const PixelPoint m = cam.PhotoToPixel(truth[i].measured);
    EXPECT_NEAR(m.c, p.c, 1e-6);
    EXPECT_NEAR(m.r, p.r, 1e-6);
    const PixelPoint n = cam.PhotoToPixel(noisy[i].measured);
    sum2 += (n.c - m.c) * (n.c - m.c) + (n.r - m.r) * (n.r - m.r);
  }
  const double rms = std::sqrt(sum2 / (2 * truth.size()));
  EXPECT_NEAR(rms, 0.3, 0.3 * 4 / std::sqrt(2.0 * truth.size()));  // 4 sigma of the estimate
}

TEST_F(DatasetTest, MissingFrameIsNamedOrMarkedMissing) {
  const std::string copy = *dir_ + "/ds_missing";
  fs::copy(*dir_ + "/ds", copy, fs::copy_options::recursive);
  fs::remove(copy + "/CAM3/000001.png");
  {
    RecordedDatasetSource source(copy);
    FrameSet set;
    ASSERT_TRUE(source.Next(&set));
    try {
      source.Next(&set);
      FAIL() << "a missing frame must be an error";
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find("CAM3/000001.png"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("missing frame"), std::string::npos) << e.what();
    }
  }
  RecordedDatasetSource::Options lenient;
  lenient.missing_frame_is_error = false;
  RecordedDatasetSource source(copy, lenient);
  FrameSet set;
  ASSERT_TRUE(source.Next(&set));
  ASSERT_TRUE(source.Next(&set));
  EXPECT_EQ(set.frames[0].status, FrameStatus::kOk);
  EXPECT_EQ(set.frames[1].status, FrameStatus::kMissing);
  EXPECT_TRUE(set.frames[1].image.empty());
}

TEST_F(DatasetTest, BadDatasetFoldersAreNamed) {
  EXPECT_THROW(RecordedDatasetSource(*dir_ + "/nope"), InputError);
  const std::string copy = *dir_ + "/ds_noframes";
  fs::copy(*dir_ + "/ds", copy, fs::copy_options::recursive);
  std::ofstream(copy + "/frames.csv") << "frame,t_ns\n0,0\n1,x\n";
  try {
    RecordedDatasetSource source(copy);
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("frames.csv:3"), std::string::npos) << e.what();
  }
}

TEST_F(DatasetTest, BadRunsLeaveNoDataset) {
  // The output folder exists already.
  EXPECT_THROW(WriteDataset(SmallDataset(*scene_, *dir_ + "/ds"), nullptr), InputError);
  // An unwritable place.
  EXPECT_THROW(WriteDataset(SmallDataset(*scene_, "/proc/collinear_dataset_test"), nullptr),
               InputError);
  EXPECT_FALSE(fs::exists("/proc/collinear_dataset_test"));
  // Table 4.3's line runs outside the room: it leaves every camera's view.
  DatasetOptions line = SmallDataset(*scene_, *dir_ + "/ds_line");
  line.trajectory.kind = TrajectoryKind::kLine;
  try {
    WriteDataset(line, nullptr);
    FAIL();
  } catch (const GeometryError& e) {
    EXPECT_NE(std::string(e.what()).find("leaves every camera's view at frame 0"),
              std::string::npos)
        << e.what();
  }
  EXPECT_FALSE(fs::exists(*dir_ + "/ds_line"));
  for (const auto& e : fs::directory_iterator(*dir_)) {
    EXPECT_EQ(e.path().filename().string().find(".tmp"), std::string::npos) << e.path();
  }
}

}  // namespace
}  // namespace collinear
