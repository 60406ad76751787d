#include "estimation/bal.h"

#include <cmath>
#include <fstream>
#include <random>
#include <sstream>

#include <ceres/jet.h>
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "estimation/errors.h"
#include "tests/test_support.h"

namespace collinear {
namespace {

// An independent Snavely projection: Eigen's angle-axis rotation instead of Ceres'.
Eigen::Vector2d ReferenceProject(const double* camera, const double* point) {
  const Eigen::Vector3d w(camera[0], camera[1], camera[2]);
  const double angle = w.norm();
  const Eigen::Matrix3d r =
      angle > 0 ? Eigen::AngleAxisd(angle, w / angle).toRotationMatrix() : Eigen::Matrix3d::Identity();
  const Eigen::Vector3d p =
      r * Eigen::Vector3d(point[0], point[1], point[2]) + Eigen::Vector3d(camera[3], camera[4], camera[5]);
  const Eigen::Vector2d xp(-p.x() / p.z(), -p.y() / p.z());
  const double r2 = xp.squaredNorm();
  return camera[6] * (1.0 + camera[7] * r2 + camera[8] * r2 * r2) * xp;
}

std::string WriteFile(const std::string& name, const std::string& text) {
  const std::string dir = testing::MakeTempDir("bal_test");
  const std::string path = dir + "/" + name;
  std::ofstream(path) << text;
  return path;
}

// A small valid file (not a well-posed problem): 2 cameras, 5 points, 10 observations, one number
// per line for the parameters as in the published files.
std::string SmallProblemText() {
  std::ostringstream s;
  s << "2 5 10\n";
  for (int c = 0; c < 2; ++c) {
    for (int p = 0; p < 5; ++p) s << c << " " << p << " " << (10.0 * p - 20) << " " << (3.0 * c + p) << "\n";
  }
  for (int c = 0; c < 2; ++c) {
    s << "0.01\n-0.02\n0.03\n" << 0.1 * c << "\n0.2\n-5\n500\n-1e-7\n1e-13\n";
  }
  for (int p = 0; p < 5; ++p) s << 0.1 * p << "\n" << -0.2 * p << "\n" << 0.05 << "\n";
  return s.str();
}

// Expects ReadBalProblem to throw an InputError at `line` whose message contains `needle`.
void ExpectBadFile(const std::string& text, int line, const std::string& needle) {
  const std::string path = WriteFile("bad.txt", text);
  try {
    ReadBalProblem(path);
    ADD_FAILURE() << "no error for:\n" << text.substr(0, 200);
  } catch (const InputError& e) {
    EXPECT_EQ(e.line(), line) << e.what();
    EXPECT_EQ(e.file(), path);
    EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
  }
}

TEST(BalProjection, MatchesIndependentEigenImplementation) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int trial = 0; trial < 100; ++trial) {
    double camera[9] = {0.5 * u(rng), 0.5 * u(rng), 0.5 * u(rng), u(rng), u(rng), -4 + u(rng),
                        400 + 100 * u(rng), 1e-1 * u(rng), 1e-2 * u(rng)};
    double point[3] = {u(rng), u(rng), u(rng)};
    double xy[2];
    ASSERT_TRUE(SnavelyProject(camera, point, xy));
    const Eigen::Vector2d ref = ReferenceProject(camera, point);
    EXPECT_NEAR(xy[0], ref.x(), 1e-9 * (1 + std::abs(ref.x())));
    EXPECT_NEAR(xy[1], ref.y(), 1e-9 * (1 + std::abs(ref.y())));
  }
}

TEST(BalProjection, PrincipalPlaneIsRejected) {
  double camera[9] = {0, 0, 0, 0, 0, 0, 500, 0, 0};
  double point[3] = {1, 2, 0};
  double xy[2] = {7, 8};
  EXPECT_FALSE(SnavelyProject(camera, point, xy));
  EXPECT_EQ(xy[0], 7);
}

