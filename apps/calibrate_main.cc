// collinear calibrate: self-calibrating bundle adjustment of the dissertation's camera model
// (estimation/self_calibration.h), from images of a planar target (frontend/calibration_target.h)
// or from observation files of a 3D control field. Writes calib.yaml (IOP, sigmas, correlations,
// per-image and overall RMS `rms_px`), optionally OpenCV's camera_matrix / distortion_coefficients
// fitted to the model over the frame (--opencv_output), a residual plot and a report.
#include <gflags/gflags.h>
#include <glob.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iostream>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>

#include "apps/batch_progress.h"
#include "apps/common_flags.h"
#include "apps/mains.h"
#include "estimation/atomic_file.h"
#include "estimation/errors.h"
#include "estimation/observations_io.h"
#include "estimation/rig_io.h"
#include "estimation/self_calibration.h"
#include "estimation/survey.h"
#include "frontend/calibration_target.h"

DECLARE_int32(threads);         // bal_main.cc
DECLARE_int32(max_iterations);  // bal_main.cc
DEFINE_string(images, "", "calibrate: images of a planar target, a glob such as 'DIR/*.png'");
DEFINE_string(pattern, "chessboard", "calibrate: target pattern, chessboard or circles");
DEFINE_string(board,
              "9x6",
              "calibrate: inner corners (circles) COLSxROWS as OpenCV counts them, e.g. 9x6");
DEFINE_double(square, 0.0, "calibrate: square size (circle spacing) of the target, m; required");
DEFINE_double(pixel_size_mm,
              0.0,
              "calibrate --images: pixel size, mm; 0 = the frame's half-diagonal becomes 3 mm "
              "(well conditioned: rr of order 1..10 mm^2)");
DEFINE_double(corner_sigma_px,
              0.1,
              "calibrate --images: a priori sigma of a detected corner coordinate, pixels");
DEFINE_int32(min_images, 4, "calibrate --images: fewest images with the target found");
DEFINE_string(free_iop, "f,xo,yo,k1,k2,k3,p1,p2", "calibrate: IOP components estimated");
DEFINE_bool(share_iop,
            false,
            "calibrate --rig: one set of IOP for all cameras of the rig (one camera moved) "
            "instead of one per camera");
DEFINE_string(opencv_output,
              "",
              "calibrate: OpenCV FileStorage YAML with camera_matrix and distortion_coefficients "
              "fitted to the model over the frame");

