#include "estimation/bal.h"

#include <cerrno>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <sstream>

#include <ceres/ceres.h>

#include <Eigen/Core>

#include "estimation/ceres_progress.h"
#include "estimation/errors.h"
#include "estimation/skew.h"

namespace collinear {
namespace {

// Whitespace-separated tokens with the line each came from, so that every message names a line.
class TokenReader {
 public:
  explicit TokenReader(const std::string& path) : path_(path) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw InputError(path, 0, "", "cannot open the file for reading");
    std::ostringstream buffer;
    buffer << in.rdbuf();
    text_ = buffer.str();
  }

  const std::string& path() const { return path_; }
  // Line of the last token read.
  int line() const { return token_line_; }

  // Reads the next token; false at the end of the file.
  bool Next(std::string* token) {
    while (pos_ < text_.size()) {
      const char ch = text_[pos_];
      if (ch == '\n') {
        ++line_;
        ++pos_;
      } else if (ch == ' ' || ch == '\t' || ch == '\r' || ch == '\f' || ch == '\v') {
        ++pos_;
      } else {
        break;
      }
    }
    // At the end, line() stays at the last token's line: the last line with data.
    if (pos_ >= text_.size()) return false;
    const size_t begin = pos_;
    while (pos_ < text_.size() && !std::isspace(static_cast<unsigned char>(text_[pos_]))) ++pos_;
    token->assign(text_, begin, pos_ - begin);
    token_line_ = line_;
    return true;
  }

  // The next token as a finite double; `what` names it in messages.
  double Double(const std::string& what) {
    std::string token;
    if (!Next(&token)) Truncated(what);
    errno = 0;
    char* end = nullptr;
    const double v = std::strtod(token.c_str(), &end);
    if (end == token.c_str() || *end != '\0' || errno == ERANGE) {
      throw InputError(path_, token_line_, what, "'" + token + "' is not a number");
    }
    if (!std::isfinite(v)) {
      throw InputError(path_, token_line_, what, "'" + token + "' is not finite");
    }
    return v;
  }

  // The next token as a non-negative integer below `limit`.
  int Index(const std::string& what, long limit) {
    std::string token;
    if (!Next(&token)) Truncated(what);
    errno = 0;
    char* end = nullptr;
    const long v = std::strtol(token.c_str(), &end, 10);
    if (end == token.c_str() || *end != '\0' || errno == ERANGE) {
      throw InputError(path_, token_line_, what, "'" + token + "' is not an integer");
    }
    if (v < 0 || v >= limit) {
      std::ostringstream msg;
      msg << token << " is out of range [0, " << limit << ")";
      throw InputError(path_, token_line_, what, msg.str());
    }
    return static_cast<int>(v);
  }

  [[noreturn]] void Truncated(const std::string& what) const {
    throw InputError(path_, token_line_, what,
                     "the file ends here (truncated): expected " + what);
  }

 private:
  std::string path_;
  std::string text_;
  size_t pos_ = 0;
  int line_ = 1;
  int token_line_ = 1;
};

std::string Nth(const char* what, long i) {
  std::ostringstream s;
  s << what << " " << i;
  return s.str();
}

}  // namespace

bool SnavelyReprojectionErrorAnalytic::Evaluate(double const* const* parameters,
                                                double* residuals,
                                                double** jacobians) const {
  const double* camera = parameters[0];
  const double* point = parameters[1];
  const Eigen::Map<const Eigen::Vector3d> w(camera);
  const Eigen::Map<const Eigen::Vector3d> x(point);
  Eigen::Matrix3d r;  // column-major, as ceres::AngleAxisToRotationMatrix writes it
  ceres::AngleAxisToRotationMatrix(camera, r.data());
  const Eigen::Vector3d p = r * x + Eigen::Vector3d(camera[3], camera[4], camera[5]);
  if (p.z() == 0.0) return false;
  const double xp = -p.x() / p.z();
  const double yp = -p.y() / p.z();
  const double r2 = xp * xp + yp * yp;
  const double k1 = camera[7], k2 = camera[8], f = camera[6];
  const double d = 1.0 + r2 * (k1 + k2 * r2);
  residuals[0] = f * d * xp - x_px_;
  residuals[1] = f * d * yp - y_px_;
  if (jacobians == nullptr || (jacobians[0] == nullptr && jacobians[1] == nullptr)) return true;

  // d(u, v)/dP through (xp, yp).
  const double dd = k1 + 2.0 * k2 * r2;  // dd/dr2
  Eigen::Matrix2d duv_dxy;
  duv_dxy << f * (d + 2.0 * dd * xp * xp), f * 2.0 * dd * xp * yp, f * 2.0 * dd * xp * yp,
      f * (d + 2.0 * dd * yp * yp);
  Eigen::Matrix<double, 2, 3> dxy_dp;
  const double iz = 1.0 / p.z();
  dxy_dp << -iz, 0.0, p.x() * iz * iz, 0.0, -iz, p.y() * iz * iz;
  const Eigen::Matrix<double, 2, 3> duv_dp = duv_dxy * dxy_dp;

  if (jacobians[0] != nullptr) {
    Eigen::Map<Eigen::Matrix<double, 2, kBalCameraSize, Eigen::RowMajor>> j(jacobians[0]);
    const double theta2 = w.squaredNorm();
    Eigen::Matrix3d dp_dw;
    if (theta2 > 1e-10) {
      dp_dw = -r * Skew(x) *
              (w * w.transpose() + (r.transpose() - Eigen::Matrix3d::Identity()) * Skew(w)) /
              theta2;
    } else {
      // |w| < 1e-5: the bracket cancels badly; its expansion I - [w]x / 2 is exact to |w|^2.
      dp_dw = -r * Skew(x) * (Eigen::Matrix3d::Identity() - 0.5 * Skew(w));
    }
    j.block<2, 3>(0, 0) = duv_dp * dp_dw;
    j.block<2, 3>(0, 3) = duv_dp;
    j(0, 6) = d * xp;
    j(1, 6) = d * yp;
    j(0, 7) = f * r2 * xp;
    j(1, 7) = f * r2 * yp;
    j(0, 8) = f * r2 * r2 * xp;
    j(1, 8) = f * r2 * r2 * yp;
  }
  if (jacobians[1] != nullptr) {
    Eigen::Map<Eigen::Matrix<double, 2, kBalPointSize, Eigen::RowMajor>> j(jacobians[1]);
    j = duv_dp * r;
  }
  return true;
}

