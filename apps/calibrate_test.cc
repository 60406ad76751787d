// collinear calibrate end to end, in-process, on rendered calibration imagery (frontend/dataset.h)
// of CAM0 of the room rig (Table 3.1 IOP, sensor noise on): the recovered IOP against the truth
// in units of the reported sigmas, rms_px against the detected corners' own error, the OpenCV
// export against the true camera, skipped non-target images, bad input, and the control-field
// mode on the imagery's exact observations.
#include <gflags/gflags.h>
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <opencv2/calib3d.hpp>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <random>

#include "apps/command.h"
#include "apps/room_survey.h"
#include "estimation/observations_io.h"
#include "estimation/rig_io.h"
#include "estimation/self_calibration.h"
#include "frontend/calibration_target.h"
#include "frontend/dataset.h"
#include "tests/test_support.h"

namespace collinear {
namespace {
namespace fs = std::filesystem;

constexpr int kStations = 12;

int RunCalibrate(std::vector<std::string> args, std::string* out, std::string* err) {
  gflags::FlagSaver saver;  // flags set here do not leak into the next run
  args.insert(args.begin(), {"collinear", "calibrate"});
  std::vector<char*> argv;
  for (std::string& a : args) argv.push_back(a.data());
  ::testing::internal::CaptureStdout();
  ::testing::internal::CaptureStderr();
  const int status = apps::CollinearMain(static_cast<int>(argv.size()), argv.data());
  *out = ::testing::internal::GetCapturedStdout();
  *err = ::testing::internal::GetCapturedStderr();
  return status;
}

class CalibrateTest : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new std::string(testing::MakeTempDir("calibrate_test") + "/calib");
    CalibrationOptions o;
    o.rig_path = testing::ConfigPath("room_rig.yaml");
    o.camera = "CAM0";
    o.output = *dir_;
    o.stations = kStations;
    o.board_cols = 9;
    o.board_rows = 6;
    o.square_m = 0.04;
    o.seed = 3;
    o.progress = false;
    WriteCalibrationDataset(o, nullptr);
  }
  static void TearDownTestSuite() { delete dir_; }
  static const std::string& dir() { return *dir_; }
  static Iop TruthIop(double* ps) {
    const YAML::Node t = YAML::LoadFile(dir() + "/calib_truth.yaml")["camera"];
    Iop iop;
    for (int i = 0; i < kNumIop; ++i) iop[i] = t["iop"][IopName(i)].as<double>();
    *ps = t["pixel_size_mm"].as<double>();
    return iop;
  }
  static std::string* dir_;
};
std::string* CalibrateTest::dir_ = nullptr;

Iop IopOf(const YAML::Node& n) {
  Iop iop;
  for (int i = 0; i < kNumIop; ++i) iop[i] = n[IopName(i)].as<double>();
  return iop;
}

// Largest |estimate - truth| / sigma over the free IOP f..p2 (p3 held); IOP in mm units of the
// file's pixel size, truth converted from its own pixel size (f, xo, yo scale with PS, k1 with
// PS^-2, k2 PS^-4, k3 PS^-6, p1, p2 PS^-1: the same camera in pixels).
double MaxIopErrorInSigmas(const YAML::Node& cam, const Iop& truth, double truth_ps) {
  const Iop est = IopOf(cam["iop"]);
  const Iop sig = IopOf(cam["iop_sigma"]);
  const double s = cam["pixel_size_mm"].as<double>() / truth_ps;
  const double scale[kNumIop] = {
      s, s, s, std::pow(s, -2), std::pow(s, -4), std::pow(s, -6), 1 / s, 1 / s, std::pow(s, -2)};
  double worst = 0.0;
  for (int i = 0; i < kIopP3; ++i) {
    const double z = std::abs(est[i] - truth[i] * scale[i]) / sig[i];
    std::cout << "  " << IopName(i) << ": estimate " << est[i] << " truth " << truth[i] * scale[i]
              << " sigma " << sig[i] << " -> " << z << " sigma\n";
    EXPECT_GT(sig[i], 0.0) << IopName(i);
    worst = std::max(worst, z);
  }
  return worst;
}

