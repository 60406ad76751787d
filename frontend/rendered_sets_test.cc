// RenderWalk (frontend/rendered_sets.h): the frames it renders are the random walk's (against
// MakeTrajectory called here), its sets are RenderFrameSet's renders of them (pixel for pixel),
// the sets it is told are missing carry no image, its choose hook picks the stretch, and a
// stretch past the walk's end is an InputError.
#include "frontend/rendered_sets.h"

#include <gtest/gtest.h>

#include <opencv2/core.hpp>

#include "estimation/errors.h"
#include "estimation/rig_io.h"
#include "tests/test_support.h"

namespace collinear {
namespace {

TEST(RenderWalkTest, RendersTheWalksFramesAndLeavesTheMissingSetsEmpty) {
  const std::string path = testing::ConfigPath("scenes/room.yaml");
  RenderWalkOptions o;
  o.seed = 3;
  o.first = 40;
  o.count = 3;
  o.walk_frames = 60;
  o.missing = [](int i) { return i == 1; };
  int walk_size = 0;
  o.choose = [&](const std::vector<TrajectorySample>& walk, const Renderer& renderer, int* first,
                 int* count) {
    walk_size = static_cast<int>(walk.size());
    EXPECT_EQ(*first, 40);
    EXPECT_EQ(*count, 3);
    *first = 41;  // one later
  };
  const RenderedWalk w = RenderWalk(path, o);
  EXPECT_EQ(walk_size, 60);

  // The reference: the same walk and renderer, built here.
  const Scene scene = ReadScene(path);
  const Rig rig = ReadRig(scene.rig_path);
  TrajectoryOptions t;
  t.seed = 3;
  t.frames = 60;
  const std::vector<TrajectorySample> walk = MakeTrajectory(scene, rig, t);
  RenderOptions ro;
  ro.format = PixelFormat::kRgb8;
  ro.seed = 3;
  Renderer renderer(scene, rig, ro);

  ASSERT_EQ(w.rig.cameras.size(), rig.cameras.size());
  ASSERT_EQ(w.samples.size(), 3u);
  ASSERT_EQ(w.sets.size(), 3u);
  for (int i = 0; i < 3; ++i) {
    SCOPED_TRACE("set " + std::to_string(i));
    const TrajectorySample& s = walk[41 + i];
    EXPECT_EQ(w.samples[i].frame, s.frame);
    EXPECT_EQ(w.samples[i].t_ns, s.t_ns);
    EXPECT_EQ(w.samples[i].pose.position, s.pose.position);
    const FrameSet& set = w.sets[i];
    EXPECT_EQ(set.index, i);
    EXPECT_EQ(set.t_ns, s.t_ns);
    ASSERT_EQ(set.frames.size(), rig.cameras.size());
    const FrameSet reference = RenderFrameSet(&renderer, s, i);
    for (size_t k = 0; k < set.frames.size(); ++k) {
      const Frame& f = set.frames[k];
      EXPECT_EQ(f.camera, rig.cameras[k].name());
      EXPECT_EQ(f.frame_id, s.frame);
      EXPECT_EQ(f.t_ns, s.t_ns);
      EXPECT_EQ(f.format, PixelFormat::kRgb8);
      if (i == 1) {
        EXPECT_EQ(f.status, FrameStatus::kMissing);
        EXPECT_TRUE(f.image.empty());
      } else {
        EXPECT_EQ(f.status, FrameStatus::kOk);
        ASSERT_EQ(f.image.size(), reference.frames[k].image.size());
        ASSERT_EQ(f.image.type(), CV_8UC3);
        EXPECT_EQ(cv::norm(f.image, reference.frames[k].image, cv::NORM_INF), 0.0);
      }
    }
  }
}

TEST(RenderWalkTest, AStretchPastTheWalksEndIsAnInputError) {
  RenderWalkOptions o;
  o.first = 9;
  o.count = 2;
  o.walk_frames = 10;
  EXPECT_THROW(RenderWalk(testing::ConfigPath("scenes/room.yaml"), o), InputError);
}

}  // namespace
}  // namespace collinear
