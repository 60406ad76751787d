// The tracker's joint tracking stage hook (frontend/geometry_stage.h) with stand-ins: a motion
// stage that predicts the true projections of a known trajectory, and camera stages that report
// the hint they were given as their match. Checks that the joint prediction, not the projection
// of the previous fix, reaches the cameras, that the stage is asked only after a fix, and that
// it sees every frame set's final point. Plus the factory's errors.
#include "frontend/geometry_stage.h"

#include <gtest/gtest.h>

#include <mutex>

#include "estimation/errors.h"
#include "estimation/rig_io.h"
#include "frontend/tracker.h"
#include "tests/frame_set_fixtures.h"
#include "tests/test_support.h"

namespace collinear {
namespace {

Eigen::Vector3d TruthAt(int64_t frame) {
  return {149.5 + 0.02 * frame, 246.7 - 0.015 * frame, 351.3 + 0.01 * frame};
}

PixelPoint Project(const Camera& cam, const Eigen::Vector3d& X) {
  PixelPoint p;
  EXPECT_EQ(cam.ProjectToPixel(X, &p), ProjectionStatus::kOk);
  return p;
}

// Reports its hint as the match; without a hint (first frame) the true projection.
class EchoCamera : public CameraProcessor {
 public:
  explicit EchoCamera(const Camera& cam) : cam_(cam) {}
  CameraOutput Process(const Frame& frame, const CameraHint& hint) override {
    CameraOutput out;
    CameraMatch m;
    m.pixel = hint.predicted ? *hint.predicted : Project(cam_, TruthAt(frame.frame_id));
    m.score = 0.9;
    m.sigma_px = 0.3;
    m.from_tracking = hint.predicted.has_value();
    out.mode = hint.predicted ? "tracking" : "detection";
    out.candidates.push_back(m);
    std::lock_guard<std::mutex> lock(mu_);
    hints_.push_back(hint.predicted);
    return out;
  }
  bool Research(const PixelPoint&, CameraMatch*) override { return false; }
  void Feedback(const CameraRefinement&) override {}
  std::vector<std::optional<PixelPoint>> hints() {
    std::lock_guard<std::mutex> lock(mu_);
    return hints_;
  }

 private:
  Camera cam_;
  std::mutex mu_;
  std::vector<std::optional<PixelPoint>> hints_;
};

// Predicts the true projections of the frame set's frame, except on frames where it "fails".
class TruthStage : public MotionStage {
 public:
  TruthStage(const Rig& rig, int fail_frame) : rig_(rig), fail_frame_(fail_frame) {}
  std::optional<std::vector<std::optional<PixelPoint>>> Predict(const FrameSet& set) override {
    ++attempted_;
    asked_.push_back(set.index);
    if (set.index == fail_frame_) return std::nullopt;
    ++predicted_;
    std::vector<std::optional<PixelPoint>> p;
    for (const Camera& cam : rig_.cameras) p.push_back(Project(cam, TruthAt(set.index)));
    return p;
  }
  void Feedback(const FrameSet& set, const std::optional<Eigen::Vector3d>& fix) override {
    fed_.emplace_back(set.index, fix);
  }
  int predicted() const override { return predicted_; }
  int attempted() const override { return attempted_; }

