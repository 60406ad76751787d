// A prior value +- sigma on components of a parameter block: the light type shared by the
// problem builder's config (problem_builder.h) and the Ceres cost function (residuals.h), kept
// apart so that including the builder's API does not pull in Ceres' autodiff headers.
#ifndef COLLINEAR_ESTIMATION_PARAMETER_PRIOR_H_
#define COLLINEAR_ESTIMATION_PARAMETER_PRIOR_H_

namespace collinear {

struct PriorComponent {
  int index = 0;       // index into the block (IopIndex, EopIndex, or X/Y/Z)
  double value = 0.0;  // prior value, in the block's unit
  double sigma = 1.0;  // prior sigma, same unit, > 0
};

}  // namespace collinear

#endif  // COLLINEAR_ESTIMATION_PARAMETER_PRIOR_H_
