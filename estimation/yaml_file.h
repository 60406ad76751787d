// Reading a YAML file with the project's errors (estimation/errors.h): for the rig, scene and
// dataset readers.
#ifndef COLLINEAR_ESTIMATION_YAML_FILE_H_
#define COLLINEAR_ESTIMATION_YAML_FILE_H_

#include <string>

#include <yaml-cpp/yaml.h>

namespace collinear {

// The parsed file. Throws InputError(path, 0, "", cannot_open) when it cannot be opened (e.g.
// "cannot open the rig file") and InputError(path, line, "", "malformed YAML: ...") naming the
// 1-based line when it does not parse.
YAML::Node LoadYamlFile(const std::string& path, const std::string& cannot_open);

}  // namespace collinear

#endif  // COLLINEAR_ESTIMATION_YAML_FILE_H_
