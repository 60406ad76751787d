#include "frontend/scene.h"

#include <cmath>
#include <filesystem>
#include <set>

#include <Eigen/Geometry>
#include <yaml-cpp/yaml.h>

#include "estimation/errors.h"
#include "estimation/yaml_file.h"

namespace collinear {

const char* ShapeKindName(ShapeKind kind) {
  switch (kind) {
    case ShapeKind::kBox:
      return "box";
    case ShapeKind::kCylinder:
      return "cylinder";
    case ShapeKind::kCone:
      return "cone";
    case ShapeKind::kSphere:
      return "sphere";
    case ShapeKind::kDisc:
      return "disc";
    case ShapeKind::kRect:
      return "rect";
  }
  return "?";
}

const char* TargetKindName(TargetKind kind) {
  switch (kind) {
    case TargetKind::kNone:
      return "none";
    case TargetKind::kDrill:
      return "drill";
    case TargetKind::kBook:
      return "book";
  }
  return "?";
}

double Light::LevelAt(double t_s) const {
  double current = level;
  for (const LightChange& c : changes) {
    if (t_s <= c.t_s) break;
    const double f = c.ramp_s > 0.0 ? std::min(1.0, (t_s - c.t_s) / c.ramp_s) : 1.0;
    current = current + f * (c.level - current);
    if (f < 1.0) break;
  }
  return current;
}

namespace {

// Reads YAML nodes of one file, with errors naming file, line and field, and refusing unknown
// keys so that a typo in a scene is never silently ignored.
class Reader {
 public:
  explicit Reader(std::string path) : path_(std::move(path)) {}

  int Line(const YAML::Node& n) const { return n.Mark().line >= 0 ? n.Mark().line + 1 : 0; }
  [[noreturn]] void Fail(const YAML::Node& n, const std::string& field,
                         const std::string& what) const {
    throw InputError(path_, Line(n), field, what);
  }

  void RequireMap(const YAML::Node& n, const std::string& field,
                  const std::set<std::string>& keys) const {
    if (!n.IsMap()) Fail(n, field, "expected a map");
    for (const auto& kv : n) {
      const std::string key = kv.first.as<std::string>();
      if (!keys.count(key)) {
        std::string known;
        for (const std::string& k : keys) known += (known.empty() ? "" : ", ") + k;
        Fail(kv.first, field.empty() ? key : field + "." + key,
             "unknown key (known: " + known + ")");
      }
    }
  }
  YAML::Node Need(const YAML::Node& map, const std::string& key, const std::string& field) const {
    const YAML::Node n = map[key];
    if (!n) Fail(map, Join(field, key), "missing field");
    return n;
  }
  static std::string Join(const std::string& a, const std::string& b) {
    return a.empty() ? b : a + "." + b;
  }

  double Number(const YAML::Node& n, const std::string& field) const {
    if (!n.IsScalar()) Fail(n, field, "expected a number");
    double v;
    try {
      v = n.as<double>();
    } catch (const YAML::Exception&) {
      Fail(n, field, "'" + n.Scalar() + "' is not a number");
    }
    if (!std::isfinite(v)) Fail(n, field, "must be finite");
    return v;
  }
  double Number(const YAML::Node& map, const std::string& key, const std::string& field,
                std::optional<double> fallback) const {
    const YAML::Node n = map[key];
    if (!n) {
      if (fallback) return *fallback;
      Fail(map, Join(field, key), "missing field");
    }
    return Number(n, Join(field, key));
  }
  double Positive(const YAML::Node& map, const std::string& key, const std::string& field,
                  std::optional<double> fallback = std::nullopt) const {
    const double v = Number(map, key, field, fallback);
    if (!(v > 0.0)) Fail(map[key] ? map[key] : map, Join(field, key), "must be positive");
    return v;
  }
  Eigen::Vector3d Vec3(const YAML::Node& n, const std::string& field) const {
    if (!n.IsSequence() || n.size() != 3) Fail(n, field, "expected a list of three numbers");
    return {Number(n[0], field + "[0]"), Number(n[1], field + "[1]"), Number(n[2], field + "[2]")};
  }
  Eigen::Vector3d Unit(const YAML::Node& n, const std::string& field) const {
    const Eigen::Vector3d v = Vec3(n, field);
    if (v.norm() < 1e-12) Fail(n, field, "must not be the zero vector");
    return v.normalized();
  }
  std::string String(const YAML::Node& n, const std::string& field) const {
    if (!n.IsScalar()) Fail(n, field, "expected a string");
    return n.Scalar();
  }

