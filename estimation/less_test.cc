#include "estimation/less.h"

#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "estimation/errors.h"

namespace collinear {
namespace {

std::string Name(int i) { return "p" + std::to_string(i); }

TEST(GaussMarkovTest, WeightedLineFitMatchesClosedForm) {
  // y = a + b t with weights w_i: the textbook weighted regression formulas.
  std::mt19937 rng(1);
  std::normal_distribution<double> n01(0.0, 1.0);
  const int n = 25;
  Eigen::MatrixXd a(n, 2), p = Eigen::MatrixXd::Zero(n, n);
  Eigen::VectorXd y(n), t(n), w(n);
  for (int i = 0; i < n; ++i) {
    t[i] = 0.3 * i - 2.0;
    w[i] = 1.0 + (i % 4);
    y[i] = 1.5 - 0.7 * t[i] + n01(rng) / std::sqrt(w[i]);
    a(i, 0) = 1.0;
    a(i, 1) = t[i];
    p(i, i) = w[i];
  }
  const GaussMarkovSolution s = SolveGaussMarkov(a, y, p, Name, "line fit");
  const double sw = w.sum();
  const double tbar = w.dot(t) / sw, ybar = w.dot(y) / sw;
  const Eigen::VectorXd dt = t.array() - tbar, dy = y.array() - ybar;
  const double sxx = (w.array() * dt.array() * dt.array()).sum();
  const double b = (w.array() * dt.array() * dy.array()).sum() / sxx;
  const double a0 = ybar - b * tbar;
  EXPECT_NEAR(s.xi[0], a0, 1e-12);
  EXPECT_NEAR(s.xi[1], b, 1e-12);
  EXPECT_NEAR(s.cofactor(1, 1), 1.0 / sxx, 1e-14);
  EXPECT_NEAR(s.cofactor(0, 0), 1.0 / sw + tbar * tbar / sxx, 1e-14);
  EXPECT_NEAR(s.cofactor(0, 1), -tbar / sxx, 1e-14);
  double ssr = 0.0;
  for (int i = 0; i < n; ++i) ssr += w[i] * std::pow(y[i] - a0 - b * t[i], 2);
  EXPECT_NEAR(s.weighted_ssr, ssr, 1e-10);
  EXPECT_EQ(s.redundancy, n - 2);
  EXPECT_NEAR(s.sigma0_hat, std::sqrt(ssr / (n - 2)), 1e-12);
  EXPECT_NEAR(s.EstimatedDispersion()(1, 1), ssr / (n - 2) / sxx, 1e-14);
  EXPECT_NEAR(s.Dispersion(2.0)(1, 1), 4.0 / sxx, 1e-14);
  EXPECT_NEAR(s.residuals[3], y[3] - a0 - b * t[3], 1e-12);
  // P = I given as an empty matrix.
  const GaussMarkovSolution u = SolveGaussMarkov(a, y, Eigen::MatrixXd(), Name, "line fit");
  EXPECT_EQ(u.redundancy, n - 2);
  EXPECT_NEAR(u.cofactor(1, 1), 1.0 / (t.array() - t.mean()).square().sum(), 1e-14);
}

TEST(GaussMarkovTest, NoRedundancyGivesNaNSigma0) {
  Eigen::MatrixXd a(2, 2);
  a << 1, 0, 1, 1;
  const GaussMarkovSolution s = SolveGaussMarkov(a, Eigen::Vector2d(1, 3), {}, Name, "exact");
  EXPECT_NEAR(s.xi[0], 1.0, 1e-15);
  EXPECT_NEAR(s.xi[1], 2.0, 1e-15);
  EXPECT_EQ(s.redundancy, 0);
  EXPECT_TRUE(std::isnan(s.sigma0_hat));
}

TEST(GaussMarkovTest, RankDefectNamesTheParameters) {
  // Columns 1 and 2 are equal: p1 - p2 is not determined; p0 is.
  Eigen::MatrixXd a(5, 3);
  for (int i = 0; i < 5; ++i) {
    a(i, 0) = 1.0;
    a(i, 1) = a(i, 2) = 0.5 * i;
  }
  try {
    SolveGaussMarkov(a, Eigen::VectorXd::Ones(5), {}, Name, "demo");
    FAIL() << "no GeometryError";
  } catch (const GeometryError& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("demo"), std::string::npos) << msg;
    EXPECT_NE(msg.find("rank 2 of 3"), std::string::npos) << msg;
    EXPECT_NE(msg.find("p1"), std::string::npos) << msg;
    EXPECT_NE(msg.find("p2"), std::string::npos) << msg;
    EXPECT_EQ(msg.find("p0"), std::string::npos) << msg;
  }
  // A parameter no observation touches.
  a.col(2).setZero();
  try {
    SolveGaussMarkov(a, Eigen::VectorXd::Ones(5), {}, Name, "demo");
    FAIL() << "no GeometryError";
  } catch (const GeometryError& e) {
    EXPECT_NE(std::string(e.what()).find("not observed at all: p2"), std::string::npos)
        << e.what();
  }
  // Fewer observations than unknowns.
  EXPECT_THROW(SolveGaussMarkov(a.topRows(2), Eigen::VectorXd::Ones(2), {}, Name, "d"),
               GeometryError);
}

TEST(GaussMarkovTest, RankCheckIsScaleFree) {
  // Badly scaled but regular: columns in m and in micro-units.
  Eigen::MatrixXd a(4, 2);
  a << 1, 1e-6, 1, 2e-6, 1, 3e-6, 1, 5e-6;
  const GaussMarkovSolution s =
      SolveGaussMarkov(a, Eigen::Vector4d(1, 2, 3, 5), {}, Name, "scaled");
  EXPECT_NEAR(s.xi[1], 1e6, 1e-3);
  EXPECT_NEAR(s.xi[0], 0.0, 1e-9);
}

// One observation y = 0 of model(x); Gauss-Newton is then Newton's method on model(x) = 0.
class OneDimensional : public GaussMarkovProblem {
 public:
  OneDimensional(double x0, double (*f)(double), double (*df)(double)) : x_(x0), f_(f), df_(df) {}
  int NumParameters() const override { return 1; }
  int NumObservations() const override { return 1; }
  void Linearize(Eigen::VectorXd* y, Eigen::MatrixXd* a) override {
    (*y)[0] = 0.0 - f_(x_);
    (*a)(0, 0) = df_(x_);
  }
  void Update(const Eigen::VectorXd& dx) override { x_ += dx[0]; }
  std::string ParameterName(int) const override { return "x"; }
  double x() const { return x_; }