const char* BalJacobianName(BalJacobian jacobian) {
  return jacobian == BalJacobian::kAnalytic ? "analytic" : "automatic";
}

BalJacobian BalJacobianFromName(const std::string& name) {
  if (name == "analytic") return BalJacobian::kAnalytic;
  if (name == "automatic") return BalJacobian::kAutomatic;
  throw InputError("", 0, "jacobian", "unknown Jacobian '" + name + "' (analytic|automatic)");
}

BalProblem ReadBalProblem(const std::string& path) {
  TokenReader in(path);
  BalProblem problem;
  const long kMaxCount = 1L << 30;
  problem.num_cameras = in.Index("num_cameras", kMaxCount);
  problem.num_points = in.Index("num_points", kMaxCount);
  const int header_line = in.line();
  const int num_observations = in.Index("num_observations", kMaxCount);
  if (in.line() != header_line) {
    throw InputError(path, in.line(), "num_observations",
                     "the header must hold num_cameras num_points num_observations on one line");
  }
  if (problem.num_cameras == 0 || problem.num_points == 0 || num_observations == 0) {
    throw InputError(path, header_line, "header",
                     "num_cameras, num_points and num_observations must be positive");
  }
  problem.observations.resize(num_observations);
  std::vector<int> camera_seen(problem.num_cameras, 0), point_seen(problem.num_points, 0);
  for (int i = 0; i < num_observations; ++i) {
    BalObservation& o = problem.observations[i];
    o.camera = in.Index(Nth("camera index of observation", i), problem.num_cameras);
    const int line = in.line();
    o.point = in.Index(Nth("point index of observation", i), problem.num_points);
    o.x = in.Double(Nth("x of observation", i));
    o.y = in.Double(Nth("y of observation", i));
    if (in.line() != line) {
      throw InputError(path, in.line(), Nth("observation", i),
                       "an observation is one line: camera point x y");
    }
    camera_seen[o.camera] = 1;
    point_seen[o.point] = 1;
  }
  problem.cameras.resize(static_cast<size_t>(problem.num_cameras) * kBalCameraSize);
  static const char* kCameraFields[kBalCameraSize] = {"rx", "ry", "rz", "tx", "ty",
                                                      "tz", "f",  "k1", "k2"};
  for (int c = 0; c < problem.num_cameras; ++c) {
    for (int k = 0; k < kBalCameraSize; ++k) {
      problem.camera(c)[k] = in.Double(Nth("camera", c) + " " + kCameraFields[k]);
    }
  }
  problem.points.resize(static_cast<size_t>(problem.num_points) * kBalPointSize);
  static const char* kPointFields[kBalPointSize] = {"X", "Y", "Z"};
  for (int p = 0; p < problem.num_points; ++p) {
    for (int k = 0; k < kBalPointSize; ++k) {
      problem.point(p)[k] = in.Double(Nth("point", p) + " " + kPointFields[k]);
    }
  }
  std::string extra;
  if (in.Next(&extra)) {
    throw InputError(path, in.line(), "",
                     "unexpected data '" + extra +
                         "' after the last point: the counts in the header are wrong");
  }
  for (int c = 0; c < problem.num_cameras; ++c) {
    if (!camera_seen[c]) {
      throw InputError(path, header_line, Nth("camera", c), "camera has no observation");
    }
  }
  for (int p = 0; p < problem.num_points; ++p) {
    if (!point_seen[p]) {
      throw InputError(path, header_line, Nth("point", p), "point has no observation");
    }
  }
  return problem;
}