  Material ReadMaterial(const YAML::Node& n, const std::string& field) const {
    RequireMap(n, field, {"albedo", "texture", "texture_scale_m", "texture_contrast"});
    Material m;
    m.albedo = Vec3(Need(n, "albedo", field), Join(field, "albedo"));
    for (int i = 0; i < 3; ++i) {
      if (m.albedo[i] < 0.0 || m.albedo[i] > 1.0) {
        Fail(n["albedo"], Join(field, "albedo"), "must lie in [0, 1]");
      }
    }
    if (n["texture"]) {
      const std::string t = String(n["texture"], Join(field, "texture"));
      if (t == "solid") {
        m.texture = TextureKind::kSolid;
      } else if (t == "noise") {
        m.texture = TextureKind::kNoise;
      } else {
        Fail(n["texture"], Join(field, "texture"), "unknown texture '" + t + "' (solid, noise)");
      }
    }
    m.texture_scale_m = Positive(n, "texture_scale_m", field, 0.1);
    m.texture_contrast = Number(n, "texture_contrast", field, 0.0);
    if (m.texture_contrast < 0.0 || m.texture_contrast > 1.0) {
      Fail(n["texture_contrast"], Join(field, "texture_contrast"), "must lie in [0, 1]");
    }
    return m;
  }

