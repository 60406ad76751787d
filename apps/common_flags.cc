#include "apps/common_flags.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <map>
#include <utility>

#include "apps/report.h"
#include "estimation/atomic_file.h"
#include "estimation/errors.h"

DEFINE_string(rig, "", "rig YAML file (cameras with iop, eop; see README 'Rig files')");
DEFINE_string(observations,
              "",
              "observation CSV: camera,point and c,r (pixels) or x_mm,y_mm (mm); optional frame, "
              "sigma_px or sigma_mm");
DEFINE_string(control, "", "control-point CSV: point,X,Y,Z (m), optional sX,sY,sZ (m)");
DEFINE_string(output, "", "output file (written atomically: complete or not at all)");
DEFINE_string(output_dir, "", "output folder (files written atomically)");
DEFINE_string(camera, "", "name of a camera of the rig");
DEFINE_string(solver, "less", "estimator: less (the LESS Gauss-Markov solvers)");
DEFINE_double(sigma_px,
              0.5,
              "sigma of an image coordinate, pixels: the a priori sigma of observations without a "
              "sigma column (demo: also the simulated noise)");
DEFINE_string(weight_model,
              "propagated",
              "how an observation sigma weights the corrected coordinates: propagated (through "
              "the lens correction's Jacobian) or isotropic (PhotoModeler's convention)");
DEFINE_bool(quiet, false, "print nothing but errors");
DEFINE_int32(seed, 1, "seed of every random choice (reproducible runs)");
DEFINE_int64(frames,
             0,
             "number of frames or frame sets (render: to render; track, virtual-rig: stop after; "
             "motion-sim: positions); 0: the job's default");
DEFINE_string(report, "", "text report file (written atomically)");
DEFINE_string(plot, "", "plot PNG (written atomically)");

