// collinear survey: EOP of installed cameras from surveyed control points (and tie points) by a
// bundle adjustment with the IOP held (estimation/survey.h): the output rig with eop, eop_sigma,
// sigma0 and the rejected observations, a Table 3.2-shaped report, an optional residual plot.
#include <gflags/gflags.h>

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <iostream>
#include <sstream>

#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include "apps/batch_progress.h"
#include "apps/common_flags.h"
#include "apps/mains.h"
#include "estimation/atomic_file.h"
#include "estimation/errors.h"
#include "estimation/observations_io.h"
#include "estimation/rig_io.h"
#include "estimation/survey.h"

DECLARE_int32(threads);         // bal_main.cc
DECLARE_int32(max_iterations);  // bal_main.cc
DEFINE_string(robust, "none", "robust loss during the solve: none, huber, cauchy or tukey");
DEFINE_bool(snooping, false,
            "Baarda's data snooping after the solve: reject the worst observation above the "
            "critical value, re-solve, repeat");
DEFINE_double(critical_value, 3.29, "data snooping's critical value, in sigmas");

namespace collinear {
namespace apps {
namespace {

SurveyOptions OptionsFromFlags() {
  SurveyOptions options;
  // --solver is shared with intersect/resect, whose default is less; the survey's is ceres.
  gflags::CommandLineFlagInfo solver_flag;
  gflags::GetCommandLineFlagInfo("solver", &solver_flag);
  try {
    options.solver = solver_flag.is_default ? SurveySolver::kCeres : SurveySolverFromName(FLAGS_solver);
    options.loss = LossKindFromName(FLAGS_robust);
    options.weight_model = WeightModelFromName(FLAGS_weight_model);
  } catch (const InputError& e) {
    throw InputError("", 0, "flags", e.what());
  }
  options.snooping = FLAGS_snooping;
  options.snooping_options.critical_value = FLAGS_critical_value;
  options.num_threads = FLAGS_threads;
  options.max_iterations = FLAGS_max_iterations;
  if (!FLAGS_quiet) options.progress = StdoutProgress();
  std::string error;
  if (!options.Check(&error)) throw InputError("", 0, "flags", error);
  return options;
}

// One tile per photo: the frame scaled to `tile_w`, each observation a dot, its residual a line
// exaggerated so that the RMS residual is 3% of the tile width.
void WriteResidualPlot(const std::string& path, const SurveyResult& result) {
  const int n = static_cast<int>(result.rig.cameras.size());
  const int cols = std::min(n, 4);
  const int rows = (n + cols - 1) / cols;
  const int tile_w = 480;
  int tile_h = 360;
  for (const Camera& c : result.rig.cameras) {
    if (c.has_image_geometry()) {
      tile_h = static_cast<int>(std::lround(tile_w * double(c.image_size().rows) / c.image_size().cols));
      break;
    }
  }
  double ss = 0.0;
  for (const SurveyResidual& r : result.residuals) ss += r.e_px.squaredNorm();
  const double rms = result.residuals.empty() ? 1.0 : std::sqrt(ss / result.residuals.size());
  const int header = 22;
  cv::Mat canvas(rows * (tile_h + header), cols * tile_w, CV_8UC3, cv::Scalar(255, 255, 255));
  for (int i = 0; i < n; ++i) {
    const Camera& cam = result.rig.cameras[i];
    const int x0 = (i % cols) * tile_w, y0 = (i / cols) * (tile_h + header) + header;
    cv::rectangle(canvas, cv::Rect(x0 + 1, y0, tile_w - 2, tile_h - 1), cv::Scalar(160, 160, 160));
    if (!cam.has_image_geometry()) continue;
    const double s = double(tile_w) / cam.image_size().cols;  // tile px per image px
    const double exaggeration = 0.03 * tile_w / (rms * s);
    std::ostringstream label;
    label << cam.name() << "  (residuals x" << std::lround(exaggeration) << ")";
    cv::putText(canvas, label.str(), cv::Point(x0 + 4, y0 - 6), cv::FONT_HERSHEY_SIMPLEX, 0.45,
                cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
    for (const SurveyResidual& r : result.residuals) {
      if (r.camera != cam.name()) continue;
      const cv::Point2d p(x0 + s * r.measured_px.x(), y0 + s * r.measured_px.y());
      // e_px is in the photo frame (y up); the image's rows go down.
      const cv::Point2d q = p + cv::Point2d(s * exaggeration * r.e_px.x(), -s * exaggeration * r.e_px.y());
      cv::line(canvas, p, q, cv::Scalar(0, 0, 220), 1, cv::LINE_AA);
      cv::circle(canvas, p, 2, cv::Scalar(200, 80, 0), cv::FILLED, cv::LINE_AA);
    }
  }
  std::vector<uchar> png;
  if (!cv::imencode(".png", canvas, png)) throw InputError(path, 0, "--plot", "PNG encoding failed");
  WriteFileAtomic(path, std::string(png.begin(), png.end()));
}

}  // namespace

int SurveyMain() {
  const std::string rig_path = RequiredFlag("rig", FLAGS_rig);
  const std::string control_path = RequiredFlag("control", FLAGS_control);
  const std::string observations_path = RequiredFlag("observations", FLAGS_observations);
  const std::string output = RequiredFlag("output", FLAGS_output);
  const SurveyOptions options = OptionsFromFlags();
  // Every output folder is checked before the solve, so that a bad path fails fast.
  for (const std::string& p : {output, FLAGS_report, FLAGS_plot}) {
    if (!p.empty()) AtomicFile probe(p);
  }

  RigReadOptions rig_options;
  rig_options.require_eop = false;
  const RigFile rig = ReadRigFile(rig_path, rig_options);
  SurveyInput input;
  input.rig = rig.rig;
  input.has_eop = rig.has_eop;
  input.control = ReadControlPoints(control_path);
  input.observations = ReadObservations(observations_path, rig.rig, ObservationOptionsFromFlags());
  input.observations_path = observations_path;

  const SurveyResult result = RunSurvey(input, options);
  const std::string report = SurveyReport(result);
  // All outputs are prepared before any is written; each is written atomically.
  WriteSurveyRig(output, result);
  if (!FLAGS_report.empty()) WriteFileAtomic(FLAGS_report, report);
  if (!FLAGS_plot.empty()) WriteResidualPlot(FLAGS_plot, result);
  if (!FLAGS_quiet) std::cout << report;
  return 0;
}

}  // namespace apps
}  // namespace collinear
