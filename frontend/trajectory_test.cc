// Trajectories: what each promises (views, lengths, end points, the tip on the cone), seeded.
#include "frontend/trajectory.h"

#include <gtest/gtest.h>

#include "estimation/errors.h"
#include "estimation/rig_io.h"
#include "tests/test_support.h"

namespace collinear {
namespace {

struct World {
  Scene scene;
  Rig rig;
};

World Load(const std::string& name) {
  World w;
  w.scene = ReadScene(testing::ConfigPath("scenes/" + name));
  w.rig = ReadRig(w.scene.rig_path);
  return w;
}

std::vector<TrajectorySample> Make(const World& w, TrajectoryKind kind, int frames = 0,
                                   uint64_t seed = 1) {
  TrajectoryOptions o;
  o.kind = kind;
  o.frames = frames;
  o.seed = seed;
  return MakeTrajectory(w.scene, w.rig, o);
}

TEST(TrajectoryTest, RandomWalkStaysSeenByTwoCamerasAndIsSmooth) {
  const World w = Load("room.yaml");
  const auto t = Make(w, TrajectoryKind::kRandomWalk);
  ASSERT_EQ(t.size(), 1022u);  // Figure 3.15
  double max_step = 0, path = 0;
  int not_side_on = 0;
  for (size_t i = 0; i < t.size(); ++i) {
    const Eigen::Vector3d& p = t[i].pose.position;
    EXPECT_GE(CamerasSeeing(w.rig, p, 40.0), 2) << "frame " << i;
    // ... and at least two of them see the stripes from the side in all but a few frames where
    // the turn rate limit lags (bit >= 68 degrees from the
    // line of sight), so that the BWB is not hidden behind the drill's own body.
    int side_on = 0;
    for (const Camera& c : w.rig.cameras) {
      PixelPoint px;
      if (c.ProjectToPixel(p, &px) != ProjectionStatus::kOk || !c.InImage(px)) continue;
      side_on += std::abs(t[i].pose.direction.dot((p - c.center()).normalized())) <
                 std::cos(68.0 * M_PI / 180.0);
    }
    not_side_on += side_on < 2;
    EXPECT_TRUE((p - w.scene.volume_min).minCoeff() >= 0 &&
                (w.scene.volume_max - p).minCoeff() >= 0)
        << "frame " << i;
    EXPECT_NEAR(t[i].pose.direction.norm(), 1.0, 1e-12);
    EXPECT_EQ(t[i].t_ns, static_cast<int64_t>(i) * 100000000);
    if (i > 0) {
      const double step = (p - t[i - 1].pose.position).norm();
      max_step = std::max(max_step, step);
      path += step;
      EXPECT_GT(t[i].pose.direction.dot(t[i - 1].pose.direction), 0.95) << "frame " << i;
    }
  }
  EXPECT_LE(not_side_on, 5) << "of 1022 frames";
  EXPECT_LT(max_step, 0.08);  // m per frame at 10 Hz
  EXPECT_GT(path, 5.0);       // it does move around
  // Seeded: same seed, same walk; another seed, another walk.
  const auto again = Make(w, TrajectoryKind::kRandomWalk, 50, 1);
  const auto other = Make(w, TrajectoryKind::kRandomWalk, 50, 2);
  EXPECT_EQ((again[49].pose.position - t[49].pose.position).norm(), 0.0);
  EXPECT_GT((other[49].pose.position - t[49].pose.position).norm(), 1e-3);
}

TEST(TrajectoryTest, LineIsTable43) {
  const World w = Load("stereo.yaml");
  const auto t = Make(w, TrajectoryKind::kLine);
  ASSERT_EQ(t.size(), 553u);
  EXPECT_NEAR((t.front().pose.position - Eigen::Vector3d(140.0, 249.0, 352.0)).norm(), 0, 1e-12);
  EXPECT_NEAR((t.back().pose.position - Eigen::Vector3d(144.0, 245.5, 350.5)).norm(), 0, 1e-12);
  EXPECT_NEAR((t.back().pose.position - t.front().pose.position).norm(), 5.523, 5e-4);
  for (const auto& s : t) EXPECT_EQ(CamerasSeeing(w.rig, s.pose.position, 0.0), 2);
}

TEST(TrajectoryTest, BookMoves0_1956mIn90Frames) {
  const World w = Load("stereo.yaml");
  const auto t = Make(w, TrajectoryKind::kBook);
  ASSERT_EQ(t.size(), 90u);
  double path = 0;
  for (size_t i = 1; i < t.size(); ++i) {
    path += (t[i].pose.position - t[i - 1].pose.position).norm();
  }
  EXPECT_NEAR(path, 0.1956, 1e-9);
  EXPECT_NEAR((t.back().pose.position - Eigen::Vector3d(146.726187, 246.223044, 351.503914)).norm(),
              0.0, 1e-12);
}

TEST(TrajectoryTest, TipTouchesTheCone) {
  const World w = Load("room.yaml");
  const auto t = Make(w, TrajectoryKind::kTipCone);
  ASSERT_EQ(t.size(), 100u);
  for (const auto& s : t) {
    EXPECT_NEAR((TargetTip(w.scene, s.pose) - w.scene.cone_target->apex).norm(), 0.0, 1e-12);
    EXPECT_LT(s.pose.direction.z(), -0.5);  // pointing down at the cone
  }
}

TEST(TrajectoryTest, MockupHoldsFourPositions) {
  const World w = Load("room.yaml");
  const auto t = Make(w, TrajectoryKind::kMockup, 8);
  ASSERT_EQ(t.size(), 8u);
  for (int i = 0; i < 8; ++i) {
    EXPECT_EQ((t[i].pose.position - w.scene.mockup_positions[i / 2].position).norm(), 0.0);
  }
}

TEST(TrajectoryTest, LeavingEveryViewIsAnError) {
  const World w = Load("room.yaml");  // Table 4.3's line lies outside the room
  try {
    Make(w, TrajectoryKind::kLine);
    FAIL();
  } catch (const GeometryError& e) {
    EXPECT_NE(std::string(e.what()).find("leaves every camera's view at frame 0"),
              std::string::npos)
        << e.what();
  }
  EXPECT_THROW(TrajectoryKindFromName("spiral"), InputError);
}

}  // namespace
}  // namespace collinear
