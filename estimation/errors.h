// Errors that are the user's mistake: a bad file, flag, value or geometry. They carry where the
// problem is (file, line, field, camera) so that the message names it. Broken invariants in our
// own code are CHECKs, not these.
#ifndef COLLINEAR_ESTIMATION_ERRORS_H_
#define COLLINEAR_ESTIMATION_ERRORS_H_

#include <stdexcept>
#include <string>

namespace collinear {

// Bad input: a malformed, truncated or inconsistent file, a missing or non-numeric field, an
// unknown camera, a wrong flag. Apps exit with status 2.
class InputError : public std::runtime_error {
 public:
  // file: path or "" ; line: 1-based, 0 when not applicable; field: column or key, "" when n/a.
  InputError(const std::string& file, int line, const std::string& field, const std::string& what);
  explicit InputError(const std::string& what) : InputError("", 0, "", what) {}

  const std::string& file() const { return file_; }
  int line() const { return line_; }
  const std::string& field() const { return field_; }

 private:
  std::string file_;
  int line_ = 0;
  std::string field_;
};

// Degenerate geometry or a solve that cannot be done: too few observations, coincident cameras,
// near-parallel rays, collinear control, a rank-deficient normal matrix, divergence. The message
// says what is wrong and with which camera or point. Apps exit with status 2.
class GeometryError : public std::runtime_error {
 public:
  explicit GeometryError(const std::string& what) : std::runtime_error(what) {}
};

}  // namespace collinear

#endif  // COLLINEAR_ESTIMATION_ERRORS_H_
