#include "apps/command.h"

#include <gflags/gflags.h>

#include <algorithm>
#include <cstring>
#include <iostream>

#include "estimation/errors.h"

namespace collinear {
namespace apps {
namespace {

const Subcommand* Find(const std::string& name) {
  for (const Subcommand& s : Subcommands()) {
    if (s.name == name) return &s;
  }
  return nullptr;
}

void PrintHelp() {
  std::cout << "collinear: photogrammetric estimation and real-time multi-camera 3D tracking\n\n"
               "usage: collinear SUBCOMMAND [--flag=value ...]\n"
               "       collinear SUBCOMMAND --help\n\nsubcommands:\n";
  size_t width = 0;
  for (const Subcommand& s : Subcommands()) width = std::max(width, s.name.size());
  for (const Subcommand& s : Subcommands()) {
    std::cout << "  " << s.name << std::string(width + 2 - s.name.size(), ' ') << s.summary
              << "\n";
  }
}

void PrintSubcommandHelp(const Subcommand& s) {
  std::cout << "collinear " << s.name << ": " << s.summary << "\n\n" << s.usage << "\n";
  if (s.flags.empty()) return;
  std::cout << "\nflags:\n";
  for (const std::string& name : s.flags) {
    gflags::CommandLineFlagInfo info;
    if (!gflags::GetCommandLineFlagInfo(name.c_str(), &info)) continue;
    std::cout << "  --" << info.name << " (" << info.type << ", default \""
              << info.default_value << "\")\n      " << info.description << "\n";
  }
}

// The flag name of an argument "--name=value", "--name value", "-name", "--noname".
std::string FlagName(const char* arg) {
  const char* p = arg;
  while (*p == '-') ++p;
  std::string name(p);
  const size_t eq = name.find('=');
  if (eq != std::string::npos) name.resize(eq);
  return name;
}

}  // namespace

int RunGuarded(const std::string& subcommand, const std::function<int()>& body) {
  try {
    return body();
  } catch (const InputError& e) {
    std::cerr << "collinear " << subcommand << ": error: " << e.what() << "\n";
    return 2;
  } catch (const GeometryError& e) {
    std::cerr << "collinear " << subcommand << ": degenerate geometry: " << e.what() << "\n";
    return 2;
  }
}

int CollinearMain(int argc, char** argv) {
  if (argc < 2 || !std::strcmp(argv[1], "help") || !std::strcmp(argv[1], "--help") ||
      !std::strcmp(argv[1], "-h")) {
    if (argc >= 3 && !std::strcmp(argv[1], "help")) {
      if (const Subcommand* s = Find(argv[2])) {
        PrintSubcommandHelp(*s);
        return 0;
      }
    }
    PrintHelp();
    return argc < 2 ? 1 : 0;
  }
  const Subcommand* sub = Find(argv[1]);
  if (sub == nullptr) {
    std::cerr << "collinear: unknown subcommand '" << argv[1] << "' (see `collinear help`)\n";
    return 2;
  }
  for (int i = 2; i < argc; ++i) {
    if (!std::strcmp(argv[i], "--help") || !std::strcmp(argv[i], "-h") ||
        !std::strcmp(argv[i], "-help")) {
      PrintSubcommandHelp(*sub);
      return 0;
    }
  }
  // Refuse flags this subcommand does not read, before gflags sees them.
  for (int i = 2; i < argc; ++i) {
    if (argv[i][0] != '-') {
      std::cerr << "collinear " << sub->name << ": unexpected argument '" << argv[i]
                << "' (flags are --name=value; see `collinear " << sub->name << " --help`)\n";
      return 2;
    }
    std::string name = FlagName(argv[i]);
    const bool known = std::find(sub->flags.begin(), sub->flags.end(), name) != sub->flags.end();
    const bool negated = name.rfind("no", 0) == 0 &&
                         std::find(sub->flags.begin(), sub->flags.end(), name.substr(2)) !=
                             sub->flags.end();
    if (!known && !negated) {
      std::cerr << "collinear " << sub->name << ": unknown flag --" << name << " (see `collinear "
                << sub->name << " --help`)\n";
      return 2;
    }
  }
  std::string program = std::string("collinear ") + sub->name;
  gflags::SetUsageMessage(program);
  // Shift argv so that gflags sees "collinear SUB" as the program name.
  std::vector<char*> args;
  args.push_back(argv[0]);
  for (int i = 2; i < argc; ++i) args.push_back(argv[i]);
  int n = static_cast<int>(args.size());
  char** a = args.data();
  gflags::ParseCommandLineNonHelpFlags(&n, &a, /*remove_flags=*/true);
  return RunGuarded(sub->name, sub->run);
}

}  // namespace apps
}  // namespace collinear
