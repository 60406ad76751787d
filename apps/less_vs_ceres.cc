#include "apps/less_vs_ceres.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <map>
#include <random>
#include <stdexcept>

#include "apps/report.h"
#include "apps/room_survey.h"
#include "estimation/bal.h"
#include "estimation/intersection.h"
#include "estimation/resection.h"
#include "tests/builder_fixtures.h"

namespace collinear {
namespace apps {
namespace {

constexpr double kEstimateFloor = 1.0;  // rad, m
constexpr double kIopFloor = 1e-3;      // mm, mm^-k
constexpr double kLongSolveS = 2.0;     // a solve this long is timed once, s

void AddEop(const Eop& eop, const Eop& sigma, PathOutcome* out) {
  for (int i = 0; i < kNumEop; ++i) {
    out->estimates.push_back(eop[i]);
    out->floors.push_back(kEstimateFloor);
    out->angles.push_back(i < 3);
    out->sigmas.push_back(sigma[i]);
  }
}

void AddPoint(const Eigen::Vector3d& xyz, const Eigen::Vector3d& sigma, PathOutcome* out) {
  for (int k = 0; k < 3; ++k) {
    out->estimates.push_back(xyz[k]);
    out->floors.push_back(kEstimateFloor);
    out->angles.push_back(false);
    out->sigmas.push_back(sigma[k]);
  }
}

Eigen::Vector3d SqrtDiagonal(const Eigen::Matrix3d& c) {
  return c.diagonal().cwiseMax(0.0).cwiseSqrt();
}

double WrapAngle(double a) {
  a = std::remainder(a, 2.0 * M_PI);  // [-pi, pi]
  return a;
}

}  // namespace

SolveOptions SuiteSolveOptions(const BenchSuiteOptions& options) {
  SolveOptions s;
  s.num_threads = options.ceres_threads;
  if (options.tight) {
    s.function_tolerance = 1e-16;
    s.gradient_tolerance = 1e-20;
    s.parameter_tolerance = 1e-16;
    s.max_iterations = 200;
  }
  // Nadir blocks correlate phi with XL and omega with YL above 0.95 by their geometry; the
  // warnings would only flood the benchmark's output.
  s.correlation_warning_threshold = 1.0;
  return s;
}

LessOptions SuiteLessOptions(const BenchSuiteOptions& options) {
  LessOptions l;
  if (options.tight) {
    l.tolerance_sigma = 1e-8;  // 1e-10 is below the noise floor of a 300-photo block
    l.max_iterations = 50;
  }
  return l;
}

namespace {

BundleLessOptions SuiteBundleOptions(const BenchSuiteOptions& options) {
  BundleLessOptions b;
  b.less = SuiteLessOptions(options);
  return b;
}

std::string Sizes(int photos, int points, int observations) {
  char buf[96];
  std::snprintf(buf, sizeof(buf), "%d photos, %d points, %d obs", photos, points, observations);
  return buf;
}

// Eight cameras looking at the room volume: the room rig, then four on the walls.
std::vector<Camera> EightCameras() {
  std::vector<Camera> cams = testing::RoomCameras();
  const Eigen::Vector3d target(149.85, 246.75, 351.4);
  const Eigen::Vector3d wall[4] = {
      {145.5, 246.7, 351.8}, {154.2, 246.8, 351.6}, {149.9, 242.5, 352.0}, {149.8, 251.0, 351.2}};
  for (int i = 0; i < 4; ++i) {
    const Camera& like = cams[i];
    cams.emplace_back("WALL" + std::to_string(i + 4), like.iop(),
                      testing::LookAt(wall[i], target, 0.0), like.image_size(),
                      like.pixel_size_mm());
  }
  return cams;
}

Rig RigOf(const Network& net) {
  Rig rig;
  rig.cameras = net.photos;
  return rig;
}

// The demo's room as a Network: the true rig, the targets as fixed control, the noisy
// observations of the targets.
Network RoomNetwork(const BenchSuiteOptions& options) {
  Rig truth;
  truth.cameras = testing::RoomCameras();
  RoomSurveyOptions ro;
  ro.seed = options.seed;
  ro.sigma_px = options.sigma_px;
  ro.num_check_points = 1;
  const RoomSurveyResult room = RunRoomSurvey(truth, ro);
  Network net;
  net.photos = truth.cameras;
  std::map<std::string, int> index;
  for (const ControlPoint& c : room.control) {
    NetworkPoint p;
    p.name = c.name;
    p.xyz = c.xyz;
    p.kind = NetworkPoint::Kind::kFixedControl;
    index[c.name] = static_cast<int>(net.points.size());
    net.points.push_back(p);
  }
  for (const Observation& o : room.control_observations) {
    NetworkObservation n;
    n.photo = o.camera;
    n.point = index.at(o.point);
    n.measured = o.measured;
    n.sigma_mm = o.sigma_mm;
    net.observations.push_back(n);
  }
  return net;
}

void PerturbEops(Network* net, std::mt19937* rng) {
  std::normal_distribution<double> angle(0.0, 0.003), pos(0.0, 0.03);
  for (Camera& cam : net->photos) {
    Eop e = cam.eop();
    for (int i = 0; i < 3; ++i) e[i] += angle(*rng);
    for (int i = 3; i < 6; ++i) e[i] += pos(*rng);
    cam.set_eop(e);
  }
}

}  // namespace

bool BenchSuiteOptions::Check(std::string* error) const {
  auto fail = [&](const char* what) {
    *error = what;
    return false;
  };
  if (!(sigma_px > 0.0 && std::isfinite(sigma_px))) return fail("sigma_px must be > 0");
  if (ceres_threads < 1) return fail("ceres_threads must be >= 1");
  if (!(min_time_s >= 0.0)) return fail("min_time_s must be >= 0");
  for (int n : intersection_cameras) {
    if (n < 2 || n > 8) return fail("intersection_cameras must be 2 to 8");
  }
  for (const auto& g : network_grids) {
    if (g.first < 2 || g.second < 2) return fail("network_grids must be at least 2 x 2");
  }
  return true;
}

PathDifference ComparePaths(const PathOutcome& less, const PathOutcome& ceres) {
  if (less.estimates.size() != ceres.estimates.size() ||
      less.sigmas.size() != ceres.sigmas.size() || less.floors.size() != less.estimates.size() ||
      less.angles.size() != less.estimates.size()) {
    throw std::invalid_argument("ComparePaths: outcomes of different shapes");
  }
  PathDifference d;
  for (size_t i = 0; i < less.estimates.size(); ++i) {
    const double a = less.estimates[i], b = ceres.estimates[i];
    double diff = a - b;
    if (less.angles[i]) diff = WrapAngle(diff);
    const double rel = std::abs(diff) / std::max({std::abs(a), std::abs(b), less.floors[i]});
    if (!std::isnan(d.max_estimate_rel) && !(rel <= d.max_estimate_rel)) {  // NaN stays the worst
      d.max_estimate_rel = rel;
      d.worst_estimate = static_cast<int>(i);
    }
  }
  for (size_t i = 0; i < less.sigmas.size(); ++i) {
    const double a = less.sigmas[i], b = ceres.sigmas[i];
    if (a == 0.0 && b == 0.0) continue;  // held on both paths
    const double rel = std::abs(a - b) / std::max(std::abs(a), std::abs(b));
    if (!std::isnan(d.max_sigma_rel) && !(rel <= d.max_sigma_rel)) {
      d.max_sigma_rel = rel;
      d.worst_sigma = static_cast<int>(i);
    }
  }
  return d;
}

PathOutcome LessNetworkOutcome(const Network& net, const BundleLessOptions& options) {
  const BundleLessResult r = BundleAdjustLess(net, options);
  const bool cov = options.compute_covariance;
  PathOutcome out;
  out.iterations = r.iterations;
  for (size_t p = 0; p < net.photos.size(); ++p) {
    AddEop(r.eops[p], cov ? EopSigmas(r.photo_covariance[p]) : Eop(), &out);
  }
  for (size_t j = 0; j < net.points.size(); ++j) {
    AddPoint(r.points[j], cov ? SqrtDiagonal(r.point_covariance[j]) : Eigen::Vector3d::Zero(),
             &out);
  }
  for (size_t k = 0; k < options.estimate_iop.size(); ++k) {
    out.estimates.push_back(r.iops[0][options.estimate_iop[k]]);
    out.floors.push_back(kIopFloor);
    out.angles.push_back(false);
    out.sigmas.push_back(cov ? std::sqrt(std::max(0.0, r.iop_covariance[0](k, k))) : 0.0);
  }
  return out;
}

PathOutcome CeresNetworkOutcome(const Network& net,
                                const std::vector<int>& estimate_iop,
                                const SolveOptions& options) {
  AdjustmentConfig config;
  for (int i : estimate_iop) config.free_iop.set(i);
  const AdjustmentResult r = Adjust(net, config, options);
  PathOutcome out;
  out.iterations = r.iterations;
  for (size_t p = 0; p < net.photos.size(); ++p) {
    AddEop(r.network.photos[p].eop(), r.EopSigma(static_cast<int>(p), false), &out);
  }
  for (size_t j = 0; j < net.points.size(); ++j) {
    AddPoint(r.network.points[j].xyz, r.PointSigma(static_cast<int>(j), false), &out);
  }
  if (!estimate_iop.empty()) {
    const Iop& iop = r.network.photos[0].iop();
    const Iop sigma = r.IopSigma(0, false);
    for (int i : estimate_iop) {
      out.estimates.push_back(iop[i]);
      out.floors.push_back(kIopFloor);
      out.angles.push_back(false);
      out.sigmas.push_back(sigma[i]);
    }
  }
  return out;
}

BenchCase IntersectionCase(int num_cameras, const BenchSuiteOptions& options) {
  std::mt19937 rng(options.seed + 100 * num_cameras);
  const std::vector<Camera> all = EightCameras();
  Network net;
  net.photos.assign(all.begin(), all.begin() + num_cameras);
  // A room point every camera sees.
  for (int attempt = 0;; ++attempt) {
    if (attempt > 10000) throw std::logic_error("no room point seen by every camera");
    const Eigen::Vector3d x = testing::RoomVolumePoints(1, &rng)[0];
    bool all_see = true;
    for (const Camera& cam : net.photos) {
      PixelPoint px;
      all_see = all_see && cam.ProjectToPixel(x, &px) == ProjectionStatus::kOk && cam.InImage(px);
    }
    if (!all_see) continue;
    net.points = testing::MakePoints({x}, NetworkPoint::Kind::kUnknown);
    break;
  }
  testing::Observe(&net, options.sigma_px, &rng);
  const Rig rig = RigOf(net);
  std::vector<IntersectionObservation> obs;
  for (const NetworkObservation& o : net.observations) {
    obs.push_back({o.photo, o.measured, o.sigma_mm});
  }
  net.points[0].xyz += Eigen::Vector3d(0.02, -0.02, 0.02);  // Ceres' start
  BenchCase c;
  c.problem = "intersection";
  c.size = std::to_string(num_cameras) + " cameras";
  IntersectionOptions io;
  if (options.tight) io.tolerance_m = 1e-12;
  io.max_iterations = std::max(io.max_iterations, SuiteLessOptions(options).max_iterations);
  c.less = [rig, obs, io]() {
    const IntersectionResult r = IntersectPoint(rig, obs, io);
    PathOutcome out;
    out.iterations = r.iterations;
    AddPoint(r.point, SqrtDiagonal(r.covariance), &out);
    return out;
  };
  SolveOptions so = SuiteSolveOptions(options);
  c.ceres = [net, so]() {
    AdjustmentConfig config;
    config.free_eop = EopMask();  // cameras held: the point only
    const AdjustmentResult r = Adjust(net, config, so);
    PathOutcome out;
    out.iterations = r.iterations;
    AddPoint(r.network.points[0].xyz, r.PointSigma(0, false), &out);
    return out;
  };
  c.note = "LESS starts from the linear intersection, Ceres 3.5 cm off";
  return c;
}

BenchCase ResectionCase(const BenchSuiteOptions& options) {
  const Network room = RoomNetwork(options);
  Network net;
  net.photos = {room.photos[0]};
  std::vector<int> index(room.points.size(), -1);
  std::vector<ResectionObservation> obs;
  for (const NetworkObservation& o : room.observations) {
    if (o.photo != 0) continue;
    if (index[o.point] < 0) {
      index[o.point] = static_cast<int>(net.points.size());
      net.points.push_back(room.points[o.point]);
    }
    NetworkObservation n = o;
    n.photo = 0;
    n.point = index[o.point];
    net.observations.push_back(n);
    obs.push_back({room.points[o.point].xyz, o.measured, o.sigma_mm, room.points[o.point].name});
  }
  std::mt19937 rng(options.seed + 7);
  PerturbEops(&net, &rng);  // Ceres' start
  BenchCase c;
  c.problem = "resection";
  c.size = std::to_string(obs.size()) + " control points";
  const Camera camera = room.photos[0];
  ResectionOptions ro;
  ro.less = SuiteLessOptions(options);
  c.less = [camera, obs, ro]() {
    const ResectionResult r = ResectCamera(camera, obs, ro);
    PathOutcome out;
    out.iterations = r.iterations;
    // The resection's angles are on OpkFromRotation's branch (phi in [-pi/2, pi/2]); the room's
    // CAM0 has phi = -2.14 rad: the same rotation as (omega + pi, pi - phi, kappa + pi), with
    // the same sigmas.
    AddEop(NearestAngleBranch(r.eop, camera.eop()), EopSigmas(r.covariance), &out);
    return out;
  };
  const SolveOptions so = SuiteSolveOptions(options);
  c.ceres = [net, so]() {
    const AdjustmentResult r = Adjust(net, AdjustmentConfig(), so);
    PathOutcome out;
    out.iterations = r.iterations;
    AddEop(r.network.photos[0].eop(), r.EopSigma(0, false), &out);
    return out;
  };
  c.note = "CAM0 of the demo's room; LESS starts from the DLT, Ceres from a perturbed EOP";
  return c;
}

BenchCase RoomSurveyCase(const BenchSuiteOptions& options) {
  Network net = RoomNetwork(options);
  std::mt19937 rng(options.seed + 11);
  PerturbEops(&net, &rng);
  BenchCase c;
  c.problem = "room survey";
  c.size = Sizes(static_cast<int>(net.photos.size()), static_cast<int>(net.points.size()),
                 static_cast<int>(net.observations.size()));
  const BundleLessOptions lo = SuiteBundleOptions(options);
  c.less = [net, lo]() { return LessNetworkOutcome(net, lo); };
  const SolveOptions so = SuiteSolveOptions(options);
  c.ceres = [net, so]() { return CeresNetworkOutcome(net, {}, so); };
  c.note = "fixed control, EOP estimated (bundle, IOP held)";
  return c;
}

BenchCase SelfCalibrationCase(const BenchSuiteOptions& options) {
  Network net = testing::CalibrationRing(20, 60, 0.3, options.seed + 5);
  for (Camera& cam : net.photos) {
    Iop iop = cam.iop();
    iop.f() += 0.02;
    iop[kIopK1] = 0.0;
    cam.set_iop(iop);
  }
  std::mt19937 rng(options.seed + 13);
  PerturbEops(&net, &rng);
  const std::vector<int> estimate = {kIopF, kIopXo, kIopYo, kIopK1, kIopK2, kIopP1, kIopP2};
  BenchCase c;
  c.problem = "self-calibration";
  c.size = Sizes(static_cast<int>(net.photos.size()), static_cast<int>(net.points.size()),
                 static_cast<int>(net.observations.size()));
  BundleLessOptions lo = SuiteBundleOptions(options);
  lo.estimate_iop = estimate;
  c.less = [net, lo]() { return LessNetworkOutcome(net, lo); };
  const SolveOptions so = SuiteSolveOptions(options);
  c.ceres = [net, estimate, so]() { return CeresNetworkOutcome(net, estimate, so); };
  c.note = "one camera, 3D target field, f xo yo k1 k2 p1 p2 + EOP";
  return c;
}

Network AerialBlock(int rows, int cols, double sigma_px, unsigned seed) {
  std::mt19937 rng(seed);
  const Camera like = testing::RoomCameras()[0];
  // 8 m above the ground the image covers about 7.1 x 5.3 m; bases of 2.8 m along the rows and
  // 2.6 m across give 60 % and 50 % overlap.
  const double height_m = 8.0, base_x_m = 2.8, base_y_m = 2.6;
  std::normal_distribution<double> tilt(0.0, 0.02);
  Network net;
  for (int r = 0; r < rows; ++r) {
    for (int c = 0; c < cols; ++c) {
      Eop e;
      e.v = {tilt(rng), tilt(rng), tilt(rng), c * base_x_m, r * base_y_m, height_m};
      net.photos.emplace_back("B" + std::to_string(r) + "_" + std::to_string(c), like.iop(), e,
                              like.image_size(), like.pixel_size_mm());
    }
  }
  // Points over the block's footprint, about 12 new ones per photo, ground heights 0-1 m.
  const double x0 = -3.0, x1 = (cols - 1) * base_x_m + 3.0;
  const double y0 = -2.2, y1 = (rows - 1) * base_y_m + 2.2;
  std::uniform_real_distribution<double> ux(x0, x1), uy(y0, y1), uz(0.0, 1.0);
  std::vector<Eigen::Vector3d> xyz;
  for (int j = 0; j < 12 * rows * cols; ++j) xyz.emplace_back(ux(rng), uy(rng), uz(rng));
  Network all = net;
  all.points = testing::MakePoints(xyz, NetworkPoint::Kind::kUnknown);
  for (size_t j = 0; j < all.points.size(); j += 10) {
    all.points[j].kind = NetworkPoint::Kind::kFixedControl;
  }
  testing::Observe(&all, sigma_px, &rng);
  // Keep tie points seen by at least two photos and control seen at all.
  std::vector<int> views(all.points.size(), 0);
  for (const NetworkObservation& o : all.observations) ++views[o.point];
  std::vector<int> index(all.points.size(), -1);
  for (size_t j = 0; j < all.points.size(); ++j) {
    const bool control = all.points[j].kind == NetworkPoint::Kind::kFixedControl;
    if (views[j] >= (control ? 1 : 2)) {
      index[j] = static_cast<int>(net.points.size());
      net.points.push_back(all.points[j]);
    }
  }
  for (NetworkObservation o : all.observations) {
    if (index[o.point] < 0) continue;
    o.point = index[o.point];
    net.observations.push_back(o);
  }
  // Start: EOP and tie points perturbed.
  PerturbEops(&net, &rng);
  std::normal_distribution<double> offset(0.0, 0.03);
  for (NetworkPoint& p : net.points) {
    if (p.kind != NetworkPoint::Kind::kUnknown) continue;
    p.xyz += Eigen::Vector3d(offset(rng), offset(rng), offset(rng));
  }
  return net;
}

BenchCase NetworkCase(int rows, int cols, const BenchSuiteOptions& options, bool covariance) {
  const Network net = AerialBlock(rows, cols, options.sigma_px, options.seed + rows * 1000 + cols);
  BenchCase c;
  c.problem = covariance ? "network" : "network, no cov";
  c.size = Sizes(static_cast<int>(net.photos.size()), static_cast<int>(net.points.size()),
                 static_cast<int>(net.observations.size()));
  BundleLessOptions lo = SuiteBundleOptions(options);
  lo.compute_covariance = covariance;
  c.less = [net, lo]() { return LessNetworkOutcome(net, lo); };
  SolveOptions so = SuiteSolveOptions(options);
  so.compute_covariance = covariance;
  c.ceres = [net, so]() { return CeresNetworkOutcome(net, {}, so); };
  char note[96];
  std::snprintf(note, sizeof(note), "aerial block %d x %d, 10%% fixed control", rows, cols);
  c.note = note;
  return c;
}

BenchCase BalCase(const std::string& path, const BenchSuiteOptions& options) {
  const BalProblem problem = ReadBalProblem(path);
  BenchCase c;
  c.problem = "BAL";
  c.size =
      Sizes(problem.num_cameras, problem.num_points, static_cast<int>(problem.observations.size()));
  const int threads = options.ceres_threads;
  c.ceres = [problem, threads]() {
    BalProblem p = problem;
    BalSolveOptions bo;
    bo.num_threads = threads;
    const BalSolveSummary s = SolveBal(bo, &p);
    PathOutcome out;
    out.iterations = s.iterations;
    return out;
  };
  c.note = "Ceres only: LESS has no Snavely camera model; SPARSE_SCHUR, no covariance";
  return c;
}

std::vector<BenchCase> LessVsCeresCases(const BenchSuiteOptions& options) {
  std::string error;
  if (!options.Check(&error)) throw std::invalid_argument("BenchSuiteOptions: " + error);
  std::vector<BenchCase> cases;
  for (int n : options.intersection_cameras) cases.push_back(IntersectionCase(n, options));
  cases.push_back(ResectionCase(options));
  cases.push_back(RoomSurveyCase(options));
  cases.push_back(SelfCalibrationCase(options));
  for (const auto& g : options.network_grids) {
    if (g.first * g.second > options.max_network_photos) continue;
    cases.push_back(NetworkCase(g.first, g.second, options, true));
  }
  for (const auto& g : options.network_grids) {
    if (g.first * g.second > options.max_network_photos) continue;
    cases.push_back(NetworkCase(g.first, g.second, options, false));
  }
  if (!options.bal_problem.empty()) cases.push_back(BalCase(options.bal_problem, options));
  return cases;
}

double MedianSecondsPerCall(const std::function<void()>& fn, double min_time_s) {
  using Clock = std::chrono::steady_clock;
  std::vector<double> t;
  double total_s = 0.0;
  while (t.size() < 3 || total_s < min_time_s) {
    const auto s = Clock::now();
    fn();
    t.push_back(std::chrono::duration<double>(Clock::now() - s).count());
    total_s += t.back();
    if (t.back() > kLongSolveS) break;  // one sample of a long solve is enough
  }
  return Median(t);
}

namespace {

// Runs solve once for its outcome; that run is the only timing sample when it is long, else the
// warm-up of MedianSecondsPerCall.
PathOutcome OutcomeAndTime(const std::function<PathOutcome()>& solve,
                           double min_time_s,
                           double* seconds) {
  const auto s = std::chrono::steady_clock::now();
  PathOutcome outcome = solve();
  const double once = std::chrono::duration<double>(std::chrono::steady_clock::now() - s).count();
  *seconds = once > kLongSolveS ? once : MedianSecondsPerCall([&] { solve(); }, min_time_s);
  return outcome;
}

}  // namespace

BenchRow RunBenchCase(const BenchCase& c, double min_time_s) {
  BenchRow row;
  row.problem = c.problem;
  row.size = c.size;
  row.note = c.note;
  const PathOutcome ceres = OutcomeAndTime(c.ceres, min_time_s, &row.ceres_s);
  row.ceres_iterations = ceres.iterations;
  if (c.less) {
    const PathOutcome less = OutcomeAndTime(c.less, min_time_s, &row.less_s);
    row.less_iterations = less.iterations;
    const PathDifference d = ComparePaths(less, ceres);
    row.max_estimate_rel = d.max_estimate_rel;
    // Without covariance both report zero sigmas: nothing compared.
    const bool sigmas =
        std::any_of(ceres.sigmas.begin(), ceres.sigmas.end(), [](double v) { return v != 0.0; });
    row.max_sigma_rel = sigmas ? d.max_sigma_rel : -1.0;
  }
  return row;
}

void PrintBenchTable(std::ostream& out, const std::vector<BenchRow>& rows) {
  auto time = [](double s) {
    char buf[32];
    if (s < 0.0) return std::string("-");
    if (s < 1e-3) {
      std::snprintf(buf, sizeof(buf), "%.1f us", s * 1e6);
    } else if (s < 1.0) {
      std::snprintf(buf, sizeof(buf), "%.2f ms", s * 1e3);
    } else {
      std::snprintf(buf, sizeof(buf), "%.2f s", s);
    }
    return std::string(buf);
  };
  auto sci = [](double v) {
    if (v < 0.0) return std::string("-");
    char buf[32];
    std::snprintf(buf, sizeof(buf), "%.1e", v);
    return std::string(buf);
  };
  char line[512];
  std::snprintf(line, sizeof(line), "%-17s %-36s %11s %11s %8s %6s %6s %9s %9s\n", "problem",
                "size", "LESS", "Ceres", "Ceres/LESS", "it L", "it C", "max d est", "max d sig");
  out << line;
  for (const BenchRow& r : rows) {
    std::string ratio = "-";
    if (r.less_s > 0.0 && r.ceres_s > 0.0) {
      char buf[32];
      std::snprintf(buf, sizeof(buf), "%.2f", r.ceres_s / r.less_s);
      ratio = buf;
    }
    std::snprintf(
        line, sizeof(line), "%-17s %-36s %11s %11s %8s %6s %6d %9s %9s\n", r.problem.c_str(),
        r.size.c_str(), time(r.less_s).c_str(), time(r.ceres_s).c_str(), ratio.c_str(),
        r.less_iterations < 0 ? "-" : std::to_string(r.less_iterations).c_str(), r.ceres_iterations,
        sci(r.max_estimate_rel).c_str(), sci(r.max_sigma_rel).c_str());
    out << line;
  }
  out << "Ceres/LESS > 1: LESS faster. Times: median wall time per solve, covariance included "
         "(but in the \"no cov\" rows).\n";
  for (const BenchRow& r : rows) {
    if (!r.note.empty()) out << "  " << r.problem << " (" << r.size << "): " << r.note << "\n";
  }
}

}  // namespace apps
}  // namespace collinear
