#include "frontend/renderer.h"

#include <algorithm>
#include <atomic>
#include <functional>
#include <cmath>
#include <limits>
#include <random>
#include <thread>

#include "estimation/errors.h"

namespace collinear {
namespace {

constexpr int kTile = 16;                 // tile size of the candidate lists, pixels
constexpr int kRegionsPerPrim = 64;       // region id = prim * 64 + band/ring/face/square
constexpr double kEps = 1e-9;             // self-intersection guard along a ray, m
constexpr int kNoiseTableBits = 20;

using Vec3 = Eigen::Vector3d;
using Vec3f = Eigen::Vector3f;

// ---------------------------------------------------------------- procedural texture
inline uint32_t HashInt(int x, int y, int z, uint32_t seed) {
  uint32_t h = static_cast<uint32_t>(x) * 73856093u ^ static_cast<uint32_t>(y) * 19349663u ^
               static_cast<uint32_t>(z) * 83492791u ^ seed * 2654435761u;
  h ^= h >> 13;
  h *= 0x5bd1e995u;
  h ^= h >> 15;
  return h;
}

inline double Lattice(int x, int y, int z, uint32_t seed) {
  return (HashInt(x, y, z, seed) & 0xffffff) * (1.0 / 16777215.0);
}

// Smooth value noise in [0, 1], deterministic in the point.
double ValueNoise(const Vec3& p, uint32_t seed) {
  const double fx = std::floor(p.x()), fy = std::floor(p.y()), fz = std::floor(p.z());
  const int ix = static_cast<int>(fx), iy = static_cast<int>(fy), iz = static_cast<int>(fz);
  double ux = p.x() - fx, uy = p.y() - fy, uz = p.z() - fz;
  ux = ux * ux * (3 - 2 * ux);
  uy = uy * uy * (3 - 2 * uy);
  uz = uz * uz * (3 - 2 * uz);
  double v[2][2][2];
  for (int a = 0; a < 2; ++a)
    for (int b = 0; b < 2; ++b)
      for (int c = 0; c < 2; ++c) v[a][b][c] = Lattice(ix + a, iy + b, iz + c, seed);
  auto lerp = [](double a, double b, double t) { return a + t * (b - a); };
  const double x00 = lerp(v[0][0][0], v[1][0][0], ux), x10 = lerp(v[0][1][0], v[1][1][0], ux);
  const double x01 = lerp(v[0][0][1], v[1][0][1], ux), x11 = lerp(v[0][1][1], v[1][1][1], ux);
  return lerp(lerp(x00, x10, uy), lerp(x01, x11, uy), uz);
}

Vec3 Albedo(const Material& m, const Vec3& world, uint32_t seed) {
  if (m.texture == TextureKind::kSolid || m.texture_contrast <= 0.0) return m.albedo;
  const Vec3 q = world / m.texture_scale_m;
  const double n = 0.6 * ValueNoise(q, seed) + 0.4 * ValueNoise(2.7 * q + Vec3(17, 5, 3), seed);
  const double f = 1.0 + m.texture_contrast * (2.0 * n - 1.0);
  return (m.albedo * f).cwiseMax(0.0).cwiseMin(1.0);
}

// Sub-sample (a, b) of n x n in pixel (x, y): stratified with a deterministic jitter per pixel
// and stratum, so that the coverage errors of neighbouring edge pixels do not correlate (a regular
// grid quantises a straight edge identically along its length and biases its position).
inline PixelPoint SubSample(int x, int y, int a, int b, int n) {
  const uint32_t h = HashInt(x, y, a * 16 + b, 0x9e3779b9u);
  const double ja = (h & 0xffff) * (1.0 / 65536.0), jb = (h >> 16) * (1.0 / 65536.0);
  return PixelPoint{x - 0.5 + (a + ja) / n, y - 0.5 + (b + jb) / n};
}

// ---------------------------------------------------------------- primitives
struct Prim {
  Shape shape;
  Eigen::Matrix3d rt;  // world -> local (transpose of the shape frame)
  Vec3 sphere_center;  // bounding sphere, m
  double sphere_radius = 0.0;
  uint32_t seed = 0;   // texture seed (from the name)
  bool dynamic = false;
};

struct Hit {
  double t = std::numeric_limits<double>::infinity();
  int prim = -1;
  int region = -1;  // band / ring / face / square
  Vec3 local;       // hit point in the shape frame
  Vec3 normal_local;
};

Prim MakePrim(const Shape& s, bool dynamic) {
  Prim p;
  p.shape = s;
  p.rt = s.frame.transpose();
  p.dynamic = dynamic;
  const Vec3 z = s.frame.col(2);
  switch (s.kind) {
    case ShapeKind::kBox:
      p.sphere_center = s.origin;
      p.sphere_radius = s.size.norm();
      break;
    case ShapeKind::kCylinder:
      p.sphere_center = s.origin + 0.5 * s.size.z() * z;
      p.sphere_radius = std::hypot(s.size.x(), 0.5 * s.size.z());
      break;
    case ShapeKind::kCone:
      p.sphere_center = s.origin + 0.5 * s.size.z() * z;
      p.sphere_radius = std::hypot(s.size.x(), 0.5 * s.size.z());
      break;
    case ShapeKind::kSphere:
    case ShapeKind::kDisc:
      p.sphere_center = s.origin;
      p.sphere_radius = s.size.x();
      break;
    case ShapeKind::kRect:
      p.sphere_center = s.origin;
      p.sphere_radius = std::hypot(s.size.x(), s.size.y());
      break;
  }
  uint32_t h = 2166136261u;
  for (char c : s.name) h = (h ^ static_cast<unsigned char>(c)) * 16777619u;
  p.seed = h;
  return p;
}

inline bool SphereHit(const Vec3& c, double r, const Vec3& o, const Vec3& d, double t_max) {
  const Vec3 oc = c - o;
  const double b = oc.dot(d);
  const double dist2 = oc.squaredNorm() - b * b;
  if (dist2 > r * r) return false;
  if (b + r < 0.0) return false;
  if (b - r > t_max) return false;
  return true;
}

int BandOf(const Shape& s, double z) {
  for (size_t i = 0; i < s.bands.size(); ++i) {
    if (z >= s.bands[i].from_m && z < s.bands[i].to_m) return static_cast<int>(i);
  }
  return s.bands.empty() ? 0 : static_cast<int>(kRegionsPerPrim - 1);
}

int DiscRegion(const Shape& s, double x, double y) {
  if (s.pattern == SurfacePattern::kQuadrants) return (x >= 0.0 ? 1 : 0) + (y >= 0.0 ? 2 : 0);
  const double r = std::hypot(x, y);
  for (size_t i = 0; i < s.rings.size(); ++i) {
    if (r < s.rings[i].outer_radius_m) return static_cast<int>(i);
  }
  return static_cast<int>(s.rings.size());
}

int RectRegion(const Shape& s, double x, double y) {
  if (s.pattern == SurfacePattern::kPlain || s.square_m <= 0.0) return 0;
  const double gx = x + 0.5 * s.board_cols * s.square_m;
  const double gy = y + 0.5 * s.board_rows * s.square_m;
  const int i = static_cast<int>(std::floor(gx / s.square_m));
  const int j = static_cast<int>(std::floor(gy / s.square_m));
  if (i < 0 || j < 0 || i >= s.board_cols || j >= s.board_rows) return 0;
  if (s.pattern == SurfacePattern::kChessboard) return 1 + ((i + j) & 1);
  const double cx = (i + 0.5) * s.square_m - gx, cy = (j + 0.5) * s.square_m - gy;
  return std::hypot(cx, cy) < 0.25 * s.square_m ? 1 : 0;
}

// Exact ray-shape intersection in the shape's frame; updates *hit when nearer than hit->t.
bool Intersect(const Prim& p, int index, const Vec3& o_world, const Vec3& d_world, Hit* hit) {
  const Shape& s = p.shape;
  const Vec3 o = p.rt * (o_world - s.origin);
  const Vec3 d = p.rt * d_world;
  double best = hit->t;
  int region = -1;
  Vec3 n;
  auto consider = [&](double t, int reg, const Vec3& normal) {
    if (t > kEps && t < best) {
      best = t;
      region = reg;
      n = normal;
    }
  };
  switch (s.kind) {
    case ShapeKind::kBox: {
      double tn = -std::numeric_limits<double>::infinity();
      double tf = std::numeric_limits<double>::infinity();
      int an = -1, af = -1;
      for (int a = 0; a < 3; ++a) {
        if (std::abs(d[a]) < 1e-300) {
          if (std::abs(o[a]) > s.size[a]) return false;
          continue;
        }
        double t1 = (-s.size[a] - o[a]) / d[a], t2 = (s.size[a] - o[a]) / d[a];
        if (t1 > t2) std::swap(t1, t2);
        if (t1 > tn) {
          tn = t1;
          an = a;
        }
        if (t2 < tf) {
          tf = t2;
          af = a;
        }
      }
      if (tn > tf) return false;
      if (s.inside) {
        if (af < 0) return false;
        const int face = 2 * af + (d[af] > 0 ? 1 : 0);
        Vec3 nn = Vec3::Zero();
        nn[af] = d[af] > 0 ? -1.0 : 1.0;
        consider(tf, face, nn);
      } else if (an >= 0) {
        const int face = 2 * an + (d[an] > 0 ? 0 : 1);
        Vec3 nn = Vec3::Zero();
        nn[an] = d[an] > 0 ? -1.0 : 1.0;
        consider(tn, face, nn);
      }
      break;
    }
    case ShapeKind::kCylinder: {
      const double r = s.size.x(), len = s.size.z();
      const double a = d.x() * d.x() + d.y() * d.y();
      if (a > 1e-300) {
        const double b = o.x() * d.x() + o.y() * d.y();
        const double c = o.x() * o.x() + o.y() * o.y() - r * r;
        const double disc = b * b - a * c;
        if (disc >= 0.0) {
          const double sq = std::sqrt(disc);
          for (double t : {(-b - sq) / a, (-b + sq) / a}) {
            const double z = o.z() + t * d.z();
            if (z >= 0.0 && z <= len) {
              const Vec3 q = o + t * d;
              consider(t, BandOf(s, z), Vec3(q.x() / r, q.y() / r, 0.0));
            }
          }
        }
      }
      if (std::abs(d.z()) > 1e-300) {
        for (int cap = 0; cap < 2; ++cap) {
          const double t = ((cap ? len : 0.0) - o.z()) / d.z();
          const Vec3 q = o + t * d;
          if (q.x() * q.x() + q.y() * q.y() <= r * r) {
            consider(t, kRegionsPerPrim - 3 + cap, Vec3(0, 0, cap ? 1.0 : -1.0));
          }
        }
      }
      break;
    }
    case ShapeKind::kCone: {
      const double k = s.size.x() / s.size.z(), h = s.size.z();
      const double k2 = k * k;
      const double a = d.x() * d.x() + d.y() * d.y() - k2 * d.z() * d.z();
      const double b = o.x() * d.x() + o.y() * d.y() - k2 * o.z() * d.z();
      const double c = o.x() * o.x() + o.y() * o.y() - k2 * o.z() * o.z();
      auto side = [&](double t) {
        const Vec3 q = o + t * d;
        if (q.z() >= 0.0 && q.z() <= h) {
          consider(t, 0, Vec3(q.x(), q.y(), -k2 * q.z()).normalized());
        }
      };
      if (std::abs(a) > 1e-300) {
        const double disc = b * b - a * c;
        if (disc >= 0.0) {
          const double sq = std::sqrt(disc);
          side((-b - sq) / a);
          side((-b + sq) / a);
        }
      } else if (std::abs(b) > 1e-300) {
        side(-c / (2 * b));
      }
      if (std::abs(d.z()) > 1e-300) {
        const double t = (h - o.z()) / d.z();
        const Vec3 q = o + t * d;
        if (q.x() * q.x() + q.y() * q.y() <= s.size.x() * s.size.x()) {
          consider(t, 1, Vec3(0, 0, 1));
        }
      }
      break;
    }
    case ShapeKind::kSphere: {
      const double r = s.size.x();
      const double b = o.dot(d);
      const double c = o.squaredNorm() - r * r;
      const double disc = b * b - c;
      if (disc >= 0.0) {
        const double sq = std::sqrt(disc);
        for (double t : {-b - sq, -b + sq}) {
          const Vec3 q = o + t * d;
          consider(t, 0, q / r);
        }
      }
      break;
    }
    case ShapeKind::kDisc:
    case ShapeKind::kRect: {
      if (std::abs(d.z()) < 1e-300) return false;
      const double t = -o.z() / d.z();
      const Vec3 q = o + t * d;
      if (s.kind == ShapeKind::kDisc) {
        if (q.x() * q.x() + q.y() * q.y() <= s.size.x() * s.size.x()) {
          consider(t, DiscRegion(s, q.x(), q.y()), Vec3(0, 0, 1));
        }
      } else if (std::abs(q.x()) <= s.size.x() && std::abs(q.y()) <= s.size.y()) {
        consider(t, RectRegion(s, q.x(), q.y()), Vec3(0, 0, 1));
      }
      break;
    }
  }
  if (region < 0) return false;
  hit->t = best;
  hit->prim = index;
  hit->region = region;
  hit->local = o + best * d;
  hit->normal_local = n;
  return true;
}

const Material& RegionMaterial(const Shape& s, int region) {
  switch (s.kind) {
    case ShapeKind::kBox:
      if (!s.faces.empty() && region >= 0 && region < static_cast<int>(s.faces.size())) {
        return s.faces[region];
      }
      return s.material;
    case ShapeKind::kCylinder:
      if (region >= 0 && region < static_cast<int>(s.bands.size())) return s.bands[region].material;
      return s.material;
    case ShapeKind::kDisc:
      if (s.pattern == SurfacePattern::kQuadrants) {
        return (region == 0 || region == 3) && !s.rings.empty() ? s.rings[0].material
                                                                : s.material;
      }
      if (region >= 0 && region < static_cast<int>(s.rings.size())) return s.rings[region].material;
      return s.material;
    default:
      return s.material;
  }
}

// Whether the albedo at a hit varies inside a region (procedural noise): only such pixels need
// area integration when their corners agree.
bool Textured(const Prim& p, const Hit& h) {
  const Shape& s = p.shape;
  if (s.kind == ShapeKind::kRect && s.pattern != SurfacePattern::kPlain) return false;
  const Material& m = RegionMaterial(s, h.region);
  return m.texture != TextureKind::kSolid && m.texture_contrast > 0.0;
}

// Sample (a, b) of the regular m x m grid over pixel (x, y): the midpoint rule for the pixel's
// box integral (textured interiors; no jitter, so that the grid moves with nothing and a
// shifted texture gives a shifted image).
inline PixelPoint GridSample(int x, int y, int a, int b, int m) {
  return PixelPoint{x - 0.5 + (a + 0.5) / m, y - 0.5 + (b + 0.5) / m};
}

Vec3 RectAlbedo(const Shape& s, int region) {
  if (s.pattern == SurfacePattern::kChessboard) {
    return region == 1 ? Vec3(0.04, 0.04, 0.04) : Vec3(0.9, 0.9, 0.9);
  }
  if (s.pattern == SurfacePattern::kCircles) {
    return region == 1 ? Vec3(0.04, 0.04, 0.04) : Vec3(0.9, 0.9, 0.9);
  }
  return s.material.albedo;
}

Vec3 Shade(const Prim& p, const Hit& h, const Vec3& o, const Vec3& d, double ambient) {
  const Shape& s = p.shape;
  const Vec3 world = o + h.t * d;
  Vec3 albedo;
  if (s.kind == ShapeKind::kRect && s.pattern != SurfacePattern::kPlain) {
    albedo = RectAlbedo(s, h.region);
  } else {
    // A moving shape carries its texture: the noise is evaluated in the shape's own frame.
    // (In world coordinates the texture stood still while the shape moved through it, so that
    // the images of a textured target did not follow its motion.) Static shapes keep the world
    // frame, so that renders of the static scene are unchanged.
    albedo = Albedo(RegionMaterial(s, h.region), p.dynamic ? h.local : world, p.seed);
  }
  const Vec3 n = s.frame * h.normal_local;
  const double cosine = std::abs(n.dot(d)) / std::max(1e-12, n.norm());
  return albedo * (ambient + (1.0 - ambient) * cosine);
}

// ---------------------------------------------------------------- per camera
struct CameraCache {
  Camera camera;
  int cols = 0, rows = 0;
  int tiles_x = 0, tiles_y = 0;
  Vec3 center;
  Vec3 axis;
  double ppr_max = 0.0;      // largest pixels per radian over the frame
  double theta_max = 0.0;    // largest angle between the axis and a pixel ray, rad
  std::vector<Vec3f> center_rays;   // cols * rows
  std::vector<Vec3f> corner_rays;   // (cols + 1) * (rows + 1); corner (i, j) = pixel (i-.5, j-.5)
  std::vector<Vec3f> radiance;      // static background, cols * rows, light level 1
  std::vector<int32_t> corner_region;  // static region id at each corner
  std::vector<float> corner_depth;     // static depth at each corner, m
  std::vector<std::vector<int>> tile_static;  // per tile: static prims that can be seen there