  Shape ReadShape(const YAML::Node& n, const std::string& field) const {
    if (!n.IsMap()) Fail(n, field, "expected a shape map");
    const std::string type = String(Need(n, "type", field), Join(field, "type"));
    Shape s;
    if (n["name"]) s.name = String(n["name"], Join(field, "name"));
    if (type == "box") {
      RequireMap(n, field, {"type", "name", "center", "half_size", "yaw_deg", "material"});
      s.kind = ShapeKind::kBox;
      s.origin = Vec3(Need(n, "center", field), Join(field, "center"));
      s.size = Vec3(Need(n, "half_size", field), Join(field, "half_size"));
      if (!(s.size.minCoeff() > 0.0)) Fail(n["half_size"], Join(field, "half_size"),
                                           "must be positive");
      const double yaw = Number(n, "yaw_deg", field, 0.0) * M_PI / 180.0;
      s.frame = Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()).toRotationMatrix();
    } else if (type == "cylinder" || type == "cone") {
      const bool cyl = type == "cylinder";
      std::set<std::string> keys = {"type", "name", "axis", "radius_m", "material"};
      keys.insert(cyl ? "base" : "apex");
      keys.insert(cyl ? "length_m" : "height_m");
      if (cyl) keys.insert("bands");
      RequireMap(n, field, keys);
      s.kind = cyl ? ShapeKind::kCylinder : ShapeKind::kCone;
      s.origin = Vec3(Need(n, cyl ? "base" : "apex", field), Join(field, cyl ? "base" : "apex"));
      const Eigen::Vector3d axis = Unit(Need(n, "axis", field), Join(field, "axis"));
      s.frame = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), axis)
                    .toRotationMatrix();
      s.size = {Positive(n, "radius_m", field), 0.0,
                Positive(n, cyl ? "length_m" : "height_m", field)};
      if (cyl && n["bands"]) {
        const YAML::Node bands = n["bands"];
        if (!bands.IsSequence()) Fail(bands, Join(field, "bands"), "expected a list");
        for (size_t i = 0; i < bands.size(); ++i) {
          const std::string bf = Join(field, "bands[" + std::to_string(i) + "]");
          RequireMap(bands[i], bf, {"from_m", "to_m", "material"});
          Band b;
          b.from_m = Number(bands[i], "from_m", bf, std::nullopt);
          b.to_m = Number(bands[i], "to_m", bf, std::nullopt);
          if (!(b.to_m > b.from_m)) Fail(bands[i], bf + ".to_m", "must exceed from_m");
          b.material = ReadMaterial(Need(bands[i], "material", bf), Join(bf, "material"));
          s.bands.push_back(b);
        }
      }
    } else if (type == "sphere") {
      RequireMap(n, field, {"type", "name", "center", "radius_m", "material"});
      s.kind = ShapeKind::kSphere;
      s.origin = Vec3(Need(n, "center", field), Join(field, "center"));
      s.size = {Positive(n, "radius_m", field), 0.0, 0.0};
    } else if (type == "disc") {
      RequireMap(n, field, {"type", "name", "center", "normal", "radius_m", "material"});
      s.kind = ShapeKind::kDisc;
      s.origin = Vec3(Need(n, "center", field), Join(field, "center"));
      const Eigen::Vector3d normal = Unit(Need(n, "normal", field), Join(field, "normal"));
      s.frame = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), normal)
                    .toRotationMatrix();
      s.size = {Positive(n, "radius_m", field), 0.0, 0.0};
    } else {
      Fail(n["type"], Join(field, "type"),
           "unknown shape type '" + type + "' (box, cylinder, cone, sphere, disc)");
    }
    s.material = ReadMaterial(Need(n, "material", field), Join(field, "material"));
    if (s.name.empty()) s.name = type;
    return s;
  }

  TargetPose ReadPose(const YAML::Node& n, const std::string& field) const {
    RequireMap(n, field, {"position", "direction", "roll_deg"});
    TargetPose p;
    p.position = Vec3(Need(n, "position", field), Join(field, "position"));
    p.direction = Unit(Need(n, "direction", field), Join(field, "direction"));
    p.roll_rad = Number(n, "roll_deg", field, 0.0) * M_PI / 180.0;
    return p;
  }

 private:
  std::string path_;
};

Material Solid(const Eigen::Vector3d& albedo) {
  Material m;
  m.albedo = albedo;
  return m;
}

}  // namespace

