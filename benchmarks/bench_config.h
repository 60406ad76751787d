// Where the benchmarks find the project's configs/: run them from the source folder, or set
// COLLINEAR_SOURCE_DIR.
#ifndef COLLINEAR_BENCHMARKS_BENCH_CONFIG_H_
#define COLLINEAR_BENCHMARKS_BENCH_CONFIG_H_

#include <cstdlib>
#include <string>

namespace collinear {
namespace bench {

// COLLINEAR_SOURCE_DIR/configs/name, or ./configs/name when it is not set.
inline std::string ConfigPath(const std::string& name) {
  const char* root = std::getenv("COLLINEAR_SOURCE_DIR");
  return std::string(root ? root : ".") + "/configs/" + name;
}

}  // namespace bench
}  // namespace collinear

#endif  // COLLINEAR_BENCHMARKS_BENCH_CONFIG_H_
