// collinear demo: the `make demo` job until the tracker exists - the survey of the dissertation's
// room on the room rig (apps/room_survey.h): synthetic control targets, noisy observations by
// CAM0..CAM3, every camera resected with no initial EOP, check points intersected, and a report
// shaped like Table 3.2 with the intersection accuracy.
//
//   collinear demo [--seed=1] [--sigma_px=0.5] [--output_dir=D] [--rig=configs/room_rig.yaml]
//
// --output_dir defaults to <build>/demo when the executable runs from a build tree
// (<build>/bin/collinear next to <build>/CMakeCache.txt), else a fresh folder under the system
// temp dir. The report is also written to D/report.txt.
#include <stdlib.h>

#include <filesystem>
#include <iostream>
#include <sstream>

#include "apps/common_flags.h"
#include "apps/mains.h"
#include "apps/room_survey.h"
#include "estimation/atomic_file.h"
#include "estimation/errors.h"
#include "estimation/rig_io.h"

namespace collinear {
namespace apps {

namespace {

std::string DefaultOutputDir() {
  namespace fs = std::filesystem;
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const fs::path build = exe.parent_path().parent_path();
    if (fs::is_regular_file(build / "CMakeCache.txt", ec)) return (build / "demo").string();
  }
  std::string pattern = (fs::temp_directory_path() / "collinear-demo-XXXXXX").string();
  if (mkdtemp(pattern.data()) == nullptr) {
    throw InputError(pattern, 0, "--output_dir", "cannot create a temporary folder");
  }
  return pattern;
}

RoomSurveyOptions RoomSurveyOptionsFromFlags() {
  RoomSurveyOptions options;
  options.seed = FLAGS_seed;
  options.sigma_px = FLAGS_sigma_px;
  options.weight_model = WeightModelFromFlags();
  std::string error;
  if (!options.Check(&error)) throw InputError("", 0, "--sigma_px", error);
  return options;
}

}  // namespace

int DemoMain() {
  const RoomSurveyOptions options = RoomSurveyOptionsFromFlags();
  const std::string rig_path = FLAGS_rig.empty() ? FindConfig("room_rig.yaml") : FLAGS_rig;
  RoomSurveyResult result = RunRoomSurvey(ReadRig(rig_path), options);
  result.rig_path = rig_path;
  const std::string dir = FLAGS_output_dir.empty() ? DefaultOutputDir() : FLAGS_output_dir;

  std::ostringstream report;
  PrintRoomSurveyReport(report, result);
  std::vector<std::string> files = WriteRoomSurveyFiles(dir, result);
  const std::string report_path = (std::filesystem::path(dir) / "report.txt").string();
  WriteFileAtomic(report_path, report.str());
  files.push_back(report_path);
  if (!FLAGS_quiet) {
    std::cout << report.str() << "\nfiles:";
    for (const std::string& f : files) std::cout << " " << f;
    std::cout << "\n";
  }
  return 0;
}

}  // namespace apps
}  // namespace collinear
