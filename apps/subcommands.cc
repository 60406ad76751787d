// The table of subcommands. Each entry's body lives in its own *_main.cc with its flags.
#include "apps/command.h"
#include "apps/mains.h"

namespace collinear {
namespace apps {

const std::vector<Subcommand>& Subcommands() {
  static const std::vector<Subcommand> kSubcommands = {
      {"version", "print the version and the libraries it was built with",
       "collinear version", {}, &VersionMain},
      {"motion-sim", "Table 4.3: 3D motion from image motions along a line, chained (Eq. 4.9-4.13)", "collinear motion-sim --rig=configs/stereo_rig.yaml --from=140,249,352 --to=144,245.5,350.5 --frames=553 --output=sim.csv [--noise_px=0.05 --seed=K --plot=errors.png]", {"rig", "from", "to", "frames", "output", "noise_px", "seed", "plot"}, &MotionSimMain},
      {"bal", "solve a Bundle Adjustment in the Large problem (Snavely camera model, Ceres)",
       "collinear bal --input=problem.txt [--threads=2] [--max_iterations=50] [--quiet]",
       {"input", "threads", "max_iterations", "quiet"}, &BalMain},
      {"import-photomodeler", "convert a PhotoModeler text export into rig, observations, control",
       "collinear import-photomodeler --input=X-pmexport.txt --output_dir=D [--pm_control=ctrlpts.txt]",
       {"input", "output_dir", "pm_control"}, &ImportPhotoModelerMain},
      {"survey", "EOP of installed cameras from control points: bundle adjustment, IOP held",
       "collinear survey --rig=R --control=C --observations=O --output=rig.yaml "
       "[--report=report.txt]\n  [--solver=ceres|less] [--robust=none|huber|cauchy|tukey] "
       "[--snooping] [--plot=residuals.png] [--weight_model=propagated|isotropic]\n"
       "initial EOP from the rig where it has them, else a resection of the camera",
       {"rig", "control", "observations", "output", "report", "solver", "robust", "snooping",
        "critical_value", "plot", "weight_model", "sigma_px", "threads", "max_iterations",
        "quiet"},
       &SurveyMain},
      {"calibrate", "self-calibrating bundle adjustment: IOP from images of a planar target or a 3D control field",
       "collinear calibrate --images='DIR/*.png' --pattern=chessboard|circles --board=9x6 --square=M\n"
       "  [--pixel_size_mm=PS] --output=calib.yaml [--opencv_output=cv.yml] [--plot=residuals.png]\n"
       "collinear calibrate --rig=R --control=C --observations=O --output=calib.yaml [--share_iop]",
       {"images", "pattern", "board", "square", "pixel_size_mm", "corner_sigma_px", "min_images",
        "free_iop", "share_iop", "rig", "control", "observations", "output", "opencv_output",
        "plot", "report", "sigma_px", "weight_model", "threads", "max_iterations", "quiet"},
       &CalibrateMain},
      {"intersect",
       "space intersection of every point of every frame (LESS)",
       "collinear intersect --rig=R --observations=O --output=P.csv [--solver=less]\n"
       "writes frame,point,X,Y,Z,sX,sY,sZ,sigma0,n_cameras (m; sigmas with the a priori "
       "sigma0 = 1)",
       {"rig", "observations", "output", "solver", "sigma_px", "weight_model", "quiet"},
       &IntersectMain},
      {"resect",
       "EOP of one camera from control points, no initial EOP needed (LESS)",
       "collinear resect --rig=R --camera=NAME --control=C --observations=O --output=E.yaml\n"
       "writes camera, eop, eop_sigma, sigma0, redundancy, iterations, n_observations, residuals",
       {"rig", "camera", "control", "observations", "output", "solver", "sigma_px", "weight_model",
        "quiet"},
       &ResectMain},
      {"demo",
       "survey of the dissertation's room: resection and intersection on synthetic data",
       "collinear demo [--seed=1] [--sigma_px=0.5] [--output_dir=D] [--rig=R]\n"
       "simulates 82 control targets in the 8 x 5 x 2.5 m room seen by CAM0..CAM3 of "
       "configs/room_rig.yaml,\nresects every camera, intersects check points, prints a Table "
       "3.2-shaped report",
       {"seed", "sigma_px", "output_dir", "rig", "weight_model", "quiet"},
       &DemoMain},
      {"render", "render a synthetic dataset (scene, trajectory, truth) or calibration imagery", "collinear render --scene=configs/scenes/room.yaml --trajectory=random_walk --frames=N --seed=K --output=DIR [--format=Mono8|RGB8|BayerRG8]\ncollinear render --scene=calib --rig=configs/room_rig.yaml --camera=CAM0 --frames=20 --output=DIR", {"scene", "trajectory", "frames", "seed", "output", "format", "noise_dn", "shot_noise", "exposure", "supersampling", "texture_supersampling", "psf_sigma_px", "psf_samples", "motion_blur", "shutter_s", "render_threads", "control_noise_px", "calib_pattern", "calib_board", "calib_square", "rig", "camera", "quiet"}, &RenderMain},
      {"virtual-rig", "serve a dataset's cameras as GigE Vision devices on loopback (Aravis)", "collinear virtual-rig --dataset=DIR [--fps=F] [--address=127.0.0.10] [--pixel_format=Mono8|BayerRG8] [--lost_packet_ratio=R] [--stall=CAM:5s@10s] [--lag=CAM:1] [--frames=N | --duration_s=S]", {"dataset", "fps", "address", "pixel_format", "exposure_us", "lost_packet_ratio", "stall", "lag", "frames", "duration_s", "add_loopback"}, &VirtualRigMain},
      {"lk", "pyramidal Lucas-Kanade on two images: points in, tracked points with status out", "collinear lk --prev=A.png --next=B.png --points=P.csv --output=F.csv [--window=21 --levels=3 --iterations=30 --epsilon_px=0.01 --min_eigenvalue=0.1 --gradient=scharr --lk_interpolation=bilinear|catmull_rom|lagrange6]", {"prev", "next", "points", "output", "window", "levels", "iterations", "epsilon_px", "min_eigenvalue", "gradient", "lk_interpolation"}, &LkMain},
      {"track", "the real-time multi-camera tracker: detection, tracking, refinement, 3D",
       "collinear track --source=gige:ADDR,ADDR,...|virtual:DATASET|dataset:DIR [--rig=R]\n"
       "  [--truth=DIR] [--display=window|video:FILE|png:DIR|none] [--frames=N] [--output=track.csv]\n"
       "  [--smoother=none|window --window=5 --smoother_accel_sigma=2.0]\n"
       "  [--tracker=lk|geometry [--geometry_window=5 --geometry_solver=ceres|less]]\n"
       "stops after N frame sets, at the end of a dataset, or on SIGINT/SIGTERM",
       {"source", "rig", "truth", "display", "frames", "output", "json", "udp", "report", "plot",
        "tracker", "bwb_stripe_mm", "bwb_radius_mm", "bit_length_m", "camera_timeout_ms",
        "max_sigma0_px", "good_score", "match_sigma_px", "bwb_model", "bwb_k", "drill_model",
        "track_fps", "first_address", "quiet", "smoother", "window", "smoother_accel_sigma",
        "max_camera_skew_ms", "lost_packet_ratio", "stall", "lag", "geometry_solver",
        "geometry_window", "source_queue_sets", "trigger_lock", "trigger_lead_ms",
        "realtime_priority"},
       &TrackMain},
      {"compare-trackers", "LK-then-triangulation vs tracking from geometry on a dataset: success rate and 3D RMSE per window size", "collinear compare-trackers --source=dataset:DIR [--truth=DIR] [--windows=2,5,10] [--target=X,Y,Z | --detect_marker] [--success_mm=10] [--frames=N] [--geometry_solver=ceres|less] [--geometry_key_frame=true] [--geometry_rekey_ratio=3] [--geometry_model=auto|point|chuck|both] [--geometry_sample_step=1] [--geometry_normal=camera|truth|X,Y,Z] [--geometry_patch_half=7] [--geometry_levels=3] [--epsilon_px=0.01 --iterations=30 --lk_interpolation=bilinear|catmull_rom|lagrange6 (LK)] [--lk_motion=joint,reseeded_equal,reseeded_gradient] [--output=per_frame.csv] [--report=table.txt]", {"source", "truth", "windows", "target", "detect_marker", "success_mm", "frames", "geometry_solver", "geometry_key_frame", "geometry_rekey_ratio", "geometry_model", "geometry_sample_step", "geometry_normal", "geometry_patch_half", "geometry_levels", "epsilon_px", "iterations", "lk_interpolation", "lk_motion", "output", "report", "quiet"}, &CompareTrackersMain},
      {"bench", "LESS vs Ceres on the same problems: time, iterations, differences in estimates and sigmas", "collinear bench [--bench_problems=all|intersection,resection,room,calibration,network,bal] [--bench_min_time_s=0.2] [--bench_max_photos=300] [--bench_tight] [--threads=2] [--input=BAL.txt] [--seed=1] [--sigma_px=0.5] [--output=table.txt]", {"bench_problems", "bench_min_time_s", "bench_max_photos", "bench_tight", "threads", "input", "seed", "sigma_px", "output", "quiet"}, &BenchMain},
  };
  return kSubcommands;
}

}  // namespace apps
}  // namespace collinear
