// collinear render: datasets of the synthetic world (issue 4 §3) and calibration imagery.
#include <gflags/gflags.h>

#include <iostream>

#include "apps/common_flags.h"
#include "apps/mains.h"
#include "estimation/errors.h"
#include "frontend/dataset.h"

DEFINE_string(scene, "configs/scenes/room.yaml",
              "scene YAML (configs/scenes/*.yaml), or 'calib' for calibration imagery of a "
              "planar target seen by --camera of --rig");
DEFINE_string(trajectory, "random_walk", "random_walk, mockup, tip_cone, line or book");
DEFINE_string(format, "Mono8", "pixel format of the images: Mono8, RGB8 or BayerRG8");
DEFINE_double(noise_dn, 1.5, "sensor read noise sigma, DN (0 and --shot_noise=0: clean images)");
DEFINE_double(shot_noise, 0.05, "shot noise variance per DN of signal");
DEFINE_double(exposure, 0.9, "exposure: DN per unit radiance / 255");
DEFINE_int32(supersampling, 4, "n x n samples in pixels on edges (1..8)");
DEFINE_int32(texture_supersampling, 1,
             "m x m samples (regular grid, the pixel's area integral) in pixels inside textured "
             "surfaces (1: the centre ray, point sampling; 1..8)");
DEFINE_double(psf_sigma_px, 0.0,
              "optical blur: Gaussian PSF sigma, px (0: off; > 0: every pixel integrates the "
              "scene over its box convolved with the Gaussian, psf_samples^2 rays per pixel "
              "over the support)");
DEFINE_int32(psf_samples, 4, "--psf_sigma_px > 0: grid samples per pixel and axis (2..8)");
DEFINE_int32(motion_blur, 1, "time samples of moving objects over the shutter (1: no blur)");
DEFINE_double(shutter_s, 0.01, "shutter interval for motion blur, s");
DEFINE_int32(render_threads, 2, "worker threads");
DEFINE_double(control_noise_px, 0.3, "sigma of the noisy control observations, pixels");
DEFINE_string(calib_pattern, "chessboard", "--scene=calib: chessboard or circles");
DEFINE_string(calib_board, "9x6", "--scene=calib: inner corners (circles) across x down");
DEFINE_double(calib_square, 0.04, "--scene=calib: square size or circle spacing, m");

DECLARE_string(output);
DECLARE_bool(quiet);
DECLARE_string(camera);
DECLARE_string(rig);
DECLARE_int32(seed);
DECLARE_int64(frames);

namespace collinear {
namespace apps {
namespace {

RenderOptions RenderOptionsFromFlags() {
  RenderOptions o;
  o.format = PixelFormatFromName(FLAGS_format);
  o.read_noise_dn = FLAGS_noise_dn;
  o.shot_noise_gain = FLAGS_shot_noise;
  o.exposure = FLAGS_exposure;
  o.supersampling = FLAGS_supersampling;
  o.texture_supersampling = FLAGS_texture_supersampling;
  o.psf_sigma_px = FLAGS_psf_sigma_px;
  o.psf_samples = FLAGS_psf_samples;
  o.motion_blur_samples = FLAGS_motion_blur;
  o.shutter_s = FLAGS_shutter_s;
  o.threads = FLAGS_render_threads;
  o.seed = static_cast<uint64_t>(FLAGS_seed);
  std::string error;
  if (!o.Check(&error)) throw InputError("", 0, "render flags", error);
  return o;
}

}  // namespace

int RenderMain() {
  if (FLAGS_output.empty()) throw InputError("", 0, "--output", "flag is required");
  if (FLAGS_frames < 0 || FLAGS_frames > 1000000) {
    throw InputError("", 0, "--frames", "must lie in 0..1000000");
  }
  std::ostream* progress = FLAGS_quiet ? nullptr : &std::cerr;
  if (FLAGS_scene == "calib") {
    CalibrationOptions o;
    o.rig_path = FLAGS_rig.empty() ? "configs/room_rig.yaml" : FLAGS_rig;
    o.camera = FLAGS_camera.empty() ? "CAM0" : FLAGS_camera;
    o.output = FLAGS_output;
    if (FLAGS_frames > 0) o.stations = static_cast<int>(FLAGS_frames);
    int cols = 0, rows = 0;
    char x = 0;
    if (std::sscanf(FLAGS_calib_board.c_str(), "%d%c%d", &cols, &x, &rows) != 3 || x != 'x') {
      throw InputError("", 0, "--calib_board", "expected COLSxROWS, e.g. 9x6");
    }
    o.board_cols = cols;
    o.board_rows = rows;
    o.square_m = FLAGS_calib_square;
    if (FLAGS_calib_pattern == "chessboard") {
      o.pattern = SurfacePattern::kChessboard;
    } else if (FLAGS_calib_pattern == "circles") {
      o.pattern = SurfacePattern::kCircles;
    } else {
      throw InputError("", 0, "--calib_pattern", "expected chessboard or circles");
    }
    o.seed = static_cast<uint64_t>(FLAGS_seed);
    o.render = RenderOptionsFromFlags();
    o.progress = !FLAGS_quiet;
    std::string error;
    if (!o.Check(&error)) throw InputError("", 0, "calibration options", error);
    WriteCalibrationDataset(o, progress);
    if (!FLAGS_quiet) {
      std::cout << "wrote " << o.stations << " calibration images of a " << FLAGS_calib_board
                << " " << FLAGS_calib_pattern << " to " << o.output << "\n";
    }
    return 0;
  }
  DatasetOptions o;
  o.scene_path = FLAGS_scene;
  o.output = FLAGS_output;
  o.trajectory.kind = TrajectoryKindFromName(FLAGS_trajectory);
  o.trajectory.frames = static_cast<int>(FLAGS_frames);
  o.trajectory.seed = static_cast<uint64_t>(FLAGS_seed);
  o.render = RenderOptionsFromFlags();
  o.control_noise_px = FLAGS_control_noise_px;
  o.progress = !FLAGS_quiet;
  const DatasetSummary s = WriteDataset(o, progress);
  if (!FLAGS_quiet) {
    std::cout << "wrote " << s.frames << " frame sets of " << s.cameras << " cameras to "
              << o.output << " in " << s.render_s << " s (" << s.visible_observations
              << " visible target observations, " << s.control_observations
              << " control observations)\n";
  }
  return 0;
}

}  // namespace apps
}  // namespace collinear