TEST(BalProjection, JetInstantiationAndAutodiffJacobianMatchNumeric) {
  using Jet = ceres::Jet<double, 12>;
  const double camera[9] = {0.1, -0.2, 0.3, 0.4, -0.1, -3.0, 480, -0.05, 0.003};
  const double point[3] = {0.3, -0.4, 0.2};
  Jet jc[9], jp[3];
  for (int i = 0; i < 9; ++i) jc[i] = Jet(camera[i], i);
  for (int i = 0; i < 3; ++i) jp[i] = Jet(point[i], 9 + i);
  Jet xy[2];
  ASSERT_TRUE(SnavelyProject(jc, jp, xy));
  Eigen::VectorXd x(12);
  for (int i = 0; i < 9; ++i) x[i] = camera[i];
  for (int i = 0; i < 3; ++i) x[9 + i] = point[i];
  const Eigen::MatrixXd numeric = testing::NumericJacobian(
      [](const Eigen::VectorXd& v) {
        Eigen::VectorXd out(2);
        out = ReferenceProject(v.data(), v.data() + 9);
        return out;
      },
      x, 1e-7);
  for (int r = 0; r < 2; ++r) {
    for (int c = 0; c < 12; ++c) {
      EXPECT_NEAR(xy[r].v[c], numeric(r, c), 1e-5 * (1 + std::abs(numeric(r, c))))
          << "row " << r << " col " << c;
    }
  }
  // The residual functor as Ceres builds it.
  std::unique_ptr<ceres::CostFunction> cost(SnavelyReprojectionError::Create(1.5, -2.5));
  const double* params[2] = {camera, point};
  double residuals[2], jcam[18], jpt[6];
  double* jacobians[2] = {jcam, jpt};
  ASSERT_TRUE(cost->Evaluate(params, residuals, jacobians));
  EXPECT_NEAR(residuals[0], xy[0].a - 1.5, 1e-12);
  EXPECT_NEAR(residuals[1], xy[1].a + 2.5, 1e-12);
  for (int c = 0; c < 9; ++c) EXPECT_NEAR(jcam[c], numeric(0, c), 1e-5 * (1 + std::abs(numeric(0, c))));
  for (int c = 0; c < 3; ++c) EXPECT_NEAR(jpt[3 + c], numeric(1, 9 + c), 1e-5 * (1 + std::abs(numeric(1, 9 + c))));
}

// The analytic Jacobians against ceres::Jet automatic differentiation of the templated functor,
// over random cameras, including rotations near and at zero.
TEST(BalProjection, AnalyticJacobianMatchesAutomatic) {
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  for (int trial = 0; trial < 200; ++trial) {
    const double scale = trial < 10 ? 0.0 : (trial < 20 ? 1e-9 : 1.5);
    double camera[9] = {scale * u(rng), scale * u(rng), scale * u(rng), u(rng), u(rng), -5 + u(rng),
                        500 + 100 * u(rng), 0.1 * u(rng), 0.01 * u(rng)};
    double point[3] = {u(rng), u(rng), u(rng)};
    const double* params[2] = {camera, point};
    std::unique_ptr<ceres::CostFunction> automatic(SnavelyReprojectionError::Create(3.0, -4.0));
    SnavelyReprojectionErrorAnalytic analytic(3.0, -4.0);
    double ra[2], rb[2], ja_cam[18], ja_pt[6], jb_cam[18], jb_pt[6];
    double* ja[2] = {ja_cam, ja_pt};
    double* jb[2] = {jb_cam, jb_pt};
    ASSERT_TRUE(automatic->Evaluate(params, ra, ja));
    ASSERT_TRUE(analytic.Evaluate(params, rb, jb));
    for (int i = 0; i < 2; ++i) EXPECT_NEAR(ra[i], rb[i], 1e-9 * (1 + std::abs(ra[i])));
    // For |w| near 1e-9 Ceres' rotation switches to its first-order form, whose derivative
    // differs from the exact one by O(f |w|) ~ 1e-6.
    const double slack = scale == 1e-9 ? 1e-6 : 0.0;
    for (int i = 0; i < 18; ++i) {
      EXPECT_NEAR(ja_cam[i], jb_cam[i], slack + 1e-8 * (1 + std::abs(ja_cam[i])))
          << "trial " << trial << " camera derivative " << i % 9 << " row " << i / 9;
    }
    for (int i = 0; i < 6; ++i) {
      EXPECT_NEAR(ja_pt[i], jb_pt[i], 1e-8 * (1 + std::abs(ja_pt[i]))) << "trial " << trial;
    }
    // Residuals only, and one Jacobian only.
    double* only_point[2] = {nullptr, jb_pt};
    ASSERT_TRUE(analytic.Evaluate(params, rb, only_point));
    ASSERT_TRUE(analytic.Evaluate(params, rb, nullptr));
    EXPECT_NEAR(ra[0], rb[0], 1e-9 * (1 + std::abs(ra[0])));
  }
}

