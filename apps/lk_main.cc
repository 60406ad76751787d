// collinear lk: the tracker's own pyramidal Lucas-Kanade (frontend/lucas_kanade.h) on any two
// images, for users checking their imagery. Points in: CSV with header id,c,r (pixels, pixel
// centres at integers); out: id,c,r,status,error (status 1 when tracked; c, r the tracked
// position, or the last estimate with status 0; error the mean absolute grey-level difference of
// the windows, empty with status 0).
#include <gflags/gflags.h>

#include <cstdio>
#include <iostream>
#include <opencv2/imgproc.hpp>
#include <string>
#include <vector>

#include "apps/mains.h"
#include "estimation/atomic_file.h"
#include "estimation/csv.h"
#include "estimation/errors.h"
#include "frontend/image_io.h"
#include "frontend/lucas_kanade.h"

DEFINE_string(prev, "", "lk: the first image (8-bit grey or colour)");
DEFINE_string(next, "", "lk: the second image, same size");
DEFINE_string(points, "", "lk: CSV of points in --prev, header id,c,r (pixels)");
// The shared output flag is defined once, in apps/common_flags.cc.
DECLARE_string(output);
DEFINE_int32(window, 21, "lk: side of the square integration window, pixels (odd)");
DEFINE_int32(levels, 3, "lk: highest pyramid level, as OpenCV's maxLevel (0: no pyramid)");
DEFINE_int32(iterations, 30, "lk: Newton iterations per pyramid level at most");
DEFINE_double(epsilon_px, 0.01, "lk: stop iterating when the step is at most this, pixels");
DEFINE_double(min_eigenvalue,
              0.1,
              "lk: smallest minimum eigenvalue of the gradient matrix per window pixel, "
              "(grey levels/pixel)^2; below it a point is untrackable");
DEFINE_string(gradient, "scharr", "lk: gradient operator, scharr or central (Eq. 2.33)");
// Sub-pixel interpolation, bilinear or catmull_rom: DEFINEd in apps/compare_trackers_main.cc.
DECLARE_string(lk_interpolation);

namespace collinear {
namespace apps {
namespace {

LucasKanadeOptions OptionsFromFlags() {
  LucasKanadeOptions options;
  options.window_size = FLAGS_window;
  options.max_level = FLAGS_levels;
  options.max_iterations = FLAGS_iterations;
  options.epsilon_px = FLAGS_epsilon_px;
  options.min_eigenvalue = FLAGS_min_eigenvalue;
  options.gradient = LkGradientFromName(FLAGS_gradient);
  try {
    options.interpolation = LkInterpolationFromName(FLAGS_lk_interpolation);
  } catch (const InputError&) {
    throw InputError("", 0, "--lk_interpolation",
                     "bilinear, catmull_rom or lagrange6, got '" + FLAGS_lk_interpolation + "'");
  }
  std::string error;
  if (!options.Check(&error)) {
    // Name the flag, not the options field.
    const std::string field = error.substr(0, error.find(' '));
    const std::string flag = field == "window_size"      ? "--window"
                             : field == "max_level"      ? "--levels"
                             : field == "max_iterations" ? "--iterations"
                                                         : "--" + field;
    throw InputError("", 0, flag, error);
  }
  return options;
}

cv::Mat ReadGrey(const std::string& path, const std::string& flag) {
  if (path.empty()) throw InputError("", 0, flag, "required");
  cv::Mat image = ReadImage(path);
  if (image.depth() != CV_8U) throw InputError(path, 0, "", "8-bit images only");
  if (image.channels() == 3) cv::cvtColor(image, image, cv::COLOR_BGR2GRAY);
  if (image.channels() == 4) cv::cvtColor(image, image, cv::COLOR_BGRA2GRAY);
  if (image.channels() != 1) throw InputError(path, 0, "", "grey, BGR or BGRA images only");
  return image;
}

}  // namespace

int LkMain() {
  const LucasKanadeOptions options = OptionsFromFlags();
  if (FLAGS_output.empty()) throw InputError("", 0, "--output", "required");
  if (FLAGS_points.empty()) throw InputError("", 0, "--points", "required");
  const cv::Mat prev = ReadGrey(FLAGS_prev, "--prev");
  const cv::Mat next = ReadGrey(FLAGS_next, "--next");
  if (prev.size() != next.size()) {
    throw InputError(FLAGS_next, 0, "",
                     "size " + std::to_string(next.cols) + " x " + std::to_string(next.rows) +
                         " differs from " + FLAGS_prev + " (" + std::to_string(prev.cols) + " x " +
                         std::to_string(prev.rows) + ")");
  }
  CsvReader reader(FLAGS_points);
  reader.RequireColumns({"id", "c", "r"});
  std::vector<std::string> ids;
  std::vector<PixelPoint> points;
  while (reader.NextRow()) {
    ids.push_back(reader.GetString("id"));
    points.push_back({reader.GetDouble("c"), reader.GetDouble("r")});
  }
  const std::vector<LkTrack> tracks = TrackLucasKanade(prev, next, points, options);
  AtomicFile out(FLAGS_output);
  out.stream() << "id,c,r,status,error\n";
  int tracked = 0;
  char line[128];
  for (size_t i = 0; i < tracks.size(); ++i) {
    const LkTrack& t = tracks[i];
    if (t.tracked) {
      std::snprintf(line, sizeof(line), ",%.4f,%.4f,1,%.3f\n", t.point.c, t.point.r, t.error);
      ++tracked;
    } else {
      std::snprintf(line, sizeof(line), ",%.4f,%.4f,0,\n", t.point.c, t.point.r);
    }
    out.stream() << ids[i] << line;
  }
  out.Commit();
  std::cout << "collinear lk: tracked " << tracked << " of " << tracks.size() << " points -> "
            << FLAGS_output << "\n";
  return 0;
}

}  // namespace apps
}  // namespace collinear
