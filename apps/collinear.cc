// The collinear executable: every job is a subcommand (apps/subcommands.cc).
#include "apps/command.h"

int main(int argc, char** argv) { return collinear::apps::CollinearMain(argc, argv); }
