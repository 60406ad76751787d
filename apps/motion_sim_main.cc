// collinear motion-sim: the simulation of Table 4.3 (Lee 2014, Section 4.3.2). A point moves on a
// straight line; its exact (or noisy) image motions in every camera of the rig that sees it give
// the 3D motion by the space intersection of motion, chained from the true start; the per-frame
// true and recovered positions and the motion and position errors (Figures 4.5, 4.6) go to a CSV.
#include <gflags/gflags.h>

#include <cmath>
#include <cstdio>
#include <iostream>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "apps/common_flags.h"
#include "apps/mains.h"
#include "estimation/atomic_file.h"
#include "estimation/errors.h"
#include "estimation/motion.h"
#include "estimation/rig_io.h"

DEFINE_string(from, "140,249,352", "start position X,Y,Z of frame 0, m");
DEFINE_string(to, "144,245.5,350.5", "position X,Y,Z of the last frame, m");
DEFINE_double(noise_px, 0.0, "standard deviation of each image-motion component, pixels");

namespace collinear {
namespace apps {
namespace {

// "X,Y,Z" -> three finite numbers; InputError naming the flag otherwise.
Eigen::Vector3d ParsePoint(const std::string& flag, const std::string& text) {
  std::vector<std::string> items;
  std::stringstream in(text);
  std::string item;
  while (std::getline(in, item, ',')) items.push_back(item);
  if (items.size() != 3 || text.empty() || text.back() == ',') {
    throw InputError("", 0, "--" + flag, "expected three numbers X,Y,Z, got '" + text + "'");
  }
  Eigen::Vector3d p;
  for (int k = 0; k < 3; ++k) {
    size_t used = 0;
    double v = 0.0;
    try {
      v = std::stod(items[k], &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (used == 0 || used != items[k].size() || !std::isfinite(v)) {
      throw InputError("", 0, "--" + flag, "'" + items[k] + "' is not a finite number");
    }
    p[k] = v;
  }
  return p;
}

// Figures 4.5 and 4.6 in one picture: log10 of the motion error (blue) and of the position
// error (red), in metres, against the frame number. Written atomically.
void WriteErrorPlot(const std::string& path, const std::vector<MotionSimFrame>& frames) {
  const int width = 960, height = 540, left = 80, right = 20, top = 40, bottom = 50;
  cv::Mat image(height, width, CV_8UC3, cv::Scalar(255, 255, 255));
  double lo = 0.0, hi = -30.0;
  for (const MotionSimFrame& f : frames) {
    for (double e : {f.motion_error_m, f.position_error_m}) {
      if (e <= 0.0) continue;
      lo = std::min(lo, std::log10(e));
      hi = std::max(hi, std::log10(e));
    }
  }
  lo = std::floor(lo);
  hi = std::max(std::ceil(hi), lo + 1.0);
  const double n = std::max<double>(1.0, frames.size() - 1);
  const auto to_px = [&](double frame, double error) {
    const double y = error > 0.0 ? std::log10(error) : lo;
    return cv::Point(static_cast<int>(left + (width - left - right) * frame / n),
                     static_cast<int>(top + (height - top - bottom) * (hi - y) / (hi - lo)));
  };
  for (double e = lo; e <= hi + 1e-9; e += 1.0) {
    const int y = to_px(0, std::pow(10.0, e)).y;
    cv::line(image, {left, y}, {width - right, y}, cv::Scalar(225, 225, 225));
    cv::putText(image, "1e" + std::to_string(static_cast<int>(e)), {8, y + 5},
                cv::FONT_HERSHEY_SIMPLEX, 0.45, cv::Scalar(0, 0, 0));
  }
  cv::rectangle(image, {left, top}, {width - right, height - bottom}, cv::Scalar(0, 0, 0));
  for (size_t k = 1; k + 1 < frames.size(); ++k) {
    cv::line(image, to_px(k, frames[k].motion_error_m), to_px(k + 1, frames[k + 1].motion_error_m),
             cv::Scalar(200, 80, 0), 1, cv::LINE_AA);
    cv::line(image, to_px(k, frames[k].position_error_m),
             to_px(k + 1, frames[k + 1].position_error_m), cv::Scalar(0, 0, 210), 1, cv::LINE_AA);
  }
  cv::putText(image, "3D motion error [m] (blue), position error [m] (red) vs frame", {left, 25},
              cv::FONT_HERSHEY_SIMPLEX, 0.55, cv::Scalar(0, 0, 0));
  cv::putText(image, "frame 0 .. " + std::to_string(frames.size() - 1), {left, height - 18},
              cv::FONT_HERSHEY_SIMPLEX, 0.5, cv::Scalar(0, 0, 0));
  std::vector<uchar> png;
  if (!cv::imencode(".png", image, png)) throw InputError(path, 0, "--plot", "cannot encode PNG");
  WriteFileAtomic(path, std::string(png.begin(), png.end()));
}

MotionSimOptions OptionsFromFlags() {
  MotionSimOptions options;
  options.from_m = ParsePoint("from", FLAGS_from);
  options.to_m = ParsePoint("to", FLAGS_to);
  // --frames is shared with other subcommands (0: the job's default, Table 4.3's 553).
  if (FLAGS_frames < 0 || FLAGS_frames > 100000000) {
    throw InputError("", 0, "frames", "--frames must be in 0..1e8");
  }
  options.frames = FLAGS_frames == 0 ? 553 : static_cast<int>(FLAGS_frames);
  options.noise_px = FLAGS_noise_px;
  options.seed = static_cast<uint32_t>(FLAGS_seed);
  std::string error;
  if (!options.Check(&error)) throw InputError("", 0, "", error);
  return options;
}

}  // namespace

int MotionSimMain() {
  if (FLAGS_rig.empty()) throw InputError("", 0, "--rig", "a rig file is required");
  if (FLAGS_output.empty()) throw InputError("", 0, "--output", "an output CSV path is required");
  const MotionSimOptions options = OptionsFromFlags();
  const Rig rig = ReadRig(FLAGS_rig);
  const std::vector<MotionSimFrame> frames = SimulateLineMotion(rig, options);

  AtomicFile out(FLAGS_output);
  out.stream() << "frame,X,Y,Z,X_est,Y_est,Z_est,motion_error_m,position_error_m\n";
  char line[512];
  double max_motion_error = 0.0, max_position_error = 0.0;
  for (const MotionSimFrame& f : frames) {
    std::snprintf(line, sizeof(line), "%d,%.12f,%.12f,%.12f,%.12f,%.12f,%.12f,%.6e,%.6e\n", f.frame,
                  f.position_true_m.x(), f.position_true_m.y(), f.position_true_m.z(),
                  f.position_est_m.x(), f.position_est_m.y(), f.position_est_m.z(),
                  f.motion_error_m, f.position_error_m);
    out.stream() << line;
    max_motion_error = std::max(max_motion_error, f.motion_error_m);
    max_position_error = std::max(max_position_error, f.position_error_m);
  }
  out.Commit();
  if (!FLAGS_plot.empty()) WriteErrorPlot(FLAGS_plot, frames);
  double travelled = (options.to_m - options.from_m).norm();
  std::printf(
      "motion-sim: %d frames, %zu cameras, %.4f m travelled, image-motion noise %g px\n"
      "  largest 3D motion error   %.3e m\n"
      "  largest position error    %.3e m (last frame %.3e m)\n"
      "  written %s%s%s\n",
      options.frames, rig.cameras.size(), travelled, options.noise_px, max_motion_error,
      max_position_error, frames.back().position_error_m, FLAGS_output.c_str(),
      FLAGS_plot.empty() ? "" : " and ", FLAGS_plot.c_str());
  return 0;
}

}  // namespace apps
}  // namespace collinear