TEST_F(CalibrateTest, ImagesRecoverTheTrueIopWithinTheReportedSigmas) {
  const std::string out_dir = testing::MakeTempDir("calibrate_test");
  std::string out, err;
  ASSERT_EQ(RunCalibrate(
                {"--images=" + dir() + "/images/*.png", "--pattern=chessboard", "--board=9x6",
                 "--square=0.04", "--pixel_size_mm=0.0035", "--output=" + out_dir + "/calib.yaml",
                 "--opencv_output=" + out_dir + "/cv.yml", "--plot=" + out_dir + "/residuals.png"},
                &out, &err),
            0)
      << err << out;
  std::cout << out;
  const YAML::Node y = YAML::LoadFile(out_dir + "/calib.yaml");
  ASSERT_EQ(y["cameras"].size(), 1u);
  const YAML::Node cam = y["cameras"][0];
  double truth_ps = 0;
  const Iop truth = TruthIop(&truth_ps);
  const double worst = MaxIopErrorInSigmas(cam, truth, truth_ps);
  std::cout << "largest IOP error: " << worst << " a posteriori sigmas\n";
  EXPECT_LT(worst, 4.0);
  EXPECT_EQ(y["images"].size(), static_cast<size_t>(kStations));
  EXPECT_EQ(y["skipped"].size(), 0u);
  // Station EOP in the board frame against the truth, up to the board's 180-degree symmetry
  // about Z (X, Y -> -X, -Y), which the detector cannot resolve.
  const YAML::Node truth_stations = YAML::LoadFile(dir() + "/calib_truth.yaml")["stations"];
  double worst_eop = 0.0;
  for (int s = 0; s < kStations; ++s) {
    const YAML::Node e = y["images"][s]["eop"], se = y["images"][s]["eop_sigma"];
    const YAML::Node t = truth_stations[s]["eop"];
    const double sign =
        e["XL"].as<double>() * t["XL"].as<double>() + e["YL"].as<double>() * t["YL"].as<double>() >=
                0
            ? 1.0
            : -1.0;
    for (const char* k : {"XL", "YL"}) {
      worst_eop = std::max(
          worst_eop, std::abs(e[k].as<double>() - sign * t[k].as<double>()) / se[k].as<double>());
    }
    worst_eop = std::max(
        worst_eop, std::abs(e["ZL"].as<double>() - t["ZL"].as<double>()) / se["ZL"].as<double>());
  }
  std::cout << "largest station position error: " << worst_eop << " a posteriori sigmas\n";
  EXPECT_LT(worst_eop, 4.0);
  EXPECT_TRUE(y["converged"].as<bool>());
  // The correlation matrix: 9 x 9, symmetric, unit diagonal, |r| <= 1; the warnings list every
  // free pair above 0.95 and nothing else.
  const YAML::Node m = cam["correlation"]["matrix"];
  ASSERT_EQ(m.size(), 9u);
  int above = 0;
  for (int i = 0; i < 9; ++i) {
    EXPECT_NEAR(m[i][i].as<double>(), 1.0, 1e-9);
    for (int j = 0; j < 9; ++j) {
      EXPECT_NEAR(m[i][j].as<double>(), m[j][i].as<double>(), 1e-6);
      EXPECT_LE(std::abs(m[i][j].as<double>()), 1.0 + 1e-9);
      if (j > i && std::abs(m[i][j].as<double>()) > 0.95) ++above;
    }
  }
  EXPECT_EQ(static_cast<int>(cam["correlation_warnings"].size()), above);
  std::cout << "correlation warnings: " << above << "\n";

  // rms_px against the corners' own error: the detections (same detector) matched to the true
  // projections of board_observations.csv. With independent noise the adjustment leaves
  // sqrt(redundancy / 2n) of it.
  const Rig stations = ReadRig(dir() + "/rig.yaml");
  const auto truth_obs = ReadObservations(dir() + "/board_observations.csv", stations);
  TargetOptions target;
  double ss = 0.0;
  int n = 0;
  for (int s = 0; s < kStations; ++s) {
    char name[32];
    std::snprintf(name, sizeof(name), "/images/%06d.png", s);
    const TargetDetection d = DetectTarget(dir() + name, target);
    ASSERT_TRUE(d.found) << name;
    for (const PixelPoint& p : d.points) {
      double best = 1e9;
      for (const Observation& o : truth_obs) {
        if (o.camera != s) continue;
        const PixelPoint t = stations.cameras[s].PhotoToPixel(o.measured);
        best = std::min(best, std::hypot(p.c - t.c, p.r - t.r));
      }
      ss += best * best;
      ++n;
    }
  }
  const double detection_rms = std::sqrt(ss / n);
  const double expected = detection_rms * std::sqrt(y["redundancy"].as<double>() / (2.0 * n));
  const double rms_px = y["rms_px"].as<double>();
  std::cout << "detected corners vs truth rms " << detection_rms << " px; expected rms_px "
            << expected << ", reported " << rms_px << " (ratio " << rms_px / expected << ")\n";
  EXPECT_GT(rms_px, 0.6 * expected);
  EXPECT_LT(rms_px, 1.1 * expected);

  // The OpenCV export against the *true* camera: true pixels -> true ideal rays -> OpenCV's
  // projection with the exported model.
  cv::FileStorage fs(out_dir + "/cv.yml", cv::FileStorage::READ);
  ASSERT_TRUE(fs.isOpened());
  cv::Mat k, dist;
  fs["camera_matrix"] >> k;
  fs["distortion_coefficients"] >> dist;
  const double fit_rms = static_cast<double>(fs["fit_rms_px"]);
  ASSERT_EQ(k.rows, 3);
  ASSERT_EQ(dist.total(), 5u);
  EXPECT_LT(fit_rms, 0.05);
  const Camera true_cam("truth", truth, Eop(), stations.cameras[0].image_size(), truth_ps);
  std::vector<cv::Point3d> rays;
  std::vector<cv::Point2d> pixels;
  for (int j = 0; j <= 10; ++j) {
    for (int i = 0; i <= 10; ++i) {
      const PixelPoint px{-0.5 + 1292.0 * i / 10, -0.5 + 964.0 * j / 10};
      const PhotoPoint ideal = true_cam.CorrectPhoto(true_cam.PixelToPhoto(px));
      rays.emplace_back((ideal.x - truth.xo()) / truth.f(), -(ideal.y - truth.yo()) / truth.f(),
                        1.0);
      pixels.emplace_back(px.c, px.r);
    }
  }
  std::vector<cv::Point2d> projected;
  cv::projectPoints(rays, cv::Vec3d(0, 0, 0), cv::Vec3d(0, 0, 0), k, dist, projected);
  double worst_px = 0.0, ss_px = 0.0;
  for (size_t i = 0; i < rays.size(); ++i) {
    const double d = cv::norm(projected[i] - pixels[i]);
    worst_px = std::max(worst_px, d);
    ss_px += d * d;
  }
  // The same rays through the *estimated* model of calib.yaml (our DistortPhoto): the export
  // must reproduce it to the fit's error, so the difference to the truth above is the
  // calibration's own (largest in the frame corners, where no board corner was seen).
  const Iop est = IopOf(cam["iop"]);
  const Camera est_cam("estimate", est, Eop(), stations.cameras[0].image_size(),
                       cam["pixel_size_mm"].as<double>());
  double worst_est = 0.0, ss_est = 0.0, worst_model = 0.0, ss_model = 0.0;
  for (size_t i = 0; i < rays.size(); ++i) {
    const PhotoPoint ideal{est.xo() + est.f() * rays[i].x, est.yo() - est.f() * rays[i].y};
    PhotoPoint measured;
    ASSERT_TRUE(est_cam.DistortPhoto(ideal, &measured));
    const PixelPoint p = est_cam.PhotoToPixel(measured);
    const double d = std::hypot(projected[i].x - p.c, projected[i].y - p.r);
    worst_est = std::max(worst_est, d);
    ss_est += d * d;
    const double dm = std::hypot(pixels[i].x - p.c, pixels[i].y - p.r);
    worst_model = std::max(worst_model, dm);
    ss_model += dm * dm;
  }
  const double num_rays = static_cast<double>(rays.size());
  std::cout << "OpenCV export vs estimated model over the frame: rms "
            << std::sqrt(ss_est / num_rays) << " px, max " << worst_est << " px (fit rms "
            << fit_rms << " px)\n"
            << "OpenCV export vs true camera: rms " << std::sqrt(ss_px / num_rays) << " px, max "
            << worst_px << " px; estimated model vs true camera: rms "
            << std::sqrt(ss_model / num_rays) << " px, max " << worst_model << " px\n";
  EXPECT_LT(std::sqrt(ss_est / num_rays), 0.01);
  EXPECT_LT(worst_est, 0.1);
  EXPECT_NEAR(std::sqrt(ss_px / num_rays), std::sqrt(ss_model / num_rays), 0.01);
  EXPECT_TRUE(fs::exists(out_dir + "/residuals.png"));
  EXPECT_FALSE(cv::imread(out_dir + "/residuals.png").empty());
}

