#include "estimation/problem_builder.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <memory>
#include <sstream>
#include <utility>

#include <Eigen/Dense>
#include <ceres/ceres.h>
#include <ceres/covariance.h>
#include <ceres/manifold.h>
#include <glog/logging.h>

#include "estimation/ceres_progress.h"
#include "estimation/errors.h"
#include "estimation/residuals.h"

namespace collinear {

// ---------------------------------------------------------------------------------------------
// enum <-> string

const char* LossKindName(LossKind kind) {
  switch (kind) {
    case LossKind::kNone:
      return "none";
    case LossKind::kHuber:
      return "huber";
    case LossKind::kCauchy:
      return "cauchy";
    case LossKind::kTukey:
      return "tukey";
  }
  return "?";
}

LossKind LossKindFromName(const std::string& name) {
  for (LossKind k : {LossKind::kNone, LossKind::kHuber, LossKind::kCauchy, LossKind::kTukey}) {
    if (name == LossKindName(k)) return k;
  }
  throw InputError("", 0, "loss", "unknown loss '" + name + "' (none, huber, cauchy, tukey)");
}

const char* LinearSolverChoiceName(LinearSolverChoice choice) {
  switch (choice) {
    case LinearSolverChoice::kAuto:
      return "auto";
    case LinearSolverChoice::kDenseQr:
      return "dense_qr";
    case LinearSolverChoice::kDenseSchur:
      return "dense_schur";
    case LinearSolverChoice::kSparseSchur:
      return "sparse_schur";
    case LinearSolverChoice::kSparseNormalCholesky:
      return "sparse_normal_cholesky";
  }
  return "?";
}

LinearSolverChoice LinearSolverChoiceFromName(const std::string& name) {
  for (LinearSolverChoice c :
       {LinearSolverChoice::kAuto, LinearSolverChoice::kDenseQr, LinearSolverChoice::kDenseSchur,
        LinearSolverChoice::kSparseSchur, LinearSolverChoice::kSparseNormalCholesky}) {
    if (name == LinearSolverChoiceName(c)) return c;
  }
  throw InputError("", 0, "linear_solver",
                   "unknown linear solver '" + name +
                       "' (auto, dense_qr, dense_schur, sparse_schur, sparse_normal_cholesky)");
}

const char* CovarianceChoiceName(CovarianceChoice choice) {
  switch (choice) {
    case CovarianceChoice::kAuto:
      return "auto";
    case CovarianceChoice::kDenseSvd:
      return "dense_svd";
    case CovarianceChoice::kSparseQr:
      return "sparse_qr";
  }
  return "?";
}

CovarianceChoice CovarianceChoiceFromName(const std::string& name) {
  for (CovarianceChoice c :
       {CovarianceChoice::kAuto, CovarianceChoice::kDenseSvd, CovarianceChoice::kSparseQr}) {
    if (name == CovarianceChoiceName(c)) return c;
  }
  throw InputError("", 0, "covariance",
                   "unknown covariance algorithm '" + name + "' (auto, dense_svd, sparse_qr)");
}

const char* DatumKindName(DatumKind kind) {
  switch (kind) {
    case DatumKind::kControl:
      return "control";
    case DatumKind::kMinimalConstraint:
      return "minimal";
  }
  return "?";
}

DatumKind DatumKindFromName(const std::string& name) {
  if (name == "control") return DatumKind::kControl;
  if (name == "minimal") return DatumKind::kMinimalConstraint;
  throw InputError("", 0, "datum", "unknown datum '" + name + "' (control, minimal)");
}

namespace {

template <size_t N, typename NameFn>
std::bitset<N> MaskFromNames(const std::string& names, NameFn name_of, const char* field) {
  std::bitset<N> mask;
  if (names == "all") return mask.set();
  if (names == "none" || names.empty()) return mask;
  std::stringstream ss(names);
  std::string item;
  while (std::getline(ss, item, ',')) {
    bool found = false;
    for (size_t i = 0; i < N; ++i) {
      if (item == name_of(static_cast<int>(i))) {
        mask.set(i);
        found = true;
      }
    }
    if (!found) throw InputError("", 0, field, "unknown parameter name '" + item + "'");
  }
  return mask;
}

}  // namespace

IopMask IopMaskFromNames(const std::string& names) {
  return MaskFromNames<kNumIop>(names, IopName, "iop");
}
EopMask EopMaskFromNames(const std::string& names) {
  return MaskFromNames<kNumEop>(names, EopName, "eop");
}
std::string IopMaskNames(const IopMask& mask) {
  std::string out;
  for (int i = 0; i < kNumIop; ++i) {
    if (!mask.test(i)) continue;
    if (!out.empty()) out += ",";
    out += IopName(i);
  }
  return out.empty() ? "none" : out;
}

// ---------------------------------------------------------------------------------------------
// Options and config

bool SolveOptions::Check(std::string* error) const {
  auto fail = [error](const std::string& what) {
    if (error != nullptr) *error = what;
    return false;
  };
  if (dense_max_photos < 0) return fail("dense_max_photos must be >= 0");
  if (dense_max_parameters < 0) return fail("dense_max_parameters must be >= 0");
  if (num_threads < 1) return fail("num_threads must be >= 1");
  if (max_iterations < 0) return fail("max_iterations must be >= 0");
  if (!(function_tolerance >= 0.0)) return fail("function_tolerance must be >= 0");
  if (!(gradient_tolerance >= 0.0)) return fail("gradient_tolerance must be >= 0");
  if (!(parameter_tolerance >= 0.0)) return fail("parameter_tolerance must be >= 0");
  if (loss != LossKind::kNone && !(loss_scale_sigma > 0.0 && std::isfinite(loss_scale_sigma))) {
    return fail("loss_scale_sigma must be positive");
  }
  if (dense_covariance_max_parameters < 0) {
    return fail("dense_covariance_max_parameters must be >= 0");
  }
  if (!(correlation_warning_threshold > 0.0 && correlation_warning_threshold <= 1.0)) {
    return fail("correlation_warning_threshold must be in (0, 1]");
  }
  if (compute_redundancy && !compute_covariance) {
    return fail("compute_redundancy needs compute_covariance");
  }
  return true;
}

bool AdjustmentConfig::Check(std::string* error) const {
  auto fail = [error](const std::string& what) {
    if (error != nullptr) *error = what;
    return false;
  };
  for (const auto& [group, mask] : free_iop_by_group) {
    if (group < 0) return fail("free_iop_by_group: negative camera group");
  }
  for (const auto& [photo, mask] : free_eop_by_photo) {
    if (photo < 0) return fail("free_eop_by_photo: negative photo index");
  }
  for (int p : fixed_points) {
    if (p < 0) return fail("fixed_points: negative point index");
  }
  if (datum == DatumKind::kMinimalConstraint) {
    if (minimal_datum_photo < 0 || minimal_scale_photo < 0) {
      return fail("minimal_datum_photo / minimal_scale_photo must be >= 0");
    }
    if (minimal_datum_photo == minimal_scale_photo) {
      return fail("minimal_scale_photo must differ from minimal_datum_photo");
    }
  }
  for (size_t k = 0; k < priors.size(); ++k) {
    const ParameterPrior& prior = priors[k];
    const int size = prior.block == ParameterPrior::Block::kIop   ? kNumIop
                     : prior.block == ParameterPrior::Block::kEop ? kNumEop
                                                                  : 3;
    if (prior.index < 0) return fail("priors[" + std::to_string(k) + "].index is negative");
    for (const auto& c : prior.components) {
      if (c.index < 0 || c.index >= size) {
        return fail("priors[" + std::to_string(k) + "]: component index out of range");
      }
      if (!(c.sigma > 0.0 && std::isfinite(c.sigma)) || !std::isfinite(c.value)) {
        return fail("priors[" + std::to_string(k) + "]: sigma must be positive and finite");
      }
    }
  }
  for (int o : excluded_observations) {
    if (o < 0) return fail("excluded_observations: negative index");
  }
  return true;
}

IopMask AdjustmentConfig::FreeIop(int group) const {
  const auto it = free_iop_by_group.find(group);
  return it == free_iop_by_group.end() ? free_iop : it->second;
}

EopMask AdjustmentConfig::FreeEop(int photo) const {
  const auto it = free_eop_by_photo.find(photo);
  return it == free_eop_by_photo.end() ? free_eop : it->second;
}

// ---------------------------------------------------------------------------------------------
// Result accessors

Iop AdjustmentResult::IopSigma(int photo, bool a_posteriori) const {
  Iop s;
  const int b = iop_block_of_photo.empty() ? -1 : iop_block_of_photo.at(photo);
  if (!has_covariance || b < 0) return s;
  const double scale = a_posteriori ? sigma0_hat : 1.0;
  for (int i = 0; i < kNumIop; ++i) s[i] = scale * std::sqrt(std::max(0.0, iop_covariance[b](i, i)));
  return s;
}

Eop AdjustmentResult::EopSigma(int photo, bool a_posteriori) const {
  Eop s;
  if (!has_covariance) return s;
  const double scale = a_posteriori ? sigma0_hat : 1.0;
  for (int i = 0; i < kNumEop; ++i) {
    s[i] = scale * std::sqrt(std::max(0.0, eop_covariance.at(photo)(i, i)));
  }
  return s;
}

Eigen::Vector3d AdjustmentResult::PointSigma(int point, bool a_posteriori) const {
  if (!has_covariance) return Eigen::Vector3d::Zero();
  const double scale = a_posteriori ? sigma0_hat : 1.0;
  return scale * point_covariance.at(point).diagonal().cwiseMax(0.0).cwiseSqrt();
}

Eigen::Matrix<double, kNumIop + kNumEop, kNumIop + kNumEop> AdjustmentResult::PhotoCorrelation(
    int photo) const {
  constexpr int n = kNumIop + kNumEop;
  Eigen::Matrix<double, n, n> c = Eigen::Matrix<double, n, n>::Zero();
  if (!has_covariance) return Eigen::Matrix<double, n, n>::Identity();
  const int b = iop_block_of_photo.at(photo);
  if (b >= 0) {
    c.topLeftCorner<kNumIop, kNumIop>() = iop_covariance[b];
    c.topRightCorner<kNumIop, kNumEop>() = iop_eop_covariance[photo];
    c.bottomLeftCorner<kNumEop, kNumIop>() = iop_eop_covariance[photo].transpose();
  }
  c.bottomRightCorner<kNumEop, kNumEop>() = eop_covariance[photo];
  Eigen::Matrix<double, n, 1> s;
  for (int i = 0; i < n; ++i) s[i] = c(i, i) > 0.0 ? std::sqrt(c(i, i)) : 0.0;
  Eigen::Matrix<double, n, n> rho = Eigen::Matrix<double, n, n>::Identity();
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < n; ++j) {
      if (i != j && s[i] > 0.0 && s[j] > 0.0) rho(i, j) = c(i, j) / (s[i] * s[j]);
    }
  }
  return rho;
}

