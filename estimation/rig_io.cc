#include "estimation/rig_io.h"

#include <cmath>
#include <set>

#include "estimation/atomic_file.h"
#include "estimation/errors.h"
#include "estimation/yaml_file.h"

namespace collinear {
namespace {

int LineOf(const YAML::Node& node) { return node.Mark().line >= 0 ? node.Mark().line + 1 : 0; }

double ReadDouble(const std::string& path, const YAML::Node& node, const std::string& field) {
  if (!node.IsScalar()) throw InputError(path, LineOf(node), field, "expected a number");
  double v;
  try {
    v = node.as<double>();
  } catch (const YAML::Exception&) {
    throw InputError(path, LineOf(node), field, "'" + node.Scalar() + "' is not a number");
  }
  if (!std::isfinite(v)) throw InputError(path, LineOf(node), field, "must be finite");
  return v;
}

template <int N>
void ReadParameterMap(const std::string& path,
                      const YAML::Node& node,
                      const std::string& block,
                      const char* (*name_of)(int),
                      const std::set<std::string>& required,
                      std::array<double, N>* values) {
  if (!node.IsMap()) {
    throw InputError(path, LineOf(node), block, "expected a map {" + std::string(name_of(0)) +
                                                    ": ..., ...}");
  }
  values->fill(0.0);
  std::set<std::string> seen;
  for (const auto& kv : node) {
    const std::string key = kv.first.as<std::string>();
    int index = -1;
    for (int i = 0; i < N; ++i) {
      if (key == name_of(i)) index = i;
    }
    if (index < 0) {
      std::string known;
      for (int i = 0; i < N; ++i) known += std::string(i ? ", " : "") + name_of(i);
      throw InputError(path, LineOf(kv.first), block + "." + key,
                       "unknown key (known: " + known + ")");
    }
    (*values)[index] = ReadDouble(path, kv.second, block + "." + key);
    seen.insert(key);
  }
  for (const std::string& r : required) {
    if (!seen.count(r)) throw InputError(path, LineOf(node), block + "." + r, "missing field");
  }
}

}  // namespace

RigFile ReadRigFile(const std::string& path, const RigReadOptions& options) {
  YAML::Node root = LoadYamlFile(path, "cannot open the rig file");
  if (!root.IsMap() || !root["cameras"]) {
    throw InputError(path, 1, "cameras", "missing the list 'cameras'");
  }
  const YAML::Node cams = root["cameras"];
  if (!cams.IsSequence() || cams.size() == 0) {
    throw InputError(path, LineOf(cams), "cameras", "expected a non-empty list of cameras");
  }
  static const std::set<std::string> kKeys = {"name",      "image_size", "pixel_size_mm", "iop",
                                              "eop",       "iop_sigma",  "eop_sigma"};
  RigFile out;
  out.path = path;
  std::set<std::string> names;
  for (size_t i = 0; i < cams.size(); ++i) {
    const YAML::Node c = cams[i];
    const std::string where = "cameras[" + std::to_string(i) + "]";
    if (!c.IsMap()) throw InputError(path, LineOf(c), where, "expected a map");
    for (const auto& kv : c) {
      const std::string key = kv.first.as<std::string>();
      if (!kKeys.count(key)) throw InputError(path, LineOf(kv.first), where + "." + key,
                                              "unknown key");
    }
    if (!c["name"] || !c["name"].IsScalar() || c["name"].Scalar().empty()) {
      throw InputError(path, LineOf(c), where + ".name", "missing camera name");
    }
    const std::string name = c["name"].Scalar();
    if (!names.insert(name).second) {
      throw InputError(path, LineOf(c["name"]), where + ".name", "camera '" + name +
                                                                     "' appears twice");
    }
    const std::string cw = "camera " + name;
    ImageSize size;
    double pixel_size_mm = 0.0;
    if (c["image_size"]) {
      const YAML::Node s = c["image_size"];
      if (!s.IsSequence() || s.size() != 2) {
        throw InputError(path, LineOf(s), cw + ".image_size", "expected [nCols, nRows]");
      }
      const double cols = ReadDouble(path, s[0], cw + ".image_size");
      const double rows = ReadDouble(path, s[1], cw + ".image_size");
      if (cols < 1 || rows < 1 || cols != std::floor(cols) || rows != std::floor(rows) ||
          cols > 1e6 || rows > 1e6) {
        throw InputError(path, LineOf(s), cw + ".image_size",
                         "expected two positive integers [nCols, nRows]");
      }
      size.cols = static_cast<int>(cols);
      size.rows = static_cast<int>(rows);
    }
    if (c["pixel_size_mm"]) {
      pixel_size_mm = ReadDouble(path, c["pixel_size_mm"], cw + ".pixel_size_mm");
      if (!(pixel_size_mm > 0.0) || pixel_size_mm > 1.0) {
        throw InputError(path, LineOf(c["pixel_size_mm"]), cw + ".pixel_size_mm",
                         "must be in (0, 1] mm (a pixel size in mm, e.g. 0.0035)");
      }
    }
    if ((size.cols > 0) != (pixel_size_mm > 0.0)) {
      throw InputError(path, LineOf(c), cw,
                       "give both image_size and pixel_size_mm, or neither");
    }
    if (options.require_image_geometry && size.cols == 0) {
      throw InputError(path, LineOf(c), cw + ".image_size",
                       "missing image_size and pixel_size_mm (needed for pixel observations)");
    }
    if (!c["iop"]) throw InputError(path, LineOf(c), cw + ".iop", "missing field");
    Iop iop;
    ReadParameterMap<kNumIop>(path, c["iop"], cw + ".iop", &IopName, {"f"}, &iop.v);
    if (!(iop.f() > 0.0)) {
      throw InputError(path, LineOf(c["iop"]), cw + ".iop.f", "the focal length must be > 0 mm");
    }
    Eop eop;
    const bool has_eop = static_cast<bool>(c["eop"]);
    if (has_eop) {
      ReadParameterMap<kNumEop>(path, c["eop"], cw + ".eop", &EopName,
                                {"omega", "phi", "kappa", "XL", "YL", "ZL"}, &eop.v);
    } else if (options.require_eop) {
      throw InputError(path, LineOf(c), cw + ".eop", "missing field");
    }
    Camera camera(name, iop, eop, size, pixel_size_mm);
    if (c["iop_sigma"]) {
      Iop s;
      ReadParameterMap<kNumIop>(path, c["iop_sigma"], cw + ".iop_sigma", &IopName, {}, &s.v);
      camera.set_iop_sigma(s);
    }
    if (c["eop_sigma"]) {
      Eop s;
      ReadParameterMap<kNumEop>(path, c["eop_sigma"], cw + ".eop_sigma", &EopName, {}, &s.v);
      camera.set_eop_sigma(s);
    }
    out.rig.cameras.push_back(std::move(camera));
    out.has_eop.push_back(has_eop);
  }
  return out;
}

namespace {
template <typename Params>
void EmitParams(YAML::Emitter& out, const char* key, const Params& p, int n,
                const char* (*name_of)(int)) {
  out << YAML::Key << key << YAML::Value << YAML::Flow << YAML::BeginMap;
  for (int i = 0; i < n; ++i) out << YAML::Key << name_of(i) << YAML::Value << p[i];
  out << YAML::EndMap;
}
}  // namespace

void EmitCamera(YAML::Emitter& out, const Camera& camera) {
  out << YAML::BeginMap;
  out << YAML::Key << "name" << YAML::Value << camera.name();
  if (camera.has_image_geometry()) {
    out << YAML::Key << "image_size" << YAML::Value << YAML::Flow << YAML::BeginSeq
        << camera.image_size().cols << camera.image_size().rows << YAML::EndSeq;
    out << YAML::Key << "pixel_size_mm" << YAML::Value << camera.pixel_size_mm();
  }
  EmitParams(out, "iop", camera.iop(), kNumIop, &IopName);
  EmitParams(out, "eop", camera.eop(), kNumEop, &EopName);
  if (camera.iop_sigma()) EmitParams(out, "iop_sigma", *camera.iop_sigma(), kNumIop, &IopName);
  if (camera.eop_sigma()) EmitParams(out, "eop_sigma", *camera.eop_sigma(), kNumEop, &EopName);
  out << YAML::EndMap;
}

void WriteRig(const std::string& path, const Rig& rig) {
  YAML::Emitter out;
  out.SetDoublePrecision(15);
  out << YAML::BeginMap << YAML::Key << "cameras" << YAML::Value << YAML::BeginSeq;
  for (const Camera& c : rig.cameras) EmitCamera(out, c);
  out << YAML::EndSeq << YAML::EndMap;
  WriteFileAtomic(path, std::string(out.c_str()) + "\n");
}

}  // namespace collinear