  Vec3 CornerRay(int i, int j) const { return corner_rays[j * (cols + 1) + i].cast<double>(); }
  Vec3 CenterRay(int x, int y) const { return center_rays[y * cols + x].cast<double>(); }
};

// Pixel rectangle [x0, x1] x [y0, y1] that a sphere can reach; false when it cannot be seen.
bool SphereRect(const CameraCache& cc, const Vec3& c, double r, int* x0, int* y0, int* x1,
                int* y1) {
  const Vec3 v = c - cc.center;
  const double dist = v.norm();
  auto full = [&]() {
    *x0 = 0;
    *y0 = 0;
    *x1 = cc.cols - 1;
    *y1 = cc.rows - 1;
    return true;
  };
  if (dist <= r * 1.01) return full();
  const double alpha = std::asin(std::min(1.0, r / dist));
  const double beta = std::acos(std::clamp(v.dot(cc.axis) / dist, -1.0, 1.0));
  if (beta - alpha > cc.theta_max + 0.02) return false;
  PixelPoint px;
  if (cc.camera.ProjectToPixel(c, &px) != ProjectionStatus::kOk) return full();
  const double rad = alpha * cc.ppr_max * 1.15 + 3.0;
  *x0 = std::max(0, static_cast<int>(std::floor(px.c - rad)));
  *y0 = std::max(0, static_cast<int>(std::floor(px.r - rad)));
  *x1 = std::min(cc.cols - 1, static_cast<int>(std::ceil(px.c + rad)));
  *y1 = std::min(cc.rows - 1, static_cast<int>(std::ceil(px.r + rad)));
  return *x0 <= *x1 && *y0 <= *y1;
}

// Moving shapes of one time sample, in groups (0: the target, then one per occluder).
struct DynamicSet {
  std::vector<Prim> prims;
  std::vector<int> group_of;           // per prim
  std::vector<Vec3> group_center;
  std::vector<double> group_radius;
};

void AddGroup(DynamicSet* set, const std::vector<Shape>& shapes) {
  if (shapes.empty()) return;
  const int g = static_cast<int>(set->group_center.size());
  Vec3 lo = Vec3::Constant(1e300), hi = Vec3::Constant(-1e300);
  const size_t first = set->prims.size();
  for (const Shape& s : shapes) {
    set->prims.push_back(MakePrim(s, true));
    set->group_of.push_back(g);
    const Prim& p = set->prims.back();
    lo = lo.cwiseMin(p.sphere_center - Vec3::Constant(p.sphere_radius));
    hi = hi.cwiseMax(p.sphere_center + Vec3::Constant(p.sphere_radius));
  }
  const Vec3 c = 0.5 * (lo + hi);
  double r = 0.0;
  for (size_t i = first; i < set->prims.size(); ++i) {
    r = std::max(r, (set->prims[i].sphere_center - c).norm() + set->prims[i].sphere_radius);
  }
  set->group_center.push_back(c);
  set->group_radius.push_back(r);
}

uint64_t SplitMix(uint64_t x) {
  x += 0x9e3779b97f4a7c15ull;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ull;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebull;
  return x ^ (x >> 31);
}

void ParallelFor(int n, int threads, const std::function<void(int)>& body) {
  std::atomic<int> next{0};
  auto worker = [&]() {
    for (int i = next++; i < n; i = next++) body(i);
  };
  threads = std::max(1, std::min(threads, n));
  std::vector<std::thread> pool;
  for (int t = 1; t < threads; ++t) pool.emplace_back(worker);
  worker();
  for (std::thread& t : pool) t.join();
}

}  // namespace

bool RenderOptions::Check(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  if (supersampling < 1 || supersampling > 8) return fail("supersampling must lie in 1..8");
  if (texture_supersampling < 1 || texture_supersampling > 8) {
    return fail("texture_supersampling must lie in 1..8");
  }
  if (!(psf_sigma_px >= 0.0) || psf_sigma_px > 3.0) return fail("psf_sigma_px must lie in 0..3");
  if (psf_samples < 2 || psf_samples > 8) return fail("psf_samples must lie in 2..8");
  if (float_output && format != PixelFormat::kMono8) {
    return fail("float_output needs format Mono8");
  }
  if (!(exposure > 0.0) || !std::isfinite(exposure)) return fail("exposure must be positive");
  if (!(read_noise_dn >= 0.0)) return fail("read_noise_dn must not be negative");
  if (!(shot_noise_gain >= 0.0)) return fail("shot_noise_gain must not be negative");
  if (motion_blur_samples < 1 || motion_blur_samples > 16) {
    return fail("motion_blur_samples must lie in 1..16");
  }
  if (!(shutter_s >= 0.0)) return fail("shutter_s must not be negative");
  if (threads < 1) return fail("threads must be at least 1");
  return true;
}

class Renderer::Impl {
 public:
  Impl(const Scene& scene, const Rig& rig, const RenderOptions& options)
      : scene_(scene), rig_(rig), options_(options) {
    std::string error;
    if (!options.Check(&error)) throw InputError("", 0, "render options", error);
    for (const Camera& c : rig.cameras) {
      if (!c.has_image_geometry()) {
        throw InputError(scene.rig_path, 0, c.name(), "camera needs image_size and pixel_size_mm");
      }
    }
    room_ = MakePrim(scene.room, false);
    for (const Shape& s : StaticShapes(scene)) static_.push_back(MakePrim(s, false));
    noise_.resize(size_t{1} << kNoiseTableBits);
    std::mt19937_64 gen(SplitMix(options.seed));
    std::normal_distribution<float> normal(0.0f, 1.0f);
    for (float& v : noise_) v = normal(gen);
    for (int dn = 0; dn < 256; ++dn) {
      sigma_lut_[dn] = static_cast<float>(std::sqrt(
          options.read_noise_dn * options.read_noise_dn + options.shot_noise_gain * dn));
    }
    if (options.psf_sigma_px > 0.0) {
      // Pixel x integrates fine samples at x + u_i, u_i = -M - 1/2 + (i + 1/2) / s, with the
      // weights of (box of 1 px) * (Gaussian sigma): Phi((u + 1/2) / sigma) - Phi((u - 1/2) / sigma),
      // times the sample spacing 1/s (normalised to sum 1).
      const double sigma = options.psf_sigma_px;
      const int s = options.psf_samples;
      psf_margin_ = static_cast<int>(std::ceil(3.0 * sigma));
      const int k = s * (2 * psf_margin_ + 1);
      psf_weights_.resize(k);
      double sum = 0.0;
      auto phi = [](double z) { return 0.5 * std::erfc(-z / std::sqrt(2.0)); };
      for (int i = 0; i < k; ++i) {
        const double u = -psf_margin_ - 0.5 + (i + 0.5) / s;
        psf_weights_[i] = phi((u + 0.5) / sigma) - phi((u - 0.5) / sigma);
        sum += psf_weights_[i];
      }
      for (double& w : psf_weights_) w /= sum;
      // d/du of the same kernel, for the first moments of the exact-edge cells (PsfCells):
      // (phi((u + 1/2) / sigma) - phi((u - 1/2) / sigma)) / sigma, on the same normalisation.
      psf_dweights_.resize(k);
      auto density = [](double z) { return std::exp(-0.5 * z * z) / std::sqrt(2.0 * M_PI); };
      for (int i = 0; i < k; ++i) {
        const double u = -psf_margin_ - 0.5 + (i + 0.5) / s;
        psf_dweights_[i] = (density((u + 0.5) / sigma) - density((u - 0.5) / sigma)) / sigma / sum;
      }
    }
    cameras_.resize(rig.cameras.size());
    for (size_t k = 0; k < rig.cameras.size(); ++k) BuildCamera(static_cast<int>(k));
  }

