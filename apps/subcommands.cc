// The table of subcommands. Each entry's body lives in its own *_main.cc with its flags.
#include "apps/command.h"
#include "apps/mains.h"

namespace collinear {
namespace apps {

const std::vector<Subcommand>& Subcommands() {
  static const std::vector<Subcommand> kSubcommands = {
      {"version", "print the version and the libraries it was built with",
       "collinear version", {}, &VersionMain},
      {"bal", "solve a Bundle Adjustment in the Large problem (Snavely camera model, Ceres)",
       "collinear bal --input=problem.txt [--threads=2] [--max_iterations=50] [--quiet]",
       {"input", "threads", "max_iterations", "quiet"}, &BalMain},
      {"import-photomodeler", "convert a PhotoModeler text export into rig, observations, control",
       "collinear import-photomodeler --input=X-pmexport.txt --output_dir=D [--pm_control=ctrlpts.txt]",
       {"input", "output_dir", "pm_control"}, &ImportPhotoModelerMain},
  };
  return kSubcommands;
}

}  // namespace apps
}  // namespace collinear