bool BalSolveOptions::Check(std::string* error) const {
  if (num_threads < 1) {
    *error = "num_threads must be >= 1";
    return false;
  }
  if (max_num_iterations < 1) {
    *error = "max_num_iterations must be >= 1";
    return false;
  }
  if (!(function_tolerance > 0.0)) {
    *error = "function_tolerance must be > 0";
    return false;
  }
  if (!(gradient_tolerance > 0.0)) {
    *error = "gradient_tolerance must be > 0";
    return false;
  }
  if (!(parameter_tolerance > 0.0)) {
    *error = "parameter_tolerance must be > 0";
    return false;
  }
  return true;
}

ceres::Solver::Options BalSolverOptions(const BalSolveOptions& options) {
  ceres::Solver::Options o;
  o.minimizer_type = ceres::TRUST_REGION;
  o.trust_region_strategy_type = ceres::LEVENBERG_MARQUARDT;
  o.linear_solver_type = ceres::SPARSE_SCHUR;
  o.sparse_linear_algebra_library_type = ceres::SUITE_SPARSE;
  o.num_threads = options.num_threads;
  o.max_num_iterations = options.max_num_iterations;
  o.function_tolerance = options.function_tolerance;
  o.gradient_tolerance = options.gradient_tolerance;
  o.parameter_tolerance = options.parameter_tolerance;
  o.minimizer_progress_to_stdout = false;
  o.logging_type = ceres::SILENT;
  return o;
}

BalSolveSummary SolveBal(const BalSolveOptions& options, BalProblem* problem) {
  std::string error;
  if (!options.Check(&error)) throw InputError("", 0, "BalSolveOptions", error);
  ceres::Problem::Options problem_options;
  ceres::Problem ceres_problem(problem_options);
  for (const BalObservation& o : problem->observations) {
    ceres::CostFunction* cost = options.jacobian == BalJacobian::kAnalytic
                                    ? new SnavelyReprojectionErrorAnalytic(o.x, o.y)
                                    : SnavelyReprojectionError::Create(o.x, o.y);
    ceres_problem.AddResidualBlock(cost,
                                   /*loss_function=*/nullptr, problem->camera(o.camera),
                                   problem->point(o.point));
  }
  ceres::Solver::Options solver_options = BalSolverOptions(options);
  // Points first: the Schur complement eliminates them, leaving the reduced camera system.
  auto* ordering = new ceres::ParameterBlockOrdering;
  for (int p = 0; p < problem->num_points; ++p) ordering->AddElementToGroup(problem->point(p), 0);
  for (int c = 0; c < problem->num_cameras; ++c) {
    ordering->AddElementToGroup(problem->camera(c), 1);
  }
  solver_options.linear_solver_ordering.reset(ordering);
  ProgressCallback callback(options.progress);
  if (options.progress) {
    solver_options.callbacks.push_back(&callback);
    solver_options.update_state_every_iteration = false;
  }
  if (!solver_options.IsValid(&error)) throw InputError("", 0, "ceres::Solver::Options", error);

  ceres::Solver::Summary summary;
  const auto start = std::chrono::steady_clock::now();
  ceres::Solve(solver_options, &ceres_problem, &summary);
  const auto stop = std::chrono::steady_clock::now();

  BalSolveSummary out;
  out.initial_cost = summary.initial_cost;
  out.final_cost = summary.final_cost;
  out.iterations = summary.num_successful_steps + summary.num_unsuccessful_steps;
  out.successful_iterations = summary.num_successful_steps;
  out.time_s = std::chrono::duration<double>(stop - start).count();
  out.usable = summary.IsSolutionUsable();
  out.termination =
      std::string(ceres::TerminationTypeToString(summary.termination_type)) + ": " +
      summary.message;
  out.linear_solver =
      std::string(ceres::LinearSolverTypeToString(summary.linear_solver_type_used)) + " (" +
      ceres::SparseLinearAlgebraLibraryTypeToString(
          solver_options.sparse_linear_algebra_library_type) +
      ")";
  return out;
}

double BalCost(const BalProblem& problem) {
  double sum = 0.0;
  for (size_t i = 0; i < problem.observations.size(); ++i) {
    const BalObservation& o = problem.observations[i];
    double xy[2];
    if (!SnavelyProject(problem.camera(o.camera), problem.point(o.point), xy)) {
      std::ostringstream msg;
      msg << "observation " << i << ": point " << o.point << " lies on the principal plane of camera "
          << o.camera;
      throw GeometryError(msg.str());
    }
    const double ex = xy[0] - o.x, ey = xy[1] - o.y;
    sum += ex * ex + ey * ey;
  }
  return 0.5 * sum;
}

}  // namespace collinear