namespace collinear {
namespace apps {

std::string RequiredFlag(const char* name, const std::string& value) {
  if (value.empty()) throw InputError(std::string("flag --") + name + " is required");
  return value;
}

const char* SolverName(Solver solver) {
  switch (solver) {
    case Solver::kLess:
      return "less";
  }
  return "?";
}

Solver SolverFromName(const std::string& name) {
  if (name == "less") return Solver::kLess;
  throw InputError("", 0, "--solver",
                   "unknown or unavailable solver '" + name + "' (available: less)");
}

ObservationReadOptions ObservationOptionsFromFlags() {
  if (!(FLAGS_sigma_px > 0.0) || !std::isfinite(FLAGS_sigma_px)) {
    throw InputError("", 0, "--sigma_px", "must be a finite number > 0");
  }
  ObservationReadOptions options;
  options.default_sigma_px = FLAGS_sigma_px;
  return options;
}

WeightModel WeightModelFromFlags() {
  try {
    return WeightModelFromName(FLAGS_weight_model);
  } catch (const InputError& e) {
    throw InputError("", 0, "--weight_model", e.what());
  }
}

namespace {
template <typename Options>
Options Checked(Options options, const char* what) {
  std::string error;
  if (!options.Check(&error)) throw InputError("", 0, what, error);
  return options;
}
}  // namespace

IntersectionOptions IntersectionOptionsFromFlags() {
  IntersectionOptions options;
  options.weight_model = WeightModelFromFlags();
  return Checked(options, "intersection options");
}

ResectionOptions ResectionOptionsFromFlags() {
  ResectionOptions options;
  options.weight_model = WeightModelFromFlags();
  return Checked(options, "resection options");
}

std::vector<ObservationGroup> GroupByFramePoint(const std::vector<Observation>& observations) {
  std::map<std::pair<int64_t, std::string>, int> index;
  std::vector<ObservationGroup> groups;
  for (int i = 0; i < static_cast<int>(observations.size()); ++i) {
    const Observation& o = observations[i];
    auto [it, inserted] =
        index.emplace(std::make_pair(o.frame, o.point), static_cast<int>(groups.size()));
    if (inserted) groups.push_back({o.frame, o.point, {}});
    groups[it->second].indices.push_back(i);
  }
  // Frames ascending; within a frame the order of first appearance (stable).
  std::stable_sort(
      groups.begin(), groups.end(),
      [](const ObservationGroup& a, const ObservationGroup& b) { return a.frame < b.frame; });
  return groups;
}

void CheckPartners(const std::vector<ObservationGroup>& groups,
                   const std::vector<Observation>& observations,
                   const Rig& rig,
                   const std::string& path) {
  for (const ObservationGroup& g : groups) {
    // ReadObservations refuses a repeated (frame, camera, point), so distinct observations of a
    // group are distinct cameras.
    if (g.indices.size() >= 2) continue;
    const Observation& o = observations[g.indices.front()];
    throw InputError(path, o.line, "point",
                     "point '" + o.point + "'" +
                         (o.frame >= 0 ? " in frame " + std::to_string(o.frame) : "") +
                         " is seen by " + rig.cameras.at(o.camera).name() +
                         " only: intersection needs it in two or more cameras");
  }
}

std::vector<IntersectionObservation> IntersectionInput(
    const ObservationGroup& group, const std::vector<Observation>& observations) {
  std::vector<IntersectionObservation> input;
  input.reserve(group.indices.size());
  for (int i : group.indices) {
    const Observation& o = observations[i];
    input.push_back({o.camera, o.measured, o.sigma_mm});
  }
  return input;
}

std::vector<IntersectionResult> IntersectGroups(const Rig& rig,
                                                const std::vector<Observation>& observations,
                                                const std::vector<ObservationGroup>& groups,
                                                const IntersectionOptions& options,
                                                const std::string& path) {
  std::vector<IntersectionResult> results(groups.size());
  for (size_t i = 0; i < groups.size(); ++i) {
    const ObservationGroup& g = groups[i];
    try {
      results[i] = IntersectPoint(rig, IntersectionInput(g, observations), options);
    } catch (const GeometryError& e) {
      throw GeometryError(path + ":" + std::to_string(observations[g.indices.front()].line) +
                          ": point '" + g.point + "'" +
                          (g.frame >= 0 ? " in frame " + std::to_string(g.frame) : "") + ": " +
                          e.what());
    }
  }
  return results;
}

void WriteIntersectedPoints(const std::string& path,
                            const std::vector<ObservationGroup>& groups,
                            const std::vector<IntersectionResult>& results) {
  AtomicFile file(path);
  std::ostream& out = file.stream();
  out << "frame,point,X,Y,Z,sX,sY,sZ,sigma0,n_cameras\n";
  for (size_t i = 0; i < groups.size(); ++i) {
    const ObservationGroup& g = groups[i];
    const IntersectionResult& r = results[i];
    const Eigen::Vector3d sigma = r.covariance.diagonal().cwiseMax(0.0).cwiseSqrt();
    if (g.frame >= 0) out << g.frame;
    // nm resolution: 1e-12 relative at survey coordinates of a few hundred metres.
    out << "," << g.point
        << Format(",%.9f,%.9f,%.9f,%.9g,%.9g,%.9g,", r.point.x(), r.point.y(), r.point.z(),
                  sigma.x(), sigma.y(), sigma.z());
    if (std::isfinite(r.sigma0_hat)) out << Format("%.6g", r.sigma0_hat);
    out << "," << g.indices.size() << "\n";
  }
  file.Commit();
}

std::string FindConfig(const std::string& name) {
  namespace fs = std::filesystem;
  std::vector<fs::path> candidates = {fs::path("configs") / name};
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) {
    const fs::path bin = exe.parent_path();
    candidates.push_back(bin / ".." / ".." / "configs" / name);
    candidates.push_back(bin / ".." / "share" / "collinear" / "configs" / name);
  }
  std::string tried;
  for (const fs::path& p : candidates) {
    if (fs::is_regular_file(p, ec)) return p.lexically_normal().string();
    tried += (tried.empty() ? "" : ", ") + p.lexically_normal().string();
  }
  throw InputError(name, 0, "", "built-in config not found (looked in " + tried + ")");
}

}  // namespace apps
}  // namespace collinear
