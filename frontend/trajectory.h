// Trajectories of the target (issue 4 §1), seeded and reproducible:
//   random_walk  a smooth random walk inside the scene's volume, the BWB centre always in the
//                images of at least two cameras (Figure 3.15: 1022 frames by default);
//   mockup       the four static mock-up positions of the accuracy test (scene mockup_positions);
//   tip_cone     the drill-bit tip touching the fixed cone target while the drill swings about it;
//   line         Table 4.3's straight line, (140.0, 249.0, 352.0) -> (144.0, 245.5, 350.5), 553
//                frames;
//   book         the book marker moving 0.1956 m in 90 frames, ending at Table 4.4's position.
#ifndef COLLINEAR_FRONTEND_TRAJECTORY_H_
#define COLLINEAR_FRONTEND_TRAJECTORY_H_

#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "estimation/camera.h"
#include "frontend/scene.h"

namespace collinear {

enum class TrajectoryKind { kRandomWalk, kMockup, kTipCone, kLine, kBook };
const char* TrajectoryKindName(TrajectoryKind kind);
// Throws InputError for an unknown name.
TrajectoryKind TrajectoryKindFromName(const std::string& name);
// The number of frames of a trajectory when none is asked for.
int DefaultTrajectoryFrames(TrajectoryKind kind);

struct TrajectoryOptions {
  TrajectoryKind kind = TrajectoryKind::kRandomWalk;
  int frames = 0;              // number of frames; 0 = the trajectory's default
  uint64_t seed = 1;           // every random choice
  double speed_mps = 0.15;     // random walk: RMS speed, m/s
  int min_cameras = 2;         // random walk: cameras that must see the BWB centre
  double margin_px = 40.0;     // random walk: distance from the image border that counts as seen

  bool Check(std::string* error) const;
};

struct TrajectorySample {
  int64_t frame = 0;
  int64_t t_ns = 0;   // scene time, ns (frame / scene frame rate)
  TargetPose pose;
};

// The cameras of rig in whose image (at least margin_px inside the border) a point projects.
int CamerasSeeing(const Rig& rig, const Eigen::Vector3d& point, double margin_px);

// Generates the trajectory. Throws InputError for bad options or a scene without what the
// trajectory needs (no target, no cone target, no mock-up positions), and GeometryError naming
// the first frame whose target point is seen by no camera ("leaves every camera's view").
std::vector<TrajectorySample> MakeTrajectory(const Scene& scene, const Rig& rig,
                                             const TrajectoryOptions& options);

}  // namespace collinear

#endif  // COLLINEAR_FRONTEND_TRAJECTORY_H_
