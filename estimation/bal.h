// Bundle Adjustment in the Large (Agarwal, Snavely, Seitz, Szeliski, ECCV 2010): the problem file
// and its own camera model, a second camera model beside the dissertation's (camera_model.h).
// The two are deliberately separate: BAL's Snavely camera has an angle-axis rotation, a single
// focal length in pixels and two radial terms about the image centre, projects with
// p = -P / P.z, and measures in pixels with y up; nothing of it maps onto Iop/Eop.
//
// File format (text, whitespace separated):
//   num_cameras num_points num_observations
//   camera point x y                         num_observations lines, x y in pixels
//   9 numbers per camera                     angle-axis (3, rad), t (3), f (px), k1, k2
//   3 numbers per point                      X, Y, Z
// Projection: P = R X + t, p = -P / P.z, r = f (1 + k1 |p|^2 + k2 |p|^4) p, residual r - (x, y).
// The cost is half the sum of squared residuals (Ceres' convention).
#ifndef COLLINEAR_ESTIMATION_BAL_H_
#define COLLINEAR_ESTIMATION_BAL_H_

#include <functional>
#include <string>
#include <vector>

#include <ceres/autodiff_cost_function.h>
#include <ceres/rotation.h>
#include <ceres/sized_cost_function.h>
#include <ceres/solver.h>

#include "estimation/problem_builder.h"

namespace collinear {

constexpr int kBalCameraSize = 9;  // angle-axis[3], t[3], f, k1, k2
constexpr int kBalPointSize = 3;

struct BalObservation {
  int camera = -1;
  int point = -1;
  double x = 0.0;  // px, BAL's own image frame (origin at the centre, y up)
  double y = 0.0;
};

struct BalProblem {
  int num_cameras = 0;
  int num_points = 0;
  std::vector<BalObservation> observations;
  std::vector<double> cameras;  // kBalCameraSize per camera
  std::vector<double> points;   // kBalPointSize per point

  double* camera(int i) { return cameras.data() + kBalCameraSize * i; }
  const double* camera(int i) const { return cameras.data() + kBalCameraSize * i; }
  double* point(int j) { return points.data() + kBalPointSize * j; }
  const double* point(int j) const { return points.data() + kBalPointSize * j; }
};

// Reads a BAL problem. Throws InputError naming the file and the line for an unreadable file, a
// malformed or non-finite number (nan, inf), a non-positive or inconsistent count, an observation
// of a camera or point that does not exist, a file that ends early (truncated), or trailing data.
BalProblem ReadBalProblem(const std::string& path);

namespace internal_bal {
// Whether the scalar part of a double or a ceres::Jet is exactly zero.
inline bool IsZero(double v) { return v == 0.0; }
template <typename JetT>
inline bool IsZero(const JetT& v) {
  return v.a == 0.0;
}
}  // namespace internal_bal

// The Snavely projection of a point by a BAL camera, in pixels. Returns false (xy unchanged) for
// a point on the camera's principal plane (P.z = 0), where it is undefined.
template <typename T>
inline bool SnavelyProject(const T* camera, const T* point, T* xy) {
  T p[3];
  ceres::AngleAxisRotatePoint(camera, point, p);
  p[0] += camera[3];
  p[1] += camera[4];
  p[2] += camera[5];
  if (internal_bal::IsZero(p[2])) return false;
  const T xp = -p[0] / p[2];
  const T yp = -p[1] / p[2];
  const T r2 = xp * xp + yp * yp;
  const T distortion = T(1.0) + r2 * (camera[7] + camera[8] * r2);
  xy[0] = camera[6] * distortion * xp;
  xy[1] = camera[6] * distortion * yp;
  return true;
}

// The reprojection residual of one BAL observation: SnavelyProject(camera, point) - (x, y), px.
// Block sizes 2 residuals, camera 9, point 3.
class SnavelyReprojectionError {
 public:
  SnavelyReprojectionError(double x_px, double y_px) : x_px_(x_px), y_px_(y_px) {}

