// The table of subcommands. Each entry's body lives in its own *_main.cc with its flags.
#include "apps/command.h"
#include "apps/mains.h"

namespace collinear {
namespace apps {

const std::vector<Subcommand>& Subcommands() {
  static const std::vector<Subcommand> kSubcommands = {
      {"version", "print the version and the libraries it was built with",
       "collinear version", {}, &VersionMain},
  };
  return kSubcommands;
}

}  // namespace apps
}  // namespace collinear