  const Rig& rig() const { return rig_; }
  const RenderOptions& options() const { return options_; }

  // Nearest static hit: the room and the static prims of a candidate list (or all).
  void TraceStatic(const Vec3& o, const Vec3& d, const std::vector<int>* candidates,
                   Hit* hit) const {
    Intersect(room_, 0, o, d, hit);
    if (candidates) {
      for (int i : *candidates) {
        const Prim& p = static_[i];
        if (SphereHit(p.sphere_center, p.sphere_radius, o, d, hit->t)) {
          Intersect(p, i + 1, o, d, hit);
        }
      }
    } else {
      for (size_t i = 0; i < static_.size(); ++i) {
        const Prim& p = static_[i];
        if (SphereHit(p.sphere_center, p.sphere_radius, o, d, hit->t)) {
          Intersect(p, static_cast<int>(i) + 1, o, d, hit);
        }
      }
    }
  }

  // Nearest dynamic hit among the groups of a mask; prim ids follow the static ones.
  void TraceDynamic(const DynamicSet& set, uint64_t mask, const Vec3& o, const Vec3& d,
                    Hit* hit) const {
    const int base = static_cast<int>(static_.size()) + 1;
    for (size_t i = 0; i < set.prims.size(); ++i) {
      if (!((mask >> set.group_of[i]) & 1u)) continue;
      const Prim& p = set.prims[i];
      if (SphereHit(p.sphere_center, p.sphere_radius, o, d, hit->t)) {
        Intersect(p, base + static_cast<int>(i), o, d, hit);
      }
    }
  }

