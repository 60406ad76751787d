// `collinear intersect` end to end: the real binary on files written at full precision.
#include <gtest/gtest.h>

#include <cmath>
#include <map>

#include "estimation/csv.h"
#include "tests/apps_fixtures.h"

namespace collinear {
namespace testing {
namespace {

constexpr double kSigmaPx = 0.5;

// Writes the observations of the points (frame = index % num_frames, or no frame column when
// num_frames == 0); point i is observed by min(2 + i % 3, seen) of its cameras.
std::string WriteObservationFile(const std::string& dir, const Rig& rig,
                                 const std::vector<SeenPoint>& points, int num_frames) {
  std::string text = num_frames > 0 ? "frame,camera,point,c,r,sigma_px\n"
                                    : "camera,point,c,r,sigma_px\n";
  for (size_t i = 0; i < points.size(); ++i) {
    const SeenPoint& p = points[i];
    const size_t n = std::min<size_t>(2 + i % 3, p.cameras.size());
    for (size_t k = 0; k < n; ++k) {
      if (num_frames > 0) text += std::to_string(i % num_frames) + ",";
      text += rig.cameras[p.cameras[k]].name() + "," + p.name + "," + Num17(p.pixels[k].c) + "," +
              Num17(p.pixels[k].r) + "," + Num17(kSigmaPx) + "\n";
    }
  }
  return WriteText(dir, "obs.csv", text);
}

// The a priori sigmas of X, Y, Z from the numeric Jacobian of the projection (measured photo
// coordinates) with respect to the point.
Eigen::Vector3d IndependentSigmas(const Rig& rig, const SeenPoint& p, size_t n) {
  Eigen::MatrixXd j(2 * n, 3);
  for (size_t k = 0; k < n; ++k) {
    const Camera& camera = rig.cameras[p.cameras[k]];
    j.middleRows(2 * k, 2) = NumericJacobian(
        [&](const Eigen::VectorXd& x) {
          PhotoPoint m;
          EXPECT_EQ(camera.ProjectToPhoto(x, &m), ProjectionStatus::kOk);
          return Eigen::Vector2d(m.x, m.y).eval();
        },
        p.xyz, 1e-7);
  }
  return SigmasFromJacobian(j, kSigmaPx * rig.cameras[0].pixel_size_mm());
}

TEST(AppsIntersect, NoiseFreeObservationsRecoverTheTruthAndTheSigmas) {
  const Rig rig = RoomRig();
  const std::vector<SeenPoint> points = RandomSeenPoints(rig, 60, 7);
  const std::string dir = MakeTempDir("intersect_");
  const std::string obs = WriteObservationFile(dir, rig, points, 3);
  std::string output;
  ASSERT_EQ(RunCollinear("intersect --rig=" + ConfigPath("room_rig.yaml") + " --observations=" +
                             obs + " --output=" + dir + "/points.csv",
                         &output),
            0)
      << output;
  EXPECT_EQ(FirstLine(dir + "/points.csv"), "frame,point,X,Y,Z,sX,sY,sZ,sigma0,n_cameras");

  std::map<std::string, size_t> index;
  for (size_t i = 0; i < points.size(); ++i) index[points[i].name] = i;
  CsvReader csv(dir + "/points.csv");
  int rows = 0;
  int64_t last_frame = -1;
  double worst_relative = 0.0, worst_sigma = 0.0;
  while (csv.NextRow()) {
    ++rows;
    const size_t i = index.at(csv.GetString("point"));
    const SeenPoint& p = points[i];
    const size_t n = std::min<size_t>(2 + i % 3, p.cameras.size());
    EXPECT_EQ(csv.GetInt("frame"), static_cast<int64_t>(i % 3));
    EXPECT_GE(csv.GetInt("frame"), last_frame) << "rows are ordered by frame";
    last_frame = csv.GetInt("frame");
    EXPECT_EQ(csv.GetInt("n_cameras"), static_cast<int64_t>(n));
    const Eigen::Vector3d x(csv.GetDouble("X"), csv.GetDouble("Y"), csv.GetDouble("Z"));
    for (int a = 0; a < 3; ++a) {
      worst_relative = std::max(worst_relative, std::abs(x[a] - p.xyz[a]) / std::abs(p.xyz[a]));
    }
    const Eigen::Vector3d s(csv.GetDouble("sX"), csv.GetDouble("sY"), csv.GetDouble("sZ"));
    const Eigen::Vector3d expected = IndependentSigmas(rig, p, n);
    for (int a = 0; a < 3; ++a) {
      worst_sigma = std::max(worst_sigma, std::abs(s[a] / expected[a] - 1.0));
    }
    // No noise: the estimated reference variance is zero up to rounding.
    EXPECT_LT(csv.GetDouble("sigma0"), 1e-5);
  }
  EXPECT_EQ(rows, 60);
  EXPECT_LT(worst_relative, 1e-9);
  EXPECT_LT(worst_sigma, 1e-5);
  EXPECT_NE(output.find("60 points in 3 frame(s)"), std::string::npos) << output;
}

TEST(AppsIntersect, WithoutAFrameColumnTheFrameFieldIsEmpty) {
  const Rig rig = RoomRig();
  const std::vector<SeenPoint> points = RandomSeenPoints(rig, 5, 11);
  const std::string dir = MakeTempDir("intersect_");
  const std::string obs = WriteObservationFile(dir, rig, points, 0);
  std::string output;
  ASSERT_EQ(RunCollinear("intersect --quiet --rig=" + ConfigPath("room_rig.yaml") +
                             " --observations=" + obs + " --output=" + dir + "/p.csv",
                         &output),
            0)
      << output;
  EXPECT_TRUE(output.empty()) << "--quiet prints nothing: " << output;
  CsvReader csv(dir + "/p.csv");
  int rows = 0;
  while (csv.NextRow()) {
    EXPECT_TRUE(csv.IsEmpty("frame"));
    EXPECT_EQ(csv.GetString("point"), points[rows].name) << "file order kept";
    const Eigen::Vector3d x(csv.GetDouble("X"), csv.GetDouble("Y"), csv.GetDouble("Z"));
    EXPECT_LT((x - points[rows].xyz).norm(), 1e-8);
    ++rows;
  }
  EXPECT_EQ(rows, 5);
}

TEST(AppsIntersect, NoisyObservationsScatterAsTheirSigmas) {
  // 300 points, four cameras where seen, 0.5 px noise: the errors against the truth normalised by
  // the reported covariance average 1 per degree of freedom, and sigma0 has rms 1.
  const Rig rig = RoomRig();
  const std::vector<SeenPoint> points = RandomSeenPoints(rig, 300, 5);
  std::mt19937_64 rng(3);
  std::normal_distribution<double> noise(0.0, kSigmaPx);
  std::string text = "camera,point,c,r\n";  // no sigma column: --sigma_px gives it
  for (const SeenPoint& p : points) {
    for (size_t k = 0; k < p.cameras.size(); ++k) {
      text += rig.cameras[p.cameras[k]].name() + "," + p.name + "," +
              Num17(p.pixels[k].c + noise(rng)) + "," + Num17(p.pixels[k].r + noise(rng)) + "\n";
    }
  }
  const std::string dir = MakeTempDir("intersect_");
  const std::string obs = WriteText(dir, "obs.csv", text);
  ASSERT_EQ(RunCollinear("intersect --quiet --sigma_px=0.5 --rig=" + ConfigPath("room_rig.yaml") +
                         " --observations=" + obs + " --output=" + dir + "/p.csv"),
            0);
  CsvReader csv(dir + "/p.csv");
  double z2 = 0.0, s02 = 0.0;
  int dof = 0, rows = 0, redundancy = 0;
  while (csv.NextRow()) {
    const SeenPoint& p = points[rows++];
    for (int a = 0; a < 3; ++a) {
      const char* names[3][2] = {{"X", "sX"}, {"Y", "sY"}, {"Z", "sZ"}};
      const double z = (csv.GetDouble(names[a][0]) - p.xyz[a]) / csv.GetDouble(names[a][1]);
      z2 += z * z;
      ++dof;
    }
    const int r = 2 * static_cast<int>(csv.GetInt("n_cameras")) - 3;
    s02 += csv.GetDouble("sigma0") * csv.GetDouble("sigma0") * r;
    redundancy += r;
  }
  ASSERT_EQ(rows, 300);
  // 900 normalised errors: their mean square is 1 within a few times sqrt(2/900) = 0.047.
  EXPECT_NEAR(z2 / dof, 1.0, 0.15);
  EXPECT_NEAR(std::sqrt(s02 / redundancy), 1.0, 0.05);
}

}  // namespace
}  // namespace testing
}  // namespace collinear