Scene ReadScene(const std::string& path) {
  YAML::Node root = LoadYamlFile(path, "cannot open the scene file");
  const Reader rd(path);
  if (!root.IsMap()) throw InputError(path, 1, "", "expected a map of scene sections");
  rd.RequireMap(root, "",
                {"rig", "frame_rate_hz", "light", "room", "volume", "control_targets", "objects",
                 "occluders", "target", "cone_target", "mockup_positions"});
  Scene scene;
  scene.path = path;
  {
    const std::string rig = rd.String(rd.Need(root, "rig", ""), "rig");
    std::filesystem::path p(rig);
    if (p.is_relative()) p = std::filesystem::path(path).parent_path() / p;
    scene.rig_path = p.lexically_normal().string();
  }
  scene.frame_rate_hz = rd.Positive(root, "frame_rate_hz", "", 10.0);

  if (root["light"]) {
    const YAML::Node l = root["light"];
    rd.RequireMap(l, "light", {"level", "ambient", "changes"});
    scene.light.level = rd.Positive(l, "level", "light", 1.0);
    scene.light.ambient = rd.Number(l, "ambient", "light", 0.3);
    if (scene.light.ambient < 0.0 || scene.light.ambient > 1.0) {
      rd.Fail(l["ambient"], "light.ambient", "must lie in [0, 1]");
    }
    if (l["changes"]) {
      const YAML::Node ch = l["changes"];
      if (!ch.IsSequence()) rd.Fail(ch, "light.changes", "expected a list");
      double last = -1e300;
      for (size_t i = 0; i < ch.size(); ++i) {
        const std::string f = "light.changes[" + std::to_string(i) + "]";
        rd.RequireMap(ch[i], f, {"t_s", "level", "ramp_s"});
        LightChange c;
        c.t_s = rd.Number(ch[i], "t_s", f, std::nullopt);
        c.level = rd.Positive(ch[i], "level", f);
        c.ramp_s = rd.Number(ch[i], "ramp_s", f, 0.0);
        if (c.ramp_s < 0.0) rd.Fail(ch[i]["ramp_s"], f + ".ramp_s", "must not be negative");
        if (c.t_s < last) rd.Fail(ch[i]["t_s"], f + ".t_s", "changes must be in time order");
        last = c.t_s + c.ramp_s;
        scene.light.changes.push_back(c);
      }
    }
  }

  {
    const YAML::Node r = rd.Need(root, "room", "");
    rd.RequireMap(r, "room", {"min", "max", "floor", "walls", "ceiling"});
    const Eigen::Vector3d lo = rd.Vec3(rd.Need(r, "min", "room"), "room.min");
    const Eigen::Vector3d hi = rd.Vec3(rd.Need(r, "max", "room"), "room.max");
    if (!((hi - lo).minCoeff() > 0.0)) rd.Fail(r["max"], "room.max", "must exceed room.min");
    scene.room.kind = ShapeKind::kBox;
    scene.room.name = "room";
    scene.room.inside = true;
    scene.room.origin = 0.5 * (lo + hi);
    scene.room.size = 0.5 * (hi - lo);
    const Material walls = rd.ReadMaterial(rd.Need(r, "walls", "room"), "room.walls");
    const Material floor = r["floor"] ? rd.ReadMaterial(r["floor"], "room.floor") : walls;
    const Material ceiling = r["ceiling"] ? rd.ReadMaterial(r["ceiling"], "room.ceiling") : walls;
    scene.room.material = walls;
    scene.room.faces = {walls, walls, walls, walls, floor, ceiling};
  }
  if (root["volume"]) {
    const YAML::Node v = root["volume"];
    rd.RequireMap(v, "volume", {"min", "max"});
    scene.volume_min = rd.Vec3(rd.Need(v, "min", "volume"), "volume.min");
    scene.volume_max = rd.Vec3(rd.Need(v, "max", "volume"), "volume.max");
    if (!((scene.volume_max - scene.volume_min).minCoeff() > 0.0)) {
      rd.Fail(v["max"], "volume.max", "must exceed volume.min");
    }
  } else {
    scene.volume_min = scene.room.origin - 0.8 * scene.room.size;
    scene.volume_max = scene.room.origin + 0.8 * scene.room.size;
  }

  if (root["control_targets"]) {
    const YAML::Node c = root["control_targets"];
    rd.RequireMap(c, "control_targets", {"radius_m", "ring_radius_m", "points"});
    scene.target_radius_m = rd.Positive(c, "radius_m", "control_targets", 0.025);
    scene.target_ring_radius_m = rd.Positive(c, "ring_radius_m", "control_targets", 0.05);
    if (!(scene.target_ring_radius_m > scene.target_radius_m)) {
      rd.Fail(c, "control_targets.ring_radius_m", "must exceed radius_m");
    }
    const YAML::Node pts = rd.Need(c, "points", "control_targets");
    if (!pts.IsSequence()) rd.Fail(pts, "control_targets.points", "expected a list");
    std::set<std::string> names;
    for (size_t i = 0; i < pts.size(); ++i) {
      const std::string f = "control_targets.points[" + std::to_string(i) + "]";
      rd.RequireMap(pts[i], f, {"name", "X", "Y", "Z", "normal"});
      ControlTarget t;
      t.name = rd.String(rd.Need(pts[i], "name", f), f + ".name");
      if (!names.insert(t.name).second) rd.Fail(pts[i]["name"], f + ".name", "repeated name");
      t.center = {rd.Number(pts[i], "X", f, std::nullopt), rd.Number(pts[i], "Y", f, std::nullopt),
                  rd.Number(pts[i], "Z", f, std::nullopt)};
      t.normal = rd.Unit(rd.Need(pts[i], "normal", f), f + ".normal");
      scene.control_targets.push_back(t);
    }
  }
  if (root["objects"]) {
    const YAML::Node o = root["objects"];
    if (!o.IsSequence()) rd.Fail(o, "objects", "expected a list");
    for (size_t i = 0; i < o.size(); ++i) {
      scene.objects.push_back(rd.ReadShape(o[i], "objects[" + std::to_string(i) + "]"));
    }
  }
  if (root["occluders"]) {
    const YAML::Node o = root["occluders"];
    if (!o.IsSequence()) rd.Fail(o, "occluders", "expected a list");
    for (size_t i = 0; i < o.size(); ++i) {
      const std::string f = "occluders[" + std::to_string(i) + "]";
      rd.RequireMap(o[i], f, {"shape", "offset", "period_s", "phase"});
      Occluder occ;
      occ.shape = rd.ReadShape(rd.Need(o[i], "shape", f), f + ".shape");
      occ.offset = rd.Vec3(rd.Need(o[i], "offset", f), f + ".offset");
      occ.period_s = rd.Positive(o[i], "period_s", f, 20.0);
      occ.phase = rd.Number(o[i], "phase", f, 0.0);
      scene.occluders.push_back(occ);
    }
  }
  if (root["target"]) {
    const YAML::Node t = root["target"];
    if (!t.IsMap()) rd.Fail(t, "target", "expected a map");
    const std::string type = rd.String(rd.Need(t, "type", "target"), "target.type");
    if (type == "drill") {
      rd.RequireMap(t, "target",
                    {"type", "bwb_radius_m", "stripe_width_m", "bit_length_m", "bit_radius_m",
                     "nose_length_m", "body_radius_m", "body_length_m", "handle_length_m",
                     "body_color"});
      scene.target = TargetKind::kDrill;
      DrillParams& d = scene.drill;
      const DrillParams def;
      d.bwb_radius_m = rd.Positive(t, "bwb_radius_m", "target", def.bwb_radius_m);
      d.stripe_width_m = rd.Positive(t, "stripe_width_m", "target", def.stripe_width_m);
      d.bit_length_m = rd.Positive(t, "bit_length_m", "target", def.bit_length_m);
      d.bit_radius_m = rd.Positive(t, "bit_radius_m", "target", def.bit_radius_m);
      d.nose_length_m = rd.Positive(t, "nose_length_m", "target", def.nose_length_m);
      d.body_radius_m = rd.Positive(t, "body_radius_m", "target", def.body_radius_m);
      d.body_length_m = rd.Positive(t, "body_length_m", "target", def.body_length_m);
      d.handle_length_m = rd.Positive(t, "handle_length_m", "target", def.handle_length_m);
      if (t["body_color"]) d.body_color = rd.Vec3(t["body_color"], "target.body_color");
      if (!(d.bit_length_m > 1.5 * d.stripe_width_m + d.nose_length_m + 0.03)) {
        rd.Fail(t, "target.bit_length_m",
                "must exceed 1.5 stripe widths + nose length + 0.03 m (the bit's tip cone)");
      }
      if (!(d.bit_radius_m < d.bwb_radius_m)) {
        rd.Fail(t, "target.bit_radius_m", "must be smaller than bwb_radius_m");
      }
    } else if (type == "book") {
      rd.RequireMap(t, "target", {"type", "size_m", "marker_radius_m", "cover"});
      scene.target = TargetKind::kBook;
      if (t["size_m"]) {
        scene.book.size_m = rd.Vec3(t["size_m"], "target.size_m");
        if (!(scene.book.size_m.minCoeff() > 0.0)) {
          rd.Fail(t["size_m"], "target.size_m", "must be positive");
        }
      }
      scene.book.marker_radius_m = rd.Positive(t, "marker_radius_m", "target", 0.03);
      if (t["cover"]) scene.book.cover = rd.ReadMaterial(t["cover"], "target.cover");
      if (2.0 * scene.book.marker_radius_m > scene.book.size_m.head<2>().minCoeff()) {
        rd.Fail(t, "target.marker_radius_m", "the marker does not fit on the cover");
      }
    } else {
      rd.Fail(t["type"], "target.type", "unknown target type '" + type + "' (drill, book)");
    }
  }
  if (root["cone_target"]) {
    const YAML::Node c = root["cone_target"];
    rd.RequireMap(c, "cone_target", {"apex", "height_m", "radius_m"});
    ConeTarget ct;
    ct.apex = rd.Vec3(rd.Need(c, "apex", "cone_target"), "cone_target.apex");
    ct.height_m = rd.Positive(c, "height_m", "cone_target", 0.12);
    ct.radius_m = rd.Positive(c, "radius_m", "cone_target", 0.05);
    scene.cone_target = ct;
  }
  if (root["mockup_positions"]) {
    const YAML::Node m = root["mockup_positions"];
    if (!m.IsSequence()) rd.Fail(m, "mockup_positions", "expected a list");
    for (size_t i = 0; i < m.size(); ++i) {
      scene.mockup_positions.push_back(
          rd.ReadPose(m[i], "mockup_positions[" + std::to_string(i) + "]"));
    }
  }
  return scene;
}

