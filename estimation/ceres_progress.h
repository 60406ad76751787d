// Ceres' per-iteration summary forwarded as the builder's IterationProgress, shared by every job
// that runs a Ceres solve (the problem builder, BAL).
#ifndef COLLINEAR_ESTIMATION_CERES_PROGRESS_H_
#define COLLINEAR_ESTIMATION_CERES_PROGRESS_H_

#include <functional>

#include <ceres/iteration_callback.h>

#include "estimation/problem_builder.h"

namespace collinear {

class ProgressCallback : public ceres::IterationCallback {
 public:
  // fn must outlive the callback.
  explicit ProgressCallback(const std::function<void(const IterationProgress&)>& fn) : fn_(fn) {}
  ceres::CallbackReturnType operator()(const ceres::IterationSummary& s) override {
    IterationProgress p;
    p.iteration = s.iteration;
    p.cost = s.cost;
    p.step_norm = s.step_norm;
    p.gradient_max_norm = s.gradient_max_norm;
    p.time_s = s.cumulative_time_in_seconds;
    fn_(p);
    return ceres::SOLVER_CONTINUE;
  }

 private:
  const std::function<void(const IterationProgress&)>& fn_;
};

}  // namespace collinear

#endif  // COLLINEAR_ESTIMATION_CERES_PROGRESS_H_
