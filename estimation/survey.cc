#include "estimation/survey.h"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <map>
#include <set>
#include <sstream>

#include <yaml-cpp/yaml.h>

#include "estimation/atomic_file.h"
#include "estimation/bundle_less.h"
#include "estimation/errors.h"
#include "estimation/intersection.h"
#include "estimation/resection.h"
#include "estimation/rig_io.h"

namespace collinear {

const char* SurveySolverName(SurveySolver solver) {
  return solver == SurveySolver::kCeres ? "ceres" : "less";
}

SurveySolver SurveySolverFromName(const std::string& name) {
  if (name == "ceres") return SurveySolver::kCeres;
  if (name == "less") return SurveySolver::kLess;
  throw InputError("", 0, "solver", "unknown solver '" + name + "' (ceres|less)");
}

bool SurveyOptions::Check(std::string* error) const {
  if (num_threads < 1) {
    *error = "num_threads must be >= 1";
    return false;
  }
  if (max_iterations < 1) {
    *error = "max_iterations must be >= 1";
    return false;
  }
  if (!(loss_scale_sigma > 0.0)) {
    *error = "loss_scale_sigma must be > 0";
    return false;
  }
  if (solver == SurveySolver::kLess && (loss != LossKind::kNone || snooping)) {
    *error = "solver: the LESS path has no robust loss or data snooping (use --solver=ceres)";
    return false;
  }
  if (snooping && !snooping_options.Check(error)) {
    *error = "snooping_options: " + *error;
    return false;
  }
  return true;
}

Network BuildSurveyNetwork(const SurveyInput& input,
                           const SurveyOptions& options,
                           std::vector<bool>* resected,
                           int* single_ray_dropped) {
  const int num_cameras = static_cast<int>(input.rig.cameras.size());
  if (num_cameras == 0) throw InputError("", 0, "rig", "the rig has no camera");
  Network network;
  network.weight_model = options.weight_model;
  network.photos = input.rig.cameras;
  // Points: control first, then tie points in order of first observation.
  std::map<std::string, int> point_index;
  for (const ControlPoint& c : input.control) {
    NetworkPoint p;
    p.name = c.name;
    p.xyz = c.xyz;
    p.kind = c.sigma_m ? NetworkPoint::Kind::kWeightedControl : NetworkPoint::Kind::kFixedControl;
    if (c.sigma_m) p.sigma_m = *c.sigma_m;
    point_index[c.name] = static_cast<int>(network.points.size());
    network.points.push_back(p);
  }
  const int num_control = static_cast<int>(network.points.size());
  std::map<std::string, std::set<int>> cameras_of_tie;
  for (const Observation& o : input.observations) {
    if (o.camera < 0 || o.camera >= num_cameras) {
      throw InputError(input.observations_path, o.line, "camera", "camera index out of range");
    }
    if (!point_index.count(o.point) || point_index[o.point] >= num_control) {
      cameras_of_tie[o.point].insert(o.camera);
    }
  }

  // Step 1: initial EOP, by resection where the rig has none.
  resected->assign(num_cameras, false);
  for (int c = 0; c < num_cameras; ++c) {
    if (input.has_eop.empty() || input.has_eop[c]) continue;
    std::vector<ResectionObservation> obs;
    for (const Observation& o : input.observations) {
      if (o.camera != c) continue;
      const auto it = point_index.find(o.point);
      if (it == point_index.end() || it->second >= num_control) continue;
      ResectionObservation r;
      r.point = network.points[it->second].xyz;
      r.measured = o.measured;
      r.sigma_mm = o.sigma_mm;
      r.name = o.point;
      obs.push_back(r);
    }
    if (obs.size() < 3) {
      throw GeometryError("camera " + input.rig.cameras[c].name() +
                          " has no EOP in the rig and observes " + std::to_string(obs.size()) +
                          " control points: a resection needs at least three");
    }
    ResectionOptions ro;
    ro.weight_model = options.weight_model;
    const ResectionResult r = ResectCamera(network.photos[c], obs, ro);
    network.photos[c].set_eop(r.eop);
    (*resected)[c] = true;
  }

  // Step 2: tie points from intersection; single-ray tie points cannot be determined.
  Rig oriented;
  oriented.cameras = network.photos;
  *single_ray_dropped = 0;
  std::set<std::string> single_ray;
  for (const auto& [name, cams] : cameras_of_tie) {
    if (cams.size() < 2) {
      single_ray.insert(name);
      continue;
    }
    std::vector<IntersectionObservation> obs;
    for (const Observation& o : input.observations) {
      if (o.point != name) continue;
      IntersectionObservation io;
      io.camera = o.camera;
      io.measured = o.measured;
      io.sigma_mm = o.sigma_mm;
      obs.push_back(io);
    }
    IntersectionOptions io_options;
    io_options.weight_model = options.weight_model;
    IntersectionResult r;
    try {
      r = IntersectPoint(oriented, obs, io_options);
    } catch (const GeometryError& e) {
      throw GeometryError("tie point " + name + ": " + e.what());
    }
    NetworkPoint p;
    p.name = name;
    p.xyz = r.point;
    p.kind = NetworkPoint::Kind::kUnknown;
    point_index[name] = static_cast<int>(network.points.size());
    network.points.push_back(p);
  }
  for (const Observation& o : input.observations) {
    if (single_ray.count(o.point)) {
      ++*single_ray_dropped;
      continue;
    }
    NetworkObservation n;
    n.photo = o.camera;
    n.point = point_index.at(o.point);
    n.measured = o.measured;
    n.sigma_mm = o.sigma_mm;
    n.frame = o.frame;
    n.source_line = o.line;
    network.observations.push_back(n);
  }
  return network;
}

namespace {

// The observation residuals of the result, from the adjusted network's residual e (mm) of each
// network observation.
void AddResidual(const Network& network, int observation, const Eigen::Vector2d& e_mm,
                 const Eigen::Vector2d& whitened, SurveyResult* result) {
  const NetworkObservation& o = network.observations[observation];
  const Camera& cam = network.photos[o.photo];
  SurveyResidual s;
  s.camera = cam.name();
  s.point = network.points[o.point].name;
  const double ps = cam.has_image_geometry() ? cam.pixel_size_mm() : 1.0;
  s.e_px = e_mm / ps;
  if (cam.has_image_geometry()) {
    const PixelPoint px = cam.PhotoToPixel(o.measured);
    s.measured_px = {px.c, px.r};
  }
  s.normalized = whitened.norm();
  result->residuals.push_back(s);
}

// The LESS bundle adjustment (bundle_less.h) of the same network: IOP held, every photo free,
// control fixed or weighted as the network says.
void FillFromLess(const Network& network, SurveyResult* result) {
  BundleLessOptions less;
  less.compute_covariance = true;
  const BundleLessResult r = BundleAdjustLess(network, less);
  const double s0 = std::isfinite(r.sigma0_hat) ? r.sigma0_hat : 0.0;
  result->rig.cameras = network.photos;
  for (size_t c = 0; c < network.photos.size(); ++c) {
    Camera& cam = result->rig.cameras[c];
    cam.set_eop(r.eops[c]);
    Eop sigma;
    for (int k = 0; k < kNumEop; ++k) sigma[k] = s0 * std::sqrt(std::max(0.0, r.photo_covariance[c](k, k)));
    cam.set_eop_sigma(sigma);
  }
  result->sigma0 = s0;
  result->redundancy = r.redundancy;
  result->num_observations = static_cast<int>(network.observations.size());
  result->num_parameters = r.num_unknowns;
  result->iterations = r.iterations;
  result->solver = "less (Gauss-Markov, points eliminated)";
  for (size_t p = 0; p < network.points.size(); ++p) {
    result->point_names.push_back(network.points[p].name);
    result->points.push_back(r.points[p]);
    result->point_sigma.push_back(s0 * r.point_covariance[p].diagonal().cwiseMax(0.0).cwiseSqrt());
  }
  for (size_t i = 0; i < network.observations.size(); ++i) {
    const NetworkObservation& o = network.observations[i];
    const Eigen::Matrix2d w = ObservationSqrtInformation(network.photos[o.photo], o.measured,
                                                         o.sigma_mm, network.weight_model);
    AddResidual(network, static_cast<int>(i), r.residuals_mm[i], w * r.residuals_mm[i], result);
  }
}

}  // namespace

SurveyResult RunSurvey(const SurveyInput& input, const SurveyOptions& options) {
  std::string error;
  if (!options.Check(&error)) throw InputError("", 0, "survey options", error);
  SurveyResult result;
  const Network network =
      BuildSurveyNetwork(input, options, &result.resected, &result.num_single_ray_dropped);
  for (const Camera& c : network.photos) result.initial_eop.push_back(c.eop());
  for (const NetworkPoint& p : network.points) {
    if (p.kind == NetworkPoint::Kind::kUnknown) {
      ++result.num_tie_points;
    } else {
      ++result.num_control;
    }
  }
  if (result.num_single_ray_dropped > 0) {
    result.warnings.push_back(std::to_string(result.num_single_ray_dropped) +
                              " observations of tie points seen by one camera only were left out");
  }
  if (options.solver == SurveySolver::kLess) {
    FillFromLess(network, &result);
    return result;
  }

  AdjustmentConfig config;  // IOP held, every EOP component and tie point free, control datum
  SolveOptions solve;
  solve.num_threads = options.num_threads;
  solve.max_iterations = options.max_iterations;
  solve.loss = options.loss;
  solve.loss_scale_sigma = options.loss_scale_sigma;
  solve.compute_covariance = true;
  solve.progress = options.progress;
  // A weakly held datum (weighted control) leaves directions with sigmas of mm in which a cost
  // change of 1e-12 relative still hides a displacement of ~1e-4 sigma: converge on the step and
  // the cost change to near round-off instead, as LESS's sigma-scaled test does.
  solve.function_tolerance = 1e-16;
  solve.parameter_tolerance = 1e-14;

  AdjustmentResult adjustment;
  if (options.snooping) {
    SnoopingResult s = AdjustWithDataSnooping(network, config, solve, options.snooping_options);
    adjustment = std::move(s.adjustment);
    for (const RejectedObservation& r : s.rejected) {
      SurveyRejected out;
      out.camera = network.photos[r.photo].name();
      out.point = network.points[r.point].name;
      out.statistic = r.statistic;
      out.line = network.observations[r.observation].source_line;
      result.rejected.push_back(out);
    }
  } else {
    adjustment = Adjust(network, config, solve);
  }
  if (!adjustment.converged) {
    result.warnings.push_back("the adjustment did not converge: " + adjustment.solver_report);
  }
  for (const std::string& w : adjustment.warnings) result.warnings.push_back(w);

  result.rig.cameras = adjustment.network.photos;
  for (size_t c = 0; c < result.rig.cameras.size(); ++c) {
    result.rig.cameras[c].set_eop_sigma(adjustment.EopSigma(static_cast<int>(c), true));
  }
  result.sigma0 = adjustment.sigma0_hat;
  result.redundancy = adjustment.redundancy;
  result.num_observations = adjustment.num_observations;
  result.num_parameters = adjustment.num_parameters;
  result.iterations = adjustment.iterations;
  result.solve_time_s = adjustment.solve_time_s;
  result.solver = std::string("ceres ") + adjustment.linear_solver;
  for (size_t p = 0; p < adjustment.network.points.size(); ++p) {
    result.point_names.push_back(adjustment.network.points[p].name);
    result.points.push_back(adjustment.network.points[p].xyz);
    result.point_sigma.push_back(adjustment.PointSigma(static_cast<int>(p), true));
  }
  for (const ObservationResidual& r : adjustment.residuals) {
    AddResidual(network, r.observation, r.e_mm, r.whitened, &result);
  }
  return result;
}

void WriteSurveyRig(const std::string& path, const SurveyResult& result) {
  YAML::Emitter out;
  out.SetDoublePrecision(15);
  out << YAML::BeginMap << YAML::Key << "cameras" << YAML::Value << YAML::BeginSeq;
  for (const Camera& c : result.rig.cameras) EmitCamera(out, c);
  out << YAML::EndSeq;
  out << YAML::Key << "sigma0" << YAML::Value << result.sigma0;
  out << YAML::Key << "redundancy" << YAML::Value << result.redundancy;
  out << YAML::Key << "rejected" << YAML::Value << YAML::BeginSeq;
  for (const SurveyRejected& r : result.rejected) {
    out << YAML::Flow << YAML::BeginMap << YAML::Key << "camera" << YAML::Value << r.camera
        << YAML::Key << "point" << YAML::Value << r.point << YAML::Key << "statistic"
        << YAML::Value << r.statistic << YAML::EndMap;
  }
  out << YAML::EndSeq << YAML::EndMap;
  WriteFileAtomic(path, std::string(out.c_str()) + "\n");
}

std::string SurveyReport(const SurveyResult& result, int largest_residuals) {
  std::ostringstream r;
  r << "Survey: " << result.rig.cameras.size() << " cameras, " << result.num_control
    << " control points, " << result.num_tie_points << " tie points, "
    << result.num_observations << " observations (" << 2 * result.num_observations
    << " coordinates)\n"
    << "solver " << result.solver << ", " << result.iterations << " iterations, "
    << std::setprecision(3) << result.solve_time_s << " s\n";
  for (size_t c = 0; c < result.resected.size(); ++c) {
    if (result.resected[c]) {
      r << "initial EOP of " << result.rig.cameras[c].name() << " by resection\n";
    }
  }
  r << "\nEstimated exterior orientation parameters (values, then +- a posteriori sigma)\n";
  // Table 3.2: one row per parameter, one column per camera, four cameras per block.
  static const char* kRows[kNumEop] = {"omega [rad]", "phi [rad]", "kappa [rad]",
                                       "XL [m]",      "YL [m]",    "ZL [m]"};
  const size_t n = result.rig.cameras.size();
  for (size_t first = 0; first < n; first += 4) {
    const size_t last = std::min(n, first + 4);
    r << "\n" << std::left << std::setw(13) << "EOP";
    for (size_t c = first; c < last; ++c) {
      r << std::right << std::setw(16) << result.rig.cameras[c].name();
    }
    r << "\n";
    for (int k = 0; k < kNumEop; ++k) {
      r << std::left << std::setw(13) << kRows[k];
      for (size_t c = first; c < last; ++c) {
        r << std::right << std::setw(16) << std::fixed << std::setprecision(k < 3 ? 8 : 5)
          << result.rig.cameras[c].eop()[k];
      }
      r << "\n" << std::setw(13) << "";
      for (size_t c = first; c < last; ++c) {
        const double s = result.rig.cameras[c].eop_sigma() ? (*result.rig.cameras[c].eop_sigma())[k]
                                                            : 0.0;
        std::ostringstream v;
        v << "+-" << std::fixed << std::setprecision(k < 3 ? 8 : 5) << s;
        r << std::right << std::setw(16) << v.str();
      }
      r << "\n";
    }
  }
  r << std::defaultfloat << std::setprecision(6) << "\nsigma0 (a posteriori)   " << result.sigma0
    << "\nredundancy              " << result.redundancy << "  (" << 2 * result.num_observations
    << " coordinates + prior rows - " << result.num_parameters << " parameters)\n";
  double ss = 0.0;
  for (const SurveyResidual& s : result.residuals) ss += s.e_px.squaredNorm();
  if (!result.residuals.empty()) {
    r << "RMS residual            " << std::sqrt(ss / result.residuals.size()) << " px per point\n";
  }
  std::vector<const SurveyResidual*> sorted;
  for (const SurveyResidual& s : result.residuals) sorted.push_back(&s);
  std::sort(sorted.begin(), sorted.end(), [](const SurveyResidual* a, const SurveyResidual* b) {
    return a->normalized > b->normalized;
  });
  r << "\nLargest residuals (px, photo frame x right, y up; |W e| in sigmas)\n";
  for (int i = 0; i < largest_residuals && i < static_cast<int>(sorted.size()); ++i) {
    const SurveyResidual& s = *sorted[i];
    r << "  " << std::left << std::setw(12) << s.camera << " point " << std::setw(8) << s.point
      << std::right << std::fixed << std::setprecision(3) << " ex " << std::setw(8) << s.e_px.x()
      << " ey " << std::setw(8) << s.e_px.y() << "  |We| " << std::setprecision(2)
      << s.normalized << "\n";
  }
  r << std::defaultfloat << "\nRejected observations: " << result.rejected.size() << "\n";
  for (const SurveyRejected& s : result.rejected) {
    r << "  " << s.camera << " point " << s.point << " statistic " << std::setprecision(4)
      << s.statistic << (s.line ? " (observations line " + std::to_string(s.line) + ")" : "")
      << "\n";
  }
  for (const std::string& w : result.warnings) r << "warning: " << w << "\n";
  return r.str();
}

}  // namespace collinear