std::vector<Shape> StaticShapes(const Scene& scene) {
  std::vector<Shape> out;
  const Material white = Solid({0.92, 0.92, 0.92});
  const Material black = Solid({0.03, 0.03, 0.03});
  for (const ControlTarget& t : scene.control_targets) {
    Shape s;
    s.kind = ShapeKind::kDisc;
    s.name = t.name;
    // The printed target sits 1 mm off its surface; its surveyed point is the disc centre.
    s.origin = t.center;
    s.frame = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), t.normal)
                  .toRotationMatrix();
    s.size = {scene.target_ring_radius_m, 0.0, 0.0};
    s.rings = {{scene.target_radius_m, white}, {scene.target_ring_radius_m, black}};
    s.material = black;
    out.push_back(s);
  }
  for (const Shape& s : scene.objects) out.push_back(s);
  if (scene.cone_target) {
    const ConeTarget& c = *scene.cone_target;
    Shape cone;
    cone.kind = ShapeKind::kCone;
    cone.name = "cone_target";
    cone.origin = c.apex;
    cone.frame = Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(),
                                                    -Eigen::Vector3d::UnitZ())
                     .toRotationMatrix();
    cone.size = {c.radius_m, 0.0, c.height_m};
    cone.material = Solid({0.85, 0.25, 0.05});
    out.push_back(cone);
  }
  return out;
}

