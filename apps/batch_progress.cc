#include "apps/batch_progress.h"

#include <cstdio>

namespace collinear {
namespace apps {

std::function<void(const IterationProgress&)> StdoutProgress() {
  return [](const IterationProgress& p) {
    std::printf("iter %3d  cost %.6e  |step| %.3e  |gradient| %.3e  time %.3f s\n", p.iteration,
                p.cost, p.step_norm, p.gradient_max_norm, p.time_s);
    std::fflush(stdout);
  };
}

}  // namespace apps
}  // namespace collinear