 private:
  double x_;
  double (*f_)(double);
  double (*df_)(double);
};

double Atan(double x) { return std::atan(x); }
double DAtan(double x) { return 1.0 / (1.0 + x * x); }
double Cube(double x) { return x * x * x; }
double DCube(double x) { return 3.0 * x * x; }
double Shifted(double x) { return std::exp(x) - 2.0; }
double DShifted(double x) { return std::exp(x); }

TEST(SolveLessTest, ConvergesQuadratically) {
  // exp(x) - 2 = 0 from x = 0.
  OneDimensional p(0.0, Shifted, DShifted);
  LessOptions options;
  const LessSolution s = SolveLess(&p, options, "exp");
  EXPECT_NEAR(p.x(), std::log(2.0), 1e-12);
  EXPECT_LE(s.iterations, 8);
  EXPECT_EQ(s.redundancy, 0);
  EXPECT_TRUE(std::isnan(s.sigma0_hat));
  // 1 / f'(x)^2 = 1/4, from the last linearisation, at most tolerance_sigma * sigma away.
  EXPECT_NEAR(s.cofactor(0, 0), 1.0 / 4.0, 1e-6);
}

TEST(SolveLessTest, DivergenceIsAGeometryError) {
  // Newton on atan(x) = 0 diverges from |x0| > 1.39.
  OneDimensional p(1.5, Atan, DAtan);
  try {
    SolveLess(&p, LessOptions{}, "atan");
    FAIL() << "no GeometryError";
  } catch (const GeometryError& e) {
    EXPECT_NE(std::string(e.what()).find("atan: diverged"), std::string::npos) << e.what();
  }
  // From 1.0 it converges.
  OneDimensional q(1.0, Atan, DAtan);
  SolveLess(&q, LessOptions{}, "atan");
  EXPECT_NEAR(q.x(), 0.0, 1e-12);
}

TEST(SolveLessTest, MaxIterationsIsAGeometryError) {
  // Newton on x^3 = 0 converges only linearly (x shrinks by 2/3 per step).
  OneDimensional p(1.0, Cube, DCube);
  LessOptions options;
  options.max_iterations = 5;
  try {
    SolveLess(&p, options, "cube");
    FAIL() << "no GeometryError";
  } catch (const GeometryError& e) {
    EXPECT_NE(std::string(e.what()).find("cube: did not converge in 5 iterations"),
              std::string::npos)
        << e.what();
  }
}

TEST(SolveLessTest, OptionsCheckNamesTheField) {
  LessOptions options;
  std::string error;
  EXPECT_TRUE(options.Check(&error));
  options.rank_tolerance = 0.0;
  EXPECT_FALSE(options.Check(&error));
  EXPECT_NE(error.find("rank_tolerance"), std::string::npos);
  OneDimensional p(0.0, Shifted, DShifted);
  EXPECT_THROW(SolveLess(&p, options, "x"), InputError);
}

}  // namespace
}  // namespace collinear