TEST(BalReader, ReadsSmallProblem) {
  const BalProblem p = ReadBalProblem(WriteFile("ok.txt", SmallProblemText()));
  ASSERT_EQ(p.num_cameras, 2);
  ASSERT_EQ(p.num_points, 5);
  ASSERT_EQ(p.observations.size(), 10u);
  EXPECT_EQ(p.observations[7].camera, 1);
  EXPECT_EQ(p.observations[7].point, 2);
  EXPECT_DOUBLE_EQ(p.observations[7].x, 0.0);
  EXPECT_DOUBLE_EQ(p.observations[7].y, 5.0);
  EXPECT_DOUBLE_EQ(p.camera(1)[3], 0.1);
  EXPECT_DOUBLE_EQ(p.camera(1)[6], 500);
  EXPECT_DOUBLE_EQ(p.camera(1)[8], 1e-13);
  EXPECT_DOUBLE_EQ(p.point(4)[1], -0.8);
}

TEST(BalReader, ErrorsNameTheLine) {
  const std::string ok = SmallProblemText();
  std::vector<std::string> lines;
  std::istringstream in(ok);
  for (std::string l; std::getline(in, l);) lines.push_back(l);
  auto join = [](const std::vector<std::string>& ls) {
    std::string s;
    for (const std::string& l : ls) s += l + "\n";
    return s;
  };
  // Truncated in the observations, in the cameras, in the points.
  ExpectBadFile(join({lines.begin(), lines.begin() + 4}), 4, "truncated");
  ExpectBadFile(join({lines.begin(), lines.begin() + 20}), 20, "truncated");
  ExpectBadFile(join({lines.begin(), lines.end() - 1}), static_cast<int>(lines.size()) - 1,
                "truncated");
  // Malformed number, NaN, infinity.
  {
    auto l = lines;
    l[5] = "1 0 abc 3";
    ExpectBadFile(join(l), 6, "not a number");
    l = lines;
    l[14] = "nan";
    ExpectBadFile(join(l), 15, "not finite");
    l = lines;
    l[40] = "inf";
    ExpectBadFile(join(l), 41, "not finite");
  }
  // Counts wrong: an index out of range, trailing data, a header with zero, an observation on two
  // lines, a camera with no observation.
  {
    auto l = lines;
    l[3] = "2 2 1.0 2.0";
    ExpectBadFile(join(l), 4, "out of range");
    l = lines;
    l.push_back("0.5");
    ExpectBadFile(join(l), static_cast<int>(l.size()), "after the last point");
    l = lines;
    l[0] = "2 0 10";
    ExpectBadFile(join(l), 1, "positive");
    l = lines;
    l[2] = "0 1";
    l.insert(l.begin() + 3, "10 3");
    l.pop_back();
    ExpectBadFile(join(l), 4, "one line");
    l = lines;
    for (int i = 6; i <= 10; ++i) l[i] = "0 " + std::to_string(i - 6) + " 1 1";
    ExpectBadFile(join(l), 1, "no observation");
  }
  try {
    ReadBalProblem("/nonexistent/problem.txt");
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/problem.txt"), std::string::npos);
  }
}

