// Header-only Ceres cost functions on the camera model (camera_model.h). One residual and weight
// convention for the whole project, fixed in network.h:
//   e = CorrectPhoto(measured; iop) - (xo - f r/q, yo - f s/q)      mm, Eq. 2.18
//   whitened residual = W e, W the constant 2x2 ObservationSqrtInformation,
// so that the a priori reference variance sigma0^2 is 1 and Ceres' cost is half the weighted sum
// of squares e^T P e / 2 of the Gauss-Markov model (Eq. 2.1-2.8).
//
// Functors with a templated operator() (double and ceres::Jet) and a static Create() that owns the
// block sizes, as in Ceres' examples; analytic cost functions where they are clearly faster (the
// fixed-IOP collinearity: see benchmarks/README.md, section "builder") or where the residual is
// linear (priors).
#ifndef COLLINEAR_ESTIMATION_RESIDUALS_H_
#define COLLINEAR_ESTIMATION_RESIDUALS_H_

#include <algorithm>
#include <utility>
#include <vector>

#include <Eigen/Core>
#include <ceres/autodiff_cost_function.h>
#include <ceres/cost_function.h>
#include <ceres/sized_cost_function.h>

#include "estimation/camera_model.h"
#include "estimation/parameter_prior.h"
#include "estimation/types.h"

namespace collinear {

// Collinearity with all three blocks free or not: iop[9], eop[6], point[3] (Eq. 2.18). Returns
// false (Ceres: the step is rejected) for a point not in front of the camera.
class CollinearityResidual {
 public:
  CollinearityResidual(const PhotoPoint& measured, const Eigen::Matrix2d& sqrt_information)
      : measured_{measured.x, measured.y}, w_(sqrt_information) {}

  template <typename T>
  bool operator()(const T* iop, const T* eop, const T* point, T* residual) const {
    const T measured[2] = {T(measured_[0]), T(measured_[1])};
    T ideal[2];
    CorrectPhoto(iop, measured, ideal);
    T projected[2];
    if (!ProjectIdeal(iop, eop, point, projected)) return false;
    const T e0 = ideal[0] - projected[0];
    const T e1 = ideal[1] - projected[1];
    residual[0] = T(w_(0, 0)) * e0 + T(w_(0, 1)) * e1;
    residual[1] = T(w_(1, 0)) * e0 + T(w_(1, 1)) * e1;
    return true;
  }

  static ceres::CostFunction* Create(const PhotoPoint& measured,
                                     const Eigen::Matrix2d& sqrt_information) {
    return new ceres::AutoDiffCostFunction<CollinearityResidual, 2, kNumIop, kNumEop, 3>(
        new CollinearityResidual(measured, sqrt_information));
  }

 private:
  double measured_[2];
  Eigen::Matrix2d w_;
};

namespace internal {
// Whitened residual W (ideal - projected) and, when asked, its Jacobians -W b with respect to the
// EOP (2x6) and the point (2x3), from the analytic b-coefficients (Eq. 2.12). The IOP is held: the
// corrected measurement `ideal` is a constant. Returns false for a point not in front.
inline bool FixedIopCollinearity(const double* iop,
                                 const double* ideal,
                                 const Eigen::Matrix2d& w,
                                 const double* eop,
                                 const double* point,
                                 double* residual,
                                 double* d_eop,
                                 double* d_point) {
  const Eigen::Matrix3d m = RotationMatrix(eop[kEopOmega], eop[kEopPhi], eop[kEopKappa]);
  const Eigen::Vector3d rsq = PointInPhotoFrame(m, eop, point);
  if (!(rsq[2] < 0.0)) return false;
  double projected[2];
  CollinearityPhoto(iop, rsq, projected);
  const Eigen::Vector2d e(ideal[0] - projected[0], ideal[1] - projected[1]);
  Eigen::Map<Eigen::Vector2d> r(residual);
  r = w * e;
  if (d_eop == nullptr && d_point == nullptr) return true;
  Eigen::Matrix<double, 2, 6, Eigen::RowMajor> b_eop;
  Eigen::Matrix<double, 2, 3, Eigen::RowMajor> b_point;
  if (!CollinearityJacobian(iop, eop, m, point, b_eop.data(), b_point.data())) return false;
  // e = ideal - projected, so de/dparam = -b.
  if (d_eop != nullptr) {
    Eigen::Map<Eigen::Matrix<double, 2, 6, Eigen::RowMajor>> j(d_eop);
    j = -w * b_eop;
  }
  if (d_point != nullptr) {
    Eigen::Map<Eigen::Matrix<double, 2, 3, Eigen::RowMajor>> j(d_point);
    j = -w * b_point;
  }
  return true;
}
}  // namespace internal

// Collinearity with the IOP held: blocks eop[6], point[3], analytic Jacobians (the b-coefficients).
// The corrected measurement is computed once, at construction.
class CollinearityFixedIopCost final : public ceres::SizedCostFunction<2, kNumEop, 3> {
 public:
  CollinearityFixedIopCost(const Iop& iop,
                           const PhotoPoint& measured,
                           const Eigen::Matrix2d& sqrt_information)
      : iop_(iop), w_(sqrt_information) {
    const double m[2] = {measured.x, measured.y};
    CorrectPhoto(iop_.data(), m, ideal_);
  }

