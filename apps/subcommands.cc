// The table of subcommands. Each entry's body lives in its own *_main.cc with its flags.
#include "apps/command.h"
#include "apps/mains.h"

namespace collinear {
namespace apps {

const std::vector<Subcommand>& Subcommands() {
  static const std::vector<Subcommand> kSubcommands = {
      {"version", "print the version and the libraries it was built with",
       "collinear version", {}, &VersionMain},
      {"render", "render a synthetic dataset (scene, trajectory, truth) or calibration imagery", "collinear render --scene=configs/scenes/room.yaml --trajectory=random_walk --frames=N --seed=K --output=DIR [--format=Mono8|RGB8|BayerRG8]\ncollinear render --scene=calib --rig=configs/room_rig.yaml --camera=CAM0 --frames=20 --output=DIR", {"scene", "trajectory", "frames", "seed", "output", "format", "noise_dn", "shot_noise", "exposure", "supersampling", "motion_blur", "shutter_s", "render_threads", "control_noise_px", "calib_pattern", "calib_board", "calib_square", "rig", "camera", "quiet"}, &RenderMain},
      {"virtual-rig", "serve a dataset's cameras as GigE Vision devices on loopback (Aravis)", "collinear virtual-rig --dataset=DIR [--fps=F] [--address=127.0.0.10] [--pixel_format=Mono8|BayerRG8] [--lost_packet_ratio=R] [--stall=CAM:5s@10s] [--lag=CAM:1] [--frames=N | --duration_s=S]", {"dataset", "fps", "address", "pixel_format", "exposure_us", "lost_packet_ratio", "stall", "lag", "frames", "duration_s", "add_loopback"}, &VirtualRigMain},
  };
  return kSubcommands;
}

}  // namespace apps
}  // namespace collinear
