// collinear intersect: space intersection of every point of every frame by LESS (Eq. 2.19-2.21).
//
//   collinear intersect --rig=R --observations=O --output=P.csv [--solver=less]
//
// Writes P.csv with the header frame,point,X,Y,Z,sX,sY,sZ,sigma0,n_cameras: X, Y, Z in m; sX,
// sY, sZ the sigmas from D = sigma0^2 N^-1 with the a priori sigma0 = 1 and the observation
// sigmas (m); sigma0 the estimated sqrt of the reference variance (redundancy 2 n_cameras - 3);
// frame empty when the observation file has no frame column. A point seen by one camera only is
// bad input (exit 2, naming its line); so is degenerate geometry.
#include <cmath>
#include <iostream>

#include "apps/common_flags.h"
#include "apps/mains.h"
#include "apps/report.h"
#include "estimation/errors.h"
#include "estimation/intersection.h"
#include "estimation/observations_io.h"
#include "estimation/rig_io.h"

namespace collinear {
namespace apps {

int IntersectMain() {
  const std::string rig_path = RequiredFlag("rig", FLAGS_rig);
  const std::string obs_path = RequiredFlag("observations", FLAGS_observations);
  const std::string out_path = RequiredFlag("output", FLAGS_output);
  SolverFromName(FLAGS_solver);  // only LESS so far
  const IntersectionOptions options = IntersectionOptionsFromFlags();

  const Rig rig = ReadRig(rig_path);
  const std::vector<Observation> obs = ReadObservations(obs_path, rig, ObservationOptionsFromFlags());
  const std::vector<ObservationGroup> groups = GroupByFramePoint(obs);
  CheckPartners(groups, obs, rig, obs_path);

  // Solve everything before the output file is opened: a degenerate point leaves no file.
  const std::vector<IntersectionResult> results =
      IntersectGroups(rig, obs, groups, options, obs_path);
  WriteIntersectedPoints(out_path, groups, results);

  if (!FLAGS_quiet) {
    std::vector<double> sx, sy, sz, s0;
    for (const IntersectionResult& r : results) {
      sx.push_back(std::sqrt(r.covariance(0, 0)));
      sy.push_back(std::sqrt(r.covariance(1, 1)));
      sz.push_back(std::sqrt(r.covariance(2, 2)));
      if (std::isfinite(r.sigma0_hat)) s0.push_back(r.sigma0_hat);
    }
    size_t frames = 0;
    for (size_t i = 0; i < groups.size(); ++i) {
      frames += (i == 0 || groups[i].frame != groups[i - 1].frame);
    }
    double ss0 = 0.0, max_s0 = 0.0;
    size_t worst = 0;
    for (size_t i = 0; i < results.size(); ++i) {
      if (!std::isfinite(results[i].sigma0_hat)) continue;
      ss0 += results[i].sigma0_hat * results[i].sigma0_hat;
      if (results[i].sigma0_hat > max_s0) {
        max_s0 = results[i].sigma0_hat;
        worst = i;
      }
    }
    std::cout << "intersect (" << SolverName(Solver::kLess) << "): " << groups.size()
              << " points in " << frames << " frame(s) from " << obs.size()
              << " observations -> " << out_path << "\n"
              << Format("  median sigma X, Y, Z: %.3f, %.3f, %.3f mm (a priori sigma0 = 1)\n",
                        1e3 * Median(sx), 1e3 * Median(sy), 1e3 * Median(sz));
    if (!s0.empty()) {
      std::cout << Format("  estimated sigma0: median %.3f, rms %.3f, max %.3f (point %s)\n",
                          Median(s0), std::sqrt(ss0 / s0.size()), max_s0,
                          groups[worst].point.c_str());
    }
  }
  return 0;
}

}  // namespace apps
}  // namespace collinear
