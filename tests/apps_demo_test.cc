// `collinear demo` (the `make demo` job): it runs, writes the documented files, and what it
// reports is consistent with its sigmas, checked from its files by independent computations.
#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <regex>

#include "estimation/csv.h"
#include "estimation/observations_io.h"
#include "tests/apps_fixtures.h"

namespace collinear {
namespace testing {
namespace {

std::map<std::string, Eigen::Vector3d> ReadPoints(const std::string& path) {
  std::map<std::string, Eigen::Vector3d> out;
  CsvReader csv(path);
  while (csv.NextRow()) {
    out[csv.GetString("point")] = {csv.GetDouble("X"), csv.GetDouble("Y"), csv.GetDouble("Z")};
  }
  return out;
}

struct DemoRun {
  std::string dir, output;
  int status = -1;
};

DemoRun RunDemo(const std::string& flags) {
  DemoRun run;
  run.dir = MakeTempDir("demo_") + "/out";  // created by the demo
  run.status = RunCollinear("demo --output_dir=" + run.dir + " " + flags, &run.output);
  return run;
}

// The EOP errors of the resected rig against configs/room_rig.yaml, over their sigmas.
std::vector<double> EopZ(const std::string& dir) {
  const Rig truth = RoomRig();
  const Rig resected = ReadRig(dir + "/rig.yaml");
  std::vector<double> z;
  EXPECT_EQ(resected.cameras.size(), 4u);
  for (size_t k = 0; k < resected.cameras.size(); ++k) {
    const Camera& c = resected.cameras[k];
    EXPECT_EQ(c.name(), truth.cameras[k].name());
    EXPECT_TRUE(c.eop_sigma().has_value());
    for (int i = 0; i < kNumEop; ++i) {
      z.push_back((c.eop()[i] - truth.cameras[k].eop()[i]) / (*c.eop_sigma())[i]);
    }
  }
  return z;
}

double Rms(const std::vector<double>& v) {
  double s = 0.0;
  for (double x : v) s += x * x;
  return std::sqrt(s / v.size());
}

TEST(AppsDemo, RunsWritesItsFilesAndReportsErrorsConsistentWithItsSigmas) {
  const DemoRun run = RunDemo("--seed=1");
  ASSERT_EQ(run.status, 0) << run.output;
  const std::string& d = run.dir;
  EXPECT_EQ(FirstLine(d + "/control.csv"), "point,X,Y,Z");
  EXPECT_EQ(FirstLine(d + "/observations.csv"), "camera,point,c,r,sigma_px");
  EXPECT_EQ(FirstLine(d + "/check_observations.csv"), "camera,point,c,r,sigma_px");
  EXPECT_EQ(FirstLine(d + "/check_truth.csv"), "point,X,Y,Z");
  EXPECT_EQ(FirstLine(d + "/points.csv"), "frame,point,X,Y,Z,sX,sY,sZ,sigma0,n_cameras");
  EXPECT_EQ(ReadText(d + "/report.txt").substr(0, 40), run.output.substr(0, 40));

  // 82 targets, each on a wall or the floor of the 8 x 5 x 2.5 m room.
  const std::vector<ControlPoint> control = ReadControlPoints(d + "/control.csv");
  ASSERT_EQ(control.size(), 82u);
  Eigen::Vector3d lo = control[0].xyz, hi = control[0].xyz;
  for (const ControlPoint& p : control) {
    lo = lo.cwiseMin(p.xyz);
    hi = hi.cwiseMax(p.xyz);
  }
  EXPECT_NEAR(hi.x() - lo.x(), 8.0, 0.2);
  EXPECT_NEAR(hi.y() - lo.y(), 5.0, 0.2);
  EXPECT_LT(hi.z() - lo.z(), 2.5);
  int on_surface = 0;
  for (const ControlPoint& p : control) {
    on_surface += p.xyz.z() == lo.z() || p.xyz.x() == lo.x() || p.xyz.x() == hi.x() ||
                  p.xyz.y() == lo.y() || p.xyz.y() == hi.y();
  }
  EXPECT_EQ(on_surface, 82);

  // The resected EOP against the truth: 24 normalised errors.
  const std::vector<double> z = EopZ(d);
  for (double v : z) EXPECT_LT(std::abs(v), 4.5);
  EXPECT_GT(Rms(z), 0.5);
  EXPECT_LT(Rms(z), 1.6);

  // Intersecting the demo's check observations with the TRUE rig (collinear intersect, an
  // independent run): errors scatter as the reported sigmas.
  ASSERT_EQ(RunCollinear("intersect --quiet --rig=" + ConfigPath("room_rig.yaml") +
                         " --observations=" + d + "/check_observations.csv --output=" + d +
                         "/true_rig_points.csv"),
            0);
  const auto truth = ReadPoints(d + "/check_truth.csv");
  ASSERT_EQ(truth.size(), 200u);
  {
    CsvReader csv(d + "/true_rig_points.csv");
    double z2 = 0.0;
    int n = 0;
    while (csv.NextRow()) {
      const Eigen::Vector3d& t = truth.at(csv.GetString("point"));
      const char* names[3][2] = {{"X", "sX"}, {"Y", "sY"}, {"Z", "sZ"}};
      for (int a = 0; a < 3; ++a) {
        const double e = (csv.GetDouble(names[a][0]) - t[a]) / csv.GetDouble(names[a][1]);
        z2 += e * e;
        ++n;
      }
    }
    EXPECT_EQ(n, 600);
    EXPECT_NEAR(z2 / n, 1.0, 0.2);
  }

  // points.csv is what `collinear intersect` computes from the demo's own rig.yaml and
  // check_observations.csv, and its RMSE against the truth is the one the report prints.
  ASSERT_EQ(RunCollinear("intersect --quiet --rig=" + d + "/rig.yaml --observations=" + d +
                         "/check_observations.csv --output=" + d + "/again.csv"),
            0);
  const auto points = ReadPoints(d + "/points.csv");
  const auto again = ReadPoints(d + "/again.csv");
  ASSERT_EQ(points.size(), 200u);
  double se = 0.0;
  for (const auto& [name, x] : points) {
    EXPECT_LT((again.at(name) - x).norm(), 1e-7) << name;
    se += (x - truth.at(name)).squaredNorm();
  }
  const double rmse_mm = 1e3 * std::sqrt(se / points.size());
  std::smatch m;
  const std::regex row(R"(resected rig, sigma of the obs\.\s+\S+\s+\S+\s+(\S+);\s+(\S+))");
  ASSERT_TRUE(std::regex_search(run.output, m, row)) << run.output;
  EXPECT_NEAR(std::stod(m[2].str()), rmse_mm, 1.5e-3) << run.output;
  // The resected rig's errors carry the EOP errors: larger than the true rig's, and of the size
  // of the sigmas that include the EOP covariance (chi2/dof of one draw of the EOP errors).
  const std::regex with_eop(R"(resected rig, sigma incl\. EOP.*\s(\S+)\s+(\S+)\n)");
  ASSERT_TRUE(std::regex_search(run.output, m, with_eop)) << run.output;
  const double chi2 = std::stod(m[2].str());
  EXPECT_GT(chi2, 0.1);
  EXPECT_LT(chi2, 5.0);
}

TEST(AppsDemo, OtherSeedsAndNoiseLevelsStayConsistent) {
  for (const char* flags : {"--seed=2 --sigma_px=1.0 --quiet", "--seed=3 --sigma_px=0.2 --quiet"}) {
    const DemoRun run = RunDemo(flags);
    ASSERT_EQ(run.status, 0) << flags << "\n" << run.output;
    EXPECT_TRUE(run.output.empty()) << run.output;
    const std::vector<double> z = EopZ(run.dir);
    for (double v : z) EXPECT_LT(std::abs(v), 4.5) << flags;
    EXPECT_GT(Rms(z), 0.4) << flags;
    EXPECT_LT(Rms(z), 1.7) << flags;
  }
}

TEST(AppsDemo, HelpListsItsFlags) {
  std::string output;
  ASSERT_EQ(RunCollinear("demo --help", &output), 0);
  for (const char* flag : {"--seed", "--sigma_px", "--output_dir"}) {
    EXPECT_NE(output.find(flag), std::string::npos) << flag << "\n" << output;
  }
}

}  // namespace
}  // namespace testing
}  // namespace collinear
