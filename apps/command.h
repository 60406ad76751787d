// The `collinear` executable's subcommands, in COLMAP's manner: `collinear help`,
// `collinear SUB --help`, `collinear SUB --flag=value ...`. gflags holds every flag of every
// subcommand in one process; each subcommand lists the flags it reads, so that its --help shows
// those and a flag it does not read is refused.
#ifndef COLLINEAR_APPS_COMMAND_H_
#define COLLINEAR_APPS_COMMAND_H_

#include <functional>
#include <string>
#include <vector>

namespace collinear {
namespace apps {

struct Subcommand {
  std::string name;
  std::string summary;            // one line for `collinear help`
  std::string usage;              // shown by `collinear NAME --help` above the flags
  std::vector<std::string> flags;  // gflags names this subcommand reads
  int (*run)();                   // the body; flags are parsed when it runs
};

// All subcommands, in the order `collinear help` lists them.
const std::vector<Subcommand>& Subcommands();

// The whole program: dispatch, flag parsing, help, and the mapping of errors to exit codes
// (0 success, 1 failure of the job itself, 2 bad input or degenerate geometry).
int CollinearMain(int argc, char** argv);

// Runs body, turning InputError and GeometryError into a message on stderr and exit status 2.
int RunGuarded(const std::string& subcommand, const std::function<int()>& body);

}  // namespace apps
}  // namespace collinear

#endif  // COLLINEAR_APPS_COMMAND_H_