  template <typename T>
  bool operator()(const T* camera, const T* point, T* residuals) const {
    T xy[2];
    if (!SnavelyProject(camera, point, xy)) return false;
    residuals[0] = xy[0] - T(x_px_);
    residuals[1] = xy[1] - T(y_px_);
    return true;
  }

  static ceres::CostFunction* Create(double x_px, double y_px) {
    return new ceres::AutoDiffCostFunction<SnavelyReprojectionError, 2, kBalCameraSize,
                                           kBalPointSize>(
        new SnavelyReprojectionError(x_px, y_px));
  }

 private:
  double x_px_;
  double y_px_;
};

// The same residual with analytic Jacobians (what SolveBal uses): the derivative of the rotated
// point with respect to the angle-axis vector w is -R [X]x (w w^T + (R^T - I) [w]x) / |w|^2
// (Gallego and Yezzi, J. Math. Imaging Vis. 2015), expanded for |w| < 1e-5; the rest is the chain rule
// through p = -P / P.z and the radial polynomial. Checked against SnavelyReprojectionError's
// automatic derivatives in bal_test.cc.
class SnavelyReprojectionErrorAnalytic : public ceres::SizedCostFunction<2, kBalCameraSize, kBalPointSize> {
 public:
  SnavelyReprojectionErrorAnalytic(double x_px, double y_px) : x_px_(x_px), y_px_(y_px) {}
  bool Evaluate(double const* const* parameters,
                double* residuals,
                double** jacobians) const override;

 private:
  double x_px_;
  double y_px_;
};

// Which residual SolveBal builds: analytic Jacobians (default) or ceres::Jet automatic ones.
enum class BalJacobian { kAnalytic, kAutomatic };
const char* BalJacobianName(BalJacobian jacobian);  // "analytic", "automatic"
// Throws InputError for an unknown name.
BalJacobian BalJacobianFromName(const std::string& name);

struct BalSolveOptions {
  // How the residual's Jacobians are computed.
  BalJacobian jacobian = BalJacobian::kAnalytic;
  // Threads for the Jacobian evaluation and the Schur elimination.
  int num_threads = 2;
  // Upper bound on Levenberg-Marquardt iterations.
  int max_num_iterations = 50;
  // Ceres' relative cost-change, gradient and step tolerances (dimensionless).
  double function_tolerance = 1e-6;
  double gradient_tolerance = 1e-10;
  double parameter_tolerance = 1e-8;
  // Called after every iteration (cost, step norm, time) when set: the same progress type as the
  // photogrammetric problem builder's (problem_builder.h), so that every job reports alike.
  std::function<void(const IterationProgress&)> progress;

  // False (and *error naming the field) for a non-positive thread count, iteration bound or
  // tolerance.
  bool Check(std::string* error) const;
};

// The linear solver and the rest of the Ceres options BAL is solved with: SPARSE_SCHUR on
// SuiteSparse, points eliminated first, Levenberg-Marquardt, plain squared loss. The plain-Ceres
// benchmark builds its options with the same values written out by hand.
ceres::Solver::Options BalSolverOptions(const BalSolveOptions& options);

struct BalSolveSummary {
  double initial_cost = 0.0;  // half the sum of squared residuals, px^2
  double final_cost = 0.0;
  int iterations = 0;          // Levenberg-Marquardt iterations, successful and not
  int successful_iterations = 0;
  double time_s = 0.0;         // wall time of ceres::Solve
  bool usable = false;         // Ceres' IsSolutionUsable()
  std::string termination;     // Ceres' termination type and message
  std::string linear_solver;   // e.g. "SPARSE_SCHUR (SUITE_SPARSE)"
};

// Solves the problem in place (cameras and points updated). Throws InputError for invalid
// options.
BalSolveSummary SolveBal(const BalSolveOptions& options, BalProblem* problem);

// Half the sum of squared residuals at the current parameters, evaluated directly (no Ceres
// problem), px^2. Throws GeometryError when a point lies on a camera's principal plane.
double BalCost(const BalProblem& problem);

}  // namespace collinear

#endif  // COLLINEAR_ESTIMATION_BAL_H_