Eigen::Matrix3d TargetFrame(const TargetPose& pose) {
  const Eigen::Vector3d z = pose.direction.normalized();
  Eigen::Vector3d up = Eigen::Vector3d::UnitZ();
  if (std::abs(z.dot(up)) > 0.95) up = Eigen::Vector3d::UnitX();
  Eigen::Vector3d x = (up - up.dot(z) * z).normalized();
  Eigen::Vector3d y = z.cross(x);
  const double c = std::cos(pose.roll_rad), s = std::sin(pose.roll_rad);
  const Eigen::Vector3d xr = c * x + s * y;
  const Eigen::Vector3d yr = z.cross(xr);
  Eigen::Matrix3d f;
  f.col(0) = xr;
  f.col(1) = yr;
  f.col(2) = z;
  return f;
}

Eigen::Vector3d TargetTip(const Scene& scene, const TargetPose& pose) {
  if (scene.target == TargetKind::kDrill) {
    return pose.position + scene.drill.bit_length_m * pose.direction.normalized();
  }
  return pose.position;
}

std::vector<Shape> TargetShapes(const Scene& scene, const TargetPose& pose) {
  std::vector<Shape> out;
  const Eigen::Matrix3d f = TargetFrame(pose);
  const Eigen::Vector3d u = f.col(2);
  const Eigen::Vector3d p = pose.position;
  auto cylinder = [&](const std::string& name, double z0, double z1, double radius,
                      const Material& m) {
    Shape s;
    s.kind = ShapeKind::kCylinder;
    s.name = name;
    s.origin = p + z0 * u;
    s.frame = f;
    s.size = {radius, 0.0, z1 - z0};
    s.material = m;
    return s;
  };
  if (scene.target == TargetKind::kDrill) {
    const DrillParams& d = scene.drill;
    const double w = d.stripe_width_m;
    Shape bwb = cylinder("bwb", -1.5 * w, 1.5 * w, d.bwb_radius_m, Solid(d.black));
    bwb.bands = {{0.0, w, Solid(d.black)}, {w, 2 * w, Solid(d.white)}, {2 * w, 3 * w,
                                                                        Solid(d.black)}};
    out.push_back(bwb);
    const double nose_end = 1.5 * w + d.nose_length_m;
    out.push_back(cylinder("nose", 1.5 * w, nose_end, 0.7 * d.bwb_radius_m,
                           Solid({0.35, 0.35, 0.37})));
    const double tip_cone = 0.03;
    out.push_back(cylinder("bit", nose_end, d.bit_length_m - tip_cone, d.bit_radius_m,
                           Solid({0.22, 0.23, 0.25})));
    Shape tip;
    tip.kind = ShapeKind::kCone;
    tip.name = "tip";
    tip.origin = p + d.bit_length_m * u;
    tip.frame = f;
    tip.frame.col(2) = -u;
    tip.frame.col(1) = -f.col(1);  // keep the frame right-handed
    tip.size = {d.bit_radius_m, 0.0, tip_cone};
    tip.material = Solid({0.22, 0.23, 0.25});
    out.push_back(tip);
    Material body;
    body.albedo = d.body_color;
    out.push_back(cylinder("body", -1.5 * w - d.body_length_m, -1.5 * w, d.body_radius_m, body));
    Shape handle;
    handle.kind = ShapeKind::kBox;
    handle.name = "handle";
    handle.frame = f;
    handle.size = {0.5 * d.handle_length_m, 0.018, 0.03};
    handle.origin = p + (-1.5 * w - 0.65 * d.body_length_m) * u -
                    (d.body_radius_m + 0.5 * d.handle_length_m - 0.01) * f.col(0);
    handle.material = Solid({0.08, 0.08, 0.08});
    out.push_back(handle);
  } else if (scene.target == TargetKind::kBook) {
    const BookParams& b = scene.book;
    Shape book;
    book.kind = ShapeKind::kBox;
    book.name = "book";
    book.frame = f;
    book.size = 0.5 * b.size_m;
    book.origin = p - (0.5 * b.size_m.z() + 0.0005) * u;
    book.material = b.cover;
    out.push_back(book);
    Shape marker;
    marker.kind = ShapeKind::kDisc;
    marker.name = "marker";
    marker.frame = f;
    marker.origin = p;
    marker.size = {b.marker_radius_m, 0.0, 0.0};
    marker.pattern = SurfacePattern::kQuadrants;
    marker.material = Solid({0.03, 0.03, 0.03});
    marker.rings = {{b.marker_radius_m, Solid({0.92, 0.92, 0.92})}};
    out.push_back(marker);
  }
  return out;
}

std::vector<Shape> OccluderShapes(const Scene& scene, double t_s) {
  std::vector<Shape> out;
  for (const Occluder& o : scene.occluders) {
    Shape s = o.shape;
    const double a = 0.5 * (1.0 - std::cos(2.0 * M_PI * (t_s / o.period_s + o.phase)));
    s.origin += a * o.offset;
    out.push_back(s);
  }
  return out;
}

}  // namespace collinear