TEST_F(CalibrateTest, NonTargetImageIsNamedAndSkippedAndDefaultPixelSizeGivesTheSameCamera) {
  const std::string images = testing::MakeTempDir("calibrate_test");
  for (const auto& e : fs::directory_iterator(dir() + "/images")) {
    fs::copy_file(e.path(), images + "/" + e.path().filename().string());
  }
  cv::Mat noise(964, 1292, CV_8UC1);
  cv::randu(noise, 0, 255);
  ASSERT_TRUE(cv::imwrite(images + "/blank.png", noise));
  const std::string out_dir = testing::MakeTempDir("calibrate_test");
  std::string out, err;
  ASSERT_EQ(RunCalibrate({"--images=" + images + "/*.png", "--board=9x6", "--square=0.04",
                          "--output=" + out_dir + "/calib.yaml"},
                         &out, &err),
            0)
      << err << out;
  EXPECT_NE(out.find("skipped " + images + "/blank.png"), std::string::npos) << out;
  const YAML::Node y = YAML::LoadFile(out_dir + "/calib.yaml");
  ASSERT_EQ(y["skipped"].size(), 1u);
  EXPECT_EQ(y["skipped"][0]["image"].as<std::string>(), images + "/blank.png");
  EXPECT_EQ(y["images"].size(), static_cast<size_t>(kStations));
  const YAML::Node cam = y["cameras"][0];
  EXPECT_NEAR(cam["pixel_size_mm"].as<double>(), 3.0 / (0.5 * std::hypot(1292.0, 964.0)), 1e-12);
  double truth_ps = 0;
  const Iop truth = TruthIop(&truth_ps);
  const double worst = MaxIopErrorInSigmas(cam, truth, truth_ps);
  std::cout << "default pixel size: largest IOP error " << worst << " a posteriori sigmas\n";
  EXPECT_LT(worst, 4.0);
}