  const Prim& PrimOf(const DynamicSet* set, int id) const {
    if (id == 0) return room_;
    if (id <= static_cast<int>(static_.size())) return static_[id - 1];
    return set->prims[id - 1 - static_.size()];
  }

  Vec3 ShadeHit(const DynamicSet* set, const Hit& h, const Vec3& o, const Vec3& d) const {
    if (h.prim < 0) return Vec3::Zero();
    return Shade(PrimOf(set, h.prim), h, o, d, scene_.light.ambient);
  }

  static int RegionId(const Hit& h) { return h.prim < 0 ? -1 : h.prim * kRegionsPerPrim + h.region; }

  void BuildCamera(int k) {
    CameraCache& cc = cameras_[k];
    cc.camera = rig_.cameras[k];
    cc.cols = cc.camera.image_size().cols;
    cc.rows = cc.camera.image_size().rows;
    cc.center = cc.camera.center();
    cc.tiles_x = (cc.cols + kTile - 1) / kTile;
    cc.tiles_y = (cc.rows + kTile - 1) / kTile;
    const int W = cc.cols, H = cc.rows;
    cc.center_rays.resize(static_cast<size_t>(W) * H);
    cc.corner_rays.resize(static_cast<size_t>(W + 1) * (H + 1));
    ParallelFor(H + 1, options_.threads, [&](int j) {
      for (int i = 0; i <= W; ++i) {
        cc.corner_rays[j * (W + 1) + i] =
            cc.camera.RayDirection(PixelPoint{i - 0.5, j - 0.5}).cast<float>();
      }
      if (j < H) {
        for (int i = 0; i < W; ++i) {
          cc.center_rays[j * W + i] =
              cc.camera.RayDirection(PixelPoint{static_cast<double>(i),
                                                static_cast<double>(j)}).cast<float>();
        }
      }
    });
    cc.axis = cc.camera.RayDirection(
        cc.camera.PhotoToPixel(PhotoPoint{cc.camera.iop().xo(), cc.camera.iop().yo()}));
    double min_angle = 1e9, theta = 0.0;
    for (int j = 0; j < H; j += 4) {
      for (int i = 0; i < W; i += 4) {
        const Vec3 a = cc.CornerRay(i, j);
        const double da = std::acos(std::clamp(a.dot(cc.CornerRay(i + 1, j)), -1.0, 1.0));
        const double db = std::acos(std::clamp(a.dot(cc.CornerRay(i, j + 1)), -1.0, 1.0));
        min_angle = std::min({min_angle, da, db});
        theta = std::max(theta, std::acos(std::clamp(a.dot(cc.axis), -1.0, 1.0)));
      }
    }
    for (int j = 0; j <= H; j += H) {
      for (int i = 0; i <= W; i += W) {
        theta = std::max(theta, std::acos(std::clamp(cc.CornerRay(i, j).dot(cc.axis), -1.0, 1.0)));
      }
    }
    cc.ppr_max = 1.0 / min_angle;
    cc.theta_max = theta;
    // Candidate lists per tile.
    cc.tile_static.assign(static_cast<size_t>(cc.tiles_x) * cc.tiles_y, {});
    for (size_t i = 0; i < static_.size(); ++i) {
      int x0, y0, x1, y1;
      if (!SphereRect(cc, static_[i].sphere_center, static_[i].sphere_radius, &x0, &y0, &x1, &y1)) {
        continue;
      }
      for (int ty = y0 / kTile; ty <= y1 / kTile; ++ty) {
        for (int tx = x0 / kTile; tx <= x1 / kTile; ++tx) {
          cc.tile_static[ty * cc.tiles_x + tx].push_back(static_cast<int>(i));
        }
      }
    }
    // Static corners, then the background radiance.
    cc.corner_region.resize(cc.corner_rays.size());
    cc.corner_depth.resize(cc.corner_rays.size());
    ParallelFor(H + 1, options_.threads, [&](int j) {
      for (int i = 0; i <= W; ++i) {
        const int tx = std::min(i, W - 1) / kTile, ty = std::min(j, H - 1) / kTile;
        Hit h;
        TraceStatic(cc.center, cc.CornerRay(i, j), &cc.tile_static[ty * cc.tiles_x + tx], &h);
        cc.corner_region[j * (W + 1) + i] = RegionId(h);
        cc.corner_depth[j * (W + 1) + i] = static_cast<float>(h.t);
      }
    });
    cc.radiance.resize(cc.center_rays.size());
    if (options_.psf_sigma_px > 0.0) {
      // Blocks of 4 x 4 tiles: the margin's samples are shared by more pixels.
      constexpr int kBlock = 4 * kTile;
      const int bx = (W + kBlock - 1) / kBlock, by = (H + kBlock - 1) / kBlock;
      ParallelFor(bx * by, options_.threads, [&](int t) {
        const int x0 = (t % bx) * kBlock, y0 = (t / bx) * kBlock;
        const int x1 = std::min(W, x0 + kBlock), y1 = std::min(H, y0 + kBlock);
        std::vector<Vec3f> out;
        PsfBlock(cc, {}, {}, x0, y0, x1, y1, &out);
        for (int y = y0; y < y1; ++y) {
          for (int x = x0; x < x1; ++x) cc.radiance[y * W + x] = out[(y - y0) * (x1 - x0) + x - x0];
        }
      });
      return;
    }
    ParallelFor(H, options_.threads, [&](int y) {
      for (int x = 0; x < W; ++x) {
        const std::vector<int>* cand = &cc.tile_static[(y / kTile) * cc.tiles_x + x / kTile];
        const int c00 = cc.corner_region[y * (W + 1) + x];
        const bool uniform = c00 == cc.corner_region[y * (W + 1) + x + 1] &&
                             c00 == cc.corner_region[(y + 1) * (W + 1) + x] &&
                             c00 == cc.corner_region[(y + 1) * (W + 1) + x + 1];
        Vec3 rgb = Vec3::Zero();
        // The mean of n x n static rays at sample(x, y, a, b, n).
        auto mean = [&](int n, PixelPoint (*sample)(int, int, int, int, int)) {
          Vec3 sum = Vec3::Zero();
          for (int b = 0; b < n; ++b) {
            for (int a = 0; a < n; ++a) {
              const Vec3 d = cc.camera.RayDirection(sample(x, y, a, b, n));
              Hit h;
              TraceStatic(cc.center, d, cand, &h);
              sum += ShadeHit(nullptr, h, cc.center, d);
            }
          }
          return Vec3(sum / (n * n));
        };
        if (uniform) {
          const Vec3 d = cc.CenterRay(x, y);
          Hit h;
          TraceStatic(cc.center, d, cand, &h);
          const int m = options_.texture_supersampling;
          rgb = m > 1 && h.prim >= 0 && Textured(PrimOf(nullptr, h.prim), h)
                    ? mean(m, &GridSample)
                    : ShadeHit(nullptr, h, cc.center, d);
        } else {
          rgb = mean(options_.supersampling, &SubSample);
        }
        cc.radiance[y * W + x] = rgb.cast<float>();
      }
    });
  }