// ---------------------------------------------------------------------------------------------
// The plan: which blocks exist, which components are free, which priors apply. Shared by the
// datum check and the builder.

namespace {

using PriorComponents = std::vector<PriorComponent>;

struct Plan {
  std::vector<int> active_observations;
  std::vector<bool> photo_used, point_used;
  std::vector<int> iop_block_of_photo;  // -1: IOP held (the photo's own)
  std::vector<IopMask> iop_block_free;
  std::vector<int> iop_block_first_photo;
  std::vector<EopMask> eop_free;        // per photo
  std::vector<bool> point_free;         // per point
  std::vector<bool> point_weighted;     // control prior applies
  std::vector<PriorComponents> iop_priors, eop_priors, point_priors;
};

std::string PhotoLabel(const Network& network, int photo) {
  const std::string& name = network.photos[photo].name();
  return name.empty() ? "photo " + std::to_string(photo) : name;
}

std::string PointLabel(const Network& network, int point) {
  const std::string& name = network.points[point].name;
  return name.empty() ? "point " + std::to_string(point) : name;
}

void AddPrior(PriorComponents* out, const PriorComponent& c) {
  // A later prior on the same component replaces an earlier one.
  for (auto& existing : *out) {
    if (existing.index == c.index) {
      existing = c;
      return;
    }
  }
  out->push_back(c);
}

Plan MakePlan(const Network& network, const AdjustmentConfig& config) {
  std::string error;
  if (!config.Check(&error)) throw InputError("", 0, "config", error);
  const int n_photos = static_cast<int>(network.photos.size());
  const int n_points = static_cast<int>(network.points.size());
  if (!network.photo_camera_group.empty() &&
      static_cast<int>(network.photo_camera_group.size()) != n_photos) {
    throw InputError("", 0, "photo_camera_group",
                     "network has " + std::to_string(network.photo_camera_group.size()) +
                         " camera groups for " + std::to_string(n_photos) + " photos");
  }
  Plan plan;
  plan.photo_used.assign(n_photos, false);
  plan.point_used.assign(n_points, false);
  for (int o = 0; o < static_cast<int>(network.observations.size()); ++o) {
    const NetworkObservation& obs = network.observations[o];
    if (obs.photo < 0 || obs.photo >= n_photos || obs.point < 0 || obs.point >= n_points) {
      throw InputError("", obs.source_line, "observation",
                       "observation " + std::to_string(o) + " refers to photo " +
                           std::to_string(obs.photo) + ", point " + std::to_string(obs.point) +
                           " out of range");
    }
    if (!std::isfinite(obs.measured.x) || !std::isfinite(obs.measured.y)) {
      throw InputError("", obs.source_line, "x_mm,y_mm",
                       "observation " + std::to_string(o) + " is not finite");
    }
    if (config.excluded_observations.count(o) != 0) continue;
    plan.active_observations.push_back(o);
    plan.photo_used[obs.photo] = true;
    plan.point_used[obs.point] = true;
  }
  if (plan.active_observations.empty()) throw GeometryError("the network has no observations");
  for (int p : config.fixed_points) {
    if (p >= n_points) throw InputError("", 0, "fixed_points", "point index out of range");
  }

  // EOP.
  plan.eop_free.resize(n_photos);
  for (int p = 0; p < n_photos; ++p) plan.eop_free[p] = config.FreeEop(p);
  if (config.datum == DatumKind::kMinimalConstraint) {
    const int a = config.minimal_datum_photo, b = config.minimal_scale_photo;
    if (a >= n_photos || b >= n_photos || !plan.photo_used[a] || !plan.photo_used[b]) {
      throw InputError("", 0, "minimal_datum_photo",
                       "the minimal constraint needs two observed photos, got " +
                           std::to_string(a) + " and " + std::to_string(b));
    }
    const Eigen::Vector3d baseline = network.photos[b].center() - network.photos[a].center();
    if (!(baseline.norm() > 0.0)) {
      throw GeometryError("minimal constraint: photos " + PhotoLabel(network, a) + " and " +
                          PhotoLabel(network, b) + " have the same perspective centre");
    }
    int k = 0;
    baseline.cwiseAbs().maxCoeff(&k);
    plan.eop_free[a].reset();
    plan.eop_free[b].reset(kEopXL + k);
  }

  // IOP blocks.
  plan.iop_block_of_photo.assign(n_photos, -1);
  std::map<int, int> block_of_group;
  for (int p = 0; p < n_photos; ++p) {
    if (!plan.photo_used[p]) continue;
    const int group = network.CameraGroup(p);
    const IopMask mask = config.FreeIop(group);
    if (mask.none()) continue;
    const int key = config.share_iop ? group : -1 - p;
    auto it = block_of_group.find(key);
    if (it == block_of_group.end()) {
      it = block_of_group.emplace(key, static_cast<int>(plan.iop_block_free.size())).first;
      plan.iop_block_free.push_back(mask);
      plan.iop_block_first_photo.push_back(p);
    }
    plan.iop_block_of_photo[p] = it->second;
  }

  // Points.
  plan.point_free.assign(n_points, true);
  plan.point_weighted.assign(n_points, false);
  for (int j = 0; j < n_points; ++j) {
    const NetworkPoint& pt = network.points[j];
    if (!pt.xyz.allFinite()) {
      throw InputError("", 0, "X,Y,Z", "point " + PointLabel(network, j) + " is not finite");
    }
    if (config.fixed_points.count(j) != 0) plan.point_free[j] = false;
    if (config.datum != DatumKind::kControl) continue;
    if (pt.kind == NetworkPoint::Kind::kFixedControl) plan.point_free[j] = false;
    if (pt.kind == NetworkPoint::Kind::kWeightedControl && plan.point_free[j]) {
      if (!(pt.sigma_m.minCoeff() > 0.0) || !pt.sigma_m.allFinite()) {
        throw InputError("", 0, "sX,sY,sZ",
                         "weighted control point " + PointLabel(network, j) +
                             " needs positive sigmas");
      }
      plan.point_weighted[j] = true;
    }
  }

  // A free point needs two rays (or a prior) to be determined.
  {
    std::vector<std::set<int>> photos_of_point(n_points);
    for (int o : plan.active_observations) {
      photos_of_point[network.observations[o].point].insert(network.observations[o].photo);
    }
    for (int j = 0; j < n_points; ++j) {
      if (plan.point_used[j] && plan.point_free[j] && !plan.point_weighted[j] &&
          photos_of_point[j].size() < 2) {
        throw GeometryError("point " + PointLabel(network, j) +
                            " is observed in one photo only and cannot be intersected; hold it, "
                            "weight it or leave it out");
      }
    }
  }

  // Priors: from the rig's sigmas, then the config's (which win on the same component).
  plan.iop_priors.resize(plan.iop_block_free.size());
  plan.eop_priors.resize(n_photos);
  plan.point_priors.resize(n_points);
  if (config.rig_sigmas_as_priors) {
    for (int p = 0; p < n_photos; ++p) {
      const Camera& cam = network.photos[p];
      if (cam.eop_sigma()) {
        for (int i = 0; i < kNumEop; ++i) {
          const double s = (*cam.eop_sigma())[i];
          if (s > 0.0) AddPrior(&plan.eop_priors[p], {i, cam.eop()[i], s});
        }
      }
    }
    for (size_t b = 0; b < plan.iop_block_free.size(); ++b) {
      const Camera& cam = network.photos[plan.iop_block_first_photo[b]];
      if (!cam.iop_sigma()) continue;
      for (int i = 0; i < kNumIop; ++i) {
        const double s = (*cam.iop_sigma())[i];
        if (s > 0.0) AddPrior(&plan.iop_priors[b], {i, cam.iop()[i], s});
      }
    }
  }
  for (const ParameterPrior& prior : config.priors) {
    PriorComponents* out = nullptr;
    switch (prior.block) {
      case ParameterPrior::Block::kIop: {
        // index is a camera group (a photo when IOP are not shared).
        int block = -1;
        for (int p = 0; p < n_photos; ++p) {
          const int key = config.share_iop ? network.CameraGroup(p) : p;
          if (key == prior.index && plan.iop_block_of_photo[p] >= 0) {
            block = plan.iop_block_of_photo[p];
          }
        }
        if (block >= 0) out = &plan.iop_priors[block];
        break;
      }
      case ParameterPrior::Block::kEop:
        if (prior.index >= n_photos) {
          throw InputError("", 0, "priors", "EOP prior on photo out of range");
        }
        out = &plan.eop_priors[prior.index];
        break;
      case ParameterPrior::Block::kPoint:
        if (prior.index >= n_points) {
          throw InputError("", 0, "priors", "point prior on point out of range");
        }
        out = &plan.point_priors[prior.index];
        break;
    }
    if (out == nullptr) continue;  // IOP held: the prior has nothing to act on
    for (const auto& c : prior.components) AddPrior(out, c);
  }
  // Drop priors on held components: they would be constant rows.
  auto keep_free = [](PriorComponents* comps, auto is_free) {
    comps->erase(std::remove_if(comps->begin(), comps->end(),
                                [&](const PriorComponent& c) {
                                  return !is_free(c.index);
                                }),
                 comps->end());
  };
  for (size_t b = 0; b < plan.iop_priors.size(); ++b) {
    keep_free(&plan.iop_priors[b], [&](int i) { return plan.iop_block_free[b].test(i); });
  }
  for (int p = 0; p < n_photos; ++p) {
    if (!plan.photo_used[p]) plan.eop_priors[p].clear();
    keep_free(&plan.eop_priors[p], [&](int i) { return plan.eop_free[p].test(i); });
  }
  for (int j = 0; j < n_points; ++j) {
    if (!plan.point_used[j] || !plan.point_free[j]) plan.point_priors[j].clear();
  }
  return plan;
}

// The rotation vector w with M^T M(angles + delta) = exp(-[w]x), to first order: the Jacobian D
// of w with respect to the angles, by central differences (the angles of the room cameras are far
// from canonical ranges, so no closed-form angle extraction is used).
Eigen::Matrix3d RotationVectorPerAngle(const Eop& eop) {
  const Eigen::Matrix3d m = RotationMatrix(eop.omega(), eop.phi(), eop.kappa());
  Eigen::Matrix3d d;
  const double h = 1e-6;
  for (int i = 0; i < 3; ++i) {
    Eop plus = eop, minus = eop;
    plus[i] += h;
    minus[i] -= h;
    const Eigen::Matrix3d mp = RotationMatrix(plus.omega(), plus.phi(), plus.kappa());
    const Eigen::Matrix3d mm = RotationMatrix(minus.omega(), minus.phi(), minus.kappa());
    const Eigen::Matrix3d k = m.transpose() * (mp - mm) / (2.0 * h);  // = -[w_i]x
    d.col(i) = Eigen::Vector3d(-k(2, 1), -k(0, 2), -k(1, 0));
  }
  return d;
}

// The datum defect: rows of G are the held or weighted scalar parameters, columns the 7
// infinitesimal similarity transformations (translation t, rotation w about the centroid, scale s
// about the centroid, w and s scaled by the network's size so the columns are comparable). A
// transformation that changes none of them is free: rank G < 7.
void CheckDatumOfPlan(const Network& network, const Plan& plan) {
  std::vector<Eigen::Vector3d> positions;
  for (size_t p = 0; p < network.photos.size(); ++p) {
    if (plan.photo_used[p]) positions.push_back(network.photos[p].center());
  }
  for (size_t j = 0; j < network.points.size(); ++j) {
    if (plan.point_used[j]) positions.push_back(network.points[j].xyz);
  }
  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (const auto& x : positions) centroid += x;
  centroid /= static_cast<double>(positions.size());
  double size = 0.0;
  for (const auto& x : positions) size += (x - centroid).squaredNorm();
  size = std::sqrt(size / positions.size());
  if (!(size > 0.0)) size = 1.0;

  std::vector<Eigen::Matrix<double, 1, 7>> rows;
  // Row of component k of a position x, if that component is held or weighted.
  auto position_row = [&](const Eigen::Vector3d& x, int k) {
    const Eigen::Vector3d v = (x - centroid) / size;
    Eigen::Matrix<double, 1, 7> row = Eigen::Matrix<double, 1, 7>::Zero();
    row[k] = 1.0;
    // (w x v)_k = -([v]x w)_k
    Eigen::Matrix3d vx;
    vx << 0, -v.z(), v.y(), v.z(), 0, -v.x(), -v.y(), v.x(), 0;
    row.segment<3>(3) = -vx.row(k);
    row[6] = v[k];
    rows.push_back(row);
  };
  for (size_t p = 0; p < network.photos.size(); ++p) {
    if (!plan.photo_used[p]) continue;
    std::bitset<kNumEop> constrained = ~plan.eop_free[p];
    for (const auto& c : plan.eop_priors[p]) constrained.set(c.index);
    const Eop& eop = network.photos[p].eop();
    if (constrained.test(kEopOmega) || constrained.test(kEopPhi) || constrained.test(kEopKappa)) {
      // Object frame rotated by R = I + [w]x: the camera keeps its view when M' = M R^T, i.e.
      // its angles change by -D^-1 w (the sign does not matter for the rank).
      const Eigen::Matrix3d dinv =
          RotationVectorPerAngle(eop).completeOrthogonalDecomposition().pseudoInverse();
      for (int i = 0; i < 3; ++i) {
        if (!constrained.test(i)) continue;
        Eigen::Matrix<double, 1, 7> row = Eigen::Matrix<double, 1, 7>::Zero();
        row.segment<3>(3) = dinv.row(i);
        rows.push_back(row);
      }
    }
    for (int k = 0; k < 3; ++k) {
      if (constrained.test(kEopXL + k)) position_row(network.photos[p].center(), k);
    }
  }
  for (size_t j = 0; j < network.points.size(); ++j) {
    if (!plan.point_used[j]) continue;
    std::bitset<3> constrained;
    if (!plan.point_free[j] || plan.point_weighted[j]) constrained.set();
    for (const auto& c : plan.point_priors[j]) constrained.set(c.index);
    for (int k = 0; k < 3; ++k) {
      if (constrained.test(k)) position_row(network.points[j].xyz, k);
    }
  }
  int rank = 0;
  Eigen::Matrix<double, 7, 7> v = Eigen::Matrix<double, 7, 7>::Identity();
  Eigen::Matrix<double, 7, 1> sv = Eigen::Matrix<double, 7, 1>::Zero();
  if (!rows.empty()) {
    Eigen::MatrixXd g(rows.size(), 7);
    for (size_t r = 0; r < rows.size(); ++r) g.row(r) = rows[r];
    Eigen::JacobiSVD<Eigen::MatrixXd> svd(g, Eigen::ComputeFullV);
    const Eigen::VectorXd s = svd.singularValues();
    v = svd.matrixV();
    for (int i = 0; i < s.size(); ++i) sv[i] = s[i];
    for (int i = 0; i < s.size(); ++i) {
      if (s[i] > 1e-9 * std::max(1.0, s[0])) ++rank;
    }
  }
  if (rank == 7) return;
  // Describe the free transformations: the parts of the null vectors (unit norm) that matter.
  std::string free;
  bool t_free = false, w_free = false, s_free = false;
  for (int i = rank; i < 7; ++i) {
    const Eigen::Matrix<double, 7, 1> n = v.col(i);
    t_free = t_free || n.head<3>().norm() > 0.2;
    w_free = w_free || n.segment<3>(3).norm() > 0.2;
    s_free = s_free || std::abs(n[6]) > 0.2;
  }
  for (const auto& [flag, what] : {std::pair<bool, const char*>{t_free, "translation"},
                                   {w_free, "rotation"},
                                   {s_free, "scale"}}) {
    if (flag) free += std::string(free.empty() ? "" : ", ") + what;
  }
  throw GeometryError(
      "the network has no datum: " + std::to_string(7 - rank) +
      " of the 7 degrees of freedom of a similarity transformation are not fixed by held or "
      "weighted parameters (free: " +
      free +
      "); hold or weight at least three non-collinear control points, hold the EOP of photos, "
      "or use the minimal constraint (datum: minimal)");
}

// ---------------------------------------------------------------------------------------------
// The Ceres problem.

struct ResidualTerm {
  ceres::CostFunction* cost = nullptr;  // owned by the problem
  std::vector<double*> blocks;
};

struct Built {
  std::unique_ptr<ceres::Problem> problem;
  std::vector<std::array<double, kNumIop>> iop;  // per IOP block
  std::vector<std::array<double, kNumEop>> eop;  // per photo
  std::vector<std::array<double, 3>> point;      // per point
  std::vector<ResidualTerm> observation_terms;   // per active observation
  std::vector<Eigen::Matrix2d> observation_w;
  std::vector<ResidualTerm> prior_terms;
  int num_prior_rows = 0;
  int num_free_parameters = 0;
  bool has_free_points = false;
  int num_free_non_point_blocks = 0;
};

ceres::LossFunction* MakeLoss(LossKind kind, double scale) {
  switch (kind) {
    case LossKind::kNone:
      return nullptr;
    case LossKind::kHuber:
      return new ceres::HuberLoss(scale);
    case LossKind::kCauchy:
      return new ceres::CauchyLoss(scale);
    case LossKind::kTukey:
      return new ceres::TukeyLoss(scale);
  }
  return nullptr;
}

// A free block of `size` with the components in `free` varying: none -> constant, some -> a
// SubsetManifold, all -> Euclidean. Returns the number of free components.
template <size_t N>
int SetBlockFreedom(ceres::Problem* problem, double* block, const std::bitset<N>& free) {
  if (free.none()) {
    problem->SetParameterBlockConstant(block);
    return 0;
  }
  if (!free.all()) {
    std::vector<int> constant;
    for (size_t i = 0; i < N; ++i) {
      if (!free.test(i)) constant.push_back(static_cast<int>(i));
    }
    problem->SetManifold(block, new ceres::SubsetManifold(static_cast<int>(N), constant));
  }
  return static_cast<int>(free.count());
}

std::unique_ptr<Built> BuildProblem(const Network& network,
                                    const Plan& plan,
                                    const SolveOptions& options) {
  auto built = std::make_unique<Built>();
  built->problem = std::make_unique<ceres::Problem>();
  ceres::Problem* problem = built->problem.get();
  const int n_photos = static_cast<int>(network.photos.size());
  const int n_points = static_cast<int>(network.points.size());
  built->iop.resize(plan.iop_block_free.size());
  for (size_t b = 0; b < plan.iop_block_free.size(); ++b) {
    built->iop[b] = network.photos[plan.iop_block_first_photo[b]].iop().v;
  }
  built->eop.resize(n_photos);
  for (int p = 0; p < n_photos; ++p) built->eop[p] = network.photos[p].eop().v;
  built->point.resize(n_points);
  for (int j = 0; j < n_points; ++j) {
    for (int k = 0; k < 3; ++k) built->point[j][k] = network.points[j].xyz[k];
  }

  ceres::LossFunction* loss = MakeLoss(options.loss, options.loss_scale_sigma);
  for (int o : plan.active_observations) {
    const NetworkObservation& obs = network.observations[o];
    const Camera& cam = network.photos[obs.photo];
    const Eigen::Matrix2d w =
        ObservationSqrtInformation(cam, obs.measured, obs.sigma_mm, network.weight_model);
    ResidualTerm term;
    const int b = plan.iop_block_of_photo[obs.photo];
    if (b >= 0) {
      term.cost = CollinearityResidual::Create(obs.measured, w);
      term.blocks = {built->iop[b].data(), built->eop[obs.photo].data(),
                     built->point[obs.point].data()};
    } else {
      term.cost = new CollinearityFixedIopCost(cam.iop(), obs.measured, w);
      term.blocks = {built->eop[obs.photo].data(), built->point[obs.point].data()};
    }
    problem->AddResidualBlock(term.cost, loss, term.blocks);
    built->observation_terms.push_back(std::move(term));
    built->observation_w.push_back(w);
  }
  // Freedom of every block in the problem.
  for (size_t b = 0; b < built->iop.size(); ++b) {
    built->num_free_parameters +=
        SetBlockFreedom(problem, built->iop[b].data(), plan.iop_block_free[b]);
    ++built->num_free_non_point_blocks;
  }
  for (int p = 0; p < n_photos; ++p) {
    if (!plan.photo_used[p]) continue;
    const int n = SetBlockFreedom(problem, built->eop[p].data(), plan.eop_free[p]);
    built->num_free_parameters += n;
    if (n > 0) ++built->num_free_non_point_blocks;
  }
  for (int j = 0; j < n_points; ++j) {
    if (!plan.point_used[j]) continue;
    if (plan.point_free[j]) {
      built->num_free_parameters += 3;
      built->has_free_points = true;
    } else {
      problem->SetParameterBlockConstant(built->point[j].data());
    }
  }
  // Priors.
  auto add_prior = [&](ceres::CostFunction* cost, double* block, int rows) {
    problem->AddResidualBlock(cost, nullptr, block);
    built->prior_terms.push_back({cost, {block}});
    built->num_prior_rows += rows;
  };
  for (int j = 0; j < n_points; ++j) {
    if (!plan.point_used[j]) continue;
    if (plan.point_weighted[j]) {
      add_prior(ControlPointPrior::Create(network.points[j].xyz, network.points[j].sigma_m),
                built->point[j].data(), 3);
    }
    if (!plan.point_priors[j].empty()) {
      add_prior(new ParameterPriorCost(3, plan.point_priors[j]), built->point[j].data(),
                static_cast<int>(plan.point_priors[j].size()));
    }
  }
  for (int p = 0; p < n_photos; ++p) {
    if (!plan.eop_priors[p].empty()) {
      add_prior(new ParameterPriorCost(kNumEop, plan.eop_priors[p]), built->eop[p].data(),
                static_cast<int>(plan.eop_priors[p].size()));
    }
  }
  for (size_t b = 0; b < built->iop.size(); ++b) {
    if (!plan.iop_priors[b].empty()) {
      add_prior(new ParameterPriorCost(kNumIop, plan.iop_priors[b]), built->iop[b].data(),
                static_cast<int>(plan.iop_priors[b].size()));
    }
  }
  return built;
}

ceres::LinearSolverType ChooseLinearSolver(const SolveOptions& options,
                                           const Built& built,
                                           int num_used_photos) {
  switch (options.linear_solver) {
    case LinearSolverChoice::kDenseQr:
      return ceres::DENSE_QR;
    case LinearSolverChoice::kDenseSchur:
      return ceres::DENSE_SCHUR;
    case LinearSolverChoice::kSparseSchur:
      return ceres::SPARSE_SCHUR;
    case LinearSolverChoice::kSparseNormalCholesky:
      return ceres::SPARSE_NORMAL_CHOLESKY;
    case LinearSolverChoice::kAuto:
      break;
  }
  // Points to eliminate and something else free: Schur, dense for a few photos.
  if (built.has_free_points && built.num_free_non_point_blocks > 0) {
    return num_used_photos <= options.dense_max_photos ? ceres::DENSE_SCHUR : ceres::SPARSE_SCHUR;
  }
  return built.num_free_parameters <= options.dense_max_parameters ? ceres::DENSE_QR
                                                                  : ceres::SPARSE_NORMAL_CHOLESKY;
}

// Covariance of the blocks through ceres::Covariance. pairs: blocks (a, b), both free.
std::unique_ptr<ceres::Covariance> ComputeCovariance(
    ceres::Problem* problem,
    const std::vector<std::pair<const double*, const double*>>& pairs,
    int num_free_parameters,
    const SolveOptions& options) {
  ceres::Covariance::Options cov_options;
  const bool dense =
      options.covariance == CovarianceChoice::kDenseSvd ||
      (options.covariance == CovarianceChoice::kAuto &&
       num_free_parameters <= options.dense_covariance_max_parameters);
  cov_options.algorithm_type = dense ? ceres::DENSE_SVD : ceres::SPARSE_QR;
  cov_options.num_threads = options.num_threads;
  // The covariance of the least-squares model, also after a robust solve.
  cov_options.apply_loss_function = false;
  auto covariance = std::make_unique<ceres::Covariance>(cov_options);
  if (!covariance->Compute(pairs, problem)) {
    throw GeometryError(
        "the normal matrix is rank deficient: some parameters are not determined by the "
        "observations (a point seen by one photo only, too few observations of a photo, or a "
        "datum defect); covariance not computed");
  }
  return covariance;
}

}  // namespace

