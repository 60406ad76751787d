#include "estimation/photomodeler.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include <gtest/gtest.h>

#include "estimation/camera_model.h"
#include "estimation/errors.h"
#include "estimation/observations_io.h"
#include "estimation/rig_io.h"
#include "tests/test_support.h"

namespace collinear {
namespace {

constexpr double kPi = 3.14159265358979323846;

std::string PragueDir() {
  const std::string dir = testing::SharedDataDir();
  return dir.empty() ? "" : dir + "/photomodeler/prague2016-cam";
}

#define REQUIRE_PRAGUE()                                                                     \
  if (PragueDir().empty()) GTEST_SKIP() << "external data folder absent (COLLINEAR_SHARED_DATA_DIR)"

std::vector<std::string> ReadLines(const std::string& path) {
  std::ifstream in(path);
  std::vector<std::string> lines;
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  return lines;
}

std::string WriteLines(const std::vector<std::string>& lines) {
  const std::string path = testing::MakeTempDir("pm_test") + "/bad-pmexport.txt";
  std::ofstream out(path);
  for (const std::string& l : lines) out << l << "\n";
  return path;
}

// Residual RMS (px) of every marked point of an export at PhotoModeler's published solution (EOP
// of the report, object points of the export), through one candidate conversion.
struct Candidate {
  bool yo_from_bottom = false;   // yo = yp - (H/2) PS instead of (H/2) PS - yp
  bool p2_flipped = false;       // p2 = -P2 (decentering in the y-down frame)
  bool correction_subtracted = false;  // ideal = measured - correction
  double kappa_add_deg = 0.0;    // kappa + 180 (camera y down)
  double pixel_shift = 0.0;      // marked (c, r) + shift
};

double RmsAtPublishedSolution(const PhotoModelerExport& pm, const PmReport& report,
                              const Candidate& cand, double* sum_squares_px2 = nullptr) {
  std::map<int, Eigen::Vector3d> points;
  for (const PmPoint& p : pm.object) points[p.id] = p.xyz;
  double ps = 0.0;
  Iop iop = IopFromPhotoModeler(pm.default_camera, pm.image_size, &ps);
  if (cand.yo_from_bottom) iop[kIopYo] = -iop[kIopYo];
  if (cand.p2_flipped) iop[kIopP2] = -iop[kIopP2];
  if (cand.correction_subtracted) {
    for (int k = kIopK1; k <= kIopP2; ++k) iop[k] = -iop[k];
  }
  double ss = 0.0;
  for (const PmMark& m : pm.marks) {
    const PmReportPhoto& r = report.photos.at(m.photo);
    const std::array<double, 6> outer = {r.x, r.y, r.z, r.kappa_deg + cand.kappa_add_deg,
                                         r.phi_deg, r.omega_deg};
    const Camera camera("c", iop, EopFromPhotoModeler(outer), pm.image_size, ps);
    const PhotoPoint measured =
        camera.PixelToPhoto({m.x_px + cand.pixel_shift, m.y_px + cand.pixel_shift});
    const PhotoPoint ideal = camera.CorrectPhoto(measured);
    double xy[2];
    const Eigen::Vector3d& X = points.at(m.point);
    if (!ProjectIdeal(iop.data(), camera.eop().data(), X.data(), xy)) return 1e9;
    const double ex = (ideal.x - xy[0]) / ps, ey = (ideal.y - xy[1]) / ps;
    ss += ex * ex + ey * ey;
  }
  if (sum_squares_px2) *sum_squares_px2 = ss;
  return std::sqrt(ss / pm.marks.size());
}

TEST(PhotoModelerExport, ReadsPragueFixed) {
  REQUIRE_PRAGUE();
  const PhotoModelerExport pm = ReadPhotoModelerExport(PragueDir() + "/fixed-no-orient-pmexport.txt");
  EXPECT_EQ(pm.title, "Bundle Soln PhotoModeler Calibration Project");
  EXPECT_EQ(pm.max_iterations, 20);
  EXPECT_EQ(pm.image_size.cols, 2272);
  EXPECT_EQ(pm.image_size.rows, 1704);
  ASSERT_EQ(pm.photos.size(), 21u);
  EXPECT_EQ(pm.photos[0].image_path, "data/prague2016/cam/images/P8250021.JPG");
  EXPECT_DOUBLE_EQ(pm.photos[0].outer[0], -0.045);
  EXPECT_DOUBLE_EQ(pm.photos[0].outer[3], -179.839);  // kappa
  EXPECT_DOUBLE_EQ(pm.photos[0].outer[5], -39.434);   // omega
  EXPECT_DOUBLE_EQ(pm.default_camera[0], 7.4693);
  EXPECT_DOUBLE_EQ(pm.default_camera[5], 4.981e-3);
  EXPECT_DOUBLE_EQ(pm.photos[20].inner[0], 7.469);
  ASSERT_EQ(pm.control.size(), 4u);
  EXPECT_LT(pm.control[0].sigma.maxCoeff(), 0.0);  // fixed
  EXPECT_EQ(pm.object.size(), 100u);
  ASSERT_EQ(pm.marks.size(), 2074u);
  EXPECT_EQ(pm.marks[0].photo, 0);
  EXPECT_EQ(pm.marks[0].point, 2);
  EXPECT_DOUBLE_EQ(pm.marks[0].x_px, 1429.1871);
  EXPECT_DOUBLE_EQ(pm.marks[0].sx_px, 0.1);
}

TEST(PhotoModelerConversion, IopAndEopFormulas) {
  const PmCamera inner = {7.4693, 3.6178, 2.6087, 7.2532, 5.4399, 4.981e-3, -9.814e-5, 0, -6.587e-5, -2.806e-5};
  double ps = 0.0;
  const Iop iop = IopFromPhotoModeler(inner, {2272, 1704}, &ps);
  EXPECT_DOUBLE_EQ(ps, 7.2532 / 2272);
  EXPECT_NEAR(iop.xo(), 3.6178 - 7.2532 / 2, 1e-15);
  EXPECT_NEAR(iop.yo(), 5.4399 / 2 - 2.6087, 1e-15);
  EXPECT_DOUBLE_EQ(iop[kIopK1], 4.981e-3);
  EXPECT_DOUBLE_EQ(iop[kIopP2], -2.806e-5);
  EXPECT_EQ(iop[kIopP3], 0.0);
  const Eop eop = EopFromPhotoModeler({1, 2, 3, 90, -45, 30});
  EXPECT_NEAR(eop.kappa(), kPi / 2, 1e-15);
  EXPECT_NEAR(eop.phi(), -kPi / 4, 1e-15);
  EXPECT_NEAR(eop.omega(), kPi / 6, 1e-15);
  EXPECT_EQ(eop[kEopZL], 3.0);
  double o, p, k;
  EopToPhotoModelerDegrees(eop, &o, &p, &k);
  EXPECT_NEAR(o, 30, 1e-12);
  EXPECT_NEAR(k, 90, 1e-12);
  // Non-square pixels and a missing image size are refused.
  PmCamera skew = inner;
  skew[4] = 5.5;
  EXPECT_THROW(IopFromPhotoModeler(skew, {2272, 1704}, &ps), InputError);
  EXPECT_THROW(IopFromPhotoModeler(inner, {0, 0}, &ps), InputError);
}

// The evidence for the conversion: at PhotoModeler's own published solution the documented
// convention leaves 0.24 px RMS (DBAT reports 0.239 px for fixed, PhotoModeler 0.229 px over its
// own residual definition), and the sigma0 it implies is PhotoModeler's Last Error; every
// alternative is far worse.
TEST(PhotoModelerConversion, ResidualsAtPublishedSolutionSelectTheConvention) {
  REQUIRE_PRAGUE();
  for (const std::string kind : {"fixed", "weighted"}) {
    SCOPED_TRACE(kind);
    const PhotoModelerExport pm =
        ReadPhotoModelerExport(PragueDir() + "/" + kind + "-no-orient-pmexport.txt");
    const PmReport report = ReadPhotoModelerReport(PragueDir() + "/" + kind + "-no-orient-pmreport.txt");
    ASSERT_EQ(report.photos.size(), 21u);
    double ss = 0.0;
    const double rms = RmsAtPublishedSolution(pm, report, {}, &ss);
    EXPECT_GT(rms, 0.20);
    EXPECT_LT(rms, 0.25);
    // sigma0 against the 0.1 px marking precision with DBAT's redundancy 3734 (4148 coordinates,
    // 126 EOP, 288 object point coordinates) for fixed control; weighted adds 12 prior rows and 12
    // unknowns. The residuals of the control priors (sub-mm) are left out, so this is a lower
    // bound for weighted.
    const double sigma0 = std::sqrt(ss / (0.1 * 0.1) / 3734.0);
    if (kind == "fixed") {
      EXPECT_NEAR(sigma0, report.last_error, 0.01 * report.last_error);
    }
    std::cout << kind << ": RMS " << rms << " px, sigma0 " << sigma0 << " (PhotoModeler "
              << report.last_error << ")\n";
    Candidate c;
    c.yo_from_bottom = true;
    EXPECT_GT(RmsAtPublishedSolution(pm, report, c), 10.0);
    c = {};
    c.p2_flipped = true;
    EXPECT_GT(RmsAtPublishedSolution(pm, report, c), 1.25 * rms);
    c = {};
    c.correction_subtracted = true;
    EXPECT_GT(RmsAtPublishedSolution(pm, report, c), 10.0);
    c = {};
    c.kappa_add_deg = 180.0;
    EXPECT_GT(RmsAtPublishedSolution(pm, report, c), 100.0);
    c = {};
    c.pixel_shift = 0.5;
    EXPECT_GT(RmsAtPublishedSolution(pm, report, c), 2.5 * rms);
    c.pixel_shift = -0.5;
    EXPECT_GT(RmsAtPublishedSolution(pm, report, c), 2.5 * rms);
  }
}

TEST(PhotoModelerReport, ReadsPublishedValues) {
  REQUIRE_PRAGUE();
  const PmReport r = ReadPhotoModelerReport(PragueDir() + "/fixed-no-orient-pmreport.txt");
  EXPECT_DOUBLE_EQ(r.last_error, 1.778);
  EXPECT_DOUBLE_EQ(r.overall_rms_px, 0.229);
  ASSERT_EQ(r.photos.size(), 21u);
  EXPECT_EQ(r.photos[0].name, "P8250021");
  EXPECT_DOUBLE_EQ(r.photos[0].omega_deg, -39.433758);
  EXPECT_DOUBLE_EQ(r.photos[0].kappa_deg, -179.839441);
  EXPECT_DOUBLE_EQ(r.photos[0].z, 1.469731);
  EXPECT_DOUBLE_EQ(r.photos[0].sigma_x, 1.7e-4);
  EXPECT_DOUBLE_EQ(r.photos[11].omega_deg, 24.647550);
  EXPECT_DOUBLE_EQ(r.photos[20].sigma_omega_deg, r.photos[20].sigma_omega_deg);
  const PmReport w = ReadPhotoModelerReport(PragueDir() + "/weighted-no-orient-pmreport.txt");
  EXPECT_DOUBLE_EQ(w.last_error, 1.609);
}

TEST(PhotoModelerImport, ConvertsPragueAndRoundTripsThroughTheProjectFiles) {
  REQUIRE_PRAGUE();
  const PhotoModelerExport pm = ReadPhotoModelerExport(PragueDir() + "/fixed-no-orient-pmexport.txt");
  const PhotoModelerImport im = ConvertPhotoModelerExport(pm);
  ASSERT_EQ(im.rig.cameras.size(), 21u);
  EXPECT_EQ(im.rig.cameras[0].name(), "P8250021");
  EXPECT_EQ(im.rig.cameras[20].name(), "P8250041");
  // Every photo uses the default camera (its rounded line agrees), with the default's digits.
  EXPECT_DOUBLE_EQ(im.rig.cameras[7].iop().f(), 7.4693);
  EXPECT_EQ(im.observations.size(), 2074u);
  EXPECT_EQ(im.object_points.size(), 96u);
  ASSERT_EQ(im.control.size(), 4u);
  EXPECT_FALSE(im.control[0].sigma_m.has_value());
  const std::string dir = testing::MakeTempDir("pm_import") + "/out";
  WritePhotoModelerImport(im, dir);
  RigReadOptions ro;
  const RigFile rig = ReadRigFile(dir + "/rig.yaml", ro);
  ASSERT_EQ(rig.rig.cameras.size(), 21u);
  EXPECT_NEAR(rig.rig.cameras[3].eop().omega(), -28.562 * kPi / 180, 1e-12);
  EXPECT_NEAR(rig.rig.cameras[3].iop().yo(), 5.4399 / 2 - 2.6087, 1e-12);
  const std::vector<Observation> obs = ReadObservations(dir + "/observations.csv", rig.rig);
  ASSERT_EQ(obs.size(), 2074u);
  for (size_t i = 0; i < obs.size(); i += 97) {
    const PixelPoint px = rig.rig.cameras[obs[i].camera].PhotoToPixel(obs[i].measured);
    EXPECT_NEAR(px.c, pm.marks[i].x_px, 1e-8);
    EXPECT_NEAR(px.r, pm.marks[i].y_px, 1e-8);
    EXPECT_NEAR(obs[i].sigma_mm, 0.1 * rig.rig.cameras[0].pixel_size_mm(), 1e-12);
  }
  const std::vector<ControlPoint> control = ReadControlPoints(dir + "/control.csv");
  ASSERT_EQ(control.size(), 4u);
  EXPECT_EQ(control[0].name, "1001");
  EXPECT_EQ(control[0].xyz, Eigen::Vector3d(-0.5, 0.5, 0.0));
}

TEST(PhotoModelerImport, WeightedControlFromAControlFileIsMovedIntoTheExportFrame) {
  REQUIRE_PRAGUE();
  const PhotoModelerExport pm =
      ReadPhotoModelerExport(PragueDir() + "/weighted-no-orient-pmexport.txt");
  // Without a control file: the export's (a posteriori) values and sigmas, weighted.
  const PhotoModelerImport plain = ConvertPhotoModelerExport(pm);
  ASSERT_TRUE(plain.control[0].sigma_m.has_value());
  EXPECT_DOUBLE_EQ(plain.control[0].sigma_m->x(), 0.001139);
  PhotoModelerImportOptions options;
  options.control_path = PragueDir() + "/ctrlpts-weighted.txt";
  const PhotoModelerImport im = ConvertPhotoModelerExport(pm, options);
  // ctrlpts lists (0..1, 0..1, 0); the export's frame has them at +-0.5: offset -0.5, -0.5, 0 up
  // to the a posteriori shifts (sub-mm), averaged.
  EXPECT_NEAR(im.control_offset_m.x(), -0.5, 1e-4);
  EXPECT_NEAR(im.control_offset_m.y(), -0.5, 1e-4);
  EXPECT_NEAR(im.control_offset_m.z(), 0.0, 1e-4);
  ASSERT_EQ(im.control.size(), 4u);
  for (const ControlPoint& c : im.control) {
    ASSERT_TRUE(c.sigma_m.has_value());
    EXPECT_EQ(*c.sigma_m, Eigen::Vector3d(0.001, 0.001, 0.001));
    EXPECT_NEAR(std::abs(c.xyz.x()), 0.5, 1e-4);
    EXPECT_NEAR(std::abs(c.xyz.y()), 0.5, 1e-4);
  }
  // A control file in another frame than a translation is refused.
  const std::string dir = testing::MakeTempDir("pm_ctrl");
  std::ofstream(dir + "/ctrl.txt") << "1001, CP1, 0, 1, 0\n1002, CP2, 1, 1, 0\n1003, CP3, 0, 0, 0\n"
                                      "1004, CP4, 2, 0, 0\n";
  options.control_path = dir + "/ctrl.txt";
  EXPECT_THROW(ConvertPhotoModelerExport(pm, options), InputError);
  std::ofstream(dir + "/ctrl2.txt") << "1001, CP1, 0, 1, 0\n";
  options.control_path = dir + "/ctrl2.txt";
  EXPECT_THROW(ConvertPhotoModelerExport(pm, options), InputError);
}

// Expects the reader to throw at `line` with `needle` in the message.
void ExpectBadExport(const std::vector<std::string>& lines, int line, const std::string& needle) {
  const std::string path = WriteLines(lines);
  try {
    ReadPhotoModelerExport(path);
    ADD_FAILURE() << "no error; expected line " << line << ": " << needle;
  } catch (const InputError& e) {
    EXPECT_EQ(e.line(), line) << e.what();
    EXPECT_EQ(e.file(), path);
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

TEST(PhotoModelerExport, BadInputNamesTheLine) {
  REQUIRE_PRAGUE();
  const std::vector<std::string> ok = ReadLines(PragueDir() + "/fixed-no-orient-pmexport.txt");
  ASSERT_GT(ok.size(), 300u);
  // Truncated inside the header, inside a photo block, in the object points.
  ExpectBadExport({ok.begin(), ok.begin() + 3}, 3, "truncated");
  ExpectBadExport({ok.begin(), ok.begin() + 40}, 40, "truncated");
  ExpectBadExport({ok.begin(), ok.begin() + 200}, 200, "truncated");
  // Malformed: a non-number, a NaN, a missing field, a photo out of sequence, a mark of an
  // unknown point and of an unknown photo.
  auto l = ok;
  l[6] = "   0   -0.045    1.294    abc -179.839   -1.178  -39.434";
  ExpectBadExport(l, 7, "not a finite number");
  l = ok;
  l[3] = " 7.4693  nan  2.6087 7.25320 5.43990 4.981e-3 -9.814e-5 0 -6.587e-5 -2.806e-5";
  ExpectBadExport(l, 4, "not a finite number");
  l = ok;
  l[6] = "   0   -0.045    1.294   -179.839   -1.178  -39.434";
  ExpectBadExport(l, 7, "expected 7 fields");
  l = ok;
  l[11] = "   5 data/prague2016/cam/images/P8250022.JPG";
  ExpectBadExport(l, 12, "was expected");
  l = ok;
  // The first marked point (features and their photos follow the marks in the file).
  int mark = 0;
  while (mark < static_cast<int>(ok.size()) && ok[mark].find("1429.1871") == std::string::npos) ++mark;
  ASSERT_LT(mark, static_cast<int>(ok.size()));
  l[mark] = "  20  5000 1.0 2.0 0.10000 0.10000";
  ExpectBadExport(l, mark + 1, "neither a control nor an object point");
  l = ok;
  l[mark] = "  99  2 1.0 2.0 0.10000 0.10000";
  ExpectBadExport(l, mark + 1, "does not exist");
  try {
    ReadPhotoModelerExport("/nonexistent/x-pmexport.txt");
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/x-pmexport.txt"), std::string::npos);
  }
}

// The subcommand end to end: files written, and for a bad export exit status 2, the line in the
// message and no output file.
TEST(PhotoModelerImport, SubcommandWritesFilesOrNothing) {
  REQUIRE_PRAGUE();
  const std::string dir = testing::MakeTempDir("pm_app");
  std::string out;
  const int ok = testing::RunCommand(testing::CollinearBinary() +
                                         " import-photomodeler --input=" + PragueDir() +
                                         "/fixed-no-orient-pmexport.txt --output_dir=" + dir + "/ok",
                                     &out);
  EXPECT_EQ(ok, 0) << out;
  for (const char* f : {"rig.yaml", "observations.csv", "control.csv"}) {
    EXPECT_TRUE(std::filesystem::exists(dir + "/ok/" + f)) << f;
  }
  std::vector<std::string> lines = ReadLines(PragueDir() + "/fixed-no-orient-pmexport.txt");
  lines.resize(150);
  const std::string bad = WriteLines(lines);
  const int status = testing::RunCommand(testing::CollinearBinary() + " import-photomodeler --input=" +
                                             bad + " --output_dir=" + dir + "/bad",
                                         &out);
  EXPECT_EQ(status, 2) << out;
  EXPECT_NE(out.find(":150:"), std::string::npos) << out;
  EXPECT_FALSE(std::filesystem::exists(dir + "/bad/rig.yaml"));
  EXPECT_FALSE(std::filesystem::exists(dir + "/bad/observations.csv"));
}

}  // namespace
}  // namespace collinear