  // PSF path: the radiance of pixels [x0, x1) x [y0, y1) from point samples on the fine grid
  // (psf_samples per pixel) over the block and a margin of psf_margin_ pixels, filtered
  // separably with psf_weights_. sets/masks: the moving shapes per time sample (empty: the
  // static scene only); the samples of all time samples are averaged (motion blur).
  void PsfBlock(const CameraCache& cc, const std::vector<const DynamicSet*>& sets,
                const std::vector<uint64_t>& masks, int x0, int y0, int x1, int y1,
                std::vector<Vec3f>* out) const {
    const int s = options_.psf_samples, m = psf_margin_;
    const int fw = (x1 - x0 + 2 * m) * s, fh = (y1 - y0 + 2 * m) * s;
    const int fx0 = (x0 - m) * s, fy0 = (y0 - m) * s;  // global fine index of the first sample
    if (options_.psf_exact_edges) {
      PsfBlockExact(cc, sets, masks, x0, y0, x1, y1, out);
      return;
    }
    std::vector<Vec3f> fine(static_cast<size_t>(fw) * fh);
    for (int j = 0; j < fh; ++j) {
      const double py = (fy0 + j + 0.5) / s - 0.5;
      const int ty = std::clamp(static_cast<int>(std::lround(py)), 0, cc.rows - 1) / kTile;
      for (int i = 0; i < fw; ++i) {
        const double px = (fx0 + i + 0.5) / s - 0.5;
        const int tx = std::clamp(static_cast<int>(std::lround(px)), 0, cc.cols - 1) / kTile;
        const std::vector<int>* cand = &cc.tile_static[ty * cc.tiles_x + tx];
        const Vec3 d = cc.camera.RayDirection(PixelPoint{px, py});
        Hit hs;
        TraceStatic(cc.center, d, cand, &hs);
        if (sets.empty()) {
          fine[static_cast<size_t>(j) * fw + i] = ShadeHit(nullptr, hs, cc.center, d).cast<float>();
          continue;
        }
        Vec3 acc = Vec3::Zero();
        for (size_t t = 0; t < sets.size(); ++t) {
          Hit h = hs;
          if (masks[t]) TraceDynamic(*sets[t], masks[t], cc.center, d, &h);
          acc += ShadeHit(sets[t], h, cc.center, d);
        }
        fine[static_cast<size_t>(j) * fw + i] = (acc / static_cast<double>(sets.size())).cast<float>();
      }
    }
    PsfFilter(fine, nullptr, nullptr, fw, fh, x1 - x0, y1 - y0, out);
  }

  // The separable PSF filter of the fine cells of PsfBlock to the block's pixels (ow x oh):
  // pixel x uses fine columns x s .. x s + k - 1 (and rows likewise). v: the cells' values;
  // mx, my (exact-edge path, else null): their first moments, weighed with the kernel's
  // derivative - horizontally w v + w' mx and w my, then vertically w and w' on those.
  void PsfFilter(const std::vector<Vec3f>& v, const std::vector<Vec3f>* mx,
                 const std::vector<Vec3f>* my, int fw, int fh, int ow, int oh,
                 std::vector<Vec3f>* out) const {
    const int s = options_.psf_samples;
    const int k = static_cast<int>(psf_weights_.size());
    const bool moments = mx != nullptr && my != nullptr;
    std::vector<Vec3f> h1(static_cast<size_t>(ow) * fh), h2(moments ? h1.size() : 0);
    for (int j = 0; j < fh; ++j) {
      for (int x = 0; x < ow; ++x) {
        Vec3 a = Vec3::Zero(), b = Vec3::Zero();
        const size_t base = static_cast<size_t>(j) * fw + x * s;
        for (int i = 0; i < k; ++i) a += psf_weights_[i] * v[base + i].cast<double>();
        if (moments) {
          for (int i = 0; i < k; ++i) {
            a += psf_dweights_[i] * (*mx)[base + i].cast<double>();
            b += psf_weights_[i] * (*my)[base + i].cast<double>();
          }
          h2[static_cast<size_t>(j) * ow + x] = b.cast<float>();
        }
        h1[static_cast<size_t>(j) * ow + x] = a.cast<float>();
      }
    }
    out->assign(static_cast<size_t>(ow) * oh, Vec3f::Zero());
    for (int y = 0; y < oh; ++y) {
      for (int x = 0; x < ow; ++x) {
        Vec3 acc = Vec3::Zero();
        for (int i = 0; i < k; ++i) {
          const size_t idx = static_cast<size_t>(y * s + i) * ow + x;
          acc += psf_weights_[i] * h1[idx].cast<double>();
          if (moments) acc += psf_dweights_[i] * h2[idx].cast<double>();
        }
        (*out)[static_cast<size_t>(y) * ow + x] = acc.cast<float>();
      }
    }
  }

  // ---------------------------------------------------------------- exact-edge PSF cells
  // What one ray sees: the region id (RegionId) and the shaded radiance.
  struct Sample {
    int region = -1;
    Vec3 radiance = Vec3::Zero();
  };

  Sample CastAt(const CameraCache& cc, const DynamicSet* set, uint64_t mask, double px,
                double py) const {
    const int tx = std::clamp(static_cast<int>(std::lround(px)), 0, cc.cols - 1) / kTile;
    const int ty = std::clamp(static_cast<int>(std::lround(py)), 0, cc.rows - 1) / kTile;
    const Vec3 d = cc.camera.RayDirection(PixelPoint{px, py});
    Hit h;
    TraceStatic(cc.center, d, &cc.tile_static[ty * cc.tiles_x + tx], &h);
    if (set != nullptr && mask != 0) TraceDynamic(*set, mask, cc.center, d, &h);
    return {RegionId(h), ShadeHit(set, h, cc.center, d)};
  }

  // The moments of the radiance L over one square fine cell of side h px centred at c:
  // v = mean of L, mx / my = mean of (x - c.x) L / (y - c.y) L, px.
  struct Moments {
    Vec3 v = Vec3::Zero(), mx = Vec3::Zero(), my = Vec3::Zero();
  };

  // Where the region changes along the segment a -> b (ids differ at the ends), as a fraction of
  // the way, by bisection on ray casts: 14 halvings, h / 16384 (3e-5 px at 2 samples/px).
  double Crossing(const CameraCache& cc, const DynamicSet* set, uint64_t mask,
                  const Eigen::Vector2d& a, const Eigen::Vector2d& b, int region_a) const {
    double lo = 0.0, hi = 1.0;
    for (int it = 0; it < 14; ++it) {
      const double mid = 0.5 * (lo + hi);
      const Eigen::Vector2d p = a + mid * (b - a);
      (CastAt(cc, set, mask, p.x(), p.y()).region == region_a ? lo : hi) = mid;
    }
    return 0.5 * (lo + hi);
  }