  Rig rig_;
  int64_t fail_frame_;
  int predicted_ = 0, attempted_ = 0;
  std::vector<int64_t> asked_;
  std::vector<std::pair<int64_t, std::optional<Eigen::Vector3d>>> fed_;
};

TEST(GeometryStageTest, TheTrackerGivesTheCamerasTheJointPrediction) {
  const Rig rig = ReadRig(testing::ConfigPath("room_rig.yaml"));
  std::vector<std::unique_ptr<CameraProcessor>> stages;
  std::vector<EchoCamera*> cams;
  for (const Camera& cam : rig.cameras) {
    auto e = std::make_unique<EchoCamera>(cam);
    cams.push_back(e.get());
    stages.push_back(std::move(e));
  }
  auto stage = std::make_shared<TruthStage>(rig, /*fail_frame=*/3);
  TrackerOptions opt;
  opt.estimate_tip = false;
  opt.camera_timeout_ms = 0.0;
  opt.motion_stage = stage;
  Tracker tracker(rig, std::move(stages), opt);
  for (int64_t i = 0; i < 6; ++i) {
    const TrackRecord r = tracker.Process(testing::ImagelessFrameSet(rig, i));
    ASSERT_TRUE(r.has_fix) << i;
    // Frame 3's joint solve "failed": the cameras started from the previous fix (frame 2's
    // point), which the echo cameras report, so the fix is frame 2's point; otherwise the truth.
    const Eigen::Vector3d expected = TruthAt(i == 3 ? 2 : i);
    EXPECT_LT((r.xyz - expected).norm(), 1e-6) << i;
  }
  // Asked from frame 1 on (frame 0 has no previous fix), fed every frame set's final point.
  EXPECT_EQ(stage->asked_, (std::vector<int64_t>{1, 2, 3, 4, 5}));
  ASSERT_EQ(stage->fed_.size(), 6u);
  for (const auto& [index, fix] : stage->fed_) {
    ASSERT_TRUE(fix) << index;
    EXPECT_LT((*fix - TruthAt(index == 3 ? 2 : index)).norm(), 1e-6) << index;
  }
  for (size_t k = 0; k < cams.size(); ++k) {
    const auto hints = cams[k]->hints();
    ASSERT_EQ(hints.size(), 6u);
    EXPECT_FALSE(hints[0]);
    for (int64_t i = 1; i < 6; ++i) {
      ASSERT_TRUE(hints[i]) << i;
      const PixelPoint want = Project(rig.cameras[k], TruthAt(i == 3 ? 2 : i));
      EXPECT_NEAR(hints[i]->c, want.c, 1e-6) << k << " " << i;
      EXPECT_NEAR(hints[i]->r, want.r, 1e-6) << k << " " << i;
    }
  }
  EXPECT_GT(tracker.timer().samples().at("geometry").size(), 0u);
}

TEST(GeometryStageTest, FactoryErrors) {
  const Rig rig = ReadRig(testing::ConfigPath("stereo_rig.yaml"));
  GeometryStageOptions o;
  o.window = 1;
  try {
    MakeGeometryStage(rig, o);
    FAIL() << "window 1 accepted";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("window"), std::string::npos) << e.what();
  }
  o = GeometryStageOptions{};
  o.solver = "magic";
  EXPECT_THROW(MakeGeometryStage(rig, o), InputError);
  // The loss tests' and the region's options name themselves.
  const auto names = [&](GeometryStageOptions bad, const std::string& field) {
    std::string error;
    EXPECT_FALSE(bad.Check(&error)) << field;
    EXPECT_NE(error.find(field), std::string::npos) << error;
  };
  o = GeometryStageOptions{};
  o.lost_max_sigma_m = 0.0;
  names(o, "lost_max_sigma_m");
  o = GeometryStageOptions{};
  o.lost_max_sigma0 = -1.0;
  names(o, "lost_max_sigma0");
  o = GeometryStageOptions{};
  o.lost_max_rms = 0.0;
  names(o, "lost_max_rms");
  o = GeometryStageOptions{};
  o.lost_min_cameras = 0;
  names(o, "lost_min_cameras");
  o = GeometryStageOptions{};
  o.roi_slack_px = -1.0;
  names(o, "roi_slack_px");
  o = GeometryStageOptions{};
  o.max_iterations = 0;
  EXPECT_THROW(MakeGeometryStage(rig, o), InputError);
  o = GeometryStageOptions{};
  if (HaveGeometryTracker()) {
    EXPECT_NE(MakeGeometryStage(rig, o), nullptr);
  } else {
    EXPECT_THROW(MakeGeometryStage(rig, o), InputError);
  }
}

}  // namespace
}  // namespace collinear