TEST_F(CalibrateTest, BadInputExitsWith2AndWritesNothing) {
  const std::string out_dir = testing::MakeTempDir("calibrate_test");
  const std::string output = out_dir + "/calib.yaml";
  std::string out, err;
  EXPECT_EQ(RunCalibrate({"--images=" + dir() + "/images/nothing*.png", "--board=9x6",
                          "--square=0.04", "--output=" + output},
                         &out, &err),
            2);
  EXPECT_NE(err.find("no file matches"), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(output));

  // Three images of the target and a blank one: too few found.
  const std::string few = testing::MakeTempDir("calibrate_test");
  for (int s = 0; s < 3; ++s) {
    char name[32];
    std::snprintf(name, sizeof(name), "/%06d.png", s);
    fs::copy_file(dir() + "/images" + name, few + name);
  }
  cv::imwrite(few + "/blank.png", cv::Mat(100, 100, CV_8UC1, cv::Scalar(128)));
  EXPECT_EQ(RunCalibrate({"--images=" + few + "/*.png", "--board=9x6", "--square=0.04",
                          "--output=" + output, "--quiet"},
                         &out, &err),
            2);
  EXPECT_NE(err.find("found in 3 of 4 images"), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(output));

  for (const std::string board : {"9by6", "1x6", "9x", "9x6x2"}) {
    EXPECT_EQ(RunCalibrate({"--images=" + dir() + "/images/*.png", "--board=" + board,
                            "--square=0.04", "--output=" + output},
                           &out, &err),
              2)
        << board;
    EXPECT_NE(err.find("--board"), std::string::npos) << err;
  }
  EXPECT_EQ(
      RunCalibrate({"--images=" + dir() + "/images/*.png", "--board=9x6", "--output=" + output},
                   &out, &err),
      2);
  EXPECT_NE(err.find("--square"), std::string::npos) << err;
  EXPECT_EQ(RunCalibrate({"--images=" + dir() + "/images/*.png", "--pattern=dots", "--square=0.04",
                          "--output=" + output},
                         &out, &err),
            2);
  EXPECT_NE(err.find("--pattern"), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(output));
  for (const auto& e : fs::directory_iterator(out_dir)) ADD_FAILURE() << "left " << e.path();
}

