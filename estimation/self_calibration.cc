#include "estimation/self_calibration.h"

#include <ceres/ceres.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <sstream>

#include "estimation/errors.h"

namespace collinear {

bool SelfCalibrationOptions::Check(std::string* error) const {
  if (free_iop.none()) {
    if (error) *error = "free_iop: no IOP component is free (use survey to hold the IOP)";
    return false;
  }
  std::string e;
  if (!solve.Check(&e)) {
    if (error) *error = "solve: " + e;
    return false;
  }
  return true;
}

SelfCalibrationResult RunSelfCalibration(const Network& network,
                                         const SelfCalibrationOptions& options) {
  std::string error;
  if (!options.Check(&error)) throw InputError("", 0, "self-calibration options", error);
  for (const Camera& c : network.photos) {
    if (!c.has_image_geometry()) {
      throw InputError("", 0, "camera " + c.name(),
                       "self-calibration needs image_size and pixel_size_mm");
    }
  }
  AdjustmentConfig config;
  config.free_iop = options.free_iop;
  config.share_iop = true;
  config.datum = DatumKind::kControl;
  SolveOptions solve = options.solve;
  solve.compute_covariance = true;

  SelfCalibrationResult out;
  out.correlation_threshold = solve.correlation_warning_threshold;
  out.adjustment = Adjust(network, config, solve);
  const AdjustmentResult& adj = out.adjustment;
  const Network& adjusted = adj.network;
  const int num_photos = static_cast<int>(adjusted.photos.size());

  // Reprojection errors in pixels (see the header for the convention).
  std::vector<double> ss(num_photos, 0.0);
  out.photo_observations.assign(num_photos, 0);
  double total_ss = 0.0;
  for (const ObservationResidual& r : adj.residuals) {
    const NetworkObservation& o = adjusted.observations[r.observation];
    const Camera& cam = adjusted.photos[o.photo];
    PhotoPoint model;
    double d2 = 0.0;
    if (cam.ProjectToPhoto(adjusted.points[o.point].xyz, &model) == ProjectionStatus::kOk) {
      const double dx = (model.x - o.measured.x) / cam.pixel_size_mm();
      const double dy = (model.y - o.measured.y) / cam.pixel_size_mm();
      d2 = dx * dx + dy * dy;
    } else {
      // Outside the distortion domain: the residual of the corrected coordinates stands in.
      d2 = (r.e_mm / cam.pixel_size_mm()).squaredNorm();
    }
    ss[o.photo] += d2;
    out.photo_observations[o.photo] += 1;
    total_ss += d2;
    out.max_error_px = std::max(out.max_error_px, std::sqrt(d2));
  }
  out.photo_rms_px.assign(num_photos, 0.0);
  for (int p = 0; p < num_photos; ++p) {
    if (out.photo_observations[p] > 0)
      out.photo_rms_px[p] = std::sqrt(ss[p] / out.photo_observations[p]);
  }
  const int n = static_cast<int>(adj.residuals.size());
  out.rms_px = n > 0 ? std::sqrt(total_ss / n) : 0.0;

  // One entry per IOP block.
  int num_blocks = 0;
  for (int b : adj.iop_block_of_photo) num_blocks = std::max(num_blocks, b + 1);
  out.iop_blocks.resize(num_blocks);
  for (int p = 0; p < num_photos; ++p) {
    const int b = adj.iop_block_of_photo[p];
    if (b < 0) continue;
    CalibratedIop& blk = out.iop_blocks[b];
    if (blk.photos.empty()) {
      blk.group = adjusted.CameraGroup(p);
      blk.name = adjusted.photos[p].name();
      blk.free_iop = options.free_iop;
      blk.iop = adjusted.photos[p].iop();
      blk.sigma_a_priori = adj.IopSigma(p, false);
      blk.sigma_a_posteriori = adj.IopSigma(p, true);
      const Eigen::Matrix<double, kNumIop, kNumIop>& q = adj.iop_covariance[b];
      for (int i = 0; i < kNumIop; ++i) {
        for (int j = 0; j < kNumIop; ++j) {
          const double d = std::sqrt(q(i, i) * q(j, j));
          blk.correlation(i, j) = i == j ? 1.0 : (d > 0.0 ? q(i, j) / d : 0.0);
        }
      }
      for (int i = 0; i < kNumIop; ++i) {
        for (int j = i + 1; j < kNumIop; ++j) {
          if (std::abs(blk.correlation(i, j)) > solve.correlation_warning_threshold) {
            std::ostringstream s;
            s << IopName(i) << "," << IopName(j) << "," << std::fixed << std::setprecision(4)
              << blk.correlation(i, j);
            blk.correlation_warnings.push_back(s.str());
          }
        }
      }
    }
    blk.photos.push_back(p);
  }
  for (CalibratedIop& blk : out.iop_blocks) {
    double s = 0.0;
    int m = 0;
    for (int p : blk.photos) {
      s += out.photo_rms_px[p] * out.photo_rms_px[p] * out.photo_observations[p];
      m += out.photo_observations[p];
    }
    blk.rms_px = m > 0 ? std::sqrt(s / m) : 0.0;
  }
  return out;
}

namespace {

// OpenCV's forward model (normalised ideal -> pixel), p = {F, cx, cy, k1, k2, p1, p2, k3}.
struct OpenCvForwardCost {
  OpenCvForwardCost(double xn, double yn, double u, double v) : xn(xn), yn(yn), u(u), v(v) {}
  template <typename T>
  bool operator()(const T* p, T* residual) const {
    const T x(xn), y(yn);
    const T r2 = x * x + y * y;
    const T radial = T(1.0) + r2 * (p[3] + r2 * (p[4] + r2 * p[7]));
    const T xd = x * radial + T(2.0) * p[5] * x * y + p[6] * (r2 + T(2.0) * x * x);
    const T yd = y * radial + p[5] * (r2 + T(2.0) * y * y) + T(2.0) * p[6] * x * y;
    residual[0] = p[0] * xd + p[1] - T(u);
    residual[1] = p[0] * yd + p[2] - T(v);
    return true;
  }
  double xn, yn, u, v;
};

}  // namespace

OpenCvModelFit FitOpenCvModel(const Camera& camera, int grid_cols, int grid_rows) {
  if (!camera.has_image_geometry()) {
    throw InputError("", 0, "camera " + camera.name(), "the OpenCV fit needs image geometry");
  }
  const Iop& iop = camera.iop();
  const double ps = camera.pixel_size_mm();
  const ImageSize size = camera.image_size();
  // Start: the pinhole part exactly (Eq. 2.14: c = x/PS + nCols/2), no distortion.
  double p[8] = {iop.f() / ps,
                 size.cols / 2.0 + iop.xo() / ps,
                 size.rows / 2.0 - iop.yo() / ps,
                 0,
                 0,
                 0,
                 0,
                 0};
  struct Sample {
    double xn, yn, u, v;
  };
  std::vector<Sample> samples;
  for (int j = 0; j < grid_rows; ++j) {
    for (int i = 0; i < grid_cols; ++i) {
      const PixelPoint px{-0.5 + size.cols * double(i) / (grid_cols - 1),
                          -0.5 + size.rows * double(j) / (grid_rows - 1)};
      const PhotoPoint ideal = camera.CorrectPhoto(camera.PixelToPhoto(px));
      // OpenCV's camera frame: x right, y down (photo y is up), z forward.
      const double xn = (ideal.x - iop.xo()) / iop.f();
      const double yn = -(ideal.y - iop.yo()) / iop.f();
      if (!std::isfinite(xn) || !std::isfinite(yn)) continue;
      samples.push_back({xn, yn, px.c, px.r});
    }
  }
  ceres::Problem problem;
  for (const Sample& s : samples) {
    problem.AddResidualBlock(new ceres::AutoDiffCostFunction<OpenCvForwardCost, 2, 8>(
                                 new OpenCvForwardCost(s.xn, s.yn, s.u, s.v)),
                             nullptr, p);
  }
  ceres::Solver::Options so;
  so.linear_solver_type = ceres::DENSE_QR;
  so.max_num_iterations = 200;
  so.function_tolerance = 1e-15;
  so.gradient_tolerance = 1e-16;
  so.parameter_tolerance = 1e-15;
  ceres::Solver::Summary summary;
  ceres::Solve(so, &problem, &summary);
  if (!summary.IsSolutionUsable()) {
    throw GeometryError("camera " + camera.name() +
                        ": the OpenCV model fit failed: " + summary.BriefReport());
  }
  OpenCvModelFit fit;
  fit.fx = fit.fy = p[0];
  fit.cx = p[1];
  fit.cy = p[2];
  fit.distortion = {p[3], p[4], p[5], p[6], p[7]};
  double ss = 0.0;
  for (const Sample& s : samples) {
    double r[2];
    OpenCvForwardCost(s.xn, s.yn, s.u, s.v)(p, r);
    const double d2 = r[0] * r[0] + r[1] * r[1];
    ss += d2;
    fit.max_px = std::max(fit.max_px, std::sqrt(d2));
  }
  fit.samples = static_cast<int>(samples.size());
  fit.rms_px = samples.empty() ? 0.0 : std::sqrt(ss / samples.size());
  return fit;
}

namespace {

std::string BlockName(const CalibratedIop& blk, const CalibrationFileInfo& info) {
  return info.camera_name.empty() ? blk.name : info.camera_name;
}

void EmitIopMap(YAML::Emitter& y, const Iop& v) {
  y << YAML::Flow << YAML::BeginMap;
  for (int i = 0; i < kNumIop; ++i) y << YAML::Key << IopName(i) << YAML::Value << v[i];
  y << YAML::EndMap;
}

}  // namespace

std::string CalibrationYaml(const Network& network,
                            const SelfCalibrationResult& result,
                            const CalibrationFileInfo& info) {
  const AdjustmentResult& adj = result.adjustment;
  YAML::Emitter y;
  y.SetDoublePrecision(15);
  y << YAML::BeginMap;
  y << YAML::Key << "mode" << YAML::Value << info.mode;
  if (!info.board.empty()) {
    y << YAML::Key << "target" << YAML::Value << YAML::BeginSeq;
    for (const std::string& b : info.board) y << b;
    y << YAML::EndSeq;
  }
  y << YAML::Key << "cameras" << YAML::Value << YAML::BeginSeq;
  for (const CalibratedIop& blk : result.iop_blocks) {
    const Camera& cam = adj.network.photos[blk.photos.front()];
    y << YAML::BeginMap;
    y << YAML::Key << "name" << YAML::Value << BlockName(blk, info);
    y << YAML::Key << "image_size" << YAML::Value << YAML::Flow << YAML::BeginSeq
      << cam.image_size().cols << cam.image_size().rows << YAML::EndSeq;
    y << YAML::Key << "pixel_size_mm" << YAML::Value << cam.pixel_size_mm();
    y << YAML::Key << "iop" << YAML::Value;
    EmitIopMap(y, blk.iop);
    y << YAML::Key << "iop_sigma" << YAML::Value;
    EmitIopMap(y, blk.sigma_a_posteriori);
    y << YAML::Key << "iop_sigma_a_priori" << YAML::Value;
    EmitIopMap(y, blk.sigma_a_priori);
    y << YAML::Key << "free_iop" << YAML::Value << IopMaskNames(blk.free_iop);
    y << YAML::Key << "photos" << YAML::Value << static_cast<int>(blk.photos.size());
    y << YAML::Key << "correlation" << YAML::Value << YAML::BeginMap;
    y << YAML::Key << "names" << YAML::Value << YAML::Flow << YAML::BeginSeq;
    for (int i = 0; i < kNumIop; ++i) y << IopName(i);
    y << YAML::EndSeq;
    y << YAML::Key << "matrix" << YAML::Value << YAML::BeginSeq;
    y.SetDoublePrecision(6);
    for (int i = 0; i < kNumIop; ++i) {
      y << YAML::Flow << YAML::BeginSeq;
      for (int j = 0; j < kNumIop; ++j) y << blk.correlation(i, j);
      y << YAML::EndSeq;
    }
    y.SetDoublePrecision(15);
    y << YAML::EndSeq << YAML::EndMap;
    y << YAML::Key << "correlation_warnings" << YAML::Value << YAML::BeginSeq;
    for (const std::string& w : blk.correlation_warnings) y << w;
    y << YAML::EndSeq;
    y << YAML::Key << "rms_px" << YAML::Value << blk.rms_px;
    y << YAML::EndMap;
  }
  y << YAML::EndSeq;
  y << YAML::Key << "sigma0_a_priori" << YAML::Value << 1.0;
  y << YAML::Key << "sigma0" << YAML::Value << adj.sigma0_hat;
  y << YAML::Key << "redundancy" << YAML::Value << adj.redundancy;
  y << YAML::Key << "num_observations" << YAML::Value << adj.num_observations;
  y << YAML::Key << "num_parameters" << YAML::Value << adj.num_parameters;
  y << YAML::Key << "iterations" << YAML::Value << adj.iterations;
  y << YAML::Key << "converged" << YAML::Value << adj.converged;
  y << YAML::Key << "rms_px" << YAML::Value << result.rms_px;
  y << YAML::Key << "max_error_px" << YAML::Value << result.max_error_px;
  if (info.opencv_fit != nullptr) {
    y << YAML::Key << "opencv_fit_rms_px" << YAML::Value << info.opencv_fit->rms_px;
    y << YAML::Key << "opencv_fit_max_px" << YAML::Value << info.opencv_fit->max_px;
  }
  y << YAML::Key << "images" << YAML::Value << YAML::BeginSeq;
  for (size_t p = 0; p < network.photos.size(); ++p) {
    y << YAML::Flow << YAML::BeginMap;
    y << YAML::Key << "name" << YAML::Value
      << (p < info.photo_names.size() ? info.photo_names[p] : network.photos[p].name());
    y << YAML::Key << "rms_px" << YAML::Value << result.photo_rms_px[p];
    y << YAML::Key << "n" << YAML::Value << result.photo_observations[p];
    const Eop& eop = adj.network.photos[p].eop();
    const Eop sigma = adj.EopSigma(static_cast<int>(p), true);
    y << YAML::Key << "eop" << YAML::Value << YAML::BeginMap;
    for (int i = 0; i < kNumEop; ++i) y << YAML::Key << EopName(i) << YAML::Value << eop[i];
    y << YAML::EndMap << YAML::Key << "eop_sigma" << YAML::Value << YAML::BeginMap;
    for (int i = 0; i < kNumEop; ++i) y << YAML::Key << EopName(i) << YAML::Value << sigma[i];
    y << YAML::EndMap;
    y << YAML::EndMap;
  }
  y << YAML::EndSeq;
  y << YAML::Key << "skipped" << YAML::Value << YAML::BeginSeq;
  for (const auto& s : info.skipped) {
    y << YAML::Flow << YAML::BeginMap << YAML::Key << "image" << YAML::Value << s.first << YAML::Key
      << "reason" << YAML::Value << s.second << YAML::EndMap;
  }
  y << YAML::EndSeq;
  y << YAML::EndMap;
  return std::string(
             "# collinear calibrate: self-calibrating bundle adjustment "
             "(estimation/self_calibration.h)\n") +
         y.c_str() + "\n";
}

std::string CalibrationReport(const Network& network,
                              const SelfCalibrationResult& result,
                              const CalibrationFileInfo& info) {
  const AdjustmentResult& adj = result.adjustment;
  std::ostringstream o;
  o << "collinear calibrate (" << info.mode << "): " << network.photos.size() << " photos, "
    << adj.num_observations << " observations";
  if (!info.skipped.empty()) o << ", " << info.skipped.size() << " images skipped";
  o << "\n";
  for (const auto& s : info.skipped) o << "  skipped " << s.first << ": " << s.second << "\n";
  o << "solver " << adj.linear_solver << ", " << adj.iterations << " iterations, "
    << (adj.converged ? "converged" : "NOT converged") << ", " << std::fixed << std::setprecision(2)
    << adj.solve_time_s << " s\n";
  o << "sigma0 a priori 1, a posteriori " << std::setprecision(4) << adj.sigma0_hat
    << ", redundancy " << adj.redundancy << "\n";
  for (const CalibratedIop& blk : result.iop_blocks) {
    const Camera& cam = adj.network.photos[blk.photos.front()];
    o << "\nIOP of " << BlockName(blk, info) << " (" << blk.photos.size() << " photos, pixel "
      << std::setprecision(6) << cam.pixel_size_mm() << " mm)\n";
    o << "  param          value     +-sigma (a post.)  +-sigma (a priori)\n";
    for (int i = 0; i < kNumIop; ++i) {
      o << "  " << std::left << std::setw(5) << IopName(i) << std::right << std::scientific
        << std::setprecision(8) << std::setw(17) << blk.iop[i] << std::setprecision(3)
        << std::setw(14) << blk.sigma_a_posteriori[i] << std::setw(16) << blk.sigma_a_priori[i]
        << "\n";
    }
    o << std::fixed;
    for (const std::string& w : blk.correlation_warnings) {
      o << "  warning: |correlation| > " << result.correlation_threshold << ": " << w << "\n";
    }
    o << "  rms " << std::setprecision(4) << blk.rms_px << " px\n";
  }
  o << "\nper image rms (px):\n";
  for (size_t p = 0; p < network.photos.size(); ++p) {
    o << "  " << (p < info.photo_names.size() ? info.photo_names[p] : network.photos[p].name())
      << "  " << std::setprecision(4) << result.photo_rms_px[p] << "  ("
      << result.photo_observations[p] << " points)\n";
  }
  o << "rms_px " << std::setprecision(4) << result.rms_px << ", max " << result.max_error_px
    << " px\n";
  if (info.opencv_fit != nullptr) {
    const OpenCvModelFit& f = *info.opencv_fit;
    o << "OpenCV model fitted over the frame (" << f.samples << " pixels): rms "
      << std::setprecision(5) << f.rms_px << " px, max " << f.max_px << " px\n";
  }
  return o.str();
}

}  // namespace collinear
