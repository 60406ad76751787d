// Rig files (YAML), the public contract of issue 2 §3:
//
//   cameras:
//     - name: CAM0
//       image_size: [1292, 964]          # [nCols, nRows], pixels (may be absent, see below)
//       pixel_size_mm: 0.0035            # mm/pixel (may be absent)
//       iop: {f, xo, yo, k1, k2, k3, p1, p2, p3}     # mm units of equations.md; absent terms 0
//       eop: {omega, phi, kappa, XL, YL, ZL}         # rad, m
//       iop_sigma: {...}                 # optional, same keys
//       eop_sigma: {...}                 # optional, same keys
//
// image_size and pixel_size_mm may be absent when all observations are photo coordinates in mm.
// Every error names the file, the line and the field.
#ifndef COLLINEAR_ESTIMATION_RIG_IO_H_
#define COLLINEAR_ESTIMATION_RIG_IO_H_

#include <string>
#include <vector>

#include <yaml-cpp/yaml.h>

#include "estimation/camera.h"

namespace collinear {

struct RigReadOptions {
  // Every camera must carry an eop block (false for jobs that compute the EOP, e.g. survey).
  bool require_eop = true;
  // Every camera must carry image_size and pixel_size_mm.
  bool require_image_geometry = false;
};

struct RigFile {
  Rig rig;
  std::vector<bool> has_eop;  // per camera: whether the file gave its eop
  std::string path;
};

// Throws InputError (file, line, field) for a malformed file, a missing or non-numeric field,
// NaN or infinity, a non-positive f, pixel size or image size, an unknown key, a repeated name.
RigFile ReadRigFile(const std::string& path, const RigReadOptions& options = {});
inline Rig ReadRig(const std::string& path) { return ReadRigFile(path).rig; }

// Emits one camera as a YAML map of the format above (full double precision).
void EmitCamera(YAML::Emitter& out, const Camera& camera);
// Writes a rig file atomically.
void WriteRig(const std::string& path, const Rig& rig);

}  // namespace collinear

#endif  // COLLINEAR_ESTIMATION_RIG_IO_H_