// The reported sigmas are the scatter: the planar-target pipeline without the detector (true
// corner pixels of the rendered stations + Gaussian noise of 0.1 px, a priori 0.1 px), 40
// repetitions; per IOP the standard deviation of the estimates over the mean reported a priori
// sigma, and the RMS of sigma0_hat.
TEST_F(CalibrateTest, MonteCarloScatterMatchesTheReportedSigmas) {
  const Rig stations = ReadRig(dir() + "/rig.yaml");
  const auto truth_obs = ReadObservations(dir() + "/board_observations.csv", stations);
  double truth_ps = 0;
  const Iop truth = TruthIop(&truth_ps);
  TargetOptions target;
  std::mt19937_64 rng(11);
  std::normal_distribution<double> noise(0.0, 0.1);
  const int runs = 40;
  std::vector<Iop> estimates;
  Iop mean_sigma;
  double ss_sigma0 = 0.0;
  for (int run = 0; run < runs; ++run) {
    std::vector<TargetDetection> detections(kStations);
    std::vector<std::string> names;
    for (int s = 0; s < kStations; ++s) {
      detections[s].found = true;
      detections[s].size = stations.cameras[s].image_size();
      detections[s].path = stations.cameras[s].name();
      names.push_back(stations.cameras[s].name());
    }
    for (const Observation& o : truth_obs) {  // B0..B53 per station, the board's order
      const PixelPoint p = stations.cameras[o.camera].PhotoToPixel(o.measured);
      detections[o.camera].points.push_back({p.c + noise(rng), p.r + noise(rng)});
    }
    const Network net = PlanarTargetNetwork(detections, names, target, truth_ps, 0.1, nullptr);
    SelfCalibrationOptions options;
    const SelfCalibrationResult r = RunSelfCalibration(net, options);
    ASSERT_EQ(r.iop_blocks.size(), 1u);
    estimates.push_back(r.iop_blocks[0].iop);
    for (int i = 0; i < kNumIop; ++i) mean_sigma[i] += r.iop_blocks[0].sigma_a_priori[i] / runs;
    ss_sigma0 += r.adjustment.sigma0_hat * r.adjustment.sigma0_hat;
  }
  for (int i = 0; i < kIopP3; ++i) {
    double mean = 0.0, ss = 0.0;
    for (const Iop& e : estimates) mean += e[i] / runs;
    for (const Iop& e : estimates) ss += (e[i] - mean) * (e[i] - mean);
    const double sd = std::sqrt(ss / (runs - 1));
    std::cout << "  " << IopName(i) << ": scatter / sigma " << sd / mean_sigma[i] << ", bias "
              << (mean - truth[i]) / mean_sigma[i] << " sigma\n";
    EXPECT_GT(sd / mean_sigma[i], 0.7) << IopName(i);
    EXPECT_LT(sd / mean_sigma[i], 1.35) << IopName(i);
    EXPECT_LT(std::abs(mean - truth[i]), 4.0 * mean_sigma[i] / std::sqrt(runs)) << IopName(i);
  }
  const double sigma0_rms = std::sqrt(ss_sigma0 / runs);
  std::cout << "rms sigma0_hat " << sigma0_rms << "\n";
  EXPECT_NEAR(sigma0_rms, 1.0, 0.05);
}

