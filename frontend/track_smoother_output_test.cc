// The smoother's columns in the track CSV/JSON and its comparison in the report.
#include <gtest/gtest.h>

#include <fstream>
#include <map>

#include "frontend/track_output.h"
#include "frontend/track_report.h"
#include "tests/test_support.h"

namespace collinear {
namespace {

TrackRecord WithSmoother(int64_t frame, const Eigen::Vector3d& fix, const Eigen::Vector3d& smooth) {
  TrackRecord r;
  r.frame = frame;
  r.t_ns = frame * 100;
  r.has_fix = true;
  r.xyz = fix;
  r.covariance = Eigen::Matrix3d::Identity() * 4e-6;
  r.n_cameras = 4;
  r.latency_ms = 1.5;
  r.smoother_on = true;
  r.has_smoothed = true;
  r.smoothed_xyz = smooth;
  r.smoothed_covariance = Eigen::Matrix3d::Identity() * 1e-6;
  r.smoother_ms = 0.25;
  return r;
}

TEST(TrackSmootherOutput, CsvAndJsonCarryTheSmoothedPosition) {
  EXPECT_STREQ(kTrackCsvSmootherColumns,
               ",smooth_X,smooth_Y,smooth_Z,smooth_sX,smooth_sY,smooth_sZ,smoother_ms");
  TrackRecord r = WithSmoother(3, {1, 2, 3}, {1.5, 2.25, 3.125});
  r.tip.reset();
  EXPECT_EQ(TrackCsvLine(r),
            "3,300,1.000000,2.000000,3.000000,0.002000,0.002000,0.002000,,,,4,1.500,"
            "1.500000,2.250000,3.125000,0.001000,0.001000,0.001000,0.250");
  const std::string json = TrackJsonLine(r);
  EXPECT_NE(json.find("\"smoothed_xyz\":[1.500000,2.250000,3.125000]"), std::string::npos) << json;
  EXPECT_NE(json.find("\"smoother_ms\":0.250"), std::string::npos) << json;
  r.has_smoothed = false;
  EXPECT_EQ(TrackCsvLine(r),
            "3,300,1.000000,2.000000,3.000000,0.002000,0.002000,0.002000,,,,4,1.500,,,,,,,0.250");
  EXPECT_EQ(TrackJsonLine(r).find("smoothed_xyz"), std::string::npos);
  // Without a smoother the line is issue 5's, unchanged.
  r.smoother_on = false;
  EXPECT_EQ(TrackCsvLine(r), "3,300,1.000000,2.000000,3.000000,0.002000,0.002000,0.002000,,,,4,1.500");

  const std::string dir = testing::MakeTempDir("smoother_csv");
  {
    TrackWriter::Options opt;
    opt.csv_path = dir + "/track.csv";
    opt.smoother_columns = true;
    TrackWriter w(opt);
    w.Write(WithSmoother(0, {1, 2, 3}, {1, 2, 3}));
  }
  std::ifstream in(dir + "/track.csv");
  std::string header;
  std::getline(in, header);
  EXPECT_EQ(header, std::string(kTrackCsvHeader) + kTrackCsvSmootherColumns);
}

TEST(TrackSmootherOutput, ReportComparesSmootherWithIntersectionAgainstTruth) {
  std::map<int64_t, TruthRecord> truth;
  std::vector<TrackRecord> records;
  for (int k = 0; k < 4; ++k) {
    TruthRecord t;
    t.frame = k;
    t.bwb = Eigen::Vector3d(1, 2, 3);
    truth[k] = t;
    // Intersection 2 mm off in X, smoother 1 mm off in Y; solve times 0.1 .. 0.4 ms.
    TrackRecord r = WithSmoother(k, {1.002, 2, 3}, {1, 2.001, 3});
    r.smoother_ms = 0.1 * (k + 1);
    records.push_back(r);
  }
  const std::string text = FormatSmootherComparison(records, &truth);
  EXPECT_NE(text.find("estimate in 4 of 4 frame sets"), std::string::npos) << text;
  EXPECT_NE(text.find("median 0.250 ms"), std::string::npos) << text;
  EXPECT_NE(text.find("3D RMSE smoother 1.000 mm, intersection 2.000 mm"), std::string::npos)
      << text;
  EXPECT_NE(text.find("X 0.000/2.000, Y 1.000/0.000"), std::string::npos) << text;
  // In the full report too; and nothing without a smoother.
  EXPECT_NE(FormatTrackReport(records, &truth, StageTimer(), 1.0).find("sliding-window smoother"),
            std::string::npos);
  for (TrackRecord& r : records) r.smoother_on = false;
  EXPECT_EQ(FormatSmootherComparison(records, &truth), "");
}

}  // namespace
}  // namespace collinear