  bool Evaluate(double const* const* parameters,
                double* residuals,
                double** jacobians) const override {
    return internal::FixedIopCollinearity(iop_.data(), ideal_, w_, parameters[0], parameters[1],
                                          residuals, jacobians ? jacobians[0] : nullptr,
                                          jacobians ? jacobians[1] : nullptr);
  }

 private:
  Iop iop_;
  Eigen::Matrix2d w_;
  double ideal_[2];
};

// Collinearity of a fully known camera (IOP and EOP held) on a state block of StateDim >= 3 whose
// first three components are the object point (a 3D point, or point + velocity of a time series).
// Analytic Jacobian. For intersections and the sliding window.
template <int StateDim>
class CollinearityFixedCameraCost final : public ceres::SizedCostFunction<2, StateDim> {
  static_assert(StateDim >= 3, "the state starts with the object point");

 public:
  CollinearityFixedCameraCost(const Iop& iop,
                              const Eop& eop,
                              const PhotoPoint& measured,
                              const Eigen::Matrix2d& sqrt_information)
      : iop_(iop), eop_(eop), w_(sqrt_information) {
    const double m[2] = {measured.x, measured.y};
    CorrectPhoto(iop_.data(), m, ideal_);
  }

  bool Evaluate(double const* const* parameters,
                double* residuals,
                double** jacobians) const override {
    double d_point[6];
    double* want = (jacobians != nullptr && jacobians[0] != nullptr) ? d_point : nullptr;
    if (!internal::FixedIopCollinearity(iop_.data(), ideal_, w_, eop_.data(), parameters[0],
                                        residuals, nullptr, want)) {
      return false;
    }
    if (want != nullptr) {
      for (int row = 0; row < 2; ++row) {
        for (int col = 0; col < StateDim; ++col) {
          jacobians[0][row * StateDim + col] = col < 3 ? d_point[row * 3 + col] : 0.0;
        }
      }
    }
    return true;
  }

 private:
  Iop iop_;
  Eop eop_;
  Eigen::Matrix2d w_;
  double ideal_[2];
};

// A weighted control point (Eq. 2.24): the surveyed coordinates as an observation of the point,
// residual (X - X0) / sigma per axis. Templated functor; the sigmas must be positive.
class ControlPointPrior {
 public:
  ControlPointPrior(const Eigen::Vector3d& surveyed_m, const Eigen::Vector3d& sigma_m)
      : surveyed_(surveyed_m), inv_sigma_(sigma_m.cwiseInverse()) {}

  template <typename T>
  bool operator()(const T* point, T* residual) const {
    for (int i = 0; i < 3; ++i) residual[i] = (point[i] - T(surveyed_[i])) * T(inv_sigma_[i]);
    return true;
  }

  static ceres::CostFunction* Create(const Eigen::Vector3d& surveyed_m,
                                     const Eigen::Vector3d& sigma_m) {
    return new ceres::AutoDiffCostFunction<ControlPointPrior, 3, 3>(
        new ControlPointPrior(surveyed_m, sigma_m));
  }

 private:
  Eigen::Vector3d surveyed_;
  Eigen::Vector3d inv_sigma_;
};

// A generic parameter prior: value +- sigma on any subset of the components of one block of size
// BlockSize (IOP, EOP, point, or a state). Residual (x[i] - value) / sigma for each listed index.
// Linear, so the Jacobian is analytic and exact.
class ParameterPriorCost final : public ceres::CostFunction {
 public:
  using Component = PriorComponent;

  ParameterPriorCost(int block_size, std::vector<Component> components)
      : block_size_(block_size), components_(std::move(components)) {
    set_num_residuals(static_cast<int>(components_.size()));
    mutable_parameter_block_sizes()->push_back(block_size);
  }

  bool Evaluate(double const* const* parameters,
                double* residuals,
                double** jacobians) const override {
    const int n = static_cast<int>(components_.size());
    for (int k = 0; k < n; ++k) {
      const Component& c = components_[k];
      residuals[k] = (parameters[0][c.index] - c.value) / c.sigma;
    }
    if (jacobians != nullptr && jacobians[0] != nullptr) {
      std::fill(jacobians[0], jacobians[0] + n * block_size_, 0.0);
      for (int k = 0; k < n; ++k) {
        jacobians[0][k * block_size_ + components_[k].index] = 1.0 / components_[k].sigma;
      }
    }
    return true;
  }

