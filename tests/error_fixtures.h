// The message of the error a call throws, for tests of degenerate geometry and bad input.
#ifndef COLLINEAR_TESTS_ERROR_FIXTURES_H_
#define COLLINEAR_TESTS_ERROR_FIXTURES_H_

#include <string>

namespace collinear {
namespace testing {

// f's Error's what(), or "no <name>" when f returns (or throws something else: it propagates).
template <typename Error, typename F>
std::string ErrorMessage(F&& f, const std::string& name) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return "no " + name;
}

}  // namespace testing
}  // namespace collinear

#endif  // COLLINEAR_TESTS_ERROR_FIXTURES_H_
