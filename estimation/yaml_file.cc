#include "estimation/yaml_file.h"

#include "estimation/errors.h"

namespace collinear {

YAML::Node LoadYamlFile(const std::string& path, const std::string& cannot_open) {
  try {
    return YAML::LoadFile(path);
  } catch (const YAML::BadFile&) {
    throw InputError(path, 0, "", cannot_open);
  } catch (const YAML::Exception& e) {
    throw InputError(path, e.mark.line + 1, "", "malformed YAML: " + e.msg);
  }
}

}  // namespace collinear
