// collinear import-photomodeler: a PhotoModeler text export -> D/rig.yaml, D/observations.csv,
// D/control.csv (the conversion is documented in estimation/photomodeler.h and
// docs/photomodeler.md).
#include <gflags/gflags.h>

#include <iostream>

#include "apps/common_flags.h"
#include "apps/mains.h"
#include "estimation/errors.h"
#include "estimation/photomodeler.h"

DECLARE_string(input);  // defined in bal_main.cc
DEFINE_string(pm_control, "",
              "optional a priori control points (DBAT's ctrlpts format: id, name, X, Y, Z[, sX, "
              "sY, sZ]), moved into the export's frame by their mean offset; needed for weighted "
              "control, whose a priori values the export does not hold");

namespace collinear {
namespace apps {

int ImportPhotoModelerMain() {
  if (FLAGS_input.empty()) throw InputError("", 0, "--input", "--input=X-pmexport.txt is required");
  if (FLAGS_output_dir.empty()) throw InputError("", 0, "--output_dir", "--output_dir=D is required");
  PhotoModelerImportOptions options;
  options.control_path = FLAGS_pm_control;
  const PhotoModelerExport pm = ReadPhotoModelerExport(FLAGS_input);
  const PhotoModelerImport import = ConvertPhotoModelerExport(pm, options);
  WritePhotoModelerImport(import, FLAGS_output_dir);
  int fixed = 0;
  for (const ControlPoint& c : import.control) fixed += !c.sigma_m.has_value();
  std::cout << "PhotoModeler export " << FLAGS_input << " (" << pm.title << ")\n"
            << "  " << import.rig.cameras.size() << " photos, " << import.observations.size()
            << " marked points, " << import.control.size() << " control points (" << fixed
            << " fixed, " << import.control.size() - fixed << " weighted), "
            << import.object_points.size() << " object points\n";
  if (!options.control_path.empty()) {
    std::cout << "  control from " << options.control_path << ", moved by ("
              << import.control_offset_m.x() << ", " << import.control_offset_m.y() << ", "
              << import.control_offset_m.z() << ") m into the export's frame\n";
  } else {
    bool weighted = fixed < static_cast<int>(import.control.size());
    if (weighted) {
      std::cout << "  note: weighted control taken from the export holds PhotoModeler's a "
                   "posteriori positions and sigmas; give --pm_control for the a priori ones\n";
    }
  }
  std::cout << "  wrote " << FLAGS_output_dir << "/rig.yaml, observations.csv, control.csv\n";
  return 0;
}

}  // namespace apps
}  // namespace collinear
