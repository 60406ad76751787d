// The batch subcommands end to end through the `collinear` binary: bal, survey (and
// import-photomodeler in front of it): outputs, exit status 2 for bad input, no partial files.
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include "estimation/photomodeler.h"
#include "estimation/rig_io.h"
#include "tests/test_support.h"

namespace collinear {
namespace {

std::string Prague() {
  const std::string dir = testing::SharedDataDir();
  return dir.empty() ? "" : dir + "/photomodeler/prague2016-cam";
}

TEST(BalApp, SolvesAndReportsOrRefusesBadInput) {
  const std::string dir = testing::MakeTempDir("bal_app");
  // A truncated file: exit status 2 and the line.
  std::ofstream(dir + "/bad.txt") << "1 2 3\n0 0 1.0 2.0\n0 1 3.0\n";
  std::string out;
  EXPECT_EQ(testing::RunCommand(testing::CollinearBinary() + " bal --input=" + dir + "/bad.txt", &out), 2);
  EXPECT_NE(out.find("bad.txt:3:"), std::string::npos) << out;
  EXPECT_EQ(testing::RunCommand(testing::CollinearBinary() + " bal", &out), 2) << out;
  EXPECT_EQ(testing::RunCommand(testing::CollinearBinary() + " bal --input=x --threads=0", &out), 2);
  EXPECT_NE(out.find("num_threads"), std::string::npos) << out;
  if (testing::SharedDataDir().empty()) GTEST_SKIP() << "external data folder absent";
  const int status = testing::RunCommand(testing::CollinearBinary() + " bal --input=" +
                                             testing::SharedDataDir() +
                                             "/bal/problem-49-7776-pre.txt",
                                         &out);
  EXPECT_EQ(status, 0) << out;
  EXPECT_NE(out.find("initial cost    850912.46068084"), std::string::npos) << out;
  EXPECT_NE(out.find("iter   1  cost"), std::string::npos) << out;  // progress per iteration
  const size_t at = out.find("final cost");
  ASSERT_NE(at, std::string::npos);
  EXPECT_LT(std::stod(out.substr(at + 10)), 1.3345e4);
}

TEST(SurveyApp, PragueEndToEndWithReportAndPlot) {
  if (Prague().empty()) GTEST_SKIP() << "external data folder absent (COLLINEAR_SHARED_DATA_DIR)";
  const std::string dir = testing::MakeTempDir("survey_app");
  const std::string bin = testing::CollinearBinary();
  std::string out;
  ASSERT_EQ(testing::RunCommand(bin + " import-photomodeler --input=" + Prague() +
                                    "/weighted-no-orient-pmexport.txt --pm_control=" + Prague() +
                                    "/ctrlpts-weighted.txt --output_dir=" + dir,
                                &out),
            0)
      << out;
  const std::string survey = bin + " survey --rig=" + dir + "/rig.yaml --control=" + dir +
                             "/control.csv --observations=" + dir + "/observations.csv";
  ASSERT_EQ(testing::RunCommand(survey + " --output=" + dir + "/out.yaml --report=" + dir +
                                    "/report.txt --plot=" + dir +
                                    "/residuals.png --weight_model=isotropic --quiet",
                                &out),
            0)
      << out;
  const YAML::Node root = YAML::LoadFile(dir + "/out.yaml");
  EXPECT_NEAR(root["sigma0"].as<double>(), 1.609, 0.01 * 1.609);
  EXPECT_EQ(root["redundancy"].as<int>(), 3734);
  EXPECT_TRUE(root["rejected"].IsSequence());
  const RigFile rig = ReadRigFile(dir + "/out.yaml");
  ASSERT_EQ(rig.rig.cameras.size(), 21u);
  ASSERT_TRUE(rig.rig.cameras[0].eop_sigma().has_value());
  const PmReport pm = ReadPhotoModelerReport(Prague() + "/weighted-no-orient-pmreport.txt");
  for (size_t i = 0; i < 21; ++i) {
    const Eigen::Vector3d d =
        rig.rig.cameras[i].center() - Eigen::Vector3d(pm.photos[i].x, pm.photos[i].y, pm.photos[i].z);
    EXPECT_LT(d.cwiseAbs().maxCoeff(), 5e-5) << rig.rig.cameras[i].name();
    // A posteriori sigmas as PhotoModeler's, which prints them as 0.003 m here (+- half a unit).
    EXPECT_NEAR((*rig.rig.cameras[i].eop_sigma())[kEopXL], pm.photos[i].sigma_x, 0.5e-3);
  }
  std::ifstream report(dir + "/report.txt");
  std::stringstream text;
  text << report.rdbuf();
  EXPECT_NE(text.str().find("omega [rad]"), std::string::npos);
  EXPECT_NE(text.str().find("Largest residuals"), std::string::npos);
  EXPECT_NE(text.str().find("Rejected observations: 0"), std::string::npos);
  EXPECT_GT(std::filesystem::file_size(dir + "/residuals.png"), 10000u);

  // Data snooping with the a priori sigma0 = 1 rejects observations (the marking precision of
  // 0.1 px is optimistic by the factor sigma0 = 1.6) and lists each with its statistic.
  ASSERT_EQ(testing::RunCommand(survey + " --output=" + dir + "/snooped.yaml --snooping --critical_value=6 --weight_model=isotropic --quiet", &out), 0) << out;
  const YAML::Node snooped = YAML::LoadFile(dir + "/snooped.yaml");
  ASSERT_GT(snooped["rejected"].size(), 0u);
  for (const YAML::Node& r : snooped["rejected"]) {
    EXPECT_GT(r["statistic"].as<double>(), 6.0);
    EXPECT_FALSE(r["camera"].as<std::string>().empty());
  }
  EXPECT_LT(snooped["sigma0"].as<double>(), root["sigma0"].as<double>());
}

TEST(SurveyApp, BadInputExitsTwoWithoutOutput) {
  if (Prague().empty()) GTEST_SKIP() << "external data folder absent (COLLINEAR_SHARED_DATA_DIR)";
  const std::string dir = testing::MakeTempDir("survey_bad");
  const std::string bin = testing::CollinearBinary();
  std::string out;
  ASSERT_EQ(testing::RunCommand(bin + " import-photomodeler --input=" + Prague() +
                                    "/fixed-no-orient-pmexport.txt --output_dir=" + dir, &out), 0);
  // An observation of an unknown camera, line 5.
  std::ifstream in(dir + "/observations.csv");
  std::ofstream bad(dir + "/bad_obs.csv");
  std::string line;
  for (int i = 1; std::getline(in, line); ++i) bad << (i == 5 ? "NOCAM,2,10,10,0.1" : line) << "\n";
  bad.close();
  const std::string base = bin + " survey --rig=" + dir + "/rig.yaml --control=" + dir + "/control.csv --output=" + dir + "/out.yaml --report=" + dir + "/r.txt";
  EXPECT_EQ(testing::RunCommand(base + " --observations=" + dir + "/bad_obs.csv", &out), 2);
  EXPECT_NE(out.find("bad_obs.csv:5:"), std::string::npos) << out;
  EXPECT_FALSE(std::filesystem::exists(dir + "/out.yaml"));
  EXPECT_FALSE(std::filesystem::exists(dir + "/r.txt"));
  EXPECT_EQ(testing::RunCommand(base + " --observations=" + dir + "/observations.csv --robust=bogus", &out), 2);
  EXPECT_NE(out.find("bogus"), std::string::npos) << out;
  EXPECT_EQ(testing::RunCommand(base + " --observations=" + dir + "/observations.csv --solver=less --snooping", &out), 2);
  // A camera without EOP that sees no control point cannot be resected.
  std::ofstream(dir + "/one_control.csv") << "point,X,Y,Z\n1001,-0.5,0.5,0\n";
  YAML::Node rig = YAML::LoadFile(dir + "/rig.yaml");
  rig["cameras"][3].remove("eop");
  std::ofstream(dir + "/rig_noeop.yaml") << rig;
  EXPECT_EQ(testing::RunCommand(bin + " survey --rig=" + dir + "/rig_noeop.yaml --control=" + dir + "/one_control.csv --observations=" + dir + "/observations.csv --output=" + dir + "/out.yaml", &out), 2);
  EXPECT_NE(out.find("P8250024"), std::string::npos) << out;
  EXPECT_FALSE(std::filesystem::exists(dir + "/out.yaml"));
}

}  // namespace
}  // namespace collinear
