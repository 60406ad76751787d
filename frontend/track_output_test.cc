// Streamed tracker outputs, the accuracy report against truth, and the bounded queue.
#include <arpa/inet.h>
#include <netinet/in.h>
#include <sys/socket.h>
#include <unistd.h>

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <fstream>
#include <random>
#include <thread>

#include "frontend/bounded_queue.h"
#include "frontend/track_output.h"
#include "frontend/track_report.h"
#include "tests/test_support.h"

namespace collinear {
namespace {

TrackRecord Fix(int64_t frame, const Eigen::Vector3d& x, double sigma) {
  TrackRecord r;
  r.frame = frame;
  r.t_ns = frame * 100000000;
  r.has_fix = true;
  r.xyz = x;
  r.covariance = Eigen::Matrix3d::Identity() * sigma * sigma;
  r.tip = x + Eigen::Vector3d(0, 0, -0.15);
  r.n_cameras = 4;
  r.latency_ms = 1.5;
  return r;
}

TEST(TrackOutput, CsvLinesFollowTheHeaderWithEmptyFieldsWithoutAFix) {
  EXPECT_STREQ(kTrackCsvHeader, "frame,t_ns,X,Y,Z,sX,sY,sZ,tip_X,tip_Y,tip_Z,n_cameras,latency_ms");
  const std::string fix = TrackCsvLine(Fix(3, {149.5, 246.25, 351.125}, 0.002));
  EXPECT_EQ(fix, "3,300000000,149.500000,246.250000,351.125000,0.002000,0.002000,0.002000,"
                 "149.500000,246.250000,350.975000,4,1.500");
  TrackRecord none;
  none.frame = 4;
  none.t_ns = 400;
  none.n_cameras = 1;
  EXPECT_EQ(TrackCsvLine(none), "4,400,,,,,,,,,,1,0.000");
  const std::string json = TrackJsonLine(Fix(3, {1, 2, 3}, 0.001));
  EXPECT_NE(json.find("\"xyz\":[1.000000,2.000000,3.000000]"), std::string::npos) << json;
  EXPECT_EQ(json.front(), '{');
  EXPECT_EQ(json.back(), '}');
}

// A camera's status may carry a library's message with newlines and quotes (OpenCV's do): the
// JSON line stays one line of valid JSON, and the text comes back whole.
TEST(TrackOutput, JsonLinesEscapeQuotesBackslashesAndControlCharacters) {
  TrackRecord r = Fix(3, Eigen::Vector3d(1, 2, 3), 0.001);
  CameraTrackState cam;
  cam.camera = "CAM0";
  cam.mode = "detection";
  cam.status = "OpenCV(4.6.0) error: \"bad\"\n\tin C:\\x\x01";
  r.cameras.push_back(cam);
  const std::string line = TrackJsonLine(r);
  for (const char ch : line) EXPECT_GE(static_cast<unsigned char>(ch), 0x20) << line;
  const YAML::Node node = YAML::Load(line);  // JSON is YAML 1.2
  ASSERT_TRUE(node["cameras"].IsSequence());
  EXPECT_EQ(node["cameras"][0]["status"].as<std::string>(), cam.status);
}

TEST(TrackOutput, JsonCarriesTheDrillFields) {
  TrackRecord r = Fix(5, {1, 2, 3}, 0.001);
  r.method = "drill";
  r.drill_measured = 3;
  r.drill_cameras = 2;
  r.drill_sigma0 = 1.25;
  r.bwb_axis = Eigen::Vector3d(0, 0.6, 0.8);
  r.cameras.resize(1);
  r.cameras[0].camera = "CAM0";
  r.cameras[0].drill = "used";
  const std::string json = TrackJsonLine(r);
  EXPECT_NE(json.find("\"method\":\"drill\",\"drill_measured\":3,\"drill_cameras\":2,"
                      "\"drill_sigma0\":1.250"),
            std::string::npos)
      << json;
  EXPECT_NE(json.find("\"axis\":[0.000000,0.600000,0.800000]"), std::string::npos) << json;
  EXPECT_NE(json.find("\"drill\":\"used\""), std::string::npos) << json;
}

// The tip's covariance in the JSON (tip_cov row-major, tip_sigma its diagonal's roots), not in
// the CSV (whose header is the issue's).
TEST(TrackOutput, JsonCarriesTheTipCovarianceAndTheCsvDoesNot) {
  TrackRecord r = Fix(6, {1, 2, 3}, 0.001);
  const std::string csv_before = TrackCsvLine(r);
  Eigen::Matrix3d c;
  c << 4e-6, 1e-6, 0, 1e-6, 9e-6, 0, 0, 0, 2.5e-5;
  r.tip_covariance = c;
  const YAML::Node node = YAML::Load(TrackJsonLine(r));
  ASSERT_TRUE(node["tip_sigma"].IsSequence());
  EXPECT_NEAR(node["tip_sigma"][0].as<double>(), 0.002, 1e-9);
  EXPECT_NEAR(node["tip_sigma"][1].as<double>(), 0.003, 1e-9);
  EXPECT_NEAR(node["tip_sigma"][2].as<double>(), 0.005, 1e-9);
  ASSERT_EQ(node["tip_cov"].size(), 9u);
  EXPECT_NEAR(node["tip_cov"][1].as<double>(), 1e-6, 1e-15);
  EXPECT_NEAR(node["tip_cov"][3].as<double>(), 1e-6, 1e-15);
  EXPECT_EQ(TrackCsvLine(r), csv_before);
  // Without a tip, no tip covariance either.
  r.tip.reset();
  EXPECT_EQ(TrackJsonLine(r).find("tip_sigma"), std::string::npos);
}

TEST(TrackOutput, EveryRecordIsOnDiskAsSoonAsItIsWritten) {
  const std::string dir = testing::MakeTempDir("track");
  TrackWriter::Options opt;
  opt.csv_path = dir + "/track.csv";
  TrackWriter w(opt);
  for (int i = 0; i < 3; ++i) {
    w.Write(Fix(i, {1, 2, 3}, 0.001));
    // Read back while the writer is still open: the line is there (flushed), as after a SIGINT.
    std::ifstream in(opt.csv_path);
    int lines = 0;
    std::string l;
    while (std::getline(in, l)) ++lines;
    EXPECT_EQ(lines, i + 2);
  }
}

TEST(TrackOutput, JsonLinesReachAUdpListenerOnLoopback) {
  const int rx = socket(AF_INET, SOCK_DGRAM, 0);
  ASSERT_GE(rx, 0);
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_addr.s_addr = htonl(INADDR_LOOPBACK);
  addr.sin_port = 0;
  ASSERT_EQ(bind(rx, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)), 0);
  socklen_t len = sizeof(addr);
  getsockname(rx, reinterpret_cast<sockaddr*>(&addr), &len);
  timeval tv{2, 0};
  setsockopt(rx, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof(tv));
  TrackWriter::Options opt;
  opt.udp_destination = "127.0.0.1:" + std::to_string(ntohs(addr.sin_port));
  TrackWriter w(opt);
  const TrackRecord r = Fix(7, {149.5, 246.0, 351.0}, 0.001);
  w.Write(r);
  char buf[65536];
  const ssize_t n = recv(rx, buf, sizeof(buf), 0);
  ASSERT_GT(n, 0);
  EXPECT_EQ(std::string(buf, n), TrackJsonLine(r));
  close(rx);
  TrackWriter::Options bad;
  bad.udp_destination = "localhost";
  EXPECT_THROW(TrackWriter{bad}, std::exception);
}

// A live source's end-to-end latency (trigger -> result): in the JSON when known, absent when
// not (a recorded dataset), and its median / p99 in the report over the sets that have it.
TEST(TrackOutput, EndToEndLatencyInTheJsonAndTheReportOnlyWhenKnown) {
  TrackRecord r = Fix(3, {149.0, 246.0, 351.0}, 0.001);
  EXPECT_EQ(TrackJsonLine(r).find("e2e_latency_ms"), std::string::npos) << TrackJsonLine(r);
  EXPECT_EQ(FormatTrackReport({r}, nullptr, StageTimer(), 1.0).find("end to end"),
            std::string::npos);
  std::vector<TrackRecord> records;
  for (int i = 0; i < 100; ++i) {
    TrackRecord live = Fix(i, {149.0, 246.0, 351.0}, 0.001);
    live.e2e_latency_ms = 10.0 + i;  // 10 .. 109 ms
    records.push_back(live);
  }
  records.push_back(r);  // one without: not counted
  EXPECT_NE(TrackJsonLine(records[7]).find("\"latency_ms\":1.500,\"e2e_latency_ms\":17.000"),
            std::string::npos)
      << TrackJsonLine(records[7]);
  const std::string report = FormatTrackReport(records, nullptr, StageTimer(), 1.0);
  // PercentileOf interpolates: median of 10..109 = 59.5, p99 = 10 + 0.99 * 99 = 108.01.
  EXPECT_NE(report.find("latency trigger -> 3D (end to end, 100 sets): median 59.50 ms, "
                        "p99 108.01 ms"),
            std::string::npos)
      << report;
  EXPECT_EQ(TrackCsvLine(records[7]).find("17.000"), std::string::npos) << "not in the CSV";
}

TEST(TrackReport, AccuracyAgainstTruthEqualsAnIndependentComputation) {
  std::mt19937 rng(3);
  std::normal_distribution<double> noise(0.0, 0.001);
  std::map<int64_t, TruthRecord> truth;
  std::vector<TrackRecord> records;
  double sum2 = 0.0, max_norm = 0.0;
  int fixes = 0;
  for (int i = 0; i < 500; ++i) {
    TruthRecord t;
    t.frame = i;
    t.bwb = {149.0 + 0.001 * i, 246.0, 351.0};
    t.tip = t.bwb + Eigen::Vector3d(0, 0, -0.15);
    truth[i] = t;
    if (i % 10 == 9) {
      TrackRecord none;
      none.frame = i;
      records.push_back(none);
      continue;
    }
    const Eigen::Vector3d e(noise(rng), noise(rng), noise(rng));
    records.push_back(Fix(i, t.bwb + e, 0.001));
    sum2 += e.squaredNorm();
    max_norm = std::max(max_norm, e.norm());
    ++fixes;
  }
  const Accuracy a = CompareWithTruth(records, truth, false);
  EXPECT_EQ(a.num_frames, 500);
  EXPECT_EQ(a.num_fixes, fixes);
  EXPECT_NEAR(a.rmse_3d_m, std::sqrt(sum2 / fixes), 1e-12);
  EXPECT_NEAR(a.max_3d_m, max_norm, 1e-12);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(a.axis[k].normalized_rms, 1.0, 0.1);
  const std::string report = FormatTrackReport(records, &truth, StageTimer(), 5.0);
  EXPECT_NE(report.find("3D fix in 450 (90.0%)"), std::string::npos) << report;
  const std::string dir = testing::MakeTempDir("plot");
  PlotTrajectory(dir + "/trajectory.png", records, &truth);
  EXPECT_TRUE(std::ifstream(dir + "/trajectory.png").good());
}

// The tip's rms(err/sigma) divides by the tip's own sigma (TrackRecord::tip_covariance), not the
// BWB centre's: the make-demo report's tip ratios of 2.4/2.5/1.8 were errors of a 3 mm sigma
// divided by the centre's 1 mm one. Fixes without a tip covariance are left out of the ratio.
TEST(TrackReport, TipAccuracyIsNormalisedByTheTipCovariance) {
  std::mt19937 rng(5);
  const double bwb_sigma = 0.001, tip_sigma[3] = {0.003, 0.002, 0.0015};
  std::normal_distribution<double> unit(0.0, 1.0);
  std::map<int64_t, TruthRecord> truth;
  std::vector<TrackRecord> records;
  for (int i = 0; i < 2000; ++i) {
    TruthRecord t;
    t.frame = i;
    t.bwb = {149.0, 246.0, 351.0};
    t.tip = t.bwb + Eigen::Vector3d(0, 0, -0.3);
    truth[i] = t;
    TrackRecord r = Fix(i, t.bwb, bwb_sigma);
    Eigen::Vector3d e;
    for (int k = 0; k < 3; ++k) e[k] = tip_sigma[k] * unit(rng);
    r.tip = t.tip + e;
    if (i % 4 == 3) {
      // No tip covariance, and a gross error that must not count in the ratio.
      r.tip = t.tip + Eigen::Vector3d(0.05, 0.05, 0.05);
    } else {
      r.tip_covariance =
          Eigen::Vector3d(tip_sigma[0] * tip_sigma[0], tip_sigma[1] * tip_sigma[1],
                          tip_sigma[2] * tip_sigma[2])
              .asDiagonal();
    }
    records.push_back(r);
  }
  const Accuracy a = CompareWithTruth(records, truth, true);
  EXPECT_EQ(a.num_fixes, 2000);
  for (int k = 0; k < 3; ++k) EXPECT_NEAR(a.axis[k].normalized_rms, 1.0, 0.06) << k;
  // No tip covariance at all: no ratio.
  for (TrackRecord& r : records) r.tip_covariance.reset();
  EXPECT_TRUE(std::isnan(CompareWithTruth(records, truth, true).axis[0].normalized_rms));
}

TEST(BoundedQueue, DeliversInOrderBlocksWhenFullAndDrainsAfterClose) {
  BoundedQueue<int> q(4);
  std::thread producer([&] {
    for (int i = 0; i < 1000; ++i) ASSERT_TRUE(q.Push(i));
    q.Close();
  });
  int expected = 0;
  while (auto v = q.Pop()) {
    EXPECT_EQ(*v, expected++);
    EXPECT_LE(q.size(), 4u);
  }
  producer.join();
  EXPECT_EQ(expected, 1000);
  EXPECT_FALSE(q.Push(1));
  BoundedQueue<int> d(2);
  for (int i = 0; i < 5; ++i) d.PushDropOldest(i);
  EXPECT_EQ(d.dropped(), 3u);
  EXPECT_EQ(*d.Pop(), 3);
  EXPECT_EQ(*d.Pop(), 4);
  EXPECT_FALSE(d.PopFor(std::chrono::milliseconds(10)).has_value());
}

}  // namespace
}  // namespace collinear
