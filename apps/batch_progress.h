// One progress line per solver iteration on stdout (cost, step, gradient, time), shared by the
// batch jobs (bal, survey) so that every long solve reports alike.
#ifndef COLLINEAR_APPS_BATCH_PROGRESS_H_
#define COLLINEAR_APPS_BATCH_PROGRESS_H_

#include <functional>

#include "estimation/problem_builder.h"

namespace collinear {
namespace apps {

// A callback for SolveOptions::progress / BalSolveOptions::progress that prints
// "iter N  cost C  |step| S  |gradient| G  time T s" and flushes.
std::function<void(const IterationProgress&)> StdoutProgress();

}  // namespace apps
}  // namespace collinear

#endif  // COLLINEAR_APPS_BATCH_PROGRESS_H_