  // Moments of the cell centred at c (pixel coordinates) of side h from its corner samples q,
  // in the order (-,-), (+,-), (+,+), (-,+) (x = column, y = row). crossing(k), when given,
  // returns the cached Crossing along side k (corner k -> corner k + 1).
  //  - corners agree: the bilinear interpolant of the corners (the trapezoid rule; second order
  //    on smooth radiance, like the midpoint rule of the point-sampled path);
  //  - two regions whose boundary crosses two sides: the boundary is the straight segment
  //    between the two crossings (found by bisection), each side's area and centroid are exact
  //    for it (shoelace), and each region is shaded at its centroid. The error is that of the
  //    segment against the true (curved) boundary: second order in h, where point sampling
  //    is first order (a half-sample shift of a sharp edge moved the integral by up to h/2);
  //  - anything else (three or four regions, as at the marker's saddle; a boundary crossing all
  //    four sides): four sub-cells, recursively, to depth 3; below that a 4 x 4 midpoint grid.
  Moments CellMoments(const CameraCache& cc, const DynamicSet* set, uint64_t mask,
                      const Eigen::Vector2d& c, double h, const Sample* q, int depth,
                      const std::function<double(int)>* crossing) const {
    const Eigen::Vector2d off[4] = {{-0.5, -0.5}, {0.5, -0.5}, {0.5, 0.5}, {-0.5, 0.5}};
    Moments m;
    int differing_sides = 0;
    for (int k = 0; k < 4; ++k) differing_sides += q[k].region != q[(k + 1) % 4].region;
    if (differing_sides == 0) {
      m.v = 0.25 * (q[0].radiance + q[1].radiance + q[2].radiance + q[3].radiance);
      m.mx = h / 24.0 * ((q[1].radiance + q[2].radiance) - (q[0].radiance + q[3].radiance));
      m.my = h / 24.0 * ((q[2].radiance + q[3].radiance) - (q[0].radiance + q[1].radiance));
      return m;
    }
    int other = -1;  // the second region, when there are exactly two
    bool two = true;
    for (int k = 1; k < 4; ++k) {
      if (q[k].region == q[0].region) continue;
      if (other == -1 || q[k].region == other) {
        other = q[k].region;
      } else {
        two = false;
      }
    }
    if (two && differing_sides == 2) {
      // Polygon of region A = q[0].region, in cell-local coordinates (px about c).
      std::vector<Eigen::Vector2d> poly;
      for (int k = 0; k < 4; ++k) {
        const Eigen::Vector2d pk = h * off[k], pn = h * off[(k + 1) % 4];
        if (q[k].region == q[0].region) poly.push_back(pk);
        if (q[k].region != q[(k + 1) % 4].region) {
          const double t = crossing ? (*crossing)(k)
                                    : Crossing(cc, set, mask, c + pk, c + pn, q[k].region);
          poly.push_back(pk + t * (pn - pk));
        }
      }
      double a2 = 0.0;  // twice the signed area
      Eigen::Vector2d g = Eigen::Vector2d::Zero();
      for (size_t i = 0; i < poly.size(); ++i) {
        const Eigen::Vector2d& u = poly[i];
        const Eigen::Vector2d& w = poly[(i + 1) % poly.size()];
        const double cr = u.x() * w.y() - w.x() * u.y();
        a2 += cr;
        g += (u + w) * cr;
      }
      const double cell = h * h;
      const double area_a = std::clamp(0.5 * std::abs(a2), 0.0, cell);
      const Eigen::Vector2d g_a = std::abs(a2) > 1e-12 * cell ? Eigen::Vector2d(g / (3.0 * a2))
                                                              : Eigen::Vector2d(h * off[0]);
      const double area_b = cell - area_a;
      // The cell's first moment about its centre is zero: area_a g_a + area_b g_b = 0.
      const Eigen::Vector2d g_b =
          area_b > 1e-12 * cell ? Eigen::Vector2d(-area_a * g_a / area_b) : Eigen::Vector2d::Zero();
      // Each region shaded at its centroid (its corners' mean if the centroid ray sees another
      // region: a curved boundary).
      auto shade = [&](int region, double area, const Eigen::Vector2d& centroid) -> Vec3 {
        Vec3 mean = Vec3::Zero();
        int n = 0;
        for (int k = 0; k < 4; ++k) {
          if (q[k].region == region) {
            mean += q[k].radiance;
            ++n;
          }
        }
        mean /= std::max(1, n);
        if (area <= 1e-6 * cell) return mean;
        const Sample s = CastAt(cc, set, mask, c.x() + centroid.x(), c.y() + centroid.y());
        return s.region == region ? s.radiance : mean;
      };
      const Vec3 l_a = shade(q[0].region, area_a, g_a), l_b = shade(other, area_b, g_b);
      m.v = (area_a * l_a + area_b * l_b) / cell;
      m.mx = (area_a * g_a.x() * l_a + area_b * g_b.x() * l_b) / cell;
      m.my = (area_a * g_a.y() * l_a + area_b * g_b.y() * l_b) / cell;
      return m;
    }
    if (depth >= 3) {
      constexpr int n = 4;
      for (int b = 0; b < n; ++b) {
        for (int a = 0; a < n; ++a) {
          const double dx = h * ((a + 0.5) / n - 0.5), dy = h * ((b + 0.5) / n - 0.5);
          const Vec3 l = CastAt(cc, set, mask, c.x() + dx, c.y() + dy).radiance;
          m.v += l / (n * n);
          m.mx += dx * l / (n * n);
          m.my += dy * l / (n * n);
        }
      }
      return m;
    }
    // Four sub-cells: the side midpoints and the centre.
    Sample mid[4], centre = CastAt(cc, set, mask, c.x(), c.y());
    for (int k = 0; k < 4; ++k) {
      const Eigen::Vector2d p = c + 0.5 * h * (off[k] + off[(k + 1) % 4]);
      mid[k] = CastAt(cc, set, mask, p.x(), p.y());
    }
    const Sample sub[4][4] = {{q[0], mid[0], centre, mid[3]},
                              {mid[0], q[1], mid[1], centre},
                              {centre, mid[1], q[2], mid[2]},
                              {mid[3], centre, mid[2], q[3]}};
    for (int k = 0; k < 4; ++k) {
      const Eigen::Vector2d o = 0.5 * h * off[k];
      const Moments sm = CellMoments(cc, set, mask, c + o, 0.5 * h, sub[k], depth + 1, nullptr);
      m.v += 0.25 * sm.v;
      m.mx += 0.25 * (sm.mx + o.x() * sm.v);
      m.my += 0.25 * (sm.my + o.y() * sm.v);
    }
    return m;
  }

  // The exact-edge PSF path (RenderOptions::psf_exact_edges): the fine cells of PsfBlock, each
  // integrated over its own area (CellMoments) instead of point-sampled at its centre, and the
  // separable filter applied to the cell means and, with the kernel's derivative, to their
  // first moments: integral over the cell of L K = h^2 (K(c) v + dK/dx(c) mx + dK/dy(c) my) up
  // to second order, so the sub-cell position of an edge reaches the pixel.
  void PsfBlockExact(const CameraCache& cc, const std::vector<const DynamicSet*>& sets,
                     const std::vector<uint64_t>& masks, int x0, int y0, int x1, int y1,
                     std::vector<Vec3f>* out) const {
    const int s = options_.psf_samples, mg = psf_margin_;
    const int fw = (x1 - x0 + 2 * mg) * s, fh = (y1 - y0 + 2 * mg) * s;
    const int fx0 = (x0 - mg) * s, fy0 = (y0 - mg) * s;
    const double h = 1.0 / s;
    // Lattice point (i, j) = corner of the fine cells, pixel coordinates.
    auto lattice = [&](int i, int j) {
      return Eigen::Vector2d(static_cast<double>(fx0 + i) / s - 0.5,
                             static_cast<double>(fy0 + j) / s - 0.5);
    };
    std::vector<Vec3f> cv(static_cast<size_t>(fw) * fh, Vec3f::Zero()), cmx(cv.size(), Vec3f::Zero()),
        cmy(cv.size(), Vec3f::Zero());
    const size_t lw = fw + 1;
    std::vector<Sample> lat(lw * (fh + 1));
    std::vector<float> cross_h(static_cast<size_t>(fw) * (fh + 1)), cross_v(lw * fh);
    const int passes = sets.empty() ? 1 : static_cast<int>(sets.size());
    for (int t = 0; t < passes; ++t) {
      const DynamicSet* set = sets.empty() ? nullptr : sets[t];
      const uint64_t mask = sets.empty() ? 0 : masks[t];
      for (int j = 0; j <= fh; ++j) {
        for (int i = 0; i <= fw; ++i) {
          const Eigen::Vector2d p = lattice(i, j);
          lat[j * lw + i] = CastAt(cc, set, mask, p.x(), p.y());
        }
      }
      std::fill(cross_h.begin(), cross_h.end(), -1.0f);
      std::fill(cross_v.begin(), cross_v.end(), -1.0f);
      // Side crossings are shared by neighbouring cells: cached, always bisected from the lower
      // lattice index, so both cells see the same boundary point.
      auto horizontal = [&](int i, int j) {  // (i, j) -> (i + 1, j)
        float& c = cross_h[static_cast<size_t>(j) * fw + i];
        if (c < 0.0f) {
          c = static_cast<float>(
              Crossing(cc, set, mask, lattice(i, j), lattice(i + 1, j), lat[j * lw + i].region));
        }
        return static_cast<double>(c);
      };
      auto vertical = [&](int i, int j) {  // (i, j) -> (i, j + 1)
        float& c = cross_v[static_cast<size_t>(j) * lw + i];
        if (c < 0.0f) {
          c = static_cast<float>(
              Crossing(cc, set, mask, lattice(i, j), lattice(i, j + 1), lat[j * lw + i].region));
        }
        return static_cast<double>(c);
      };
      for (int j = 0; j < fh; ++j) {
        for (int i = 0; i < fw; ++i) {
          const Sample q[4] = {lat[j * lw + i], lat[j * lw + i + 1], lat[(j + 1) * lw + i + 1],
                               lat[(j + 1) * lw + i]};
          const Eigen::Vector2d c = lattice(i, j) + Eigen::Vector2d(0.5 * h, 0.5 * h);
          const size_t idx = static_cast<size_t>(j) * fw + i;
          if (q[0].region == q[1].region && q[0].region == q[2].region &&
              q[0].region == q[3].region) {  // the common case: no boundary, no crossings
            const Moments mo = CellMoments(cc, set, mask, c, h, q, 0, nullptr);
            cv[idx] += (mo.v / passes).cast<float>();
            cmx[idx] += (mo.mx / passes).cast<float>();
            cmy[idx] += (mo.my / passes).cast<float>();
            continue;
          }
          const std::function<double(int)> crossing = [&](int side) {
            switch (side) {
              case 0: return horizontal(i, j);
              case 1: return vertical(i + 1, j);
              case 2: return 1.0 - horizontal(i, j + 1);
              default: return 1.0 - vertical(i, j);
            }
          };
          const Moments mo = CellMoments(cc, set, mask, c, h, q, 0, &crossing);
          cv[idx] += (mo.v / passes).cast<float>();
          cmx[idx] += (mo.mx / passes).cast<float>();
          cmy[idx] += (mo.my / passes).cast<float>();
        }
      }
    }
    PsfFilter(cv, &cmx, &cmy, fw, fh, x1 - x0, y1 - y0, out);
  }

