#include "frontend/drill_measure.h"

#include <Eigen/Dense>
#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <sstream>
#include <vector>

namespace collinear {
namespace {

using Vec2 = Eigen::Vector2d;

Vec2 Perp(const Vec2& v) { return Vec2(-v.y(), v.x()); }

// Bilinear grey level of a CV_8UC1 or CV_32FC1 image; false outside [0, cols-1] x [0, rows-1].
class Sampler {
 public:
  explicit Sampler(const cv::Mat& image)
      : image_(image), is_float_(image.type() == CV_32FC1),
        max_c_(image.cols - 1.001), max_r_(image.rows - 1.001) {}

  bool At(const Vec2& p, double* value) const {
    const double c = p.x(), r = p.y();
    if (!(c >= 0.0 && r >= 0.0 && c <= max_c_ && r <= max_r_)) return false;
    const int c0 = static_cast<int>(c), r0 = static_cast<int>(r);
    const double fc = c - c0, fr = r - r0;
    double v00, v01, v10, v11;
    if (is_float_) {
      const float* a = image_.ptr<float>(r0) + c0;
      const float* b = image_.ptr<float>(r0 + 1) + c0;
      v00 = a[0], v01 = a[1], v10 = b[0], v11 = b[1];
    } else {
      const uint8_t* a = image_.ptr<uint8_t>(r0) + c0;
      const uint8_t* b = image_.ptr<uint8_t>(r0 + 1) + c0;
      v00 = a[0], v01 = a[1], v10 = b[0], v11 = b[1];
    }
    *value = (1 - fr) * ((1 - fc) * v00 + fc * v01) + fr * ((1 - fc) * v10 + fc * v11);
    return true;
  }
  // Nearest pixel, for the coarse search; 0 outside.
  double Nearest(const Vec2& p) const {
    const int c = static_cast<int>(std::floor(p.x() + 0.5)), r = static_cast<int>(std::floor(p.y() + 0.5));
    if (c < 0 || r < 0 || c >= image_.cols || r >= image_.rows) return 0.0;
    return is_float_ ? image_.ptr<float>(r)[c] : image_.ptr<uint8_t>(r)[c];
  }

 private:
  const cv::Mat& image_;
  bool is_float_;
  double max_c_, max_r_;
};

// Distorted pixel <-> lens-corrected ("ideal") pixel, where the imaged axis is a straight line.
class LensMap {
 public:
  explicit LensMap(const Camera& camera) : camera_(camera) {}
  Vec2 ToIdeal(const Vec2& px) const {
    const PixelPoint q = camera_.PhotoToPixel(camera_.CorrectPhoto(camera_.PixelToPhoto({px.x(), px.y()})));
    return Vec2(q.c, q.r);
  }
  bool ToDistorted(const Vec2& ideal, Vec2* px) const {
    PhotoPoint m;
    if (!camera_.DistortPhoto(camera_.PixelToPhoto({ideal.x(), ideal.y()}), &m)) return false;
    const PixelPoint q = camera_.PhotoToPixel(m);
    *px = Vec2(q.c, q.r);
    return true;
  }

 private:
  const Camera& camera_;
};

// A straight profile in the distorted image: base + t dir.
struct Profile {
  Vec2 base;
  Vec2 dir;    // unit, along the profile
  Vec2 side;   // unit, perpendicular (the band's averaging direction)
};

// ---- Silhouette of a shaded cylinder across its axis ------------------------------------------
//
// Grey level at t across the axis: BL (t < t0 - R), BR (t > t0 + R), P + Q sqrt(1 - u^2) with
// u = (t - t0) / R inside (Lambertian shading with the light at the camera, symmetric about the
// plane through the camera and the axis), averaged over [t - h, t + h] (pixel + interpolation).
// For fixed (t0, R) the model is linear in (P, Q, BL, BR): variable projection, Gauss-Newton on
// (t0, R) with numeric derivatives of the projected residuals.
struct SilhouetteFit {
  bool ok = false;
  double t0 = 0.0, radius = 0.0;
  double sigma_t0 = 0.0;
  double sigma_radius = 0.0;
  double inside = 0.0, left = 0.0, right = 0.0;  // mean levels (rim + half the bulge), BL, BR
  double rms = 0.0;
};

// The antiderivative of sqrt(1 - u^2) on [-1, 1], tabulated (the profile fit evaluates it a few
// hundred thousand times per image; linear interpolation is good to 1e-5).
double SqrtAntiderivative(double u) {
  constexpr int kSize = 4096;
  static const std::vector<double> table = [] {
    std::vector<double> t(kSize + 1);
    for (int i = 0; i <= kSize; ++i) {
      const double v = -1.0 + 2.0 * i / kSize;
      t[i] = 0.5 * (v * std::sqrt(std::max(0.0, 1 - v * v)) + std::asin(v));
    }
    return t;
  }();
  const double x = (std::clamp(u, -1.0, 1.0) + 1.0) * (0.5 * kSize);
  const int i = std::min(kSize - 1, static_cast<int>(x));
  const double f = x - i;
  return table[i] + f * (table[i + 1] - table[i]);
}

// Samples carry a channel: 0 for a grey image; on a raw BayerRG8 mosaic 0, 1, 2 = the site's
// R, G, B, each channel with its own levels (P, Q, BL, BR) and the shared (t0, R).
constexpr int kMaxChannels = 3;
using SilhouetteCoef = std::array<Eigen::Vector4d, kMaxChannels>;

class SilhouetteModel {
 public:
  SilhouetteModel(const std::vector<double>& t, const std::vector<double>& y,
                  const std::vector<int>& channel, int num_channels, double half_box)
      : t_(t), y_(y), ch_(channel), nch_(num_channels), h_(half_box), rows_(t.size()) {}

  // Residuals after the linear solve; coef[c] = (P, Q, BL, BR) of channel c.
  void Evaluate(double t0, double radius, Eigen::VectorXd* res, SilhouetteCoef* coef) const {
    const int n = static_cast<int>(t_.size());
    const double inv_box = 1.0 / (2 * h_), lo = t0 - radius, hi = t0 + radius;
    Eigen::Matrix4d N[kMaxChannels];
    Eigen::Vector4d b[kMaxChannels];
    for (int c = 0; c < nch_; ++c) N[c].setZero(), b[c].setZero();
    for (int i = 0; i < n; ++i) {
      const double a = t_[i] - h_, e = t_[i] + h_;
      const double ua = std::clamp((a - t0) / radius, -1.0, 1.0);
      const double ub = std::clamp((e - t0) / radius, -1.0, 1.0);
      Eigen::Vector4d& row = rows_[i];
      row(0) = (ub - ua) * radius * inv_box;
      row(1) = ua == ub ? 0.0
                        : (SqrtAntiderivative(ub) - SqrtAntiderivative(ua)) * radius * inv_box;
      row(2) = std::clamp(std::min(e, lo) - a, 0.0, 2 * h_) * inv_box;
      row(3) = std::clamp(e - std::max(a, hi), 0.0, 2 * h_) * inv_box;
      // N += row row^T and b += y row on the upper triangle, skipping the row's zeros (most
      // samples lie wholly on one background or inside): the same sums, term by term, as the
      // full outer product (a zero term adds nothing), in a fraction of the time.
      const int c = ch_[i];
      for (int j = 0; j < 4; ++j) {
        const double rj = row(j);
        if (rj == 0.0) continue;
        b[c](j) += y_[i] * rj;
        for (int l = j; l < 4; ++l) N[c](j, l) += rj * row(l);
      }
    }
    for (int c = 0; c < nch_; ++c) {
      for (int j = 0; j < 4; ++j) {
        for (int l = j + 1; l < 4; ++l) N[c](l, j) = N[c](j, l);
      }
      N[c].diagonal().array() += 1e-9 * (N[c].trace() + 1.0);
      (*coef)[c] = N[c].ldlt().solve(b[c]);
    }
    res->resize(n);
    for (int i = 0; i < n; ++i) (*res)(i) = y_[i] - rows_[i].dot((*coef)[ch_[i]]);
  }

