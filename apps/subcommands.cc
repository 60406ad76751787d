// The table of subcommands. Each entry's body lives in its own *_main.cc with its flags.
#include "apps/command.h"
#include "apps/mains.h"

namespace collinear {
namespace apps {

const std::vector<Subcommand>& Subcommands() {
  static const std::vector<Subcommand> kSubcommands = {
      {"version", "print the version and the libraries it was built with",
       "collinear version", {}, &VersionMain},
      {"virtual-rig", "serve a dataset's cameras as GigE Vision devices on loopback (Aravis)", "collinear virtual-rig --dataset=DIR [--fps=F] [--address=127.0.0.10] [--pixel_format=Mono8|BayerRG8] [--lost_packet_ratio=R] [--stall=CAM:5s@10s] [--lag=CAM:1] [--frames=N | --duration_s=S]", {"dataset", "fps", "address", "pixel_format", "exposure_us", "lost_packet_ratio", "stall", "lag", "frames", "duration_s", "add_loopback"}, &VirtualRigMain},
  };
  return kSubcommands;
}

}  // namespace apps
}  // namespace collinear