namespace collinear {
namespace apps {
namespace {

std::vector<std::string> GlobImages(const std::string& pattern) {
  glob_t g;
  std::vector<std::string> out;
  if (::glob(pattern.c_str(), 0, nullptr, &g) == 0) {
    for (size_t i = 0; i < g.gl_pathc; ++i) out.emplace_back(g.gl_pathv[i]);
  }
  globfree(&g);
  std::sort(out.begin(), out.end());
  out.erase(std::remove_if(out.begin(), out.end(),
                           [](const std::string& p) { return std::filesystem::is_directory(p); }),
            out.end());
  return out;
}

SolveOptions SolveOptionsFromFlags() {
  SolveOptions s;
  s.num_threads = FLAGS_threads;
  s.max_iterations = FLAGS_max_iterations;
  if (!FLAGS_quiet) s.progress = StdoutProgress();
  std::string error;
  if (!s.Check(&error)) throw InputError("", 0, "flags", error);
  return s;
}

// All observations of all photos over one frame; each residual (corrected measured - model,
// photo frame) drawn from its measured pixel, exaggerated so that the RMS is 3% of the width.
void WriteResidualPlot(const std::string& path,
                       const Network& network,
                       const SelfCalibrationResult& result) {
  const Camera& cam0 = result.adjustment.network.photos.front();
  const int w = 960;
  const double s = double(w) / cam0.image_size().cols;
  const int h = static_cast<int>(std::lround(s * cam0.image_size().rows));
  const int header = 24;
  cv::Mat canvas(h + header, w, CV_8UC3, cv::Scalar(255, 255, 255));
  double ss = 0.0;
  for (const ObservationResidual& r : result.adjustment.residuals) {
    ss += (r.e_mm / cam0.pixel_size_mm()).squaredNorm();
  }
  const int n = std::max<int>(1, result.adjustment.residuals.size());
  const double rms = std::max(1e-12, std::sqrt(ss / n));
  const double ex = 0.03 * w / (rms * s);
  std::ostringstream label;
  label << "residuals x" << std::lround(ex) << ", rms " << cv::format("%.3f", result.rms_px)
        << " px, " << network.photos.size() << " photos";
  cv::putText(canvas, label.str(), cv::Point(6, 17), cv::FONT_HERSHEY_SIMPLEX, 0.5,
              cv::Scalar(0, 0, 0), 1, cv::LINE_AA);
  cv::rectangle(canvas, cv::Rect(0, header, w - 1, h - 1), cv::Scalar(160, 160, 160));
  for (const ObservationResidual& r : result.adjustment.residuals) {
    const NetworkObservation& o = network.observations[r.observation];
    const Camera& cam = result.adjustment.network.photos[o.photo];
    const PixelPoint px = cam.PhotoToPixel(o.measured);
    const cv::Point2d p(s * px.c, header + s * px.r);
    const Eigen::Vector2d e = r.e_mm / cam.pixel_size_mm();
    const cv::Point2d q = p + cv::Point2d(s * ex * e.x(), -s * ex * e.y());  // photo y is up
    cv::line(canvas, p, q, cv::Scalar(0, 0, 220), 1, cv::LINE_AA);
    cv::circle(canvas, p, 1, cv::Scalar(200, 80, 0), cv::FILLED, cv::LINE_AA);
  }
  std::vector<uchar> png;
  if (!cv::imencode(".png", canvas, png))
    throw InputError(path, 0, "--plot", "PNG encoding failed");
  WriteFileAtomic(path, std::string(png.begin(), png.end()));
}

// OpenCV's FileStorage YAML (%YAML:1.0) of the fitted models; one camera: plain keys, several:
// keys prefixed by the camera name.
std::string OpenCvYaml(const SelfCalibrationResult& result,
                       const std::vector<OpenCvModelFit>& fits) {
  cv::FileStorage fs(
      ".yml", cv::FileStorage::WRITE | cv::FileStorage::MEMORY | cv::FileStorage::FORMAT_YAML);
  fs.writeComment(
      "collinear calibrate: OpenCV's pinhole + (k1 k2 p1 p2 k3) model least-squares fitted to "
      "the photogrammetric model (Eq. 2.9, 2.16-2.18) over a grid of the whole frame; fit_rms_px "
      "and fit_max_px are the 2D disagreement of the two models, pixels");
  for (size_t b = 0; b < fits.size(); ++b) {
    const std::string pre = fits.size() == 1 ? "" : result.iop_blocks[b].name + "_";
    const OpenCvModelFit& f = fits[b];
    const Camera& cam = result.adjustment.network.photos[result.iop_blocks[b].photos.front()];
    cv::Mat k = (cv::Mat_<double>(3, 3) << f.fx, 0, f.cx, 0, f.fy, f.cy, 0, 0, 1);
    cv::Mat d = (cv::Mat_<double>(1, 5) << f.distortion[0], f.distortion[1], f.distortion[2],
                 f.distortion[3], f.distortion[4]);
    fs << pre + "image_width" << cam.image_size().cols;
    fs << pre + "image_height" << cam.image_size().rows;
    fs << pre + "camera_matrix" << k;
    fs << pre + "distortion_coefficients" << d;
    fs << pre + "fit_rms_px" << f.rms_px;
    fs << pre + "fit_max_px" << f.max_px;
    fs << pre + "fit_samples" << f.samples;
    fs << pre + "avg_reprojection_error" << result.iop_blocks[b].rms_px;
  }
  return fs.releaseAndGetString();
}

}  // namespace

int CalibrateMain() {
  const std::string output = RequiredFlag("output", FLAGS_output);
  const bool images_mode = !FLAGS_images.empty();
  if (images_mode == !FLAGS_rig.empty()) {
    throw InputError("", 0, "--images",
                     "give either --images (planar target) or --rig, --control and "
                     "--observations (3D control field)");
  }
  for (const std::string& p : {output, FLAGS_opencv_output, FLAGS_report, FLAGS_plot}) {
    if (!p.empty()) AtomicFile probe(p);  // fail fast on an unwritable output
  }
  SelfCalibrationOptions options;
  try {
    options.free_iop = IopMaskFromNames(FLAGS_free_iop);
  } catch (const InputError& e) {
    throw InputError("", 0, "--free_iop", e.what());
  }
  options.solve = SolveOptionsFromFlags();
  std::string error;
  if (!options.Check(&error)) throw InputError("", 0, "flags", error);

  Network network;
  CalibrationFileInfo info;
  if (images_mode) {
    TargetOptions target;
    target.pattern = TargetPatternFromName(FLAGS_pattern);
    ParseBoard(FLAGS_board, &target.cols, &target.rows);
    if (!(FLAGS_square > 0.0) || !std::isfinite(FLAGS_square)) {
      throw InputError("", 0, "--square", "the target's square size (m) is required, > 0");
    }
    target.square_m = FLAGS_square;
    if (!target.Check(&error)) throw InputError("", 0, "--board", error);
    if (!(FLAGS_corner_sigma_px > 0.0)) {
      throw InputError("", 0, "--corner_sigma_px", "must be positive");
    }
    if (FLAGS_pixel_size_mm < 0.0 || !std::isfinite(FLAGS_pixel_size_mm)) {
      throw InputError("", 0, "--pixel_size_mm", "must be positive (or 0 for the default)");
    }
    const std::vector<std::string> files = GlobImages(FLAGS_images);
    if (files.empty()) {
      throw InputError("", 0, "--images", "no file matches '" + FLAGS_images + "'");
    }
    std::vector<TargetDetection> found;
    for (const std::string& f : files) {
      TargetDetection d = DetectTarget(f, target);
      if (d.found && !found.empty() &&
          (d.size.cols != found.front().size.cols || d.size.rows != found.front().size.rows)) {
        d.found = false;
        d.reason = "image size " + std::to_string(d.size.cols) + "x" + std::to_string(d.size.rows) +
                   " differs from the first image's";
      }
      if (d.found) {
        found.push_back(d);
      } else {
        info.skipped.emplace_back(f, d.reason);
        if (!FLAGS_quiet) std::cout << "skipped " << f << ": " << d.reason << "\n";
      }
    }
    if (static_cast<int>(found.size()) < std::max(FLAGS_min_images, 1)) {
      throw InputError("", 0, "--images",
                       "the " + std::string(TargetPatternName(target.pattern)) + " " + FLAGS_board +
                           " was found in " + std::to_string(found.size()) + " of " +
                           std::to_string(files.size()) +
                           " images, fewer than --min_images=" + std::to_string(FLAGS_min_images));
    }
    const double ps =
        FLAGS_pixel_size_mm > 0.0 ? FLAGS_pixel_size_mm : DefaultPixelSizeMm(found.front().size);
    for (const TargetDetection& d : found) {
      info.photo_names.push_back(std::filesystem::path(d.path).filename().string());
    }
    double opencv_rms = 0.0;
    network = PlanarTargetNetwork(found, info.photo_names, target, ps, FLAGS_corner_sigma_px,
                                  &opencv_rms);
    if (!FLAGS_quiet) {
      std::cout << "target found in " << found.size() << " of " << files.size()
                << " images; OpenCV start rms " << opencv_rms << " px; pixel size " << ps
                << " mm\n";
    }
    info.mode = "images";
    info.camera_name = "camera";
    info.board = {std::string("pattern: ") + TargetPatternName(target.pattern),
                  "board: " + FLAGS_board, "square_m: " + std::to_string(target.square_m),
                  "corner_sigma_px: " + std::to_string(FLAGS_corner_sigma_px)};
  } else {
    const std::string control_path = RequiredFlag("control", FLAGS_control);
    const std::string observations_path = RequiredFlag("observations", FLAGS_observations);
    RigReadOptions rig_options;
    rig_options.require_eop = false;
    rig_options.require_image_geometry = true;
    const RigFile rig = ReadRigFile(FLAGS_rig, rig_options);
    SurveyInput input;
    input.rig = rig.rig;
    input.has_eop = rig.has_eop;
    input.control = ReadControlPoints(control_path);
    input.observations =
        ReadObservations(observations_path, rig.rig, ObservationOptionsFromFlags());
    input.observations_path = observations_path;
    SurveyOptions survey;
    survey.weight_model = WeightModelFromFlags();
    std::vector<bool> resected;
    int dropped = 0;
    network = BuildSurveyNetwork(input, survey, &resected, &dropped);
    network.photo_camera_group.assign(network.photos.size(), 0);
    for (size_t p = 0; p < network.photos.size(); ++p) {
      if (!FLAGS_share_iop) network.photo_camera_group[p] = static_cast<int>(p);
      info.photo_names.push_back(network.photos[p].name());
    }
    info.mode = "control field";
  }

  const SelfCalibrationResult result = RunSelfCalibration(network, options);
  std::vector<OpenCvModelFit> fits;
  if (!FLAGS_opencv_output.empty() || images_mode) {
    for (const CalibratedIop& b : result.iop_blocks) {
      fits.push_back(FitOpenCvModel(result.adjustment.network.photos[b.photos.front()]));
    }
  }
  info.opencv_fit = fits.size() == 1 ? &fits.front() : nullptr;
  const std::string yaml = CalibrationYaml(network, result, info);
  std::string report = CalibrationReport(network, result, info);
  for (size_t b = 0; b < fits.size() && fits.size() > 1; ++b) {
    report += result.iop_blocks[b].name + ": OpenCV model fit rms " +
              std::to_string(fits[b].rms_px) + " px, max " + std::to_string(fits[b].max_px) +
              " px\n";
  }
  // Everything is prepared before anything is written; each file atomically.
  WriteFileAtomic(output, yaml);
  if (!FLAGS_opencv_output.empty()) WriteFileAtomic(FLAGS_opencv_output, OpenCvYaml(result, fits));
  if (!FLAGS_plot.empty()) WriteResidualPlot(FLAGS_plot, network, result);
  if (!FLAGS_report.empty()) WriteFileAtomic(FLAGS_report, report);
  if (!FLAGS_quiet) std::cout << report;
  return 0;
}

}  // namespace apps
}  // namespace collinear
