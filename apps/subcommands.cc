// The table of subcommands. Each entry's body lives in its own *_main.cc with its flags.
#include "apps/command.h"
#include "apps/mains.h"

namespace collinear {
namespace apps {

const std::vector<Subcommand>& Subcommands() {
  static const std::vector<Subcommand> kSubcommands = {
      {"version",
       "print the version and the libraries it was built with",
       "collinear version",
       {},
       &VersionMain},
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
  };
  return kSubcommands;
}

}  // namespace apps
}  // namespace collinear
