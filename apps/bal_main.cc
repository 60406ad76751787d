// collinear bal: solve a Bundle Adjustment in the Large problem with Ceres (SPARSE_SCHUR,
// SuiteSparse, points eliminated first, plain squared loss) and print initial and final cost,
// iterations and time.
#include <gflags/gflags.h>

#include <iomanip>
#include <iostream>

#include "apps/batch_progress.h"
#include "apps/common_flags.h"
#include "apps/mains.h"
#include "estimation/bal.h"
#include "estimation/errors.h"

// --input is shared with import-photomodeler (one definition per process).
DEFINE_string(input, "", "input file: a BAL problem (bal), a PhotoModeler text export (import-photomodeler)");
DEFINE_int32(threads, 2, "threads for the Jacobian evaluation and the Schur elimination");
DEFINE_int32(max_iterations, 50, "upper bound on Levenberg-Marquardt iterations");

namespace collinear {
namespace apps {
namespace {

BalSolveOptions OptionsFromFlags() {
  BalSolveOptions options;
  options.num_threads = FLAGS_threads;
  options.max_num_iterations = FLAGS_max_iterations;
  if (!FLAGS_quiet) options.progress = StdoutProgress();
  std::string error;
  if (!options.Check(&error)) throw InputError("", 0, "flags", error);
  return options;
}

}  // namespace

int BalMain() {
  if (FLAGS_input.empty()) throw InputError("", 0, "--input", "--input=FILE is required");
  const BalSolveOptions options = OptionsFromFlags();
  BalProblem problem = ReadBalProblem(FLAGS_input);
  std::cout << "BAL problem " << FLAGS_input << ": " << problem.num_cameras << " cameras, "
            << problem.num_points << " points, " << problem.observations.size()
            << " observations\n";
  const BalSolveSummary s = SolveBal(options, &problem);
  std::cout << std::setprecision(15) << "linear solver   " << s.linear_solver << "\n"
            << "initial cost    " << s.initial_cost << "  (half the sum of squared residuals, px^2)\n"
            << "final cost      " << s.final_cost << "\n"
            << "iterations      " << s.iterations << " (" << s.successful_iterations
            << " successful)\n"
            << std::setprecision(4) << "time            " << s.time_s << " s\n"
            << "termination     " << s.termination << "\n";
  return s.usable ? 0 : 1;
}

}  // namespace apps
}  // namespace collinear
