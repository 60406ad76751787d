#include "estimation/bundle_less.h"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <sstream>
#include <unordered_map>

#include "estimation/camera_model.h"
#include "estimation/errors.h"

namespace collinear {

bool BundleLessOptions::Check(std::string* error) const {
  if (!less.Check(error)) {
    *error = "less." + *error;
    return false;
  }
  for (size_t k = 0; k < estimate_iop.size(); ++k) {
    if (estimate_iop[k] < 0 || estimate_iop[k] >= kNumIop) {
      *error = "estimate_iop[" + std::to_string(k) + "] = " + std::to_string(estimate_iop[k]) +
               " is not an IOP index (0..8)";
      return false;
    }
    for (size_t j = 0; j < k; ++j) {
      if (estimate_iop[j] == estimate_iop[k]) {
        *error = std::string("estimate_iop lists ") + IopName(estimate_iop[k]) + " twice";
        return false;
      }
    }
  }
  return true;
}

void IopJacobian(const double* iop,
                 const double* eop,
                 const Eigen::Matrix3d& m,
                 const double* point,
                 const PhotoPoint& measured,
                 double* d_iop) {
  const Eigen::Vector3d rsq = PointInPhotoFrame(m, eop, point);
  const double xb = measured.x - iop[kIopXo], yb = measured.y - iop[kIopYo];
  const double xb2 = xb * xb, yb2 = yb * yb, rr = xb2 + yb2;
  const double tang = 1.0 + iop[kIopP3] * rr;
  const double ux = iop[kIopP1] * (3.0 * xb2 + yb2) + 2.0 * iop[kIopP2] * xb * yb;
  const double uy = iop[kIopP2] * (xb2 + 3.0 * yb2) + 2.0 * iop[kIopP1] * xb * yb;
  double jc[4];
  CorrectPhotoJacobian(iop, measured.x, measured.y, jc);
  Eigen::Map<Eigen::Matrix<double, 2, kNumIop, Eigen::RowMajor>> d(d_iop);
  // The model's part: x = xo - f r/q, y = yo - f s/q.
  d(0, kIopF) = -rsq[0] / rsq[2];
  d(1, kIopF) = -rsq[1] / rsq[2];
  // xo, yo enter both the model (+1) and the correction through xb, yb: d ideal / d xo =
  // (1 - jc00, -jc10), so d (model - ideal) / d xo = (jc00, jc10).
  d(0, kIopXo) = jc[0];
  d(1, kIopXo) = jc[2];
  d(0, kIopYo) = jc[1];
  d(1, kIopYo) = jc[3];
  // The correction's coefficients enter the ideal point only (Eq. 2.16-2.17), with a minus.
  d(0, kIopK1) = -xb * rr;
  d(1, kIopK1) = -yb * rr;
  d(0, kIopK2) = -xb * rr * rr;
  d(1, kIopK2) = -yb * rr * rr;
  d(0, kIopK3) = -xb * rr * rr * rr;
  d(1, kIopK3) = -yb * rr * rr * rr;
  d(0, kIopP1) = -tang * (3.0 * xb2 + yb2);
  d(1, kIopP1) = -tang * 2.0 * xb * yb;
  d(0, kIopP2) = -tang * 2.0 * xb * yb;
  d(1, kIopP2) = -tang * (xb2 + 3.0 * yb2);
  d(0, kIopP3) = -rr * ux;
  d(1, kIopP3) = -rr * uy;
}

namespace {

using BlockMatrix = Eigen::MatrixXd;

// The layout of the reduced (camera-side) system: one block of 6 per free photo, one block of
// |estimate_iop| per camera group.
struct Layout {
  std::vector<int> photo_block;  // per photo: block index, -1 when held
  std::vector<int> group_of_photo;  // per photo: compact group index
  std::vector<int> group_block;  // per compact group: block index, -1 when the IOP is held
  std::vector<int> group_first_photo;
  std::vector<int> block_offset;  // per block: first column in the reduced system
  std::vector<int> block_size;
  std::vector<int> point_unknown;  // per point: 1 when it has unknowns
  int num_reduced = 0;
};

struct PointBlock {
  Eigen::Matrix3d v = Eigen::Matrix3d::Zero();
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  std::vector<int> blocks;           // reduced blocks coupled to this point
  std::vector<BlockMatrix> w;        // per coupled block: size x 3
  Eigen::Matrix3d v_inv;
};

int64_t Key(int a, int b) { return static_cast<int64_t>(a) << 32 | static_cast<uint32_t>(b); }

}  // namespace

BundleLessResult BundleAdjustLess(const Network& network, const BundleLessOptions& options) {
  std::string error;
  if (!options.Check(&error)) throw InputError("bundle adjustment options: " + error);
  const int num_photos = static_cast<int>(network.photos.size());
  const int num_points = static_cast<int>(network.points.size());
  const int num_obs = static_cast<int>(network.observations.size());
  if (!network.photo_camera_group.empty() &&
      static_cast<int>(network.photo_camera_group.size()) != num_photos) {
    throw InputError("bundle adjustment: photo_camera_group has " +
                     std::to_string(network.photo_camera_group.size()) + " entries for " +
                     std::to_string(num_photos) + " photos");
  }
  const int ni = static_cast<int>(options.estimate_iop.size());

  // ---- Layout ----
  Layout lay;
  lay.photo_block.assign(num_photos, -1);
  lay.group_of_photo.assign(num_photos, -1);
  std::vector<bool> held(num_photos, false);
  for (int p : options.fixed_photos) {
    if (p < 0 || p >= num_photos) {
      throw InputError("bundle adjustment: fixed_photos has index " + std::to_string(p) +
                       ", the network has " + std::to_string(num_photos) + " photos");
    }
    held[p] = true;
  }
  std::unordered_map<int, int> group_index;
  for (int i = 0; i < num_photos; ++i) {
    const int g = network.CameraGroup(i);
    auto it = group_index.find(g);
    if (it == group_index.end()) {
      it = group_index.emplace(g, static_cast<int>(lay.group_first_photo.size())).first;
      lay.group_first_photo.push_back(i);
    }
    lay.group_of_photo[i] = it->second;
  }
  const int num_groups = static_cast<int>(lay.group_first_photo.size());
  auto add_block = [&](int size) {
    lay.block_offset.push_back(lay.num_reduced);
    lay.block_size.push_back(size);
    lay.num_reduced += size;
    return static_cast<int>(lay.block_size.size()) - 1;
  };
  for (int i = 0; i < num_photos; ++i) {
    if (!held[i]) lay.photo_block[i] = add_block(kNumEop);
  }
  lay.group_block.assign(num_groups, -1);
  if (ni > 0) {
    for (int g = 0; g < num_groups; ++g) lay.group_block[g] = add_block(ni);
  }
  const int num_blocks = static_cast<int>(lay.block_size.size());
  int num_point_unknowns = 0, num_weighted = 0, num_fixed = 0;
  lay.point_unknown.assign(num_points, 0);
  for (int j = 0; j < num_points; ++j) {
    const NetworkPoint& pt = network.points[j];
    if (!pt.xyz.allFinite()) {
      throw InputError("bundle adjustment: point " + pt.name + " has a non-finite coordinate");
    }
    if (pt.kind == NetworkPoint::Kind::kFixedControl) {
      ++num_fixed;
      continue;
    }
    if (pt.kind == NetworkPoint::Kind::kWeightedControl) {
      if (!(pt.sigma_m.minCoeff() > 0.0)) {
        throw InputError("bundle adjustment: weighted control point " + pt.name +
                         " needs positive sigmas sX, sY, sZ");
      }
      ++num_weighted;
    }
    lay.point_unknown[j] = 1;
    num_point_unknowns += 3;
  }
  const int num_unknowns = lay.num_reduced + num_point_unknowns;

  // ---- Names for messages ----
  const auto photo_name = [&](int i) {
    return network.photos[i].name().empty() ? "#" + std::to_string(i) : network.photos[i].name();
  };
  const auto point_name = [&](int j) {
    return network.points[j].name.empty() ? "#" + std::to_string(j) : network.points[j].name;
  };
  std::vector<std::string> block_name(num_blocks);
  std::vector<int> block_photo(num_blocks, -1), block_group(num_blocks, -1);
  for (int i = 0; i < num_photos; ++i) {
    if (lay.photo_block[i] >= 0) {
      block_name[lay.photo_block[i]] = "photo " + photo_name(i);
      block_photo[lay.photo_block[i]] = i;
    }
  }
  for (int g = 0; g < num_groups; ++g) {
    if (lay.group_block[g] >= 0) {
      block_name[lay.group_block[g]] = "IOP of " + photo_name(lay.group_first_photo[g]);
      block_group[lay.group_block[g]] = g;
    }
  }
  std::vector<int> column_block(lay.num_reduced);
  for (int b = 0; b < num_blocks; ++b) {
    for (int k = 0; k < lay.block_size[b]; ++k) column_block[lay.block_offset[b] + k] = b;
  }
  const ParameterNamer reduced_namer = [&](int col) {
    const int b = column_block[col];
    const int k = col - lay.block_offset[b];
    return block_name[b] + " " +
           (block_photo[b] >= 0 ? EopName(k) : IopName(options.estimate_iop[k]));
  };
  std::ostringstream what_stream;
  what_stream << "bundle adjustment (" << num_photos << " photos, " << options.fixed_photos.size()
              << " held; " << num_fixed << " fixed and " << num_weighted
              << " weighted control points)";
  const std::string what = what_stream.str();

  // ---- Observations: indices, constant weights from the initial IOP ----
  std::vector<Eigen::Matrix2d> sqrt_info(num_obs);
  std::vector<int> obs_count(num_points, 0);
  for (int o = 0; o < num_obs; ++o) {
    const NetworkObservation& ob = network.observations[o];
    if (ob.photo < 0 || ob.photo >= num_photos || ob.point < 0 || ob.point >= num_points) {
      std::ostringstream msg;
      msg << "bundle adjustment: observation " << o;
      if (ob.source_line > 0) msg << " (line " << ob.source_line << ")";
      msg << " refers to photo " << ob.photo << " and point " << ob.point << " of "
          << num_photos << " photos and " << num_points << " points";
      throw InputError(msg.str());
    }
    sqrt_info[o] = ObservationSqrtInformation(network.photos[ob.photo], ob.measured, ob.sigma_mm,
                                              network.weight_model);
    ++obs_count[ob.point];
  }
  for (int j = 0; j < num_points; ++j) {
    if (network.points[j].kind == NetworkPoint::Kind::kUnknown && obs_count[j] < 2) {
      throw GeometryError(what + ": point " + point_name(j) + " is observed in " +
                          std::to_string(obs_count[j]) +
                          " photo(s); an unknown point needs at least two");
    }
  }
  const int redundancy = 2 * num_obs + 3 * num_weighted - num_unknowns;
  if (redundancy < 0) {
    std::ostringstream msg;
    msg << what << ": " << 2 * num_obs + 3 * num_weighted << " observations for " << num_unknowns
        << " unknowns";
    throw GeometryError(msg.str());
  }

  // ---- State ----
  std::vector<Eop> eops(num_photos);
  for (int i = 0; i < num_photos; ++i) eops[i] = network.photos[i].eop();
  std::vector<Iop> iops(num_groups);
  for (int g = 0; g < num_groups; ++g) iops[g] = network.photos[lay.group_first_photo[g]].iop();
  std::vector<Eigen::Vector3d> points(num_points);
  for (int j = 0; j < num_points; ++j) points[j] = network.points[j].xyz;

  // Observations sorted by point, for the per-point elimination.
  std::vector<std::vector<int>> obs_of_point(num_points);
  for (int o = 0; o < num_obs; ++o) obs_of_point[network.observations[o].point].push_back(o);

  IterationControl control(options.less, what);
  std::vector<PointBlock> pblocks(num_points);
  std::vector<BlockMatrix> diag_u(num_blocks);
  Eigen::VectorXd scale;
  Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>, Eigen::Lower, Eigen::AMDOrdering<int>> ldlt;
  Eigen::SparseMatrix<double> s_matrix;
  bool converged = false;
  while (!converged) {
    // Linearise and build the reduced camera system S = U - sum_j W_j V_j^-1 W_j^T.
    std::unordered_map<int64_t, int> block_index;
    std::vector<BlockMatrix> blocks;
    auto block = [&](int a, int b) -> BlockMatrix& {
      const int64_t key = Key(a, b);
      auto it = block_index.find(key);
      if (it == block_index.end()) {
        it = block_index.emplace(key, static_cast<int>(blocks.size())).first;
        blocks.push_back(BlockMatrix::Zero(lay.block_size[a], lay.block_size[b]));
      }
      return blocks[it->second];
    };
    Eigen::VectorXd rhs = Eigen::VectorXd::Zero(lay.num_reduced);
    std::vector<Eigen::Matrix3d> m_rot(num_photos);
    for (int i = 0; i < num_photos; ++i) {
      m_rot[i] = RotationMatrix(eops[i].omega(), eops[i].phi(), eops[i].kappa());
    }
    for (int j = 0; j < num_points; ++j) {
      PointBlock& pb = pblocks[j];
      pb.v.setZero();
      pb.c.setZero();
      pb.blocks.clear();
      pb.w.clear();
      const bool unknown = lay.point_unknown[j] != 0;
      if (network.points[j].kind == NetworkPoint::Kind::kWeightedControl) {
        const Eigen::Vector3d wt = network.points[j].sigma_m.cwiseAbs2().cwiseInverse();
        pb.v += wt.asDiagonal();
        pb.c += wt.cwiseProduct(network.points[j].xyz - points[j]);
      }
      for (int o : obs_of_point[j]) {
        const NetworkObservation& ob = network.observations[o];
        const int i = ob.photo;
        const int g = lay.group_of_photo[i];
        const Iop& iop = iops[g];
        Eigen::Matrix<double, 2, 6, Eigen::RowMajor> b_eop;
        Eigen::Matrix<double, 2, 3, Eigen::RowMajor> b_pt;
        if (!CollinearityJacobian(iop.data(), eops[i].data(), m_rot[i], points[j].data(),
                                  b_eop.data(), b_pt.data())) {
          throw GeometryError(what + ": point " + point_name(j) + " is behind photo " +
                              photo_name(i) + " at iteration " +
                              std::to_string(control.iterations() + 1));
        }
        const double meas[2] = {ob.measured.x, ob.measured.y};
        double ideal[2], model[2];
        CorrectPhoto(iop.data(), meas, ideal);
        CollinearityPhoto(iop.data(), PointInPhotoFrame(m_rot[i], eops[i].data(), points[j].data()),
                          model);
        const Eigen::Matrix2d& w = sqrt_info[o];
        const Eigen::Vector2d wy = w * Eigen::Vector2d(ideal[0] - model[0], ideal[1] - model[1]);
        const Eigen::Matrix<double, 2, 3> a_pt = w * b_pt;
        // Camera-side rows of this observation: the photo's EOP block, the group's IOP block.
        const int pbk = lay.photo_block[i];
        const int gbk = lay.group_block[g];
        Eigen::Matrix<double, 2, 6> a_eop;
        Eigen::MatrixXd a_iop;
        if (pbk >= 0) a_eop = w * b_eop;
        if (gbk >= 0) {
          Eigen::Matrix<double, 2, kNumIop, Eigen::RowMajor> d_iop;
          IopJacobian(iop.data(), eops[i].data(), m_rot[i], points[j].data(), ob.measured,
                      d_iop.data());
          a_iop.resize(2, ni);
          for (int k = 0; k < ni; ++k) a_iop.col(k) = d_iop.col(options.estimate_iop[k]);
          a_iop = w * a_iop;
        }
        if (pbk >= 0) {
          block(pbk, pbk) += a_eop.transpose() * a_eop;
          rhs.segment<6>(lay.block_offset[pbk]) += a_eop.transpose() * wy;
        }
        if (gbk >= 0) {
          block(gbk, gbk) += a_iop.transpose() * a_iop;
          rhs.segment(lay.block_offset[gbk], ni) += a_iop.transpose() * wy;
        }
        if (pbk >= 0 && gbk >= 0) {
          if (pbk < gbk) {
            block(pbk, gbk) += a_eop.transpose() * a_iop;
          } else {
            block(gbk, pbk) += a_iop.transpose() * a_eop;
          }
        }
        if (!unknown) continue;
        pb.v += a_pt.transpose() * a_pt;
        pb.c += a_pt.transpose() * wy;
        auto couple = [&](int bk, const Eigen::MatrixXd& a_cam) {
          for (size_t k = 0; k < pb.blocks.size(); ++k) {
            if (pb.blocks[k] == bk) {
              pb.w[k] += a_cam.transpose() * a_pt;
              return;
            }
          }
          pb.blocks.push_back(bk);
          pb.w.push_back(a_cam.transpose() * a_pt);
        };
        if (pbk >= 0) couple(pbk, a_eop);
        if (gbk >= 0) couple(gbk, a_iop);
      }
      if (!unknown) continue;
      // Rank check of the point block (Jacobi-scaled pivots).
      const Eigen::Vector3d sv = pb.v.diagonal().cwiseSqrt().cwiseInverse();
      const Eigen::LLT<Eigen::Matrix3d> llt(sv.asDiagonal() * pb.v * sv.asDiagonal());
      if (llt.info() != Eigen::Success || !sv.allFinite() ||
          !(llt.matrixLLT().diagonal().cwiseAbs2().minCoeff() > options.less.rank_tolerance)) {
        std::string photos;
        for (int o : obs_of_point[j]) photos += " " + photo_name(network.observations[o].photo);
        throw GeometryError(what + ": point " + point_name(j) +
                            " is not determined (near-parallel rays or coincident photos:" +
                            photos + ")");
      }
      pb.v_inv = sv.asDiagonal() * llt.solve(Eigen::Matrix3d::Identity()) * sv.asDiagonal();
      // Eliminate: S -= W V^-1 W^T, rhs -= W V^-1 c.
      const Eigen::Vector3d vc = pb.v_inv * pb.c;
      for (size_t a = 0; a < pb.blocks.size(); ++a) {
        const int ba = pb.blocks[a];
        rhs.segment(lay.block_offset[ba], lay.block_size[ba]) -= pb.w[a] * vc;
        const Eigen::MatrixXd wv = pb.w[a] * pb.v_inv;
        for (size_t b = 0; b < pb.blocks.size(); ++b) {
          const int bb = pb.blocks[b];
          if (ba > bb) continue;
          block(ba, bb) -= wv * pb.w[b].transpose();
        }
      }
    }

    // Assemble the lower triangle of S, Jacobi-scaled.
    std::vector<Eigen::Triplet<double>> triplets;
    scale = Eigen::VectorXd::Zero(lay.num_reduced);
    for (const auto& kv : block_index) {
      const int a = static_cast<int>(kv.first >> 32), b = static_cast<int>(kv.first & 0xffffffff);
      if (a == b) {
        const BlockMatrix& m = blocks[kv.second];
        for (int k = 0; k < lay.block_size[a]; ++k) scale[lay.block_offset[a] + k] = m(k, k);
      }
    }
    for (int k = 0; k < lay.num_reduced; ++k) {
      scale[k] = scale[k] > 0.0 ? 1.0 / std::sqrt(scale[k]) : 0.0;
    }
    for (const auto& kv : block_index) {
      const int a = static_cast<int>(kv.first >> 32), b = static_cast<int>(kv.first & 0xffffffff);
      const BlockMatrix& m = blocks[kv.second];
      // Block (a, b) with a <= b is the upper part; store its transpose in the lower triangle.
      for (int r = 0; r < m.rows(); ++r) {
        for (int c = 0; c < m.cols(); ++c) {
          const int gr = lay.block_offset[a] + r, gc = lay.block_offset[b] + c;
          if (a == b && c > r) continue;
          const double v = m(r, c) * scale[gr] * scale[gc];
          if (v != 0.0) triplets.emplace_back(std::max(gr, gc), std::min(gr, gc), v);
        }
      }
    }
    s_matrix.resize(lay.num_reduced, lay.num_reduced);
    s_matrix.setFromTriplets(triplets.begin(), triplets.end());
    Eigen::VectorXd dx_c = Eigen::VectorXd::Zero(lay.num_reduced);
    if (lay.num_reduced > 0) {
      ldlt.compute(s_matrix);
      bool ok = ldlt.info() == Eigen::Success && scale.minCoeff() > 0.0;
      int worst = -1;
      if (ok) {
        const Eigen::VectorXd d = ldlt.vectorD();
        Eigen::Index k = 0;
        ok = d.allFinite() && d.minCoeff(&k) > options.less.rank_tolerance;
        worst = static_cast<int>(k);
      }
      if (!ok) {
        if (lay.num_reduced <= 1200) {
          const Eigen::SparseMatrix<double> full = s_matrix.selfadjointView<Eigen::Lower>();
          const Eigen::MatrixXd dense(full);
          // Name the null space of the reduced system (scaled; the namer sees columns).
          ThrowRankDefect(dense, options.less.rank_tolerance, reduced_namer,
                          what + " [reduced camera system; a datum defect needs fixed or "
                                 "weighted control, or held photos]");
        }
        std::string where = worst >= 0 ? reduced_namer(ldlt.permutationPinv().indices()[worst])
                                        : std::string("?");
        throw GeometryError(what + ": the reduced camera system is rank deficient (a datum "
                                   "defect needs fixed or weighted control, or held photos); "
                                   "first dependent parameter: " + where);
      }
      dx_c = scale.cwiseProduct(ldlt.solve(scale.cwiseProduct(rhs)));
    }
    // Back-substitute the points: dx_j = V^-1 (c_j - W_j^T dx_c).
    double norm2 = dx_c.dot(rhs);
    for (int j = 0; j < num_points; ++j) {
      if (!lay.point_unknown[j]) continue;
      PointBlock& pb = pblocks[j];
      Eigen::Vector3d cj = pb.c;
      for (size_t a = 0; a < pb.blocks.size(); ++a) {
        const int ba = pb.blocks[a];
        cj -= pb.w[a].transpose() * dx_c.segment(lay.block_offset[ba], lay.block_size[ba]);
      }
      const Eigen::Vector3d dxj = pb.v_inv * cj;
      points[j] += dxj;
      // dx^T N dx = dx_c^T S dx_c + (dx_j terms): with N dx = c, dx^T c = dx_c^T c_c + sum dx_j c_j
      // where c_c is the unreduced right side; rhs = c_c - sum W V^-1 c, so add back the
      // eliminated parts: dx_c^T W_j V^-1 c_j + dx_j^T c_j.
      norm2 += dxj.dot(pb.c);
      for (size_t a = 0; a < pb.blocks.size(); ++a) {
        const int ba = pb.blocks[a];
        norm2 += dx_c.segment(lay.block_offset[ba], lay.block_size[ba]).dot(pb.w[a] *
                                                                            (pb.v_inv * pb.c));
      }
    }
    for (int i = 0; i < num_photos; ++i) {
      const int bk = lay.photo_block[i];
      if (bk < 0) continue;
      for (int k = 0; k < kNumEop; ++k) eops[i][k] += dx_c[lay.block_offset[bk] + k];
    }
    for (int g = 0; g < num_groups; ++g) {
      const int bk = lay.group_block[g];
      if (bk < 0) continue;
      for (int k = 0; k < ni; ++k) iops[g][options.estimate_iop[k]] += dx_c[lay.block_offset[bk] + k];
    }
    converged = control.Step(std::sqrt(std::max(0.0, norm2)));
  }

  // ---- Results at the estimate ----
  BundleLessResult result;
  result.eops = eops;
  result.iops = iops;
  result.points = points;
  result.num_unknowns = num_unknowns;
  result.redundancy = redundancy;
  result.iterations = control.iterations();
  result.residuals_mm.resize(num_obs);
  double ssr = 0.0;
  for (int o = 0; o < num_obs; ++o) {
    const NetworkObservation& ob = network.observations[o];
    const Iop& iop = iops[lay.group_of_photo[ob.photo]];
    const double meas[2] = {ob.measured.x, ob.measured.y};
    double ideal[2], model[2];
    CorrectPhoto(iop.data(), meas, ideal);
    if (!ProjectIdeal(iop.data(), eops[ob.photo].data(), points[ob.point].data(), model)) {
      throw GeometryError(what + ": point " + point_name(ob.point) + " ended behind photo " +
                          photo_name(ob.photo));
    }
    result.residuals_mm[o] = {ideal[0] - model[0], ideal[1] - model[1]};
    ssr += (sqrt_info[o] * result.residuals_mm[o]).squaredNorm();
  }
  result.control_residuals_m.assign(num_points, Eigen::Vector3d::Zero());
  for (int j = 0; j < num_points; ++j) {
    const NetworkPoint& pt = network.points[j];
    if (pt.kind != NetworkPoint::Kind::kWeightedControl) continue;
    result.control_residuals_m[j] = pt.xyz - points[j];
    ssr += result.control_residuals_m[j].cwiseQuotient(pt.sigma_m).squaredNorm();
  }
  result.weighted_ssr = ssr;
  result.sigma0_hat = EstimatedSigma0(ssr, redundancy);

  result.photo_covariance.assign(num_photos, Eigen::Matrix<double, 6, 6>::Zero());
  result.point_covariance.assign(num_points, Eigen::Matrix3d::Zero());
  result.iop_covariance.assign(num_groups, Eigen::MatrixXd::Zero(ni, ni));
  if (options.compute_covariance) {
    // S^-1 (unscaled), dense: the reduced system's cofactor matrix.
    Eigen::MatrixXd s_inv(lay.num_reduced, lay.num_reduced);
    if (lay.num_reduced > 0) {
      s_inv = ldlt.solve(Eigen::MatrixXd::Identity(lay.num_reduced, lay.num_reduced));
      s_inv = scale.asDiagonal() * s_inv * scale.asDiagonal();
    }
    for (int i = 0; i < num_photos; ++i) {
      const int bk = lay.photo_block[i];
      if (bk >= 0) {
        result.photo_covariance[i] = s_inv.block<6, 6>(lay.block_offset[bk], lay.block_offset[bk]);
      }
    }
    for (int g = 0; g < num_groups; ++g) {
      const int bk = lay.group_block[g];
      if (bk >= 0) {
        result.iop_covariance[g] = s_inv.block(lay.block_offset[bk], lay.block_offset[bk], ni, ni);
      }
    }
    // Points: V^-1 + V^-1 W^T S^-1 W V^-1 (the lower-right block of N^-1).
    for (int j = 0; j < num_points; ++j) {
      if (!lay.point_unknown[j]) continue;
      const PointBlock& pb = pblocks[j];
      Eigen::Matrix3d wsw = Eigen::Matrix3d::Zero();
      for (size_t a = 0; a < pb.blocks.size(); ++a) {
        for (size_t b = 0; b < pb.blocks.size(); ++b) {
          const int ba = pb.blocks[a], bb = pb.blocks[b];
          wsw += pb.w[a].transpose() *
                 s_inv.block(lay.block_offset[ba], lay.block_offset[bb], lay.block_size[ba],
                             lay.block_size[bb]) *
                 pb.w[b];
        }
      }
      result.point_covariance[j] = pb.v_inv + pb.v_inv * wsw * pb.v_inv;
    }
  }
  return result;
}

}  // namespace collinear
