#include "estimation/survey.h"

#include <cmath>
#include <fstream>

#include <gtest/gtest.h>

#include "estimation/errors.h"
#include "estimation/photomodeler.h"
#include "tests/test_support.h"

namespace collinear {
namespace {

std::string PragueDir() {
  const std::string dir = testing::SharedDataDir();
  return dir.empty() ? "" : dir + "/photomodeler/prague2016-cam";
}

// Wraps an angle difference into (-180, 180] degrees.
double AngleDiffDeg(double a, double b) {
  double d = std::fmod(a - b, 360.0);
  if (d > 180.0) d -= 360.0;
  if (d <= -180.0) d += 360.0;
  return d;
}

SurveyInput InputFromImport(const PhotoModelerImport& im) {
  SurveyInput in;
  in.rig = im.rig;
  in.control = im.control;
  in.observations = im.observations;
  return in;
}

struct Comparison {
  double max_position_m = 0.0;
  double max_angle_deg = 0.0;
};

Comparison CompareWithReport(const SurveyResult& s, const PmReport& report) {
  Comparison c;
  EXPECT_EQ(s.rig.cameras.size(), report.photos.size());
  for (size_t i = 0; i < report.photos.size(); ++i) {
    const PmReportPhoto& p = report.photos[i];
    const Camera& cam = s.rig.cameras[i];
    EXPECT_EQ(cam.name(), p.name);
    const Eigen::Vector3d d = cam.center() - Eigen::Vector3d(p.x, p.y, p.z);
    c.max_position_m = std::max(c.max_position_m, d.cwiseAbs().maxCoeff());
    double o, ph, k;
    EopToPhotoModelerDegrees(cam.eop(), &o, &ph, &k);
    c.max_angle_deg = std::max({c.max_angle_deg, std::abs(AngleDiffDeg(o, p.omega_deg)),
                                std::abs(AngleDiffDeg(ph, p.phi_deg)),
                                std::abs(AngleDiffDeg(k, p.kappa_deg))});
  }
  return c;
}

// The survey on PhotoModeler's Prague projects reproduces its camera positions to 5e-5 m, its
// angles to 0.001 degree and its sigma0 (Last Error) to 1%.
SurveyResult RunPrague(const std::string& kind, const std::string& control_file,
                       SurveySolver solver = SurveySolver::kCeres) {
  const PhotoModelerExport pm = ReadPhotoModelerExport(PragueDir() + "/" + kind + "-no-orient-pmexport.txt");
  PhotoModelerImportOptions io;
  if (!control_file.empty()) io.control_path = PragueDir() + "/" + control_file;
  const PhotoModelerImport im = ConvertPhotoModelerExport(pm, io);
  const PmReport report = ReadPhotoModelerReport(PragueDir() + "/" + kind + "-no-orient-pmreport.txt");
  SurveyOptions options;
  options.weight_model = WeightModel::kIsotropic;  // PhotoModeler's and DBAT's weights
  options.solver = solver;
  const SurveyResult s = RunSurvey(InputFromImport(im), options);
  const Comparison c = CompareWithReport(s, report);
  std::cout << kind << " (" << SurveySolverName(solver) << "): max |dXYZ| " << c.max_position_m << " m, max |dangle| " << c.max_angle_deg
            << " deg, sigma0 " << s.sigma0 << " vs " << report.last_error << " ("
            << 100.0 * (s.sigma0 / report.last_error - 1.0) << " %), redundancy " << s.redundancy
            << ", " << s.iterations << " iterations\n";
  EXPECT_LT(c.max_position_m, 5e-5);
  EXPECT_LT(c.max_angle_deg, 0.001);
  EXPECT_NEAR(s.sigma0, report.last_error, 0.01 * report.last_error);
  EXPECT_EQ(s.redundancy, 3734);  // DBAT's: 4148 coordinates (+12 prior rows) - 414 (426) unknowns
  EXPECT_EQ(s.rejected.size(), 0u);
  return s;
}

TEST(SurveyPrague, FixedControlReproducesPhotoModeler) {
  if (PragueDir().empty()) GTEST_SKIP() << "external data folder absent (COLLINEAR_SHARED_DATA_DIR)";
  RunPrague("fixed", "");
}

TEST(SurveyPrague, WeightedControlReproducesPhotoModeler) {
  if (PragueDir().empty()) GTEST_SKIP() << "external data folder absent (COLLINEAR_SHARED_DATA_DIR)";
  RunPrague("weighted", "ctrlpts-weighted.txt");
}

// The LESS bundle adjustment reaches the same solution as the Ceres builder.
TEST(SurveyPrague, LessAndCeresAgree) {
  if (PragueDir().empty()) GTEST_SKIP() << "external data folder absent (COLLINEAR_SHARED_DATA_DIR)";
  for (const char* kind : {"fixed", "weighted"}) {
    const std::string control = std::string(kind) == "weighted" ? "ctrlpts-weighted.txt" : "";
    const SurveyResult ceres = RunPrague(kind, control, SurveySolver::kCeres);
    const SurveyResult less = RunPrague(kind, control, SurveySolver::kLess);
    double max_pos = 0.0, max_sigma_rel = 0.0, scale_m = 1.0;
    for (size_t i = 0; i < ceres.rig.cameras.size(); ++i) {
      max_pos = std::max(max_pos, (ceres.rig.cameras[i].center() - less.rig.cameras[i].center()).norm());
      scale_m = std::max(scale_m, ceres.rig.cameras[i].center().cwiseAbs().maxCoeff());
      for (int k = 0; k < kNumEop; ++k) {
        const double a = (*ceres.rig.cameras[i].eop_sigma())[k], b = (*less.rig.cameras[i].eop_sigma())[k];
        max_sigma_rel = std::max(max_sigma_rel, std::abs(a - b) / a);
      }
    }
    std::cout << kind << ": LESS vs Ceres max |dXYZ| " << max_pos << " m, max relative sigma difference "
              << max_sigma_rel << "\n";
    // The criterion, 1e-8 relative to the coordinates. Ceres runs on two threads and its
    // stopping point moves by about 1e-9 m from run to run, so an absolute 1e-9 m bound is flaky.
    EXPECT_LT(max_pos, 1e-8 * scale_m) << "scale " << scale_m << " m";
    EXPECT_LT(max_sigma_rel, 1e-6);
    EXPECT_NEAR(less.sigma0, ceres.sigma0, 1e-8 * ceres.sigma0);
    EXPECT_EQ(less.redundancy, ceres.redundancy);
  }
}

// Without initial EOP every camera is resected from the four control points first; the
// adjustment then reaches the same solution.
TEST(SurveyPrague, ResectionStartReachesTheSameSolution) {
  if (PragueDir().empty()) GTEST_SKIP() << "external data folder absent (COLLINEAR_SHARED_DATA_DIR)";
  const PhotoModelerImport im =
      ConvertPhotoModelerExport(ReadPhotoModelerExport(PragueDir() + "/fixed-no-orient-pmexport.txt"));
  SurveyOptions options;
  options.weight_model = WeightModel::kIsotropic;
  const SurveyResult from_rig = RunSurvey(InputFromImport(im), options);
  SurveyInput in = InputFromImport(im);
  in.has_eop.assign(in.rig.cameras.size(), false);
  for (Camera& c : in.rig.cameras) c.set_eop(Eop());
  const SurveyResult from_resection = RunSurvey(in, options);
  ASSERT_EQ(from_resection.resected.size(), 21u);
  EXPECT_TRUE(from_resection.resected[5]);
  for (size_t i = 0; i < 21; ++i) {
    EXPECT_LT((from_rig.rig.cameras[i].center() - from_resection.rig.cameras[i].center()).norm(), 1e-8);
    // The resection's start itself is within a few cm of PhotoModeler's solution.
    const Eop& start = from_resection.initial_eop[i];
    EXPECT_LT((Eigen::Vector3d(start[kEopXL], start[kEopYL], start[kEopZL]) -
               from_rig.rig.cameras[i].center()).norm(), 0.05);
  }
  EXPECT_NEAR(from_rig.sigma0, from_resection.sigma0, 1e-9);
}

}  // namespace
}  // namespace collinear
