// MERGE SHIM: definitions of flags that other subcommands share and that live elsewhere on other
// branches (apps/common_flags.cc: output, quiet, camera, rig, seed; apps/virtual_rig_main.cc:
// frames). render_main.cc only DECLAREs them. Delete this file when those definitions are on
// main (same names and types), or the link fails with duplicate FLAGS_ symbols.
#include <gflags/gflags.h>

DEFINE_string(output, "", "output file or folder (written atomically: complete or not at all)");
DEFINE_bool(quiet, false, "print nothing but errors");
DEFINE_string(camera, "", "name of a camera of the rig");
DEFINE_string(rig, "", "rig YAML file (cameras with iop, eop)");
DEFINE_int32(seed, 1, "seed of every random choice (reproducible runs)");
DEFINE_int64(frames, 0, "number of frames (0: the default of the job)");
