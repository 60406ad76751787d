// collinear resect: the EOP of one camera from control points by space resection (Eq. 2.22-2.23),
// with no initial EOP (the solver's closed-form start, refined by LESS).
//
//   collinear resect --rig=R --camera=NAME --control=C --observations=O --output=E.yaml
//
// The rig gives the camera's IOP; its eop may be absent. Observations of other cameras and of
// points that are not in the control file are ignored (and counted); weighted control is held
// fixed. E.yaml (keys documented in README.md "Resection output"):
//   camera, eop, eop_sigma (D = sigma0^2 N^-1, a priori sigma0 = 1), sigma0 (estimated),
//   redundancy, iterations, n_observations, and residuals: one entry per observation
//   {point, frame (when the file has frames), vx_mm, vy_mm, vx_px, vy_px}.
// Residuals are corrected measured minus model, in photo axes (x right, y up), in mm and in
// pixels (mm / pixel_size_mm). The angles are in the branch nearest the rig's eop when the rig
// has one, else as the solver normalises them (phi in [-pi/2, pi/2]).
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <iostream>

#include "apps/common_flags.h"
#include "apps/mains.h"
#include "apps/report.h"
#include "estimation/atomic_file.h"
#include "estimation/errors.h"
#include "estimation/observations_io.h"
#include "estimation/resection.h"
#include "estimation/rig_io.h"

namespace collinear {
namespace apps {

namespace {

void EmitEop(YAML::Emitter& out, const char* key, const Eop& eop) {
  out << YAML::Key << key << YAML::Value << YAML::Flow << YAML::BeginMap;
  for (int i = 0; i < kNumEop; ++i) out << YAML::Key << EopName(i) << YAML::Value << eop[i];
  out << YAML::EndMap;
}

}  // namespace

int ResectMain() {
  const std::string rig_path = RequiredFlag("rig", FLAGS_rig);
  const std::string camera_name = RequiredFlag("camera", FLAGS_camera);
  const std::string control_path = RequiredFlag("control", FLAGS_control);
  const std::string obs_path = RequiredFlag("observations", FLAGS_observations);
  const std::string out_path = RequiredFlag("output", FLAGS_output);
  SolverFromName(FLAGS_solver);
  const ResectionOptions options = ResectionOptionsFromFlags();

  RigReadOptions rig_options;
  rig_options.require_eop = false;
  const RigFile rig_file = ReadRigFile(rig_path, rig_options);
  const Rig& rig = rig_file.rig;
  const int cam = rig.FindCamera(camera_name);
  if (cam < 0) {
    std::string names;
    for (const Camera& c : rig.cameras) names += (names.empty() ? "" : ", ") + c.name();
    throw InputError(rig_path, 0, "--camera",
                     "no camera named '" + camera_name + "' in the rig (it has " + names + ")");
  }
  const Camera& camera = rig.cameras[cam];
  const std::vector<ControlPoint> control = ReadControlPoints(control_path);
  const std::map<std::string, int> control_index = IndexByName(control);
  const std::vector<Observation> obs = ReadObservations(obs_path, rig, ObservationOptionsFromFlags());

  std::vector<ResectionObservation> input;
  std::vector<const Observation*> used;
  int other_points = 0;
  bool frames = false;
  for (const Observation& o : obs) {
    if (o.camera != cam) continue;
    const auto it = control_index.find(o.point);
    if (it == control_index.end()) {
      ++other_points;
      continue;
    }
    input.push_back({control[it->second].xyz, o.measured, o.sigma_mm, o.point});
    used.push_back(&o);
    frames = frames || o.frame >= 0;
  }
  if (input.empty()) {
    throw InputError(obs_path, 0, "camera",
                     "no observation of camera " + camera_name + " is of a point in " +
                         control_path);
  }

  Camera start = camera;
  start.set_eop(Eop{});  // the resection needs, and uses, no initial EOP
  const ResectionResult result = ResectCamera(start, input, options);
  const bool has_reference = rig_file.has_eop[cam];
  const Eop eop = has_reference ? NearestAngleBranch(result.eop, camera.eop()) : result.eop;
  const Eop sigma = EopSigmas(result.covariance);

  YAML::Emitter out;
  out.SetDoublePrecision(15);
  out << YAML::BeginMap;
  out << YAML::Key << "camera" << YAML::Value << camera_name;
  EmitEop(out, "eop", eop);
  EmitEop(out, "eop_sigma", sigma);
  out << YAML::Key << "sigma0" << YAML::Value;
  if (std::isfinite(result.sigma0_hat)) {
    out << result.sigma0_hat;
  } else {
    out << YAML::Null;  // no redundancy: the reference variance is not estimable
  }
  out << YAML::Key << "redundancy" << YAML::Value << result.redundancy;
  out << YAML::Key << "iterations" << YAML::Value << result.iterations;
  out << YAML::Key << "n_observations" << YAML::Value << static_cast<int>(input.size());
  out << YAML::Key << "residuals" << YAML::Value << YAML::BeginSeq;
  const double pixel_mm = camera.has_image_geometry() ? camera.pixel_size_mm() : 0.0;
  double ss_px = 0.0, max_px = 0.0;
  std::string worst;
  for (size_t i = 0; i < input.size(); ++i) {
    const Eigen::Vector2d& v = result.residuals_mm[i];
    out << YAML::Flow << YAML::BeginMap;
    out << YAML::Key << "point" << YAML::Value << input[i].name;
    if (frames) out << YAML::Key << "frame" << YAML::Value << used[i]->frame;
    out << YAML::Key << "vx_mm" << YAML::Value << v.x() << YAML::Key << "vy_mm" << YAML::Value
        << v.y();
    if (pixel_mm > 0.0) {
      out << YAML::Key << "vx_px" << YAML::Value << v.x() / pixel_mm << YAML::Key << "vy_px"
          << YAML::Value << v.y() / pixel_mm;
      ss_px += v.squaredNorm() / (pixel_mm * pixel_mm);
      if (v.norm() / pixel_mm > max_px) {
        max_px = v.norm() / pixel_mm;
        worst = input[i].name;
      }
    }
    out << YAML::EndMap;
  }
  out << YAML::EndSeq << YAML::EndMap;
  WriteFileAtomic(out_path, std::string(out.c_str()) + "\n");

  if (!FLAGS_quiet) {
    std::cout << "resect " << camera_name << " (" << SolverName(Solver::kLess) << "): "
              << input.size() << " control observations";
    if (other_points > 0) std::cout << " (" << other_points << " of non-control points ignored)";
    std::cout << " -> " << out_path << "\n\n";
    EopColumn column{camera_name, eop, sigma, std::nullopt};
    if (has_reference) column.reference = camera.eop();
    PrintEopTable(std::cout, {column}, "rig file");
    std::cout << Format("\nsigma0 %.4f, redundancy %d, iterations %d", result.sigma0_hat,
                        result.redundancy, result.iterations);
    if (pixel_mm > 0.0) {
      std::cout << Format(", residual rms %.3f px, max %.3f px (point %s)",
                          std::sqrt(ss_px / (2.0 * input.size())), max_px, worst.c_str());
    }
    std::cout << "\n(sigmas with the a priori sigma0 = 1; scale by sigma0 for the a posteriori ones)\n";
  }
  return 0;
}

}  // namespace apps
}  // namespace collinear