  DynamicSet MakeDynamicSet(const SceneState& state, double frac) const {
    DynamicSet set;
    TargetPose pose = state.target;
    // Time samples span the shutter centred on the frame time.
    const double t =
        state.t_s + (options_.motion_blur_samples > 1 ? (frac - 0.5) * options_.shutter_s : 0.0);
    if (frac != 0.0) {
      pose.position = (1 - frac) * state.target.position + frac * state.target_end.position;
      pose.direction = ((1 - frac) * state.target.direction + frac * state.target_end.direction)
                           .normalized();
      pose.roll_rad = (1 - frac) * state.target.roll_rad + frac * state.target_end.roll_rad;
    }
    if (state.moving_objects) AddGroup(&set, TargetShapes(scene_, pose));
    if (set.group_center.empty()) {  // keep group 0 = target even without one
      set.group_center.push_back(Vec3::Zero());
      set.group_radius.push_back(0.0);
    }
    if (!state.moving_objects) return set;
    for (const Shape& s : OccluderShapes(scene_, t)) AddGroup(&set, {s});
    return set;
  }

  // Radiance of one pixel with the moving shapes of one time sample.
  // The region that wins (nearest of static and moving) at every corner of a tile, row-major
  // with stride kTile + 1, and whether it belongs to a moving shape. Corners are shared by four
  // pixels, so they are cast once per tile.
  void TileCorners(const CameraCache& cc, const DynamicSet& set, uint64_t mask, int tx, int ty,
                   int* winner, char* dynamic) const {
    const int W = cc.cols;
    const int x0 = tx * kTile, y0 = ty * kTile;
    const int nx = std::min(kTile, cc.cols - x0), ny = std::min(kTile, cc.rows - y0);
    for (int j = 0; j <= ny; ++j) {
      for (int i = 0; i <= nx; ++i) {
        const size_t idx = static_cast<size_t>(y0 + j) * (W + 1) + x0 + i;
        Hit h;
        h.t = cc.corner_depth[idx];
        TraceDynamic(set, mask, cc.center, cc.CornerRay(x0 + i, y0 + j), &h);
        const int k = j * (kTile + 1) + i;
        dynamic[k] = h.prim >= 0 && h.t < cc.corner_depth[idx];
        winner[k] = dynamic[k] ? RegionId(h) : cc.corner_region[idx];
      }
    }
  }

  // Radiance of one pixel with the moving shapes of one time sample, given its tile's corners.
  Vec3 DynamicPixel(const CameraCache& cc, const DynamicSet& set, uint64_t mask, int x, int y,
                    const std::vector<int>* cand, const int* winner, const char* dynamic) const {
    const int W = cc.cols;
    const int k0 = (y % kTile) * (kTile + 1) + x % kTile;
    const int k[4] = {k0, k0 + 1, k0 + kTile + 1, k0 + kTile + 2};
    const bool uniform = winner[k[0]] == winner[k[1]] && winner[k[0]] == winner[k[2]] &&
                         winner[k[0]] == winner[k[3]];
    const bool any_dynamic = dynamic[k[0]] || dynamic[k[1]] || dynamic[k[2]] || dynamic[k[3]];
    if (uniform && !any_dynamic) return cc.radiance[y * W + x].cast<double>();
    if (uniform) {
      const Vec3 d = cc.CenterRay(x, y);
      Hit h;
      TraceDynamic(set, mask, cc.center, d, &h);
      if (h.prim >= 0) {
        const int m = options_.texture_supersampling;
        if (m <= 1 || !Textured(PrimOf(&set, h.prim), h)) return ShadeHit(&set, h, cc.center, d);
        // Area integration over the pixel; the corners agree, so every ray meets the moving
        // shape (a ray that misses it falls back to the static scene).
        Vec3 rgb = Vec3::Zero();
        for (int b = 0; b < m; ++b) {
          for (int a = 0; a < m; ++a) {
            const Vec3 ds = cc.camera.RayDirection(GridSample(x, y, a, b, m));
            Hit hs;
            TraceDynamic(set, mask, cc.center, ds, &hs);
            if (hs.prim < 0) TraceStatic(cc.center, ds, cand, &hs);
            rgb += ShadeHit(&set, hs, cc.center, ds);
          }
        }
        return rgb / (m * m);
      }
    }
    const int n = options_.supersampling;
    Vec3 rgb = Vec3::Zero();
    for (int b = 0; b < n; ++b) {
      for (int a = 0; a < n; ++a) {
        const Vec3 d = cc.camera.RayDirection(SubSample(x, y, a, b, n));
        Hit h;
        TraceStatic(cc.center, d, cand, &h);
        TraceDynamic(set, mask, cc.center, d, &h);
        rgb += ShadeHit(&set, h, cc.center, d);
      }
    }
    return rgb / (n * n);
  }