void CheckDatum(const Network& network, const AdjustmentConfig& config) {
  CheckDatumOfPlan(network, MakePlan(network, config));
}

AdjustmentResult Adjust(const Network& network,
                        const AdjustmentConfig& config,
                        const SolveOptions& options) {
  std::string error;
  if (!options.Check(&error)) throw InputError("", 0, "options", error);
  const Plan plan = MakePlan(network, config);
  CheckDatumOfPlan(network, plan);
  std::unique_ptr<Built> built = BuildProblem(network, plan, options);
  ceres::Problem* problem = built->problem.get();
  const int n_photos = static_cast<int>(network.photos.size());
  const int n_points = static_cast<int>(network.points.size());
  int num_used_photos = 0;
  for (bool u : plan.photo_used) num_used_photos += u ? 1 : 0;

  AdjustmentResult result;
  result.network = network;

  // ---- solve ----
  ceres::Solver::Options solver_options;
  solver_options.linear_solver_type = ChooseLinearSolver(options, *built, num_used_photos);
  solver_options.sparse_linear_algebra_library_type = ceres::SUITE_SPARSE;
  solver_options.num_threads = options.num_threads;
  solver_options.max_num_iterations = options.max_iterations;
  solver_options.function_tolerance = options.function_tolerance;
  solver_options.gradient_tolerance = options.gradient_tolerance;
  solver_options.parameter_tolerance = options.parameter_tolerance;
  solver_options.logging_type = ceres::SILENT;
  if (built->has_free_points && (solver_options.linear_solver_type == ceres::DENSE_SCHUR ||
                                 solver_options.linear_solver_type == ceres::SPARSE_SCHUR)) {
    // Points first (eliminated), then the cameras.
    auto ordering = std::make_shared<ceres::ParameterBlockOrdering>();
    for (int j = 0; j < n_points; ++j) {
      if (plan.point_used[j]) ordering->AddElementToGroup(built->point[j].data(), 0);
    }
    for (int p = 0; p < n_photos; ++p) {
      if (plan.photo_used[p]) ordering->AddElementToGroup(built->eop[p].data(), 1);
    }
    for (auto& iop : built->iop) ordering->AddElementToGroup(iop.data(), 1);
    solver_options.linear_solver_ordering = ordering;
  }
  std::unique_ptr<ProgressCallback> callback;
  if (options.progress) {
    callback = std::make_unique<ProgressCallback>(options.progress);
    solver_options.callbacks.push_back(callback.get());
  }
  ceres::Solver::Summary summary;
  ceres::Solve(solver_options, problem, &summary);
  if (summary.termination_type == ceres::FAILURE || !summary.IsSolutionUsable()) {
    throw GeometryError("the adjustment failed: " + summary.message);
  }
  result.converged = summary.termination_type == ceres::CONVERGENCE;
  result.iterations = static_cast<int>(summary.iterations.size()) - 1;
  result.initial_cost = summary.initial_cost;
  result.final_cost = summary.final_cost;
  result.solve_time_s = summary.total_time_in_seconds;
  result.linear_solver = ceres::LinearSolverTypeToString(summary.linear_solver_type_used);
  result.solver_report = summary.BriefReport();
  if (!result.converged) {
    result.warnings.push_back("the adjustment did not converge in " +
                              std::to_string(result.iterations) + " iterations: " +
                              summary.message);
  }

  // ---- adjusted values ----
  for (int p = 0; p < n_photos; ++p) {
    Camera& cam = result.network.photos[p];
    Eop eop;
    eop.v = built->eop[p];
    cam.set_eop(eop);
    const int b = plan.iop_block_of_photo[p];
    if (b >= 0) {
      Iop iop;
      iop.v = built->iop[b];
      cam.set_iop(iop);
    }
    if (!plan.photo_used[p]) {
      result.warnings.push_back("photo " + PhotoLabel(network, p) +
                                " has no observations and was not adjusted");
    }
  }
  for (int j = 0; j < n_points; ++j) {
    result.network.points[j].xyz =
        Eigen::Vector3d(built->point[j][0], built->point[j][1], built->point[j][2]);
  }

  // ---- residuals and the reference variance (not robustified) ----
  result.num_observations = static_cast<int>(plan.active_observations.size());
  result.num_prior_rows = built->num_prior_rows;
  result.num_parameters = built->num_free_parameters;
  result.redundancy = 2 * result.num_observations + result.num_prior_rows - result.num_parameters;
  double wss = 0.0;
  result.residuals.resize(plan.active_observations.size());
  for (size_t k = 0; k < plan.active_observations.size(); ++k) {
    const ResidualTerm& term = built->observation_terms[k];
    Eigen::Vector2d r;
    if (!term.cost->Evaluate(term.blocks.data(), r.data(), nullptr)) {
      throw GeometryError("observation " + std::to_string(plan.active_observations[k]) +
                          " is behind its camera after the adjustment");
    }
    ObservationResidual& out = result.residuals[k];
    out.observation = plan.active_observations[k];
    out.whitened = r;
    out.e_mm = built->observation_w[k].inverse() * r;
    wss += r.squaredNorm();
  }
  for (const ResidualTerm& term : built->prior_terms) {
    Eigen::VectorXd r(term.cost->num_residuals());
    term.cost->Evaluate(term.blocks.data(), r.data(), nullptr);
    wss += r.squaredNorm();
  }
  result.weighted_sum_of_squares = wss;
  if (result.redundancy > 0) {
    result.sigma0_hat = std::sqrt(wss / result.redundancy);
  } else {
    result.warnings.push_back("redundancy " + std::to_string(result.redundancy) +
                              ": sigma0 cannot be estimated; a posteriori sigmas are 0");
  }

  // ---- covariance ----
  if (options.compute_covariance && result.num_parameters > 0) {
    auto is_free = [&](const double* block) { return !problem->IsParameterBlockConstant(block); };
    std::set<std::pair<const double*, const double*>> pair_set;
    auto want = [&](const double* a, const double* b) {
      if (!is_free(a) || !is_free(b)) return;
      if (pair_set.count({b, a}) == 0) pair_set.insert({a, b});
    };
    for (auto& iop : built->iop) want(iop.data(), iop.data());
    for (int p = 0; p < n_photos; ++p) {
      if (!plan.photo_used[p]) continue;
      want(built->eop[p].data(), built->eop[p].data());
      if (plan.iop_block_of_photo[p] >= 0) {
        want(built->iop[plan.iop_block_of_photo[p]].data(), built->eop[p].data());
      }
    }
    for (int j = 0; j < n_points; ++j) {
      if (plan.point_used[j]) want(built->point[j].data(), built->point[j].data());
    }
    if (options.compute_redundancy) {
      for (const ResidualTerm& term : built->observation_terms) {
        for (size_t a = 0; a < term.blocks.size(); ++a) {
          for (size_t b = a; b < term.blocks.size(); ++b) want(term.blocks[a], term.blocks[b]);
        }
      }
    }
    const std::vector<std::pair<const double*, const double*>> pairs(pair_set.begin(),
                                                                       pair_set.end());
    std::unique_ptr<ceres::Covariance> covariance =
        ComputeCovariance(problem, pairs, result.num_parameters, options);
    // Block (a, b) in the ambient parameterisation (zeros for held components), row-major.
    auto block = [&](const double* a, int na, const double* b, int nb) {
      Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> c(na, nb);
      c.setZero();
      if (pair_set.count({a, b}) != 0) {
        covariance->GetCovarianceBlock(a, b, c.data());
      } else if (pair_set.count({b, a}) != 0) {
        Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor> t(nb, na);
        covariance->GetCovarianceBlock(b, a, t.data());
        c = t.transpose();
      }
      return Eigen::MatrixXd(c);
    };
    result.has_covariance = true;
    result.iop_block_of_photo = plan.iop_block_of_photo;
    result.iop_covariance.resize(built->iop.size());
    for (size_t b = 0; b < built->iop.size(); ++b) {
      result.iop_covariance[b] = block(built->iop[b].data(), kNumIop, built->iop[b].data(), kNumIop);
    }
    result.eop_covariance.assign(n_photos, Eigen::Matrix<double, kNumEop, kNumEop>::Zero());
    result.iop_eop_covariance.assign(n_photos, Eigen::Matrix<double, kNumIop, kNumEop>::Zero());
    for (int p = 0; p < n_photos; ++p) {
      if (!plan.photo_used[p]) continue;
      const double* e = built->eop[p].data();
      result.eop_covariance[p] = block(e, kNumEop, e, kNumEop);
      const int b = plan.iop_block_of_photo[p];
      if (b >= 0) {
        result.iop_eop_covariance[p] = block(built->iop[b].data(), kNumIop, e, kNumEop);
      }
    }
    result.point_covariance.assign(n_points, Eigen::Matrix3d::Zero());
    for (int j = 0; j < n_points; ++j) {
      if (!plan.point_used[j]) continue;
      const double* x = built->point[j].data();
      result.point_covariance[j] = block(x, 3, x, 3);
    }
    // Redundancy numbers: Q_vv = I - A_i Q A_i^T per observation (whitened, P = I).
    if (options.compute_redundancy) {
      for (size_t k = 0; k < built->observation_terms.size(); ++k) {
        const ResidualTerm& term = built->observation_terms[k];
        const int nb = static_cast<int>(term.blocks.size());
        std::vector<Eigen::Matrix<double, Eigen::Dynamic, Eigen::Dynamic, Eigen::RowMajor>> jac(nb);
        std::vector<double*> jac_ptr(nb);
        const std::vector<int32_t>& sizes = term.cost->parameter_block_sizes();
        for (int a = 0; a < nb; ++a) {
          jac[a].resize(2, sizes[a]);
          jac_ptr[a] = jac[a].data();
        }
        Eigen::Vector2d r;
        term.cost->Evaluate(term.blocks.data(), r.data(), jac_ptr.data());
        Eigen::Matrix2d aqa = Eigen::Matrix2d::Zero();
        for (int a = 0; a < nb; ++a) {
          for (int b = 0; b < nb; ++b) {
            aqa += jac[a] * block(term.blocks[a], sizes[a], term.blocks[b], sizes[b]) *
                   jac[b].transpose();
          }
        }
        result.residuals[k].qvv = Eigen::Matrix2d::Identity() - aqa;
        result.residuals[k].has_qvv = true;
      }
    }
    // Correlation warnings among the IOP and EOP of each photo (shared IOP blocks once).
    std::set<std::string> seen;
    for (int p = 0; p < n_photos; ++p) {
      if (!plan.photo_used[p]) continue;
      const auto rho = result.PhotoCorrelation(p);
      for (int i = 0; i < kNumIop + kNumEop; ++i) {
        for (int j = i + 1; j < kNumIop + kNumEop; ++j) {
          if (!(std::abs(rho(i, j)) > options.correlation_warning_threshold)) continue;
          const bool both_iop = j < kNumIop;
          const int b = plan.iop_block_of_photo[p];
          const std::string who =
              both_iop ? "IOP of " + PhotoLabel(network, plan.iop_block_first_photo[b])
                       : PhotoLabel(network, p);
          auto name = [](int k) { return k < kNumIop ? IopName(k) : EopName(k - kNumIop); };
          std::ostringstream msg;
          msg << who << ": correlation of " << name(i) << " and " << name(j) << " is "
              << rho(i, j) << " (above " << options.correlation_warning_threshold << ")";
          if (seen.insert(msg.str()).second) result.warnings.push_back(msg.str());
        }
      }
    }
  }
  for (const std::string& w : result.warnings) LOG(WARNING) << w;
  return result;
}

}  // namespace collinear