// Control-field mode on the imagery's exact observations (true projections, no detector): from
// a start 2% off in f, 0.02 mm off in xo and without distortion, the true IOP to 1e-6 relative.
TEST_F(CalibrateTest, ControlFieldModeRecoversTheIopFromExactObservations) {
  Rig rig = ReadRig(dir() + "/rig.yaml");
  double truth_ps = 0;
  const Iop truth = TruthIop(&truth_ps);
  for (Camera& c : rig.cameras) {
    Iop start;
    start.f() = truth.f() * 1.02;
    start.xo() = truth.xo() + 0.02;
    start.yo() = truth.yo() - 0.01;
    c.set_iop(start);
  }
  const std::string out_dir = testing::MakeTempDir("calibrate_test");
  WriteRig(out_dir + "/start_rig.yaml", rig);
  std::string out, err;
  ASSERT_EQ(RunCalibrate({"--rig=" + out_dir + "/start_rig.yaml",
                          "--control=" + dir() + "/board_control.csv",
                          "--observations=" + dir() + "/board_observations.csv", "--share_iop",
                          "--output=" + out_dir + "/calib.yaml", "--quiet"},
                         &out, &err),
            0)
      << err;
  const YAML::Node y = YAML::LoadFile(out_dir + "/calib.yaml");
  ASSERT_EQ(y["cameras"].size(), 1u);
  const Iop est = IopOf(y["cameras"][0]["iop"]);
  // Relative to each term's effect at the frame's half-diagonal (2.82 mm), as the terms differ by
  // orders of magnitude.
  const double rho = 0.5 * std::hypot(1292.0, 964.0) * truth_ps;
  const double effect[kNumIop] = {
      1, 1, 1, std::pow(rho, 3), std::pow(rho, 5), std::pow(rho, 7), rho * rho, rho * rho, 0};
  for (int i = 0; i < kIopP3; ++i) {
    EXPECT_NEAR(est[i] * effect[i], truth[i] * effect[i], 1e-6 * truth.f()) << IopName(i);
  }
  EXPECT_LT(y["rms_px"].as<double>(), 1e-4);
  EXPECT_EQ(y["images"].size(), static_cast<size_t>(kStations));
}

// A symmetric circle grid (CAM1 of the room rig): centres by cv::findCirclesGrid. The centre of
// a circle's image is not the image of its centre (perspective), a bias of a few hundredths of a
// pixel here, so the bound is looser than for the chessboard.
TEST(CalibrateCirclesTest, CircleGridRecoversTheTrueIop) {
  const std::string dir = testing::MakeTempDir("calibrate_test") + "/circles";
  CalibrationOptions o;
  o.rig_path = testing::ConfigPath("room_rig.yaml");
  o.camera = "CAM1";
  o.output = dir;
  o.stations = 10;
  o.pattern = SurfacePattern::kCircles;
  o.seed = 7;
  o.progress = false;
  WriteCalibrationDataset(o, nullptr);
  std::string out, err;
  ASSERT_EQ(RunCalibrate({"--images=" + dir + "/images/*.png", "--pattern=circles", "--board=9x6",
                          "--square=0.04", "--pixel_size_mm=0.0035",
                          "--output=" + dir + "/calib.yaml", "--quiet"},
                         &out, &err),
            0)
      << err;
  const YAML::Node y = YAML::LoadFile(dir + "/calib.yaml");
  const YAML::Node t = YAML::LoadFile(dir + "/calib_truth.yaml")["camera"];
  const double worst = MaxIopErrorInSigmas(y["cameras"][0], IopOf(t["iop"]), 0.0035);
  std::cout << "circles: largest IOP error " << worst << " a posteriori sigmas, rms_px "
            << y["rms_px"].as<double>() << "\n";
  EXPECT_LT(worst, 6.0);
  EXPECT_LT(y["rms_px"].as<double>(), 0.2);
}

