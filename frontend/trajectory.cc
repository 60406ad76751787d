#include "frontend/trajectory.h"

#include <algorithm>
#include <cmath>
#include <random>
#include <sstream>

#include "estimation/errors.h"

namespace collinear {

const char* TrajectoryKindName(TrajectoryKind kind) {
  switch (kind) {
    case TrajectoryKind::kRandomWalk:
      return "random_walk";
    case TrajectoryKind::kMockup:
      return "mockup";
    case TrajectoryKind::kTipCone:
      return "tip_cone";
    case TrajectoryKind::kLine:
      return "line";
    case TrajectoryKind::kBook:
      return "book";
  }
  return "?";
}

TrajectoryKind TrajectoryKindFromName(const std::string& name) {
  for (TrajectoryKind k : {TrajectoryKind::kRandomWalk, TrajectoryKind::kMockup,
                           TrajectoryKind::kTipCone, TrajectoryKind::kLine,
                           TrajectoryKind::kBook}) {
    if (name == TrajectoryKindName(k)) return k;
  }
  throw InputError("", 0, "--trajectory",
                   "unknown trajectory '" + name +
                       "' (random_walk, mockup, tip_cone, line, book)");
}

int DefaultTrajectoryFrames(TrajectoryKind kind) {
  switch (kind) {
    case TrajectoryKind::kRandomWalk:
      return 1022;  // Figure 3.15
    case TrajectoryKind::kMockup:
      return 100;   // four positions, 25 frames each
    case TrajectoryKind::kTipCone:
      return 100;
    case TrajectoryKind::kLine:
      return 553;   // Table 4.3
    case TrajectoryKind::kBook:
      return 90;    // section 4.3.3
  }
  return 100;
}

bool TrajectoryOptions::Check(std::string* error) const {
  auto fail = [&](const std::string& m) {
    if (error) *error = m;
    return false;
  };
  if (frames < 0) return fail("frames must not be negative");
  if (!(speed_mps > 0.0) || !std::isfinite(speed_mps)) return fail("speed_mps must be positive");
  if (min_cameras < 1) return fail("min_cameras must be at least 1");
  if (!(margin_px >= 0.0)) return fail("margin_px must not be negative");
  return true;
}

int CamerasSeeing(const Rig& rig, const Eigen::Vector3d& point, double margin_px) {
  int n = 0;
  for (const Camera& c : rig.cameras) {
    PixelPoint px;
    if (c.ProjectToPixel(point, &px) != ProjectionStatus::kOk) continue;
    if (px.c >= margin_px - 0.5 && px.r >= margin_px - 0.5 &&
        px.c <= c.image_size().cols - 0.5 - margin_px &&
        px.r <= c.image_size().rows - 0.5 - margin_px) {
      ++n;
    }
  }
  return n;
}

namespace {

Eigen::Vector3d Direction(double yaw, double pitch) {
  return {std::cos(pitch) * std::cos(yaw), std::cos(pitch) * std::sin(yaw), std::sin(pitch)};
}

// Cameras that see a point inside their image (margin_px) with the bit direction at least 68
// degrees from the line of sight: the striped chuck from its side, clear of the wider body
// behind it (radius 0.045 m against 0.025 m), which hides it at shallower angles.
int SideOn(const Rig& rig, const Eigen::Vector3d& p, const Eigen::Vector3d& u, double margin_px) {
  int n = 0;
  for (const Camera& c : rig.cameras) {
    Rig one;
    one.cameras = {c};
    if (CamerasSeeing(one, p, margin_px) == 1 &&
        std::abs(u.dot((p - c.center()).normalized())) < std::cos(68.0 * M_PI / 180.0)) {
      ++n;
    }
  }
  return n;
}

std::vector<TargetPose> RandomWalk(const Scene& scene, const Rig& rig,
                                   const TrajectoryOptions& o, int frames) {
  std::mt19937_64 rng(o.seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> uniform(0.0, 1.0);
  const double margin = 0.05;
  const Eigen::Vector3d lo = scene.volume_min + Eigen::Vector3d::Constant(margin);
  const Eigen::Vector3d hi = scene.volume_max - Eigen::Vector3d::Constant(margin);
  auto seen = [&](const Eigen::Vector3d& p) {
    return CamerasSeeing(rig, p, o.margin_px) >= o.min_cameras;
  };
  Eigen::Vector3d p = 0.5 * (lo + hi);
  for (int tries = 0; !seen(p); ++tries) {
    if (tries > 2000) {
      throw GeometryError("random walk: no point of the scene volume is seen by " +
                          std::to_string(o.min_cameras) + " cameras of " + scene.rig_path);
    }
    for (int a = 0; a < 3; ++a) p[a] = lo[a] + uniform(rng) * (hi[a] - lo[a]);
  }
  const double dt = 1.0 / scene.frame_rate_hz;
  const double tau_s = 1.5;  // correlation time of the velocity (Ornstein-Uhlenbeck)
  const double sigma = o.speed_mps * std::sqrt(2.0 / tau_s);
  Eigen::Vector3d v = Eigen::Vector3d::Zero();
  double yaw = 2.0 * M_PI * uniform(rng), yaw_rate = 0.0;
  double pitch = -0.15, roll = 0.0;
  std::vector<TargetPose> out;
  for (int i = 0; i < frames; ++i) {
    TargetPose pose;
    pose.position = p;
    pose.direction = Direction(yaw, pitch);
    pose.roll_rad = roll;
    out.push_back(pose);
    for (int attempt = 0; attempt < 50; ++attempt) {
      Eigen::Vector3d vn = v - v * (dt / tau_s);
      for (int a = 0; a < 3; ++a) vn[a] += sigma * std::sqrt(dt) * normal(rng);
      Eigen::Vector3d pn = p + vn * dt;
      for (int a = 0; a < 3; ++a) {
        if (pn[a] < lo[a] || pn[a] > hi[a]) {
          vn[a] = -vn[a];
          pn[a] = std::clamp(p[a] + vn[a] * dt, lo[a], hi[a]);
        }
      }
      if (seen(pn)) {
        p = pn;
        v = vn;
        break;
      }
      v = -v;  // turn back into the seen volume and draw again
    }
    // The orientation turns smoothly; a turn that would show the stripes end-on to all but one
    // camera is reversed, so the BWB stays visible from the side in min_cameras cameras where
    // the position allows.
    for (int attempt = 0; attempt < 20; ++attempt) {
      double rate = yaw_rate + (-yaw_rate * dt / 2.0 + 0.5 * std::sqrt(dt) * normal(rng));
      double pn = pitch + (-(pitch + 0.15) * dt / 2.0 + 0.25 * std::sqrt(dt) * normal(rng));
      pn = std::clamp(pn, -0.6, 0.2);
      const double yn = yaw + rate * dt;
      if (SideOn(rig, p, Direction(yn, pn), o.margin_px) >= o.min_cameras || attempt == 19) {
        yaw_rate = rate;
        yaw = yn;
        pitch = pn;
        break;
      }
      yaw_rate = -yaw_rate;
    }
    if (SideOn(rig, p, Direction(yaw, pitch), o.margin_px) < o.min_cameras) {
      // Still end-on to too many cameras (the position moved on): turn towards the nearest
      // heading that shows the stripes from the side, at most 0.15 rad per frame.
      for (int step = 1; step <= 36; ++step) {
        bool found = false;
        for (int sign : {1, -1}) {
          const double delta = sign * step * 5.0 * M_PI / 180.0;
          if (SideOn(rig, p, Direction(yaw + delta, pitch), o.margin_px) >= o.min_cameras) {
            yaw += std::clamp(delta, -0.15, 0.15);
            yaw_rate = 0.0;
            found = true;
            break;
          }
        }
        if (found) break;
      }
    }
    roll += -roll * dt / 3.0 + 0.2 * std::sqrt(dt) * normal(rng);
    roll = std::clamp(roll, -0.5, 0.5);
  }
  return out;
}

// Constant speed from a (frame 0) to b (the last frame), fixed direction.
std::vector<TargetPose> StraightLine(const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                                     const Eigen::Vector3d& direction, int frames) {
  std::vector<TargetPose> poses;
  TargetPose pose;
  pose.direction = direction;
  for (int i = 0; i < frames; ++i) {
    const double s = frames > 1 ? i / double(frames - 1) : 0.0;
    pose.position = a + s * (b - a);
    poses.push_back(pose);
  }
  return poses;
}

}  // namespace

std::vector<TrajectorySample> MakeTrajectory(const Scene& scene, const Rig& rig,
                                             const TrajectoryOptions& options) {
  std::string error;
  if (!options.Check(&error)) throw InputError("", 0, "trajectory options", error);
  if (scene.target == TargetKind::kNone) {
    throw InputError(scene.path, 0, "target", "the scene has no target to move");
  }
  const int frames = options.frames > 0 ? options.frames : DefaultTrajectoryFrames(options.kind);
  std::vector<TargetPose> poses;
  switch (options.kind) {
    case TrajectoryKind::kRandomWalk:
      poses = RandomWalk(scene, rig, options, frames);
      break;
    case TrajectoryKind::kMockup: {
      if (scene.mockup_positions.empty()) {
        throw InputError(scene.path, 0, "mockup_positions",
                         "the mockup trajectory needs mockup_positions in the scene");
      }
      const int n = static_cast<int>(scene.mockup_positions.size());
      for (int i = 0; i < frames; ++i) {
        poses.push_back(scene.mockup_positions[std::min(n - 1, i * n / frames)]);
      }
      break;
    }
    case TrajectoryKind::kTipCone: {
      if (!scene.cone_target) {
        throw InputError(scene.path, 0, "cone_target", "the tip_cone trajectory needs a cone_target");
      }
      std::mt19937_64 rng(options.seed);
      std::uniform_real_distribution<double> uniform(0.0, 2.0 * M_PI);
      const double az0 = uniform(rng), ph = uniform(rng);
      const double length = (TargetTip(scene, TargetPose{}) - TargetPose{}.position).norm();
      for (int i = 0; i < frames; ++i) {
        const double t = i / scene.frame_rate_hz;
        const double el = (50.0 + 12.0 * std::sin(2 * M_PI * t / 7.0 + ph)) * M_PI / 180.0;
        const double az = az0 + 70.0 * M_PI / 180.0 * std::sin(2 * M_PI * t / 11.0);
        TargetPose pose;
        pose.direction = Direction(az, -el);
        pose.position = scene.cone_target->apex - length * pose.direction;
        pose.roll_rad = 0.2 * std::sin(2 * M_PI * t / 5.0);
        poses.push_back(pose);
      }
      break;
    }
    case TrajectoryKind::kLine: {
      const Eigen::Vector3d a(140.0, 249.0, 352.0), b(144.0, 245.5, 350.5);  // Table 4.3
      poses = StraightLine(a, b, scene.target == TargetKind::kBook
                                     ? Eigen::Vector3d(1.0, -0.12, 0.0).normalized()
                                     : Eigen::Vector3d(0.0, 1.0, 0.0),
                           frames);
      break;
    }
    case TrajectoryKind::kBook: {
      // Ends at Table 4.4's last position, 0.1956 m of straight travel (section 4.3.3).
      const Eigen::Vector3d end(146.726187, 246.223044, 351.503914);
      const Eigen::Vector3d motion = Eigen::Vector3d(0.15, -0.8, 0.55).normalized();
      const Eigen::Vector3d start = end - 0.1956 * motion;
      poses = StraightLine(start, end, scene.target == TargetKind::kBook
                                           ? Eigen::Vector3d(1.0, -0.12, 0.05).normalized()
                                           : Eigen::Vector3d(0.0, 1.0, 0.0),
                           frames);
      break;
    }
  }
  std::vector<TrajectorySample> out;
  for (int i = 0; i < frames; ++i) {
    const Eigen::Vector3d room_offset = (poses[i].position - scene.room.origin).cwiseAbs();
    const bool in_room = (scene.room.size - room_offset).minCoeff() > 0.0;
    if (!in_room || CamerasSeeing(rig, poses[i].position, 0.0) == 0) {
      std::ostringstream msg;
      msg.precision(10);
      msg << "trajectory '" << TrajectoryKindName(options.kind)
          << "' leaves every camera's view at frame " << i << ": the target point ("
          << poses[i].position.x() << ", " << poses[i].position.y() << ", "
          << poses[i].position.z() << ") "
          << (in_room ? "projects into no image of " + scene.rig_path
                      : std::string("lies outside the room of ") + scene.path);
      throw GeometryError(msg.str());
    }
    TrajectorySample s;
    s.frame = i;
    s.t_ns = static_cast<int64_t>(std::llround(i * 1e9 / scene.frame_rate_hz));
    s.pose = poses[i];
    out.push_back(s);
  }
  return out;
}

}  // namespace collinear
