#include "estimation/errors.h"

namespace collinear {
namespace {
std::string FormatInputError(const std::string& file,
                             int line,
                             const std::string& field,
                             const std::string& what) {
  std::string where;
  if (!file.empty()) where += file;
  if (line > 0) where += (where.empty() ? "line " : ":") + std::to_string(line);
  if (!field.empty()) where += (where.empty() ? "field '" : ": field '") + field + "'";
  return where.empty() ? what : where + ": " + what;
}
}  // namespace

InputError::InputError(const std::string& file,
                       int line,
                       const std::string& field,
                       const std::string& what)
    : std::runtime_error(FormatInputError(file, line, field, what)),
      file_(file),
      line_(line),
      field_(field) {}

}  // namespace collinear
