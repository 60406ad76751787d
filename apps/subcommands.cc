// The table of subcommands. Each entry's body lives in its own *_main.cc with its flags.
#include "apps/command.h"
#include "apps/mains.h"

namespace collinear {
namespace apps {

const std::vector<Subcommand>& Subcommands() {
  static const std::vector<Subcommand> kSubcommands = {
      {"version", "print the version and the libraries it was built with",
       "collinear version", {}, &VersionMain},
      {"lk", "pyramidal Lucas-Kanade on two images: points in, tracked points with status out", "collinear lk --prev=A.png --next=B.png --points=P.csv --output=F.csv [--window=21 --levels=3 --iterations=30 --epsilon_px=0.01 --min_eigenvalue=0.1 --gradient=scharr]", {"prev", "next", "points", "output", "window", "levels", "iterations", "epsilon_px", "min_eigenvalue", "gradient"}, &LkMain},
  };
  return kSubcommands;
}

}  // namespace apps
}  // namespace collinear
