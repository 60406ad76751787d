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
  };
  return kSubcommands;
}

}  // namespace apps
}  // namespace collinear