 private:
  const std::vector<double>& t_;
  const std::vector<double>& y_;
  const std::vector<int>& ch_;
  int nch_;
  double h_;
  mutable std::vector<Eigen::Vector4d> rows_;
};

// curve_px (1 - sqrt(1 - (t / radius_px)^2)), so it stays inside one stripe in oblique views.
// mosaic: a raw BayerRG8 frame (R at even rows and columns); then the fit reads its sites
// instead of the grey image.
SilhouetteFit FitSilhouette(const Sampler& image, const cv::Mat* mosaic, const Profile& p,
                            double radius_px, double search_px, double band_px,
                            double max_width_error, double curve_px) {
  SilhouetteFit fit;
  const double step = 0.5, outside = 2.5;
  const double half = radius_px + search_px + outside;
  const int n = static_cast<int>(std::floor(half / step));
  std::vector<double> t, y;
  std::vector<int> channel;
  t.reserve(2 * n + 1);
  y.reserve(2 * n + 1);
  int num_channels = 1;
  double half_box = 0.6;  // pixel + bilinear interpolation
  auto bend_at = [&](double ti) {
    const double tn = std::min(1.0, std::abs(ti) / radius_px);
    return curve_px * (1.0 - std::sqrt(1.0 - tn * tn));
  };
  if (mosaic != nullptr) {
    // The raw sites within the band (as far from the profile's line as the grey path's three
    // lines reach), each at its own t, in its own channel: no demosaicing, no interpolation.
    num_channels = kMaxChannels;
    half_box = 0.5;  // the pixel's box
    const double reach = (band_px >= 0.75 ? band_px : 0.0) + 0.5;
    const double bend_max = std::abs(curve_px);
    const Vec2 a = p.base - half * p.dir, b = p.base + half * p.dir;
    const double ext = reach + bend_max + 1.0;
    const int x0 = static_cast<int>(std::floor(std::min(a.x(), b.x()) - ext));
    const int x1 = static_cast<int>(std::ceil(std::max(a.x(), b.x()) + ext));
    const int y0 = static_cast<int>(std::floor(std::min(a.y(), b.y()) - ext));
    const int y1 = static_cast<int>(std::ceil(std::max(a.y(), b.y()) + ext));
    if (x0 < 0 || y0 < 0 || x1 >= mosaic->cols || y1 >= mosaic->rows) return fit;
    // Per row, only the columns inside both slabs |t| <= half and |s| <= reach + bend_max (a
    // superset of the band; the exact tests follow).
    auto slab = [](double ux, double uy, double lim, double dy, double* lo, double* hi) {
      if (std::abs(ux) < 1e-12) {
        if (std::abs(dy * uy) > lim) *lo = 1, *hi = 0;  // empty
        return;
      }
      const double e1 = (-lim - dy * uy) / ux, e2 = (lim - dy * uy) / ux;
      *lo = std::max(*lo, std::min(e1, e2));
      *hi = std::min(*hi, std::max(e1, e2));
    };
    for (int yy = y0; yy <= y1; ++yy) {
      const uint8_t* row = mosaic->ptr<uint8_t>(yy);
      const double dy = yy - p.base.y();
      double lo = x0 - p.base.x(), hi = x1 - p.base.x();
      slab(p.dir.x(), p.dir.y(), half, dy, &lo, &hi);
      slab(p.side.x(), p.side.y(), reach + bend_max, dy, &lo, &hi);
      if (lo > hi) continue;
      const int xa = std::max(x0, static_cast<int>(std::floor(p.base.x() + lo)));
      const int xb = std::min(x1, static_cast<int>(std::ceil(p.base.x() + hi)));
      for (int xx = xa; xx <= xb; ++xx) {
        const Vec2 d(xx - p.base.x(), yy - p.base.y());
        const double ti = d.dot(p.dir);
        if (std::abs(ti) > half) continue;
        if (std::abs(d.dot(p.side) - bend_at(ti)) > reach) continue;
        t.push_back(ti);
        y.push_back(row[xx]);
        channel.push_back((yy & 1) == 0 ? (xx & 1) : 1 + (xx & 1));
      }
    }
  } else {
    const int num_band = band_px >= 0.75 ? 3 : 1;
    for (int i = -n; i <= n; ++i) {
      const double ti = i * step;
      const double bend = bend_at(ti);
      double sum = 0.0;
      for (int k = 0; k < num_band; ++k) {
        const double s = num_band == 1 ? 0.0 : (k - 1) * band_px;
        double v;
        if (!image.At(p.base + ti * p.dir + (s + bend) * p.side, &v)) return fit;
        sum += v;
      }
      t.push_back(ti);
      y.push_back(sum / num_band);
      channel.push_back(0);
    }
  }
  const SilhouetteModel model(t, y, channel, num_channels, half_box);
  double t0 = 0.0, radius = radius_px;
  Eigen::VectorXd res, res_t, res_r;
  SilhouetteCoef coef;
  // Start at the best of a coarse scan: Gauss-Newton from the search's centre can lock on one
  // silhouette when the part is low-contrast against its background.
  double cost = std::numeric_limits<double>::infinity();
  if (search_px > 2.0) {
    // Steps of a quarter of the radius (at most 0.75 px): within the fit's basin.
    const double scan_step = std::clamp(0.25 * radius_px, 0.5, 0.75);
    for (double ts = -search_px; ts <= search_px + 1e-9; ts += scan_step) {
      model.Evaluate(ts, radius_px, &res, &coef);
      if (res.squaredNorm() < cost) cost = res.squaredNorm(), t0 = ts;
    }
  }
  model.Evaluate(t0, radius, &res, &coef);
  cost = res.squaredNorm();
  double lambda = 1e-3;
  const double eps = 1e-3;
  Eigen::Matrix<double, Eigen::Dynamic, 2> J(t.size(), 2);
  for (int iter = 0; iter < 10; ++iter) {
    SilhouetteCoef c2;
    model.Evaluate(t0 + eps, radius, &res_t, &c2);
    model.Evaluate(t0, radius + eps, &res_r, &c2);
    J.col(0) = (res_t - res) / eps;
    J.col(1) = (res_r - res) / eps;
    const Eigen::Matrix2d JtJ = J.transpose() * J;
    const Eigen::Vector2d g = J.transpose() * res;
    bool improved = false;
    for (int tries = 0; tries < 6 && !improved; ++tries) {
      Eigen::Matrix2d H = JtJ;
      H.diagonal() *= (1.0 + lambda);
      const Eigen::Vector2d delta = -H.ldlt().solve(g);
      const double nt0 = t0 + delta(0), nr = std::max(0.3 * radius_px, radius + delta(1));
      Eigen::VectorXd nres;
      SilhouetteCoef ncoef;
      model.Evaluate(nt0, nr, &nres, &ncoef);
      const double ncost = nres.squaredNorm();
      if (ncost < cost) {
        const bool small = std::abs(delta(0)) < 2e-3 && std::abs(delta(1)) < 2e-3;
        t0 = nt0, radius = nr, res = nres, coef = ncoef, cost = ncost;
        lambda = std::max(1e-6, lambda * 0.3);
        improved = true;
        if (small) iter = 100;
      } else {
        lambda *= 10.0;
      }
    }
    if (!improved) break;
  }
  if (std::abs(t0) > search_px + 0.5) return fit;
  if (std::abs(radius / radius_px - 1.0) > max_width_error) return fit;
  const int dof = static_cast<int>(t.size()) - 4 * num_channels - 2;
  if (dof < 3) return fit;
  {
    SilhouetteCoef c2;
    model.Evaluate(t0 + eps, radius, &res_t, &c2);
    model.Evaluate(t0, radius + eps, &res_r, &c2);
    J.col(0) = (res_t - res) / eps;
    J.col(1) = (res_r - res) / eps;
  }
  const double s2 = cost / dof;
  const Eigen::Matrix2d cov = s2 * (J.transpose() * J).inverse();
  fit.ok = std::isfinite(cov(0, 0)) && cov(0, 0) > 0;
  fit.t0 = t0;
  fit.radius = radius;
  fit.sigma_t0 = std::sqrt(std::max(0.0, cov(0, 0)));
  fit.sigma_radius = std::sqrt(std::max(0.0, cov(1, 1)));
  // Grey levels: the channels' with RGB2GRAY's weights (the grey image's scale).
  const double w[kMaxChannels] = {0.299, 0.587, 0.114};
  for (int c = 0; c < num_channels; ++c) {
    const double wc = num_channels == 1 ? 1.0 : w[c];
    fit.inside += wc * (coef[c](0) + 0.785 * coef[c](1));
    fit.left += wc * coef[c](2);
    fit.right += wc * coef[c](3);
  }
  fit.rms = std::sqrt(cost / t.size());
  return fit;
}

// ---- A step edge along a profile: the area method -----------------------------------------
//
// Between plateaus IA (before) and IB (after), the normalized level g = (I - IA) / (IB - IA)
// integrates over [A, B] to B - e for a step at e blurred by any kernel of unit area centred on
// it: e = B - integral g. Exact for the box-filtered step of an anti-aliased edge.
struct EdgeFit {
  bool ok = false;
  double x = 0.0;         // edge position along the profile, px
  double contrast = 0.0;  // IB - IA
  double level_before = 0.0, level_after = 0.0;
};

EdgeFit FitEdge(const Sampler& image, const Profile& p, double x_guess, double before_px,
                double after_px, int polarity, double min_contrast) {
  EdgeFit fit;
  const double step = 0.25;
  double x = x_guess;
  {
    // Start at the steepest step of the right polarity within the window (central differences
    // over 1 px).
    double best = 0.0;
    const double reach = 0.5 * std::min(before_px, after_px);
    for (double xi = x_guess - reach; xi <= x_guess + reach + 1e-9; xi += step) {
      double a, b;
      if (!image.At(p.base + (xi - 0.5) * p.dir, &a) || !image.At(p.base + (xi + 0.5) * p.dir, &b)) {
        return fit;
      }
      if (polarity * (b - a) > best) best = polarity * (b - a), x = xi;
    }
  }
  for (int round = 0; round < 3; ++round) {
    const double A = x - before_px, B = x + after_px;
    const int n = static_cast<int>(std::ceil((B - A) / step));
    const double h = (B - A) / n;
    const double plateau_a = std::min(1.0, 0.4 * before_px);
    const double plateau_b = std::min(1.0, 0.4 * after_px);
    std::vector<double> v(n + 1);
    double ia = 0, ib = 0;
    int na = 0, nb = 0;
    for (int i = 0; i <= n; ++i) {
      const double xi = A + i * h;
      if (!image.At(p.base + xi * p.dir, &v[i])) return EdgeFit();
      if (xi <= A + plateau_a + 1e-9) ia += v[i], ++na;
      if (xi >= B - plateau_b - 1e-9) ib += v[i], ++nb;
    }
    ia /= na;
    ib /= nb;
    const double contrast = ib - ia;
    if (polarity * contrast < min_contrast) return EdgeFit();
    double integral = 0.0;
    for (int i = 0; i <= n; ++i) {
      const double g = (v[i] - ia) / contrast;
      integral += (i == 0 || i == n ? 0.5 : 1.0) * g * h;
    }
    const double e = B - integral;
    if (!(e > A && e < B)) return EdgeFit();
    fit.ok = true;
    fit.x = e;
    fit.contrast = contrast;
    fit.level_before = ia;
    fit.level_after = ib;
    if (std::abs(e - x) < 0.01) break;
    x = e;
  }
  return fit;
}

// ---- Robust line through the axis samples (ideal pixels) ---------------------------------------
struct AxisPoint {
  Vec2 ideal;
  Vec2 pixel;
  double sigma = 0.1;
  DrillPart part = DrillPart::kChuck;
  double half_width = 0.0;        // the silhouettes' half distance, distorted px
  double sigma_half_width = 0.0;  // px
  double weight = 1.0;  // robust weight, 0 = rejected
  bool output = true;   // false: only steers the line
};

// Weighted total least squares with Tukey reweighting; direction oriented along *u. Only the
// points with weight > 0 on entry take part.
bool FitLine(std::vector<AxisPoint>* points, Vec2* m, Vec2* u, double* rms) {
  Vec2 dir = *u;
  for (int iter = 0; iter < 6; ++iter) {
    double sw = 0;
    Vec2 mean = Vec2::Zero();
    for (const AxisPoint& p : *points) {
      const double w = p.weight / (p.sigma * p.sigma);
      sw += w;
      mean += w * p.ideal;
    }
    if (sw <= 0) return false;
    mean /= sw;
    Eigen::Matrix2d S = Eigen::Matrix2d::Zero();
    for (const AxisPoint& p : *points) {
      const Vec2 d = p.ideal - mean;
      S += p.weight / (p.sigma * p.sigma) * d * d.transpose();
    }
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> es(S);
    dir = es.eigenvectors().col(1);
    if (dir.dot(*u) < 0) dir = -dir;
    const Vec2 n = Perp(dir);
    // Robust scale of the normalized residuals (at least 1: the sigmas are honest).
    std::vector<double> z, zs;
    for (const AxisPoint& p : *points) {
      z.push_back(std::abs(n.dot(p.ideal - mean)) / p.sigma);
      if (p.weight > 0) zs.push_back(z.back());
    }
    std::nth_element(zs.begin(), zs.begin() + zs.size() / 2, zs.end());
    const double scale = std::max(1.0, 1.4826 * zs[zs.size() / 2]);
    const double c = 4.685 * scale;
    int used = 0;
    for (size_t i = 0; i < points->size(); ++i) {
      if ((*points)[i].weight <= 0) continue;
      const double q = z[i] / c;
      (*points)[i].weight = q < 1 ? (1 - q * q) * (1 - q * q) : 0.0;
      used += q < 1;
    }
    if (used < 2) return false;
    *m = mean;
  }
  *u = dir;
  double ss = 0, sw = 0;
  const Vec2 n = Perp(dir);
  for (const AxisPoint& p : *points) {
    if (p.weight <= 0) continue;
    const double r = n.dot(p.ideal - *m);
    ss += p.weight * r * r;
    sw += p.weight;
  }
  *rms = std::sqrt(ss / std::max(sw, 1e-12));
  return true;
}

// The ellipse of a stripe edge across the lateral profiles: x(l) = e0_j + beta ln + gamma (1 -
// sqrt(1 - ln^2)), ln = l / R, one e0 per edge, beta and gamma shared (or given).
struct EllipseFit {
  bool ok = false;
  std::vector<double> e0, sigma_e0;
  double beta = 0, gamma = 0, sigma_beta = 0, sigma_gamma = 0, rms = 0;
};

EllipseFit FitEllipse(const std::vector<std::vector<double>>& x,       // [edge][lateral], NaN =
                      const std::vector<std::vector<bool>>& valid,   // missing
                      const std::vector<double>& ln, double noise_floor_px) {
  EllipseFit fit;
  const int ne = static_cast<int>(x.size()), nl = static_cast<int>(ln.size());
  const int np = ne + 2;
  std::vector<Eigen::VectorXd> rows;
  std::vector<double> obs;
  for (int j = 0; j < ne; ++j) {
    for (int i = 0; i < nl; ++i) {
      if (!valid[j][i]) continue;
      Eigen::VectorXd a = Eigen::VectorXd::Zero(np);
      a(j) = 1.0;
      a(ne) = ln[i];
      a(ne + 1) = 1.0 - std::sqrt(std::max(0.0, 1.0 - ln[i] * ln[i]));
      rows.push_back(a);
      obs.push_back(x[j][i]);
    }
  }
  const int n = static_cast<int>(rows.size());
  if (n < np + 2) return fit;
  Eigen::MatrixXd A(n, np);
  Eigen::VectorXd y(n);
  for (int k = 0; k < n; ++k) A.row(k) = rows[k].transpose(), y(k) = obs[k];
  const Eigen::MatrixXd N = A.transpose() * A;
  Eigen::FullPivLU<Eigen::MatrixXd> lu(N);
  if (lu.rank() < np) return fit;
  const Eigen::VectorXd sol = lu.solve(A.transpose() * y);
  const Eigen::VectorXd res = y - A * sol;
  const int dof = n - np;
  // The scatter from few degrees of freedom is itself noisy: pooled with a prior noise level
  // (noise_floor_px with 4 degrees of freedom) so one lucky fit does not claim 0.001 px.
  const double prior_dof = 4.0;
  const double s2 = (res.squaredNorm() + prior_dof * noise_floor_px * noise_floor_px) /
                    (dof + prior_dof);
  const Eigen::MatrixXd cov = s2 * N.inverse();
  fit.ok = true;
  for (int j = 0; j < ne; ++j) {
    fit.e0.push_back(sol(j));
    fit.sigma_e0.push_back(std::sqrt(cov(j, j)));
  }
  fit.beta = sol(ne);
  fit.gamma = sol(ne + 1);
  fit.sigma_beta = std::sqrt(cov(ne, ne));
  fit.sigma_gamma = std::sqrt(cov(ne + 1, ne + 1));
  fit.rms = std::sqrt(res.squaredNorm() / n);
  return fit;
}

// The slope dx/dl (px along ud per px along nd = Perp(ud), distorted pixels) that a stripe
// edge's tangent has where the imaged axis crosses it, at the chuck's pixel cd, when the imaged
// axis through cd with direction ud is the true one: the plane through the perspective centre and
// the axis is the view's plane of symmetry, so the circle's tangent at its crossing with that
// plane is along the plane's normal, and its image is the normal's image at cd. ~0, but not 0
// off the optical axis (the central projection of the plane across the ray is not conformal)
// and with the lens' distortion. False when a ray or projection fails.
bool ExpectedEdgeSlope(const Camera& camera, const LensMap& lens, const Vec2& p0_ideal,
                       const Vec2& u_ideal, const Vec2& cd, const Vec2& ud, double* slope) {
  Vec2 far;
  if (!lens.ToDistorted(p0_ideal + 20.0 * u_ideal, &far)) return false;
  const Eigen::Vector3d r1 = camera.RayDirection(PixelPoint{cd.x(), cd.y()}).normalized();
  const Eigen::Vector3d r2 = camera.RayDirection(PixelPoint{far.x(), far.y()}).normalized();
  const Eigen::Vector3d normal = r1.cross(r2);
  if (!(normal.norm() > 1e-12)) return false;
  const Eigen::Vector3d P = camera.center() + r1;
  PixelPoint a, b;
  if (camera.ProjectToPixel(P, &a) != ProjectionStatus::kOk ||
      camera.ProjectToPixel(P + 1e-4 * normal.normalized(), &b) != ProjectionStatus::kOk) {
    return false;
  }
  const Vec2 t(b.c - a.c, b.r - a.r);
  const double across = t.dot(Perp(ud));
  if (!(std::abs(across) > 1e-12)) return false;
  *slope = t.dot(ud) / across;
  return true;
}

bool Fail(std::string* why, const std::string& message) {
  if (why) *why = message;
  return false;
}

}  // namespace

bool DrillMeasureOptions::Check(std::string* error) const {
  auto bad = [&](const char* field, const char* what) {
    if (error) *error = std::string("DrillMeasureOptions.") + field + ": " + what;
    return false;
  };
  if (!(search_px > 0 && search_px <= 50)) return bad("search_px", "must be in (0, 50]");
  if (!(min_radius_px >= 2)) return bad("min_radius_px", "must be >= 2");
  if (!(min_stripe_px >= 2)) return bad("min_stripe_px", "must be >= 2");
  if (!(min_sin_view > 0 && min_sin_view < 1)) return bad("min_sin_view", "must be in (0, 1)");
  if (!(min_contrast_dn > 0)) return bad("min_contrast_dn", "must be > 0");
  if (!(max_width_error > 0 && max_width_error < 1)) {
    return bad("max_width_error", "must be in (0, 1)");
  }
  if (!(max_stripe_ratio_error > 0 && max_stripe_ratio_error < 1)) {
    return bad("max_stripe_ratio_error", "must be in (0, 1)");
  }
  if (num_bit_profiles < 0 || num_bit_profiles > 64) {
    return bad("num_bit_profiles", "must be in [0, 64]");
  }
  if (num_lateral_profiles < 3 || num_lateral_profiles > 15) {
    return bad("num_lateral_profiles", "must be in [3, 15]");
  }
  if (!(lateral_extent > 0 && lateral_extent <= 0.85)) {
    return bad("lateral_extent", "must be in (0, 0.85]");
  }
  if (!(min_view_cos >= 0 && min_view_cos < 1)) return bad("min_view_cos", "must be in [0, 1)");
  if (iterations < 2 || iterations > 10) return bad("iterations", "must be in [2, 10]");
  if (!(max_line_residual_px > 0)) return bad("max_line_residual_px", "must be > 0");
  if (!(max_bit_offset_px > 0)) return bad("max_bit_offset_px", "must be > 0");
  if (!(axis_sigma_scale > 0)) return bad("axis_sigma_scale", "must be > 0");
  if (!(edge_sigma_scale > 0)) return bad("edge_sigma_scale", "must be > 0");
  if (!(bayer_edge_sigma_factor > 0) || !std::isfinite(bayer_edge_sigma_factor)) {
    return bad("bayer_edge_sigma_factor", "must be finite and > 0");
  }
  if (!(axis_sigma_floor_px > 0)) return bad("axis_sigma_floor_px", "must be > 0");
  if (!(edge_sigma_floor_px > 0)) return bad("edge_sigma_floor_px", "must be > 0");
  if (!(edge_across_sigma_px > 0)) return bad("edge_across_sigma_px", "must be > 0");
  if (!(max_edge_tilt_sigma > 0)) return bad("max_edge_tilt_sigma", "must be > 0");
  if (!(edge_tilt_model_sigma_rad >= 0)) {
    return bad("edge_tilt_model_sigma_rad", "must be >= 0");
  }
  return true;
}

bool GuessFromPose(const Camera& camera, const Eigen::Vector3d& C, const Eigen::Vector3d& a,
                   DrillImageGuess* guess) {
  const Eigen::Vector3d axis = a.normalized();
  PixelPoint c, ahead, side;
  if (camera.ProjectToPixel(C, &c) != ProjectionStatus::kOk || !camera.InImage(c)) return false;
  const Eigen::Vector3d view = camera.center() - C;
  const double distance = view.norm();
  if (!(distance > 0)) return false;
  const Eigen::Vector3d across = axis.cross(view).normalized();
  const double step_m = 0.01;
  if (camera.ProjectToPixel(C + step_m * axis, &ahead) != ProjectionStatus::kOk ||
      camera.ProjectToPixel(C + step_m * across, &side) != ProjectionStatus::kOk) {
    return false;
  }
  Vec2 d(ahead.c - c.c, ahead.r - c.r);
  if (d.norm() < 1e-9) {
    // End-on: any direction; MeasureDrill rejects it by sin_view.
    d = Vec2(1, 0);
  }
  d.normalize();
  guess->centre = c;
  guess->dir_c = d.x();
  guess->dir_r = d.y();
  guess->pixels_per_metre = std::hypot(side.c - c.c, side.r - c.r) / step_m;
  const double cos_view = std::abs(view.dot(axis)) / distance;
  guess->sin_view = std::sqrt(std::max(0.0, 1.0 - cos_view * cos_view));
  return true;
}

namespace {

// One measurement; allow_oblique: the line through the white stripe and the bit may replace the
// chuck's. *tilt_rejected: rejected because the line disagrees with the stripe edges' tilt.
bool MeasureDrillOnce(const cv::Mat& grey, const Camera& camera, int camera_index,
                      const DrillParams& drill, const DrillImageGuess& guess,
                      const DrillMeasureOptions& options, bool allow_oblique,
                      const cv::Mat* mosaic,
                      DrillImageObservation* out, std::string* why, DrillMeasureStats* stats,
                      bool* tilt_rejected) {
  *tilt_rejected = false;
  if (grey.empty() || (grey.type() != CV_8UC1 && grey.type() != CV_32FC1)) {
    return Fail(why, "image must be CV_8UC1 or CV_32FC1");
  }
  const Sampler image(grey);
  const LensMap lens(camera);
  const double k = guess.pixels_per_metre;
  const double R = drill.bwb_radius_m * k;     // chuck radius in the image, px
  const double W = drill.stripe_width_m * k;   // stripe width seen square on, px
  if (!(k > 0) || R < options.min_radius_px) {
    std::ostringstream s;
    s << "chuck too small: radius " << R << " px < " << options.min_radius_px;
    return Fail(why, s.str());
  }
  if (guess.sin_view > 0 && guess.sin_view < options.min_sin_view) {
    std::ostringstream s;
    s << "seen end-on: sin(view) " << guess.sin_view << " < " << options.min_sin_view;
    return Fail(why, s.str());
  }
  Vec2 g(guess.centre.c, guess.centre.r), d(guess.dir_c, guess.dir_r);
  if (!(d.norm() > 1e-9)) return Fail(why, "guess direction is zero");
  d.normalize();
  const double reach = options.search_px + 1.5 * W + 2 * R + 4;
  if (g.x() < reach || g.y() < reach || g.x() > grey.cols - 1 - reach ||
      g.y() > grey.rows - 1 - reach) {
    return Fail(why, "chuck too close to the image border");
  }

  // ---- Coarse: the black-white-black pattern, a box filter over a grid around the guess.
  std::vector<double> f_list;
  if (guess.sin_view > 0) {
    f_list = {guess.sin_view};
  } else {
    f_list = {1.0, 0.75, 0.5};
  }
  const Vec2 n = Perp(d);
  double best = -1e9, best_s = 0, best_t = 0, best_f = f_list.front(), best_cos = 0;
  const double grid = std::max(1.0, 0.15 * R);
  const int ng = static_cast<int>(std::ceil(options.search_px / grid));
  std::vector<std::pair<double, double>> fc_list;  // (foreshortening, signed ellipse / R)
  for (double f : f_list) {
    const double c = std::sqrt(std::max(0.0, 1.0 - f * f));
    fc_list.push_back({f, c});
    if (c > 0.05) fc_list.push_back({f, -c});
  }
  for (const auto& [f, cv] : fc_list) {
    const double sw = f * W;
    // Narrow boxes: a 10 deg error of the guessed direction shifts their ends by 0.07 R.
    const double along[3] = {-0.25 * sw, 0.0, 0.25 * sw};
    const double across[5] = {-0.4 * R, -0.2 * R, 0.0, 0.2 * R, 0.4 * R};
    double bend[5];
    for (int i = 0; i < 5; ++i) {
      bend[i] = cv * R * (1.0 - std::sqrt(1.0 - (across[i] / R) * (across[i] / R)));
    }
    auto box = [&](const Vec2& c) {
      double sum = 0;
      for (double a : along) {
        for (int i = 0; i < 5; ++i) sum += image.Nearest(c + (a + bend[i]) * d + across[i] * n);
      }
      return sum / 15.0;
    };
    const double grid_along = std::min(1.0, 0.25 * sw);
    const int ng_along = static_cast<int>(std::ceil(options.search_px / grid_along));
    for (int i = -ng_along; i <= ng_along; ++i) {
      for (int j = -ng; j <= ng; ++j) {
        const Vec2 c = g + (i * grid_along) * d + (j * grid) * n;
        const double w = box(c), b1 = box(c - sw * d), b2 = box(c + sw * d);
        const double score = w - 0.5 * (b1 + b2) - std::abs(b1 - b2);
        if (score > best) {
          best = score, best_s = i * grid_along, best_t = j * grid, best_f = f, best_cos = cv;
        }
      }
    }
  }
  if (best < options.min_contrast_dn) {
    std::ostringstream s;
    s << "stripe pattern not found near the guess (contrast " << best << " < "
      << options.min_contrast_dn << ")";
    return Fail(why, s.str());
  }

  // ---- Fine: alternate the axis line (across-profiles) and the stripe edges (along-profiles).
  Vec2 p0 = lens.ToIdeal(g + best_s * d + best_t * n);
  Vec2 u = (lens.ToIdeal(g + best_s * d + best_t * n + d) - p0).normalized();
  double f = best_f;
  double R_img = R;
  std::vector<AxisPoint> points;
  EllipseFit edges12;
  // Lateral offsets of the along-profiles, in chuck radii: narrower in oblique views, where the
  // edges' ellipses bend by up to R |cos| and the stripes are narrow.
  std::vector<double> ln;
  auto set_lateral = [&](double cos_view) {
    const double extent =
        options.lateral_extent * std::min(1.0, 0.5 / std::max(std::abs(cos_view), 1e-3));
    ln.clear();
    for (int i = 0; i < options.num_lateral_profiles; ++i) {
      ln.push_back(extent * (2.0 * i / (options.num_lateral_profiles - 1) - 1.0));
    }
  };
  set_lateral(best_cos);
  Vec2 cd, ud;  // the chuck centre's distorted pixel and the along direction there
  double along_scale = 1.0;  // distorted px per ideal px along the axis at the chuck
  double contrast = 0.0;
  // The distorted pixel of p0 and the unit along direction there.
  auto chuck_frame = [&]() {
    Vec2 cd2;
    if (!lens.ToDistorted(p0, &cd) || !lens.ToDistorted(p0 + u, &cd2)) return false;
    along_scale = (cd2 - cd).norm();
    ud = (cd2 - cd) / along_scale;
    return true;
  };
  bool oblique_line = false;  // the line through the white stripe and the bit was taken
  for (int iter = 0; iter < options.iterations; ++iter) {
    const double search = iter == 0 ? 3.0 : 1.5;
    oblique_line = false;
    points.clear();
    auto frame_at = [&](double s, Profile* p) {
      const Vec2 q = p0 + s * u;
      Vec2 qd, qd2;
      if (!lens.ToDistorted(q, &qd) || !lens.ToDistorted(q + u, &qd2)) return false;
      p->side = (qd2 - qd).normalized();
      p->dir = Perp(p->side);
      p->base = qd;
      return true;
    };
    // The stripes' ellipse (gamma), once measured; before, the chuck's widths are loose.
    const double curve = edges12.ok ? edges12.gamma : best_cos * R;
    const double width_error = options.max_width_error;
    auto add_station = [&](double s, double radius, double band, DrillPart part,
                           double bend = 0.0, double station_search = -1.0) {
      Profile p;
      if (!frame_at(s, &p)) return;
      const SilhouetteFit fit = FitSilhouette(
          image, mosaic, p, radius, station_search > 0 ? station_search : search, band,
          part == DrillPart::kChuck ? width_error : options.max_width_error, bend);
      if (!fit.ok || fit.sigma_t0 > options.max_sample_sigma_px) return;
      // A part stands out from the background on both sides (texture makes fake cylinders).
      if (part != DrillPart::kChuck &&
          std::min(std::abs(fit.inside - fit.left), std::abs(fit.inside - fit.right)) <
              options.min_part_contrast_dn) {
        return;
      }
      AxisPoint a;
      a.pixel = p.base + fit.t0 * p.dir;
      a.ideal = lens.ToIdeal(a.pixel);
      a.sigma = std::max(fit.sigma_t0, 1e-3);
      a.part = part;
      a.half_width = fit.radius;
      a.sigma_half_width = std::max(fit.sigma_radius, 1e-3);
      points.push_back(a);
      if (part == DrillPart::kChuck) R_img = fit.radius;
    };
    const double sw = f * W;
    const double band_chuck = std::min(1.0, 0.25 * sw);
    int num_chuck = 0;
    // The white stripe's profile follows its ellipse. The black stripes' silhouettes border the
    // body's face and the chuck's cap, and the handle is not symmetric: they only set the first
    // direction.
    for (double s : {-sw, 0.0, sw}) {
      const size_t before = points.size();
      add_station(s, R, band_chuck, DrillPart::kChuck, s == 0.0 ? curve : 0.0);
      if (points.size() > before) {
        ++num_chuck;
        if (s != 0.0) {
          points.back().sigma *= options.black_stripe_deweight;
          points.back().output = false;
        }
      }
    }
    if (num_chuck < 1) return Fail(why, "chuck silhouette not found (occluded?)");
    if (iter > 0) {
      const double nose_mid = f * k * (1.5 * drill.stripe_width_m + 0.5 * drill.nose_length_m);
      add_station(nose_mid, 0.7 * R, std::min(1.0, 0.2 * f * k * drill.nose_length_m),
                  DrillPart::kNose);
      const double bit_from = 1.5 * drill.stripe_width_m + drill.nose_length_m + 0.015;
      const double bit_to = drill.bit_length_m - 0.03 - 0.015;
      const double bit_r = drill.bit_radius_m * k;
      if (bit_to > bit_from && bit_r >= 1.5) {
        // First round on the bit: walk out from the chuck, each station predicted by the line
        // through the samples so far, the search growing with the distance from the last one
        // (the chuck's direction alone is good to a degree or two in oblique views).
        double s_last = 0.0;
        for (int i = 0; i < options.num_bit_profiles; ++i) {
          const double sm = bit_from + (bit_to - bit_from) * (i + 0.5) / options.num_bit_profiles;
          const double s_px = f * k * sm;
          if (iter > 1) {
            add_station(s_px, bit_r, 1.0, DrillPart::kBit);
            continue;
          }
          const size_t before = points.size();
          add_station(s_px, bit_r, 1.0, DrillPart::kBit, 0.0,
                      std::min(8.0, 1.5 + options.walk_search_per_px * (s_px - s_last)));
          if (points.size() == before) continue;
          s_last = s_px;
          std::vector<AxisPoint> walk = points;
          for (AxisPoint& a : walk) a.weight = 1.0;
          Vec2 m, uw = u;
          double rms_w;
          if (walk.size() >= 2 && FitLine(&walk, &m, &uw, &rms_w)) {
            u = uw;
            p0 = m + (p0 - m).dot(u) * u;
          }
        }
      }
    }
    // The chuck and the nose anchor the line; a bit sample more than max_bit_offset_px off
    // their line is something else (the background, an occluder); then all together.
    Vec2 m;
    double rms = 0;
    int num_anchor = 0;
    for (AxisPoint& a : points) {
      a.weight = a.part == DrillPart::kBit ? 0.0 : 1.0;
      num_anchor += a.part != DrillPart::kBit;
    }
    if (num_anchor < 2) {
      // Only the white stripe's centre: the previous direction through it.
      m = points.front().ideal;
    } else if (!FitLine(&points, &m, &u, &rms)) {
      return Fail(why, "axis line fit failed");
    }
    {
      const Vec2 nline = Perp(u);
      for (AxisPoint& a : points) {
        a.weight = a.part != DrillPart::kBit ||
                           std::abs(nline.dot(a.ideal - m)) < options.max_bit_offset_px
                       ? 1.0
                       : 0.0;
      }
    }
    // In oblique views from the bit's side the black stripes' silhouettes (next to the body's
    // face and the chuck's cap) tilt the chuck's line by a degree or more, and the bit samples,
    // 100+ px out, miss it: then the line through the white stripe and the bit, robustly, when
    // it keeps more of the bit and the white stripe stays on it.
    int bit_total = 0, bit_kept = 0;
    for (const AxisPoint& a : points) {
      bit_total += a.part == DrillPart::kBit;
      bit_kept += a.part == DrillPart::kBit && a.weight > 0;
    }
    if (allow_oblique && bit_total >= 3 && 2 * bit_kept < bit_total) {
      std::vector<AxisPoint> alt = points;
      for (AxisPoint& a : alt) a.weight = a.output ? 1.0 : 0.0;
      Vec2 m2, u2 = u;
      double rms2 = 0;
      if (FitLine(&alt, &m2, &u2, &rms2)) {
        int alt_kept = 0;
        bool white_on_line = true;
        const Vec2 n2 = Perp(u2);
        for (const AxisPoint& a : alt) {
          alt_kept += a.part == DrillPart::kBit && a.weight > 0;
          if (a.part == DrillPart::kChuck && a.output &&
              (a.weight <= 0 || std::abs(n2.dot(a.ideal - m2)) > options.max_line_residual_px)) {
            white_on_line = false;
          }
        }
        if (white_on_line && alt_kept > bit_kept) {
          for (AxisPoint& a : alt) {
            // The black stripes only steer the line; keep them out of it here.
            if (!a.output) a.weight = 0.0;
          }
          points = alt;
          oblique_line = true;
        }
      }
    }
    if (points.size() > 1 && !FitLine(&points, &m, &u, &rms)) {
      return Fail(why, "axis line fit failed");
    }
    p0 = m + (p0 - m).dot(u) * u;
    if (stats) stats->line_rms_px = rms;

    // Along-profiles at the chuck centre.
    if (!chuck_frame()) return Fail(why, "chuck centre outside the distortion domain");
    const Vec2 nd = Perp(ud);
    const double half = 0.45 * sw;
    std::vector<std::vector<double>> x(2, std::vector<double>(ln.size(), 0.0));
    std::vector<std::vector<bool>> ok(2, std::vector<bool>(ln.size(), false));
    double sum_contrast = 0;
    int num_contrast = 0;
    for (size_t i = 0; i < ln.size(); ++i) {
      Profile p;
      p.base = cd + ln[i] * R_img * nd;
      p.dir = ud;
      p.side = nd;
      const double xs[2] = {-0.5 * sw, 0.5 * sw};
      const int polarity[2] = {+1, -1};
      for (int j = 0; j < 2; ++j) {
        const double sag = 1 - std::sqrt(1 - ln[i] * ln[i]);
        const double shift =
            edges12.ok ? edges12.gamma * sag + edges12.beta * ln[i] : best_cos * R * sag;
        const double xg = edges12.ok ? edges12.e0[j] + shift : xs[j];
        const EdgeFit e = FitEdge(image, p, xg, half, half, polarity[j], options.min_contrast_dn);
        if (!e.ok) continue;
        x[j][i] = e.x;
        ok[j][i] = true;
        sum_contrast += std::abs(e.contrast);
        ++num_contrast;
      }
    }
    const EllipseFit fit = FitEllipse(x, ok, ln, options.edge_sigma_floor_px);
    if (!fit.ok) return Fail(why, "white stripe edges not found (occluded or low contrast)");
    contrast = sum_contrast / num_contrast;
    // Re-centre on the white stripe: its edges are symmetric about the centre to first order.
    const double centre_shift = 0.5 * (fit.e0[0] + fit.e0[1]);
    const double width = fit.e0[1] - fit.e0[0];
    if (!(width > 0)) return Fail(why, "white stripe edges in the wrong order");
    f = width / W;
    if (f * W < options.min_stripe_px) {
      std::ostringstream s;
      s << "stripes too narrow: " << f * W << " px (end-on or far)";
      return Fail(why, s.str());
    }
    if (f < options.min_sin_view) {
      std::ostringstream s;
      s << "seen end-on: stripe foreshortening " << f << " < " << options.min_sin_view;
      return Fail(why, s.str());
    }
    if (f > 1.3) return Fail(why, "white stripe wider than the chuck allows (not the drill?)");
    if (fit.rms > options.max_edge_rms_px) {
      std::ostringstream s;
      s << "white stripe edges not on their ellipses (rms " << fit.rms << " px; occluded?)";
      return Fail(why, s.str());
    }
    // The stripe's foreshortening (sin) and its ellipse (cos) must describe one view angle.
    const double c_view = fit.gamma / R_img;
    if (std::abs(f * f + c_view * c_view - 1.0) > options.max_view_inconsistency) {
      std::ostringstream s;
      s << "stripe width (sin " << f << ") and curvature (cos " << c_view
        << ") disagree (occluded?)";
      return Fail(why, s.str());
    }
    p0 += (centre_shift / along_scale) * u;
    edges12 = fit;
    set_lateral(c_view);
    // In the new frame the edges sit at -+ width / 2.
    edges12.e0[0] -= centre_shift;
    edges12.e0[1] -= centre_shift;
  }
  // Final frame at the re-centred chuck.
  if (!chuck_frame()) return Fail(why, "chuck centre outside the distortion domain");
  // Check the chuck samples against the line; drop any sample the robust fit kept that is
  // still far from it.
  {
    const Vec2 nline = Perp(u);
    int rejected = 0;
    for (AxisPoint& a : points) {
      const double r = std::abs(nline.dot(a.ideal - p0));
      if (a.part != DrillPart::kChuck && r > options.max_bit_offset_px) {
        a.weight = 0;
      }
      if (a.weight <= 0) ++rejected;
      if (a.part == DrillPart::kChuck && a.output &&
          std::abs(nline.dot(a.ideal - p0)) > options.max_line_residual_px) {
        return Fail(why, "chuck silhouettes not on one line (occluded?)");
      }
    }
    if (stats) stats->num_axis_rejected = rejected;
  }
  if (contrast < options.min_contrast_dn) return Fail(why, "low contrast");
  // The line's direction against the stripe edges' tilt (ExpectedEdgeSlope): a line through
  // something else than the drill's axis turns the edges' tangents away from its normal's image.
  double tilt = 0.0, tilt_sigma = 0.0;
  {
    double expected = 0.0;
    if (ExpectedEdgeSlope(camera, lens, p0, u, cd, ud, &expected)) {
      const double measured = edges12.beta / R_img;
      tilt = std::atan(measured) - std::atan(expected);
      tilt_sigma = std::hypot(edges12.sigma_beta / R_img, options.edge_tilt_model_sigma_rad);
      if (stats) stats->oblique_line = oblique_line;
      if (std::abs(tilt) > options.max_edge_tilt_sigma * tilt_sigma) {
        *tilt_rejected = true;
        std::ostringstream s;
        s << "axis line " << tilt * 180.0 / M_PI << " deg off the stripe edges' tilt (sigma "
          << tilt_sigma * 180.0 / M_PI << " deg): not the drill's axis?";
        return Fail(why, s.str());
      }
    }
  }

  // Edges 0 and 3 with the white stripe's ellipse (beta, gamma fixed).
  const double sw = f * W;
  const double view_cos = edges12.gamma / R_img;
  const Vec2 nd = Perp(ud);
  struct Outer {
    int edge;
    double x_guess;
    int polarity;
    bool use;
  };
  const bool sure = std::abs(edges12.gamma) > 3 * edges12.sigma_gamma;
  std::vector<Outer> outer = {
      {0, edges12.e0[0] - sw, -1, sure && view_cos > options.min_view_cos},
      {3, edges12.e0[1] + sw, +1, sure && view_cos < -options.min_view_cos}};
  std::vector<std::pair<int, double>> outer_e0;  // edge, e0
  std::vector<double> outer_sigma;
  for (const Outer& o : outer) {
    if (!o.use) continue;
    std::vector<double> xs;
    std::vector<double> resid;
    for (size_t i = 0; i < ln.size(); ++i) {
      Profile p;
      p.base = cd + ln[i] * R_img * nd;
      p.dir = ud;
      p.side = nd;
      const double shape =
          edges12.beta * ln[i] + edges12.gamma * (1 - std::sqrt(1 - ln[i] * ln[i]));
      // The inner side is the black stripe; the outer one (body face or nose) may be short.
      // Edge 0: beyond it lies the body's front face, a sliver (body_radius - r) |cos| wide in
      // the image, then the body's side, shaded differently: the plateau must be on the face.
      const double face_px =
          (drill.body_radius_m - drill.bwb_radius_m) * k * std::abs(view_cos);
      const double inner = 0.45 * sw;
      const double outer_len = o.edge == 0 ? std::min(face_px - 0.6, 2.5) : std::min(inner, 2.5);
      if (outer_len < 1.2) break;
      const double before = o.edge == 0 ? outer_len : inner;
      const double after = o.edge == 0 ? inner : outer_len;
      const EdgeFit e = FitEdge(image, p, o.x_guess + shape, before, after, o.polarity,
                                options.min_contrast_dn);
      if (!e.ok) continue;
      xs.push_back(e.x - shape);
    }
    if (static_cast<int>(xs.size()) < 3) continue;
    double mean = 0;
    for (double v : xs) mean += v;
    mean /= xs.size();
    double ss = 0;
    for (double v : xs) ss += (v - mean) * (v - mean);
    const double prior = 4.0, floor = options.edge_sigma_floor_px;
    const double s2 = (ss + prior * floor * floor) / (xs.size() - 1 + prior);
    // The stripe widths must agree with the white stripe's (foreshortening varies by a few %).
    const double width = o.edge == 0 ? edges12.e0[0] - mean : mean - edges12.e0[1];
    if (std::abs(width / sw - 1.0) > options.max_stripe_ratio_error) {
      std::ostringstream s;
      s << "stripe " << (o.edge == 0 ? "body/black" : "black/nose") << " width " << width
        << " px vs white " << sw << " px (occluded?)";
      return Fail(why, s.str());
    }
    outer_e0.push_back({o.edge, mean});
    outer_sigma.push_back(std::sqrt(s2 / xs.size()));
  }

  // ---- Output.
  DrillImageObservation obs;
  obs.camera = camera_index;
  for (const AxisPoint& a : points) {
    if (a.weight <= 0 || !a.output) continue;
    DrillAxisSample s;
    s.pixel = {a.pixel.x(), a.pixel.y()};
    s.sigma_px = std::max(options.axis_sigma_floor_px, options.axis_sigma_scale * a.sigma);
    s.part = a.part;
    // Only the chuck's (the white stripe's): the nose's and the bit's are biased (see
    // DrillMeasureOptions::output_widths).
    if (options.output_widths && a.part == DrillPart::kChuck) {
      s.half_width_px = a.half_width;
      s.half_width_sigma_px = std::max(options.width_sigma_floor_px,
                                       options.width_sigma_scale * a.sigma_half_width);
      s.radius_m = drill.bwb_radius_m;
    }
    obs.axis.push_back(s);
  }
  if (static_cast<int>(obs.axis.size()) < options.min_axis_samples) {
    std::ostringstream s;
    s << "only " << obs.axis.size() << " axis samples (bit hidden or outside the image?)";
    return Fail(why, s.str());
  }
  auto edge_pixel = [&](double e_distorted, PixelPoint* px) {
    Vec2 q;
    if (!lens.ToDistorted(p0 + (e_distorted / along_scale) * u, &q)) return false;
    *px = {q.x(), q.y()};
    return true;
  };
  auto add_edge = [&](int edge, double e, double sigma) {
    DrillEdgeSample s;
    s.edge = edge;
    if (!edge_pixel(e, &s.pixel)) return;
    s.sigma_px = std::max(options.edge_sigma_floor_px, options.edge_sigma_scale * sigma);
    // On a BayerRG8 frame the edges are measured on the demosaiced grey: a larger scatter than
    // their fits' residuals show (DrillMeasureOptions::bayer_edge_sigma_factor).
    if (mosaic != nullptr) s.sigma_px *= options.bayer_edge_sigma_factor;
    s.across_sigma_px = options.edge_across_sigma_px;
    obs.edges.push_back(s);
  };
  for (size_t i = 0; i < outer_e0.size(); ++i) {
    if (outer_e0[i].first == 0) add_edge(0, outer_e0[i].second, outer_sigma[i]);
  }
  add_edge(1, edges12.e0[0], edges12.sigma_e0[0]);
  add_edge(2, edges12.e0[1], edges12.sigma_e0[1]);
  for (size_t i = 0; i < outer_e0.size(); ++i) {
    if (outer_e0[i].first == 3) add_edge(3, outer_e0[i].second, outer_sigma[i]);
  }
  obs.axis_dc = ud.x();
  obs.axis_dr = ud.y();
  if (stats) {
    stats->oblique_line = oblique_line;
    stats->edge_tilt_rad = tilt;
    stats->edge_tilt_sigma_rad = tilt_sigma;
    stats->view_cos = view_cos;
    stats->sin_view = f;
    stats->contrast_dn = contrast;
    stats->chuck = {cd.x(), cd.y()};
  }
  *out = std::move(obs);
  if (why) why->clear();
  return true;
}

}  // namespace

bool MeasureDrill(const cv::Mat& grey, const Camera& camera, int camera_index,
                  const DrillParams& drill, const DrillImageGuess& guess,
                  const DrillMeasureOptions& options, DrillImageObservation* out,
                  std::string* why, DrillMeasureStats* stats, const cv::Mat* bayer_mosaic) {
  std::string error;
  if (!options.Check(&error)) return Fail(why, error);
  if (bayer_mosaic != nullptr &&
      (bayer_mosaic->type() != CV_8UC1 || bayer_mosaic->size() != grey.size())) {
    return Fail(why, "the Bayer mosaic must be CV_8UC1 of the grey image's size");
  }
  bool tilt_rejected = false;
  DrillMeasureStats local;
  DrillMeasureStats* st = stats ? stats : &local;
  if (MeasureDrillOnce(grey, camera, camera_index, drill, guess, options, true, bayer_mosaic, out,
                       why, st, &tilt_rejected)) {
    return true;
  }
  // The line through the white stripe and the bit went through something else (on room1022
  // frame 578 CAM2 it turned the 3D axis by 6.6 deg): the chuck's line instead, checked again.
  if (!tilt_rejected || !st->oblique_line) return false;
  const std::string first = why ? *why : "";
  if (MeasureDrillOnce(grey, camera, camera_index, drill, guess, options, false, bayer_mosaic, out,
                       why, st, &tilt_rejected)) {
    return true;
  }
  if (why) *why = first + "; without the oblique line: " + *why;
  return false;
}

}  // namespace collinear