// A noise-free synthetic problem: the solver must reach zero cost from a perturbed start.
TEST(BalSolve, RecoversNoiseFreeSyntheticProblem) {
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(-1.0, 1.0);
  std::normal_distribution<double> n(0.0, 1.0);
  BalProblem truth;
  truth.num_cameras = 6;
  truth.num_points = 60;
  for (int c = 0; c < truth.num_cameras; ++c) {
    const double yaw = 0.3 * (c - 2.5);
    const double cam[9] = {0.05 * u(rng), yaw, 0.05 * u(rng), 0.2 * u(rng), 0.2 * u(rng), -6.0,
                           600 + 50 * u(rng), -0.02, 0.001};
    truth.cameras.insert(truth.cameras.end(), cam, cam + 9);
  }
  for (int p = 0; p < truth.num_points; ++p) {
    truth.points.push_back(u(rng));
    truth.points.push_back(u(rng));
    truth.points.push_back(u(rng));
  }
  for (int c = 0; c < truth.num_cameras; ++c) {
    for (int p = 0; p < truth.num_points; ++p) {
      double xy[2];
      ASSERT_TRUE(SnavelyProject(truth.camera(c), truth.point(p), xy));
      truth.observations.push_back({c, p, xy[0], xy[1]});
    }
  }
  EXPECT_LT(BalCost(truth), 1e-20);
  BalProblem start = truth;
  for (double& v : start.points) v += 0.01 * n(rng);
  for (int c = 0; c < start.num_cameras; ++c) {
    for (int k = 0; k < 6; ++k) start.camera(c)[k] += 0.005 * n(rng);
  }
  const double initial = BalCost(start);
  ASSERT_GT(initial, 1.0);
  BalSolveOptions options;
  options.function_tolerance = 1e-14;
  options.gradient_tolerance = 1e-16;
  options.parameter_tolerance = 1e-14;
  options.max_num_iterations = 100;
  for (BalJacobian jacobian : {BalJacobian::kAnalytic, BalJacobian::kAutomatic}) {
    SCOPED_TRACE(BalJacobianName(jacobian));
    options.jacobian = jacobian;
    BalProblem problem = start;
    const BalSolveSummary s = SolveBal(options, &problem);
    EXPECT_NEAR(s.initial_cost, initial, 1e-10 * initial);
    EXPECT_TRUE(s.usable) << s.termination;
    EXPECT_LT(s.final_cost, 1e-12 * initial);
    EXPECT_NEAR(BalCost(problem), s.final_cost, 1e-9 + 1e-9 * s.final_cost);
    EXPECT_EQ(s.linear_solver, "SPARSE_SCHUR (SUITE_SPARSE)");
    double max_error = 0.0;
    for (size_t i = 0; i < problem.points.size(); ++i) {
      max_error = std::max(max_error, std::abs(problem.points[i] - truth.points[i]));
    }
    // The gauge (7 dof) is free, so the points are recovered only up to a similarity: the cost,
    // not the coordinates, is the truth here; still they cannot wander far from the start.
    EXPECT_LT(max_error, 0.2);
  }
}

TEST(BalSolve, JacobianNames) {
  EXPECT_EQ(BalJacobianFromName("analytic"), BalJacobian::kAnalytic);
  EXPECT_EQ(BalJacobianFromName(BalJacobianName(BalJacobian::kAutomatic)), BalJacobian::kAutomatic);
  EXPECT_THROW(BalJacobianFromName("numeric"), InputError);
}

TEST(BalSolve, OptionsCheckNamesTheField) {
  BalSolveOptions o;
  std::string error;
  EXPECT_TRUE(o.Check(&error));
  o.num_threads = 0;
  EXPECT_FALSE(o.Check(&error));
  EXPECT_NE(error.find("num_threads"), std::string::npos);
  o = BalSolveOptions();
  o.function_tolerance = 0;
  EXPECT_FALSE(o.Check(&error));
  EXPECT_NE(error.find("function_tolerance"), std::string::npos);
}

// The published problem (49 cameras, 7776 points): initial cost to 1e-10 relative, and the solve
// below 1.3345e+04.
TEST(BalLadybug, InitialCostAndConvergence) {
  const std::string dir = testing::SharedDataDir();
  if (dir.empty()) GTEST_SKIP() << "external data folder absent (COLLINEAR_SHARED_DATA_DIR)";
  const std::string path = dir + "/bal/problem-49-7776-pre.txt";
  BalProblem p = ReadBalProblem(path);
  ASSERT_EQ(p.num_cameras, 49);
  ASSERT_EQ(p.num_points, 7776);
  ASSERT_EQ(p.observations.size(), 31843u);
  const double kPublished = 8.50912460680839605629e+05;
  EXPECT_NEAR(BalCost(p), kPublished, 1e-10 * kPublished);
  BalSolveOptions options;
  const BalSolveSummary s = SolveBal(options, &p);
  EXPECT_NEAR(s.initial_cost, kPublished, 1e-10 * kPublished);
  EXPECT_TRUE(s.usable) << s.termination;
  EXPECT_LT(s.final_cost, 1.3345e+04);
  EXPECT_NEAR(BalCost(p), s.final_cost, 1e-9 * s.final_cost);
  std::cout << "Ladybug 49: initial " << s.initial_cost << " final " << s.final_cost << " in "
            << s.iterations << " iterations, " << s.time_s << " s\n";
}

}  // namespace
}  // namespace collinear
