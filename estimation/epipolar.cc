#include "estimation/epipolar.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include "estimation/errors.h"
#include "estimation/skew.h"

namespace collinear {

bool EpipolarOptions::Check(std::string* error) const {
  std::ostringstream why;
  if (!(near_m > 0.0) || !std::isfinite(near_m)) {
    why << "near_m must be positive and finite (is " << near_m << ")";
  } else if (!(far_m > near_m)) {
    why << "far_m must be greater than near_m (is " << far_m << ")";
  } else if (initial_samples < 2) {
    why << "initial_samples must be at least 2 (is " << initial_samples << ")";
  } else if (!(max_segment_px > 0.0) || !std::isfinite(max_segment_px)) {
    why << "max_segment_px must be positive and finite (is " << max_segment_px << ")";
  } else if (!(refine_margin_px >= 0.0)) {
    why << "refine_margin_px must be non-negative (is " << refine_margin_px << ")";
  } else if (max_samples < initial_samples) {
    why << "max_samples must be at least initial_samples (is " << max_samples << ")";
  }
  if (why.str().empty()) return true;
  if (error != nullptr) *error = why.str();
  return false;
}

int EpipolarCurve::num_samples() const {
  int n = 0;
  for (const auto& piece : pieces) n += static_cast<int>(piece.size());
  return n;
}

Eigen::Vector3d PointOnRay(const Camera& a, const PixelPoint& pixel, double range_m) {
  return a.center() + range_m * a.RayDirection(pixel);
}

namespace {

// One sample of the ray, parametrised by inverse range (0 = at infinity).
struct RaySample {
  double inv_range = 0.0;  // 1/m
  bool ok = false;         // projects into B
  PixelPoint pixel;
  double q = 0.0;  // q of dir + base * inv_range
};

// Projects the point at 1/inv_range along the ray: M_b (C_a + d / inv - C_b), scaled by inv > 0
// (or the direction alone at infinity) so that infinity needs no special case.
RaySample Sample(const Camera& b,
                 const Eigen::Vector3d& base_in_b,
                 const Eigen::Vector3d& dir_in_b,
                 double inv_range) {
  RaySample s;
  s.inv_range = inv_range;
  PhotoPoint photo;
  const Eigen::Vector3d rsq = base_in_b * inv_range + dir_in_b;
  s.q = rsq.z();
  s.ok = b.ProjectPhotoFrameToPhoto(rsq, &photo) == ProjectionStatus::kOk;
  if (s.ok) s.pixel = b.PhotoToPixel(photo);
  return s;
}

double PixelDistance(const PixelPoint& p, const PixelPoint& q) {
  return std::hypot(p.c - q.c, p.r - q.r);
}

void RequireImageGeometry(const Camera& camera, const char* what) {
  if (!camera.has_image_geometry()) {
    throw GeometryError(std::string(what) + ": camera " + camera.name() +
                        " has no image_size/pixel_size_mm, so it has no pixels");
  }
}

}  // namespace

namespace {

// The interval of inverse range [u_lo, u_hi] within [u_min, u_max] where the ray can project
// into B at all: in front of B (q < 0) and with its ideal photo point inside the image of B's
// distortion domain, f^2 (r^2 + s^2) <= R^2 q^2 with R^2 = max_ideal_rr_mm2. Along the ray,
// (r, s, q) ~ dir + u base (u = 1/range > 0), so q is linear and the cone test quadratic in u;
// the cone is convex, so its intersection with the ray is one interval. False when empty.
bool ProjectableInterval(const Camera& b,
                         const Eigen::Vector3d& base,
                         const Eigen::Vector3d& dir,
                         double u_min,
                         double u_max,
                         double* u_lo,
                         double* u_hi) {
  const double f2 = b.iop().f() * b.iop().f();
  const double r2 = b.max_ideal_rr_mm2();
  const double qa = dir.z(), qb = base.z();
  const double a = f2 * (base.x() * base.x() + base.y() * base.y()) - r2 * qb * qb;
  const double bb = 2.0 * (f2 * (base.x() * dir.x() + base.y() * dir.y()) - r2 * qa * qb);
  const double c = f2 * (dir.x() * dir.x() + dir.y() * dir.y()) - r2 * qa * qa;
  std::vector<double> cuts = {u_min, u_max};
  if (qb != 0.0) cuts.push_back(-qa / qb);
  if (a != 0.0) {
    const double disc = bb * bb - 4.0 * a * c;
    if (disc >= 0.0) {
      const double sq = std::sqrt(disc);
      cuts.push_back((-bb - sq) / (2.0 * a));
      cuts.push_back((-bb + sq) / (2.0 * a));
    }
  } else if (bb != 0.0) {
    cuts.push_back(-c / bb);
  }
  std::sort(cuts.begin(), cuts.end());
  const auto inside = [&](double u) {
    const double q = qa + u * qb;
    return q < 0.0 && (a * u + bb) * u + c <= 0.0;
  };
  bool found = false;
  for (size_t i = 0; i + 1 < cuts.size(); ++i) {
    const double lo = std::max(cuts[i], u_min), hi = std::min(cuts[i + 1], u_max);
    if (!(hi > lo) || !inside(0.5 * (lo + hi))) continue;
    if (!found) {
      *u_lo = lo;
      found = true;
    }
    *u_hi = hi;
  }
  return found;
}

// True when the axis-aligned box of the segment overlaps the image grown by margin_px.
bool NearImage(const Camera& b, const PixelPoint& p, const PixelPoint& q, double margin_px) {
  return std::max(p.c, q.c) >= -0.5 - margin_px &&
         std::min(p.c, q.c) <= b.image_size().cols - 0.5 + margin_px &&
         std::max(p.r, q.r) >= -0.5 - margin_px &&
         std::min(p.r, q.r) <= b.image_size().rows - 0.5 + margin_px;
}

}  // namespace

EpipolarCurve ComputeEpipolarCurve(const Camera& a,
                                   const PixelPoint& pixel_a,
                                   const Camera& b,
                                   const EpipolarOptions& options) {
  std::string error;
  if (!options.Check(&error)) throw InputError("", 0, "epipolar options", error);
  RequireImageGeometry(a, "epipolar curve");
  RequireImageGeometry(b, "epipolar curve");
  const Eigen::Vector3d base_in_b = b.rotation() * (a.center() - b.center());
  const Eigen::Vector3d dir_in_b = b.rotation() * a.RayDirection(pixel_a);
  const double inv_near = 1.0 / options.near_m;
  const double inv_far = std::isfinite(options.far_m) ? 1.0 / options.far_m : 0.0;
  double u_lo = 0.0, u_hi = 0.0;
  if (!ProjectableInterval(b, base_in_b, dir_in_b, inv_far, inv_near, &u_lo, &u_hi)) return {};

  // Uniform in inverse range over the projectable stretch, which is close to uniform along the
  // curve in B.
  std::vector<RaySample> samples;
  for (int i = 0; i < options.initial_samples; ++i) {
    const double t = static_cast<double>(i) / (options.initial_samples - 1);
    samples.push_back(Sample(b, base_in_b, dir_in_b, u_lo + t * (u_hi - u_lo)));
  }
  // Refine: halve every interval whose ends are too far apart in B (where it can be near B's
  // image), and every interval between a projecting and a non-projecting sample (to find where
  // the curve starts or stops), until nothing changes or the budget is spent.
  const double min_interval = 1e-9 * (inv_near - inv_far);
  bool changed = true;
  while (changed && static_cast<int>(samples.size()) < options.max_samples) {
    changed = false;
    std::vector<RaySample> next;
    next.reserve(2 * samples.size());
    for (size_t i = 0; i + 1 < samples.size(); ++i) {
      const RaySample& s0 = samples[i];
      const RaySample& s1 = samples[i + 1];
      next.push_back(s0);
      const bool split =
          std::abs(s1.inv_range - s0.inv_range) > min_interval &&
          ((s0.ok && s1.ok && PixelDistance(s0.pixel, s1.pixel) > options.max_segment_px &&
            NearImage(b, s0.pixel, s1.pixel, options.refine_margin_px)) ||
           (s0.ok != s1.ok));
      if (split && static_cast<int>(samples.size() + next.size()) < 2 * options.max_samples) {
        next.push_back(Sample(b, base_in_b, dir_in_b, 0.5 * (s0.inv_range + s1.inv_range)));
        changed = true;
      }
    }
    next.push_back(samples.back());
    samples.swap(next);
  }

  // Polylines by increasing range, i.e. decreasing inverse range.
  EpipolarCurve curve;
  std::vector<EpipolarSample> piece;
  for (auto it = samples.rbegin(); it != samples.rend(); ++it) {
    if (it->ok) {
      const double range =
          it->inv_range > 0.0 ? 1.0 / it->inv_range : std::numeric_limits<double>::infinity();
      piece.push_back({range, it->pixel, it->q});
    } else if (!piece.empty()) {
      curve.pieces.push_back(std::move(piece));
      piece.clear();
    }
  }
  if (!piece.empty()) curve.pieces.push_back(std::move(piece));
  return curve;
}

bool RayRangeInVolume(const Camera& a,
                      const PixelPoint& pixel_a,
                      const WorkingVolume& volume,
                      double* near_m,
                      double* far_m) {
  const Eigen::Vector3d o = a.center();
  const Eigen::Vector3d d = a.RayDirection(pixel_a);
  double t0 = 0.0, t1 = std::numeric_limits<double>::infinity();
  for (int k = 0; k < 3; ++k) {
    if (d[k] == 0.0) {
      if (o[k] < volume.min[k] || o[k] > volume.max[k]) return false;
      continue;
    }
    double ta = (volume.min[k] - o[k]) / d[k];
    double tb = (volume.max[k] - o[k]) / d[k];
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
  }
  if (!(t0 <= t1) || !std::isfinite(t1)) return false;
  *near_m = t0;
  *far_m = t1;
  return true;
}

EpipolarCurve VerticalLineLocus(const Camera& a,
                                const PixelPoint& pixel_a,
                                const Camera& b,
                                double near_m,
                                double far_m,
                                const EpipolarOptions& options) {
  EpipolarOptions o = options;
  o.near_m = near_m;
  o.far_m = far_m;
  return ComputeEpipolarCurve(a, pixel_a, b, o);
}

EpipolarCurve VerticalLineLocus(const Camera& a,
                                const PixelPoint& pixel_a,
                                const Camera& b,
                                const WorkingVolume& volume,
                                const EpipolarOptions& options) {
  double near_m = 0.0, far_m = 0.0;
  if (!RayRangeInVolume(a, pixel_a, volume, &near_m, &far_m)) return {};
  // A ray starting inside the volume: begin just off the perspective centre.
  near_m = std::max(near_m, 1e-3);
  if (!(far_m > near_m)) return {};
  return VerticalLineLocus(a, pixel_a, b, near_m, far_m, options);
}

EpipolarDistance DistanceToCurve(const EpipolarCurve& curve, const PixelPoint& pixel_b) {
  EpipolarDistance best;
  best.distance_px = std::numeric_limits<double>::infinity();
  const Eigen::Vector2d p(pixel_b.c, pixel_b.r);
  for (const auto& piece : curve.pieces) {
    for (size_t i = 0; i < piece.size(); ++i) {
      const Eigen::Vector2d p0(piece[i].pixel.c, piece[i].pixel.r);
      double t = 0.0;
      Eigen::Vector2d closest = p0;
      if (i + 1 < piece.size()) {
        const Eigen::Vector2d p1(piece[i + 1].pixel.c, piece[i + 1].pixel.r);
        const Eigen::Vector2d seg = p1 - p0;
        const double len2 = seg.squaredNorm();
        t = len2 > 0.0 ? std::clamp((p - p0).dot(seg) / len2, 0.0, 1.0) : 0.0;
        closest = p0 + t * seg;
      }
      const double dist = (p - closest).norm();
      if (dist < best.distance_px) {
        best.valid = true;
        best.distance_px = dist;
        best.closest = {closest.x(), closest.y()};
        // Perspective-correct interpolation of the inverse range u: (r, s, q) is linear in u and
        // the image a projection of it, so u/q and 1/q are linear along the image segment.
        const double inv0 = 1.0 / piece[i].range_m;
        const double q0 = piece[i].q_weight;
        const double inv1 = i + 1 < piece.size() ? 1.0 / piece[i + 1].range_m : inv0;
        const double q1 = i + 1 < piece.size() ? piece[i + 1].q_weight : q0;
        const double inv = ((1.0 - t) * inv0 / q0 + t * inv1 / q1) / ((1.0 - t) / q0 + t / q1);
        best.range_m = inv > 0.0 ? 1.0 / inv : std::numeric_limits<double>::infinity();
      }
    }
  }
  if (!best.valid) best.distance_px = 0.0;
  return best;
}

namespace {
// Homogeneous ideal photo (x, y, 1) -> photo-frame ray direction (x - xo, y - yo, -f).
Eigen::Matrix3d PhotoToRay(const Camera& c) {
  Eigen::Matrix3d k;
  k << 1, 0, -c.iop().xo(), 0, 1, -c.iop().yo(), 0, 0, -c.iop().f();
  return k;
}

// Homogeneous pixel (c, r, 1) -> homogeneous photo (x, y, 1), Eq. 2.14.
Eigen::Matrix3d PixelToPhotoMatrix(const Camera& c) {
  const double ps = c.pixel_size_mm();
  Eigen::Matrix3d p;
  p << ps, 0, -0.5 * c.image_size().cols * ps, 0, -ps, 0.5 * c.image_size().rows * ps, 0, 0, 1;
  return p;
}
}  // namespace

Eigen::Matrix3d EssentialMatrix(const Camera& a, const Camera& b) {
  // d_b . ((C_b - C_a) x d_a) = 0 for the world directions d = M^T v of the two rays.
  return b.rotation() * Skew(b.center() - a.center()) * a.rotation().transpose();
}

Eigen::Matrix3d FundamentalMatrixPhoto(const Camera& a, const Camera& b) {
  return PhotoToRay(b).transpose() * EssentialMatrix(a, b) * PhotoToRay(a);
}

Eigen::Matrix3d FundamentalMatrix(const Camera& a, const Camera& b) {
  RequireImageGeometry(a, "fundamental matrix");
  RequireImageGeometry(b, "fundamental matrix");
  return PixelToPhotoMatrix(b).transpose() * FundamentalMatrixPhoto(a, b) * PixelToPhotoMatrix(a);
}

double EpipolarLineDistance(const Eigen::Matrix3d& f,
                            const Eigen::Vector2d& point_a,
                            const Eigen::Vector2d& point_b) {
  const Eigen::Vector3d line = f * Eigen::Vector3d(point_a.x(), point_a.y(), 1.0);
  return std::abs(line.dot(Eigen::Vector3d(point_b.x(), point_b.y(), 1.0))) / line.head<2>().norm();
}

}  // namespace collinear