  const std::vector<Component>& components() const { return components_; }

 private:
  int block_size_;
  std::vector<Component> components_;
};

// A linear residual on several blocks, r = J (x - x0) + r0, with x the concatenation of the
// blocks: the prior left by marginalisation in a sliding window (basalt, VINS-Mono), where
// J^T J is the Schur complement of the information and J^T r0 the matching gradient at x0.
class LinearPriorCost final : public ceres::CostFunction {
 public:
  LinearPriorCost(std::vector<int> block_sizes,
                  Eigen::MatrixXd jacobian,
                  Eigen::VectorXd x0,
                  Eigen::VectorXd r0)
      : j_(std::move(jacobian)), x0_(std::move(x0)), r0_(std::move(r0)) {
    set_num_residuals(static_cast<int>(j_.rows()));
    *mutable_parameter_block_sizes() = std::move(block_sizes);
  }

  bool Evaluate(double const* const* parameters,
                double* residuals,
                double** jacobians) const override {
    const std::vector<int32_t>& sizes = parameter_block_sizes();
    Eigen::VectorXd dx(x0_.size());
    int offset = 0;
    for (size_t b = 0; b < sizes.size(); ++b) {
      for (int i = 0; i < sizes[b]; ++i) dx[offset + i] = parameters[b][i] - x0_[offset + i];
      offset += sizes[b];
    }
    Eigen::Map<Eigen::VectorXd> r(residuals, j_.rows());
    r = j_ * dx + r0_;
    if (jacobians != nullptr) {
      offset = 0;
      for (size_t b = 0; b < sizes.size(); ++b) {
        if (jacobians[b] != nullptr) {
          Eigen::Map<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> jb(
              jacobians[b], j_.rows(), sizes[b]);
          jb = j_.middleCols(offset, sizes[b]);
        }
        offset += sizes[b];
      }
    }
    return true;
  }

 private:
  Eigen::MatrixXd j_;
  Eigen::VectorXd x0_;
  Eigen::VectorXd r0_;
};

// Random walk between consecutive states of a time series: (x1 - x0) / sigma per component, for a
// point-only state. Templated functor.
template <int StateDim>
class RandomWalkPrior {
 public:
  explicit RandomWalkPrior(const Eigen::Matrix<double, StateDim, 1>& sigma)
      : inv_sigma_(sigma.cwiseInverse()) {}

  template <typename T>
  bool operator()(const T* x0, const T* x1, T* residual) const {
    for (int i = 0; i < StateDim; ++i) residual[i] = (x1[i] - x0[i]) * T(inv_sigma_[i]);
    return true;
  }

  static ceres::CostFunction* Create(const Eigen::Matrix<double, StateDim, 1>& sigma) {
    return new ceres::AutoDiffCostFunction<RandomWalkPrior, StateDim, StateDim, StateDim>(
        new RandomWalkPrior(sigma));
  }

 private:
  Eigen::Matrix<double, StateDim, 1> inv_sigma_;
};

// Constant velocity between consecutive states {X, Y, Z, VX, VY, VZ} (m, m/s) dt_s apart:
// residuals (p1 - p0 - v0 dt) / sigma_position_m and (v1 - v0) / sigma_velocity_mps, i.e. a
// white-noise acceleration model whose sigmas the caller sets. Templated functor.
class ConstantVelocityPrior {
 public:
  ConstantVelocityPrior(double dt_s, double sigma_position_m, double sigma_velocity_mps)
      : dt_s_(dt_s), inv_sp_(1.0 / sigma_position_m), inv_sv_(1.0 / sigma_velocity_mps) {}

  template <typename T>
  bool operator()(const T* x0, const T* x1, T* residual) const {
    for (int i = 0; i < 3; ++i) {
      residual[i] = (x1[i] - x0[i] - x0[3 + i] * T(dt_s_)) * T(inv_sp_);
      residual[3 + i] = (x1[3 + i] - x0[3 + i]) * T(inv_sv_);
    }
    return true;
  }

  static ceres::CostFunction* Create(double dt_s, double sigma_position_m,
                                     double sigma_velocity_mps) {
    return new ceres::AutoDiffCostFunction<ConstantVelocityPrior, 6, 6, 6>(
        new ConstantVelocityPrior(dt_s, sigma_position_m, sigma_velocity_mps));
  }

 private:
  double dt_s_;
  double inv_sp_;
  double inv_sv_;
};

}  // namespace collinear

#endif  // COLLINEAR_ESTIMATION_RESIDUALS_H_