  void Render(const SceneState& state, int64_t frame_index, std::vector<cv::Mat>* images) {
    const int samples = options_.motion_blur_samples;
    std::vector<DynamicSet> sets;
    for (int s = 0; s < samples; ++s) {
      sets.push_back(MakeDynamicSet(state, samples == 1 ? 0.0 : s / double(samples - 1)));
    }
    const double gain = 255.0 * options_.exposure * scene_.light.LevelAt(state.t_s);
    images->resize(cameras_.size());
    // Per camera: a mask of the groups that can reach each tile, per time sample.
    std::vector<std::vector<std::vector<uint64_t>>> masks(cameras_.size());
    for (size_t k = 0; k < cameras_.size(); ++k) {
      const CameraCache& cc = cameras_[k];
      const int type = options_.float_output                    ? CV_32FC1
                       : options_.format == PixelFormat::kRgb8 ? CV_8UC3
                                                               : CV_8UC1;
      if ((*images)[k].rows != cc.rows || (*images)[k].cols != cc.cols ||
          (*images)[k].type() != type) {
        (*images)[k].create(cc.rows, cc.cols, type);
      }
      masks[k].assign(samples, std::vector<uint64_t>(cc.tiles_x * cc.tiles_y, 0));
      for (int s = 0; s < samples; ++s) {
        const DynamicSet& set = sets[s];
        for (size_t g = 0; g < set.group_center.size() && g < 64; ++g) {
          if (set.group_radius[g] <= 0.0) continue;
          int x0, y0, x1, y1;
          if (!SphereRect(cc, set.group_center[g], set.group_radius[g], &x0, &y0, &x1, &y1)) {
            continue;
          }
          // The PSF spreads a shape's light psf_margin_ px beyond its image.
          x0 = std::max(0, x0 - psf_margin_);
          y0 = std::max(0, y0 - psf_margin_);
          x1 = std::min(cc.cols - 1, x1 + psf_margin_);
          y1 = std::min(cc.rows - 1, y1 + psf_margin_);
          for (int ty = y0 / kTile; ty <= y1 / kTile; ++ty) {
            for (int tx = x0 / kTile; tx <= x1 / kTile; ++tx) {
              masks[k][s][ty * cc.tiles_x + tx] |= uint64_t{1} << g;
            }
          }
        }
      }
    }
    // Jobs: one tile row of one camera.
    std::vector<std::pair<int, int>> jobs;
    for (size_t k = 0; k < cameras_.size(); ++k) {
      for (int ty = 0; ty < cameras_[k].tiles_y; ++ty) jobs.emplace_back(static_cast<int>(k), ty);
    }
    ParallelFor(static_cast<int>(jobs.size()), options_.threads, [&](int job) {
      const int k = jobs[job].first, ty = jobs[job].second;
      const CameraCache& cc = cameras_[k];
      cv::Mat& img = (*images)[k];
      std::vector<Vec3f> row(cc.cols);
      if (options_.psf_sigma_px > 0.0) {
        const int y0 = ty * kTile, y1 = std::min(cc.rows, y0 + kTile);
        std::vector<Vec3f> band(static_cast<size_t>(cc.cols) * (y1 - y0));
        for (int y = y0; y < y1; ++y) {
          std::copy(cc.radiance.begin() + static_cast<size_t>(y) * cc.cols,
                    cc.radiance.begin() + static_cast<size_t>(y + 1) * cc.cols,
                    band.begin() + static_cast<size_t>(y - y0) * cc.cols);
        }
        std::vector<const DynamicSet*> set_ptrs;
        for (const DynamicSet& d : sets) set_ptrs.push_back(&d);
        std::vector<uint64_t> tile_masks(samples);
        std::vector<Vec3f> out;
        for (int tx = 0; tx < cc.tiles_x; ++tx) {
          bool any = false;
          for (int sm = 0; sm < samples; ++sm) {
            tile_masks[sm] = masks[k][sm][ty * cc.tiles_x + tx];
            any |= tile_masks[sm] != 0;
          }
          if (!any) continue;
          const int x0 = tx * kTile, x1 = std::min(cc.cols, x0 + kTile);
          PsfBlock(cc, set_ptrs, tile_masks, x0, y0, x1, y1, &out);
          for (int y = y0; y < y1; ++y) {
            std::copy(out.begin() + static_cast<size_t>(y - y0) * (x1 - x0),
                      out.begin() + static_cast<size_t>(y - y0 + 1) * (x1 - x0),
                      band.begin() + static_cast<size_t>(y - y0) * cc.cols + x0);
          }
        }
        for (int y = y0; y < y1; ++y) {
          std::copy(band.begin() + static_cast<size_t>(y - y0) * cc.cols,
                    band.begin() + static_cast<size_t>(y - y0 + 1) * cc.cols, row.begin());
          WriteRow(cc, k, frame_index, y, gain, row, &img);
        }
        return;
      }
      // Corner winners of the tiles of this row (per tile, per time sample).
      std::vector<int> winners(static_cast<size_t>(cc.tiles_x) * samples * (kTile + 1) *
                               (kTile + 1));
      std::vector<char> dynamics(winners.size());
      for (int y = ty * kTile; y < std::min(cc.rows, (ty + 1) * kTile); ++y) {
        for (int tx = 0; tx < cc.tiles_x; ++tx) {
          const int x_end = std::min(cc.cols, (tx + 1) * kTile);
          bool any = false;
          for (int s = 0; s < samples; ++s) any |= masks[k][s][ty * cc.tiles_x + tx] != 0;
          if (!any) {
            for (int x = tx * kTile; x < x_end; ++x) row[x] = cc.radiance[y * cc.cols + x];
            continue;
          }
          const std::vector<int>* cand = &cc.tile_static[ty * cc.tiles_x + tx];
          // Corners of this tile for every time sample, cast on the tile's first row.
          const size_t stride = (kTile + 1) * (kTile + 1);
          const size_t tile_slot = static_cast<size_t>(tx) * samples * stride;
          if (y % kTile == 0) {
            for (int s = 0; s < samples; ++s) {
              const uint64_t m = masks[k][s][ty * cc.tiles_x + tx];
              if (m) {
                TileCorners(cc, sets[s], m, tx, ty, &winners[tile_slot + s * stride],
                            &dynamics[tile_slot + s * stride]);
              }
            }
          }
          for (int x = tx * kTile; x < x_end; ++x) {
            Vec3 acc = Vec3::Zero();
            for (int s = 0; s < samples; ++s) {
              const uint64_t m = masks[k][s][ty * cc.tiles_x + tx];
              acc += m ? DynamicPixel(cc, sets[s], m, x, y, cand,
                                      &winners[tile_slot + s * stride],
                                      &dynamics[tile_slot + s * stride])
                       : cc.radiance[y * cc.cols + x].cast<double>();
            }
            row[x] = (acc / samples).cast<float>();
          }
        }
        WriteRow(cc, k, frame_index, y, gain, row, &img);
      }
    });
  }

  void WriteRow(const CameraCache& cc, int camera, int64_t frame, int y, double gain,
                const std::vector<Vec3f>& row, cv::Mat* img) const {
    const uint64_t mask = (uint64_t{1} << kNoiseTableBits) - 1;
    uint64_t start = SplitMix(options_.seed ^ SplitMix(static_cast<uint64_t>(frame) * 1315423911u ^
                                                       (static_cast<uint64_t>(camera) << 40) ^
                                                       static_cast<uint64_t>(y)));
    const bool noisy = options_.read_noise_dn > 0.0 || options_.shot_noise_gain > 0.0;
    const float g = static_cast<float>(gain);
    auto quantise = [&](float signal, uint64_t i) -> uint8_t {
      float v = signal;
      if (noisy) {
        const int level = static_cast<int>(std::clamp(signal, 0.0f, 255.0f));
        v += sigma_lut_[level] * noise_[(start + i) & mask];
      }
      v = std::nearbyint(v);
      return static_cast<uint8_t>(std::clamp(v, 0.0f, 255.0f));
    };
    if (options_.float_output) {  // Mono8 (Check): unrounded DN, same noise as the 8-bit path
      float* out = img->ptr<float>(y);
      for (int x = 0; x < cc.cols; ++x) {
        const Vec3f& c = row[x];
        const float signal = g * (0.299f * c[0] + 0.587f * c[1] + 0.114f * c[2]);
        float v = signal;
        if (noisy) {
          const int level = static_cast<int>(std::clamp(signal, 0.0f, 255.0f));
          v += sigma_lut_[level] * noise_[(start + x) & mask];
        }
        out[x] = v;
      }
      return;
    }
    uint8_t* out = img->ptr<uint8_t>(y);
    switch (options_.format) {
      case PixelFormat::kMono8:
        for (int x = 0; x < cc.cols; ++x) {
          const Vec3f& c = row[x];
          out[x] = quantise(g * (0.299f * c[0] + 0.587f * c[1] + 0.114f * c[2]), x);
        }
        break;
      case PixelFormat::kRgb8:
        for (int x = 0; x < cc.cols; ++x) {
          for (int ch = 0; ch < 3; ++ch) out[3 * x + ch] = quantise(g * row[x][ch], 3 * x + ch);
        }
        break;
      case PixelFormat::kBayerRg8:
        // RGGB: even rows R G R G ..., odd rows G B G B ...
        for (int x = 0; x < cc.cols; ++x) {
          const int ch = (y & 1) == 0 ? ((x & 1) == 0 ? 0 : 1) : ((x & 1) == 0 ? 1 : 2);
          out[x] = quantise(g * row[x][ch], x);
        }
        break;
    }
  }

  RayHit CastPixel(int camera, const PixelPoint& pixel, const SceneState& state) const {
    const Camera& cam = rig_.cameras.at(camera);
    const Vec3 d = cam.RayDirection(pixel);
    const Vec3 o = cam.center();
    const DynamicSet set = MakeDynamicSet(state, 0.0);
    Hit h;
    TraceStatic(o, d, nullptr, &h);
    TraceDynamic(set, ~uint64_t{0}, o, d, &h);
    RayHit out;
    if (h.prim < 0) return out;
    const Prim& p = PrimOf(&set, h.prim);
    out.hit = true;
    out.shape = p.shape.name;
    out.band = h.region;
    out.dynamic = p.dynamic;
    out.distance_m = h.t;
    return out;
  }

 private:
  Scene scene_;
  Rig rig_;
  RenderOptions options_;
  Prim room_;
  std::vector<Prim> static_;
  std::vector<CameraCache> cameras_;
  std::vector<float> noise_;
  float sigma_lut_[256];
  std::vector<double> psf_weights_;  // PSF path: 1D weights of the fine samples of one pixel
  std::vector<double> psf_dweights_;  // PSF path: their derivatives along the axis, per px
  int psf_margin_ = 0;               // PSF path: kernel support beyond the pixel, px
};

Renderer::Renderer(const Scene& scene, const Rig& rig, const RenderOptions& options)
    : impl_(new Impl(scene, rig, options)) {}
Renderer::~Renderer() = default;
const Rig& Renderer::rig() const { return impl_->rig(); }
const RenderOptions& Renderer::options() const { return impl_->options(); }
void Renderer::Render(const SceneState& state, int64_t frame_index, std::vector<cv::Mat>* images) {
  impl_->Render(state, frame_index, images);
}
RayHit Renderer::CastPixel(int camera, const PixelPoint& pixel, const SceneState& state) const {
  return impl_->CastPixel(camera, pixel, state);
}

}  // namespace collinear