// The dissertation's case: the 82-target room (apps/room_survey.h: targets on the walls and the
// floor, CAM0..CAM3 of Table 3.1/3.2, Gaussian noise of sigma_px on c and r). Each camera is
// calibrated from its one view of the 3D field, IOP starting 1% off in f, 0.03 mm off in xo, yo
// and without distortion, EOP from a resection; the true IOP must lie within the reported sigmas.
TEST(CalibrateRoomTest, ControlFieldRoomRecoversEachCamerasIop) {
  apps::RoomSurveyOptions ro;
  ro.sigma_px = 0.1;
  ro.num_check_points = 1;
  const Rig truth = ReadRig(testing::ConfigPath("room_rig.yaml"));
  const apps::RoomSurveyResult room = apps::RunRoomSurvey(truth, ro);
  const std::string dir = testing::MakeTempDir("calibrate_test");
  WriteControlPoints(dir + "/control.csv", room.control);
  WriteObservations(dir + "/observations.csv", truth, room.control_observations);
  Rig start = truth;
  for (Camera& c : start.cameras) {
    Iop iop;
    iop.f() = c.iop().f() * 1.01;
    iop.xo() = c.iop().xo() + 0.03;
    iop.yo() = c.iop().yo() - 0.03;
    c.set_iop(iop);
  }
  WriteRig(dir + "/start.yaml", start);
  std::string out, err;
  ASSERT_EQ(RunCalibrate(
                {"--rig=" + dir + "/start.yaml", "--control=" + dir + "/control.csv",
                 "--observations=" + dir + "/observations.csv", "--output=" + dir + "/calib.yaml",
                 "--opencv_output=" + dir + "/cv.yml", "--quiet"},
                &out, &err),
            0)
      << err;
  const YAML::Node y = YAML::LoadFile(dir + "/calib.yaml");
  ASSERT_EQ(y["cameras"].size(), 4u);
  double worst = 0.0;
  for (int i = 0; i < 4; ++i) {
    const YAML::Node cam = y["cameras"][i];
    EXPECT_EQ(cam["name"].as<std::string>(), truth.cameras[i].name());
    std::cout << truth.cameras[i].name() << ":\n";
    worst = std::max(worst, MaxIopErrorInSigmas(cam, truth.cameras[i].iop(), 0.0035));
  }
  std::cout << "room: largest IOP error " << worst << " a posteriori sigmas, sigma0 "
            << y["sigma0"].as<double>() << ", rms_px " << y["rms_px"].as<double>() << "\n";
  EXPECT_LT(worst, 4.0);
  EXPECT_NEAR(y["sigma0"].as<double>(), 1.0, 0.15);  // the simulated noise is the a priori sigma
  cv::FileStorage fs(dir + "/cv.yml", cv::FileStorage::READ);
  ASSERT_TRUE(fs.isOpened());
  cv::Mat k;
  fs["CAM0_camera_matrix"] >> k;
  EXPECT_EQ(k.rows, 3);
}

// Without distortion both models are the pinhole: the fit must be it exactly (Eq. 2.14:
// cx = nCols/2 + xo/PS, cy = nRows/2 - yo/PS, fx = f/PS, no distortion).
TEST(OpenCvModelFitTest, DistortionFreeCameraFitsThePinholeExactly) {
  Iop iop;
  iop.f() = 5.0;
  iop.xo() = 0.03;
  iop.yo() = -0.02;
  const Camera cam("c", iop, Eop(), {1292, 964}, 0.0035);
  const OpenCvModelFit fit = FitOpenCvModel(cam);
  EXPECT_NEAR(fit.fx, 5.0 / 0.0035, 1e-7);
  EXPECT_NEAR(fit.cx, 646.0 + 0.03 / 0.0035, 1e-7);
  EXPECT_NEAR(fit.cy, 482.0 + 0.02 / 0.0035, 1e-7);
  for (double d : fit.distortion) EXPECT_NEAR(d, 0.0, 1e-10);
  EXPECT_LT(fit.rms_px, 1e-8);
  EXPECT_EQ(fit.samples, 41 * 31);
}

}  // namespace
}  // namespace collinear
