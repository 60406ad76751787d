#include "apps/room_survey.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <map>
#include <random>
#include <stdexcept>

#include "apps/report.h"
#include "estimation/atomic_file.h"
#include "estimation/errors.h"
#include "estimation/rig_io.h"

namespace collinear {
namespace apps {

bool RoomSurveyOptions::Check(std::string* error) const {
  auto fail = [&](const char* what) {
    *error = what;
    return false;
  };
  if (!(sigma_px > 0.0) || !std::isfinite(sigma_px)) return fail("sigma_px must be > 0");
  if (num_targets < 6) return fail("num_targets must be >= 6");
  if (num_check_points < 1) return fail("num_check_points must be >= 1");
  if (!(room_x_m > 0.0 && room_y_m > 0.0 && room_z_m > 0.0)) {
    return fail("room_x_m, room_y_m, room_z_m must be > 0");
  }
  if (!(ceiling_above_cameras_m >= 0.0 && ceiling_above_cameras_m < room_z_m)) {
    return fail("ceiling_above_cameras_m must be in [0, room_z_m)");
  }
  if (!(min_target_spacing_m >= 0.0)) return fail("min_target_spacing_m must be >= 0");
  if (min_views_per_target < 1) return fail("min_views_per_target must be >= 1");
  if (!(image_margin_px >= 0.0)) return fail("image_margin_px must be >= 0");
  if (!(check_max.array() > check_min.array()).all()) {
    return fail("check_max must exceed check_min in X, Y and Z");
  }
  return true;
}

namespace {

// The pixel of a point in a camera when it projects inside the image, margin_px from the border.
bool Observe(const Camera& camera, const Eigen::Vector3d& point, double margin_px,
             PixelPoint* pixel) {
  if (camera.ProjectToPixel(point, pixel) != ProjectionStatus::kOk) return false;
  const ImageSize& size = camera.image_size();
  return pixel->c >= margin_px - 0.5 && pixel->r >= margin_px - 0.5 &&
         pixel->c <= size.cols - 0.5 - margin_px && pixel->r <= size.rows - 0.5 - margin_px;
}

int CountViews(const Rig& rig, const Eigen::Vector3d& point, double margin_px) {
  int n = 0;
  PixelPoint p;
  for (const Camera& c : rig.cameras) n += Observe(c, point, margin_px, &p);
  return n;
}

// Observations of a point by every camera it projects into, with noise.
void AddObservations(const Rig& rig, const std::string& name, const Eigen::Vector3d& point,
                     const RoomSurveyOptions& options, std::mt19937_64* rng,
                     std::vector<Observation>* out) {
  std::normal_distribution<double> noise(0.0, options.sigma_px);
  for (int k = 0; k < static_cast<int>(rig.cameras.size()); ++k) {
    const Camera& camera = rig.cameras[k];
    PixelPoint p;
    if (!Observe(camera, point, options.image_margin_px, &p)) continue;
    p.c += noise(*rng);
    p.r += noise(*rng);
    Observation o;
    o.camera = k;
    o.point = name;
    o.measured = camera.PixelToPhoto(p);
    o.sigma_mm = options.sigma_px * camera.pixel_size_mm();
    out->push_back(o);
  }
}

std::string Name(const char* prefix, int i, int width) {
  return Format("%s%0*d", prefix, width, i);
}

// Targets on the four walls and the floor, area-weighted (Figure 3.4).
std::vector<ControlPoint> PlaceTargets(const Rig& rig, const RoomSurveyOptions& options,
                                       const Eigen::Vector3d& lo, const Eigen::Vector3d& hi,
                                       std::mt19937_64* rng) {
  const Eigen::Vector3d size = hi - lo;
  // Surfaces: floor, walls X = lo, X = hi (Y x Z), walls Y = lo, Y = hi (X x Z).
  const double areas[5] = {size.x() * size.y(), size.y() * size.z(), size.y() * size.z(),
                           size.x() * size.z(), size.x() * size.z()};
  std::discrete_distribution<int> surface(std::begin(areas), std::end(areas));
  std::uniform_real_distribution<double> u(0.0, 1.0);
  // Targets are mounted a little inside the walls' edges.
  constexpr double kEdge = 0.05;  // m
  std::vector<ControlPoint> targets;
  const int max_attempts = 2000 * options.num_targets;
  for (int attempt = 0; attempt < max_attempts &&
                        static_cast<int>(targets.size()) < options.num_targets;
       ++attempt) {
    Eigen::Vector3d p;
    for (int i = 0; i < 3; ++i) p[i] = lo[i] + kEdge + u(*rng) * (size[i] - 2 * kEdge);
    switch (surface(*rng)) {
      case 0: p.z() = lo.z(); break;
      case 1: p.x() = lo.x(); break;
      case 2: p.x() = hi.x(); break;
      case 3: p.y() = lo.y(); break;
      default: p.y() = hi.y(); break;
    }
    if (CountViews(rig, p, options.image_margin_px) < options.min_views_per_target) continue;
    bool crowded = false;
    for (const ControlPoint& t : targets) {
      crowded = crowded || (t.xyz - p).norm() < options.min_target_spacing_m;
    }
    if (crowded) continue;
    ControlPoint t;
    t.name = Name("T", static_cast<int>(targets.size()) + 1, 2);
    t.xyz = p;
    targets.push_back(t);
  }
  if (static_cast<int>(targets.size()) < options.num_targets) {
    throw GeometryError(Format("could place only %d of %d targets seen by %d camera(s) in the room",
                               static_cast<int>(targets.size()), options.num_targets,
                               options.min_views_per_target));
  }
  return targets;
}

// d point / d eop of camera k (numeric, central differences), at the rig's EOP of camera k
// replaced by eop_k: the intersected point as a function of the EOP the resection estimated.
Eigen::Matrix<double, 3, 6> PointEopJacobian(Rig* rig, int k, const Eop& eop_k,
                                             const std::vector<IntersectionObservation>& input,
                                             const IntersectionOptions& options) {
  const Eop saved = rig->cameras[k].eop();
  Eigen::Matrix<double, 3, 6> j;
  for (int i = 0; i < kNumEop; ++i) {
    const double h = i < 3 ? 1e-7 : 1e-6;  // rad, m: well above the solver's tolerance effects
    Eop plus = eop_k, minus = eop_k;
    plus[i] += h;
    minus[i] -= h;
    rig->cameras[k].set_eop(plus);
    const Eigen::Vector3d xp = IntersectPoint(*rig, input, options).point;
    rig->cameras[k].set_eop(minus);
    const Eigen::Vector3d xm = IntersectPoint(*rig, input, options).point;
    j.col(i) = (xp - xm) / (2 * h);
  }
  rig->cameras[k].set_eop(saved);
  return j;
}

}  // namespace

RoomSurveyResult RunRoomSurvey(const Rig& truth_rig, const RoomSurveyOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  std::string error;
  if (!options.Check(&error)) throw InputError("", 0, "demo options", error);
  if (truth_rig.cameras.size() < 2) throw InputError("the room survey needs two or more cameras");
  for (const Camera& c : truth_rig.cameras) {
    if (!c.has_image_geometry()) {
      throw InputError("", 0, c.name(), "the room survey needs image_size and pixel_size_mm");
    }
  }
  RoomSurveyResult result;
  result.options = options;
  result.truth_rig = truth_rig;

  Eigen::Vector3d mean = Eigen::Vector3d::Zero();
  for (const Camera& c : truth_rig.cameras) mean += c.center();
  mean /= static_cast<double>(truth_rig.cameras.size());
  const double ceiling = mean.z() + options.ceiling_above_cameras_m;
  result.room_min = {mean.x() - options.room_x_m / 2, mean.y() - options.room_y_m / 2,
                     ceiling - options.room_z_m};
  result.room_max = {mean.x() + options.room_x_m / 2, mean.y() + options.room_y_m / 2, ceiling};

  std::mt19937_64 rng(static_cast<uint64_t>(options.seed));
  result.control = PlaceTargets(truth_rig, options, result.room_min, result.room_max, &rng);
  for (const ControlPoint& t : result.control) {
    AddObservations(truth_rig, t.name, t.xyz, options, &rng, &result.control_observations);
  }

  // Resection of every camera from its noisy control observations, with no initial EOP.
  ResectionOptions resection_options;
  resection_options.weight_model = options.weight_model;
  result.resected_rig = truth_rig;
  const std::map<std::string, int> control_index = IndexByName(result.control);
  for (int k = 0; k < static_cast<int>(truth_rig.cameras.size()); ++k) {
    const Camera& truth = truth_rig.cameras[k];
    std::vector<ResectionObservation> input;
    for (const Observation& o : result.control_observations) {
      if (o.camera != k) continue;
      const int t = control_index.at(o.point);
      input.push_back({result.control[t].xyz, o.measured, o.sigma_mm, o.point});
    }
    Camera blind = truth;
    blind.set_eop(Eop{});
    RoomSurveyCamera cam;
    cam.num_observations = static_cast<int>(input.size());
    cam.resection = ResectCamera(blind, input, resection_options);
    cam.truth = truth.eop();
    cam.estimate = NearestAngleBranch(cam.resection.eop, truth.eop());
    cam.sigma = EopSigmas(cam.resection.covariance);
    result.resected_rig.cameras[k].set_eop(cam.estimate);
    result.resected_rig.cameras[k].set_eop_sigma(cam.sigma);
    result.cameras.push_back(cam);
  }

  // Check points in the tracking volume, seen by two or more cameras.
  std::uniform_real_distribution<double> u(0.0, 1.0);
  int placed = 0;
  for (int attempt = 0; placed < options.num_check_points; ++attempt) {
    if (attempt > 1000 * options.num_check_points) {
      throw GeometryError("the check volume is seen by fewer than two cameras");
    }
    Eigen::Vector3d p;
    for (int i = 0; i < 3; ++i) {
      p[i] = options.check_min[i] + u(rng) * (options.check_max[i] - options.check_min[i]);
    }
    if (CountViews(truth_rig, p, options.image_margin_px) < 2) continue;
    ++placed;
    RoomSurveyCheckPoint cp;
    cp.name = Name("C", placed, 3);
    cp.truth = p;
    result.check_points.push_back(cp);
    AddObservations(truth_rig, cp.name, p, options, &rng, &result.check_observations);
  }
  result.check_groups = GroupByFramePoint(result.check_observations);
  // Groups keep the order of first appearance: group i is check point i.
  for (size_t i = 0; i < result.check_groups.size(); ++i) {
    if (result.check_groups[i].point != result.check_points[i].name) {
      throw std::logic_error("room survey: check point groups out of order");
    }
  }

  IntersectionOptions intersection_options;
  intersection_options.weight_model = options.weight_model;
  Rig perturbed = result.resected_rig;
  for (size_t i = 0; i < result.check_groups.size(); ++i) {
    const ObservationGroup& g = result.check_groups[i];
    RoomSurveyCheckPoint& cp = result.check_points[i];
    const std::vector<IntersectionObservation> input =
        IntersectionInput(g, result.check_observations);
    cp.resected = IntersectPoint(result.resected_rig, input, intersection_options);
    cp.true_rig = IntersectPoint(truth_rig, input, intersection_options);
    // Each camera's EOP error is independent of the others (separate resections) and of the
    // check observations: C = C_obs + sum_k J_k C_eop,k J_k^T.
    cp.covariance_with_eop = cp.resected.covariance;
    for (const IntersectionObservation& o : input) {
      const RoomSurveyCamera& cam = result.cameras[o.camera];
      // The Jacobian at the EOP as the solver returned it (the same rotation as the nearest
      // branch), so that its covariance applies unchanged.
      const Eigen::Matrix<double, 3, 6> j =
          PointEopJacobian(&perturbed, o.camera, cam.resection.eop, input, intersection_options);
      cp.covariance_with_eop += j * cam.resection.covariance * j.transpose();
    }
  }
  result.seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

namespace {

CheckPointStats Stats(const RoomSurveyResult& r, bool true_rig, bool with_eop) {
  CheckPointStats s;
  const double n = static_cast<double>(r.check_points.size());
  for (const RoomSurveyCheckPoint& cp : r.check_points) {
    const IntersectionResult& x = true_rig ? cp.true_rig : cp.resected;
    const Eigen::Matrix3d& c = with_eop ? cp.covariance_with_eop : x.covariance;
    const Eigen::Vector3d e = x.point - cp.truth;
    s.rmse_m += e.cwiseAbs2();
    s.rms_sigma_m += c.diagonal();
    s.mean_chi2_per_dof += e.dot(c.ldlt().solve(e)) / 3.0;
  }
  s.rmse_3d_m = std::sqrt(s.rmse_m.sum() / n);
  s.rms_sigma_3d_m = std::sqrt(s.rms_sigma_m.sum() / n);
  s.rmse_m = (s.rmse_m / n).cwiseSqrt();
  s.rms_sigma_m = (s.rms_sigma_m / n).cwiseSqrt();
  s.mean_chi2_per_dof /= n;
  return s;
}

}  // namespace

RoomSurveySummary Summarize(const RoomSurveyResult& r) {
  RoomSurveySummary s;
  double zz = 0.0, s0 = 0.0;
  for (const RoomSurveyCamera& c : r.cameras) {
    for (int i = 0; i < kNumEop; ++i) {
      const double z = (c.estimate[i] - c.truth[i]) / c.sigma[i];
      zz += z * z;
      s.eop_z_max = std::max(s.eop_z_max, std::abs(z));
    }
    s0 += c.resection.sigma0_hat * c.resection.sigma0_hat;
  }
  s.eop_z_rms = std::sqrt(zz / (kNumEop * r.cameras.size()));
  s.resection_sigma0_rms = std::sqrt(s0 / r.cameras.size());
  double c0 = 0.0, t0 = 0.0;
  for (const RoomSurveyCheckPoint& cp : r.check_points) {
    c0 += cp.resected.sigma0_hat * cp.resected.sigma0_hat;
    t0 += cp.true_rig.sigma0_hat * cp.true_rig.sigma0_hat;
  }
  s.check_sigma0_rms = std::sqrt(c0 / r.check_points.size());
  s.true_rig_check_sigma0_rms = std::sqrt(t0 / r.check_points.size());
  s.true_rig = Stats(r, true, false);
  s.resected = Stats(r, false, false);
  s.resected_with_eop = Stats(r, false, true);
  return s;
}

void PrintRoomSurveyReport(std::ostream& out, const RoomSurveyResult& r) {
  const RoomSurveyOptions& o = r.options;
  const RoomSurveySummary s = Summarize(r);
  out << "collinear demo: survey of the dissertation's room, " << r.rig_path
      << " (its EOP, Table 3.2, as the truth)\n"
      << Format("  room %.1f x %.1f x %.1f m: X %.2f..%.2f, Y %.2f..%.2f, Z %.2f..%.2f m\n",
                o.room_x_m, o.room_y_m, o.room_z_m, r.room_min.x(), r.room_max.x(),
                r.room_min.y(), r.room_max.y(), r.room_min.z(), r.room_max.z())
      << Format("  %d control targets on the walls and the floor, image noise %.2f px, seed %d\n",
                static_cast<int>(r.control.size()), o.sigma_px, o.seed)
      << "  targets observed:";
  for (size_t k = 0; k < r.cameras.size(); ++k) {
    out << " " << r.truth_rig.cameras[k].name() << " " << r.cameras[k].num_observations;
  }
  out << "\n\nExterior orientation by space resection (LESS, no initial EOP), shaped like Table "
         "3.2\n(sigmas with the a priori sigma0 = 1)\n\n";
  std::vector<EopColumn> columns;
  for (size_t k = 0; k < r.cameras.size(); ++k) {
    const RoomSurveyCamera& c = r.cameras[k];
    columns.push_back({r.truth_rig.cameras[k].name(), c.estimate, c.sigma, c.truth});
  }
  PrintEopTable(out, columns, "truth");
  auto camera_row = [&](const char* label, auto cell) {
    out << Format("%-22s", label);
    for (const RoomSurveyCamera& c : r.cameras) out << Format("%15s", cell(c).c_str());
    out << "\n";
  };
  camera_row("sigma0", [](const RoomSurveyCamera& c) {
    return Format("%.4f", c.resection.sigma0_hat);
  });
  camera_row("redundancy", [](const RoomSurveyCamera& c) {
    return Format("%d", c.resection.redundancy);
  });
  camera_row("iterations", [](const RoomSurveyCamera& c) {
    return Format("%d", c.resection.iterations);
  });
  out << Format("\nEOP error/sigma over %d parameters: rms %.2f, max %.2f (expected about 1 and "
                "below 4)\n",
                static_cast<int>(kNumEop * r.cameras.size()), s.eop_z_rms, s.eop_z_max);

  int min_views = 99, max_views = 0;
  for (const ObservationGroup& g : r.check_groups) {
    min_views = std::min(min_views, static_cast<int>(g.indices.size()));
    max_views = std::max(max_views, static_cast<int>(g.indices.size()));
  }
  out << Format("\nCheck points: %d in X %.1f-%.1f, Y %.1f-%.1f, Z %.1f-%.1f m, each seen by %d-%d "
                "cameras, intersected by LESS\n\n",
                static_cast<int>(r.check_points.size()), o.check_min.x(), o.check_max.x(),
                o.check_min.y(), o.check_max.y(), o.check_min.z(), o.check_max.z(), min_views,
                max_views)
      << Format("%-34s%28s%28s%11s%10s\n", "", "RMSE X, Y, Z; 3D [mm]",
                "rms sigma X, Y, Z; 3D [mm]", "RMSE/sig", "chi2/dof");
  auto stats_row = [&](const char* label, const CheckPointStats& c) {
    out << Format("%-34s %6.3f %6.3f %6.3f; %5.3f %6.3f %6.3f %6.3f; %5.3f %10.3f %9.3f\n", label,
                  1e3 * c.rmse_m.x(), 1e3 * c.rmse_m.y(), 1e3 * c.rmse_m.z(), 1e3 * c.rmse_3d_m,
                  1e3 * c.rms_sigma_m.x(), 1e3 * c.rms_sigma_m.y(), 1e3 * c.rms_sigma_m.z(),
                  1e3 * c.rms_sigma_3d_m, c.rmse_3d_m / c.rms_sigma_3d_m, c.mean_chi2_per_dof);
  };
  stats_row("true rig (image noise only)", s.true_rig);
  stats_row("resected rig, sigma of the obs.", s.resected);
  stats_row("resected rig, sigma incl. EOP", s.resected_with_eop);
  out << Format("\nestimated sigma0, rms: resections %.3f, check points with the true rig %.3f "
                "(both expected 1),\n  with the resected rig %.3f (above 1: the EOP errors make "
                "the rays disagree)\n",
                s.resection_sigma0_rms, s.true_rig_check_sigma0_rms, s.check_sigma0_rms)
      << "(the resected-rig errors share each camera's one EOP error, so they scatter as one draw "
         "of it;\n the observation-only sigmas leave that error out)\n"
      << Format("job time %.2f s\n", r.seconds);
}

std::vector<std::string> WriteRoomSurveyFiles(const std::string& dir,
                                              const RoomSurveyResult& r) {
  namespace fs = std::filesystem;
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec || !fs::is_directory(dir)) {
    throw InputError(dir, 0, "--output_dir", "cannot create the output folder");
  }
  auto path = [&](const char* name) { return (fs::path(dir) / name).string(); };
  std::vector<std::string> written;
  WriteControlPoints(path("control.csv"), r.control);
  written.push_back(path("control.csv"));
  WriteObservations(path("observations.csv"), r.truth_rig, r.control_observations);
  written.push_back(path("observations.csv"));
  WriteObservations(path("check_observations.csv"), r.truth_rig, r.check_observations);
  written.push_back(path("check_observations.csv"));
  std::vector<ControlPoint> truth;
  for (const RoomSurveyCheckPoint& cp : r.check_points) {
    ControlPoint p;
    p.name = cp.name;
    p.xyz = cp.truth;
    truth.push_back(p);
  }
  WriteControlPoints(path("check_truth.csv"), truth);
  written.push_back(path("check_truth.csv"));
  WriteRig(path("rig.yaml"), r.resected_rig);
  written.push_back(path("rig.yaml"));
  std::vector<IntersectionResult> results;
  for (const RoomSurveyCheckPoint& cp : r.check_points) results.push_back(cp.resected);
  WriteIntersectedPoints(path("points.csv"), r.check_groups, results);
  written.push_back(path("points.csv"));
  return written;
}

}  // namespace apps
}  // namespace collinear
