// The tracker's orchestration with stand-in camera stages that see a known trajectory: the
// workers, the timeout for a late camera, missing frames, correspondence among detection
// candidates, refinement and the tip. (The image stages are tested on rendered images in their
// own suites.)
#include <gtest/gtest.h>

#include <random>
#include <thread>

#include "estimation/rig_io.h"
#include "frontend/tracker.h"
#include "tests/frame_set_fixtures.h"
#include "tests/test_support.h"

namespace collinear {
namespace {

Eigen::Vector3d TruthAt(int64_t frame) {
  return {149.5 + 0.5 * std::sin(0.05 * frame), 246.7 + 0.4 * std::cos(0.03 * frame),
          351.3 + 0.2 * std::sin(0.07 * frame)};
}
const Eigen::Vector3d kBitDir = Eigen::Vector3d(0.2, 0.1, -0.97).normalized();

// Detects the target where a flat template match sees it (the projection of the BWB model's
// apparent centre, estimation/bwb_model.h, plus noise) among four decoys in detection mode, and
// tracks it in tracking mode; optionally sleeps to be late.
class StandIn : public CameraProcessor {
 public:
  StandIn(const Camera& cam, int seed, int late_every = 0)
      : cam_(cam), rng_(seed), late_every_(late_every) {}
  CameraOutput Process(const Frame& frame, const CameraHint&) override {
    if (late_every_ > 0 && frame.frame_id % late_every_ == 0) {
      std::this_thread::sleep_for(std::chrono::milliseconds(120));
    }
    frame_ = frame.frame_id;
    CameraOutput out;
    out.mode = tracking_ ? "tracking" : "detection";
    const PixelPoint truth = Truth();
    CameraMatch m;
    m.pixel = {truth.c + noise_(rng_), truth.r + noise_(rng_)};
    m.score = 0.9;
    m.sigma_px = 0.3;
    m.from_tracking = tracking_;
    out.candidates.push_back(m);
    if (!tracking_) {
      std::uniform_real_distribution<double> uc(0, 1291), ur(0, 963);
      for (int i = 0; i < 4; ++i) {
        CameraMatch d = m;
        d.pixel = {uc(rng_), ur(rng_)};
        d.score = 0.95;  // decoys score better: only geometry finds the target
        out.candidates.insert(out.candidates.begin(), d);
      }
    }
    PixelPoint along;
    cam_.ProjectToPixel(TruthAt(frame_) + 0.1 * kBitDir, &along);
    out.bit_along = PixelPoint{along.c + m.pixel.c - truth.c, along.r + m.pixel.r - truth.r};
    // bit_along belongs to the best (first) candidate.
    if (!tracking_) out.bit_along.reset();
    return out;
  }
  bool Research(const PixelPoint&, CameraMatch* found) override {
    const PixelPoint t = Truth();
    found->pixel = t;
    found->score = 0.9;
    found->sigma_px = 0.3;
    return true;
  }
  void Feedback(const CameraRefinement& r) override { tracking_ = r.used; }

 private:
  PixelPoint Truth() const {
    PixelPoint p;
    PredictBwbPixel(cam_, TruthAt(frame_), kBitDir, BwbModelOptions(), &p);
    return p;
  }
  Camera cam_;
  std::mt19937 rng_;
  std::normal_distribution<double> noise_{0.0, 0.3};
  int late_every_;
  int64_t frame_ = 0;
  bool tracking_ = false;
};

struct RunSummary {
  int fixes = 0, late_seen = 0, with_tip = 0;
  double max_err_m = 0.0, max_tip_err_m = 0.0, mean_err_m = 0.0;
  int with_axis = 0;
  double max_axis_err_rad = 0.0;
};

RunSummary RunTracker(const Rig& rig, const TrackerOptions& opt, StageTimer* timer = nullptr) {
  std::vector<std::unique_ptr<CameraProcessor>> stages;
  for (int k = 0; k < 4; ++k) {
    stages.push_back(std::make_unique<StandIn>(rig.cameras[k], 10 + k, k == 2 ? 7 : 0));
  }
  Tracker tracker(rig, std::move(stages), opt);
  RunSummary s;
  for (int64_t i = 1; i <= 60; ++i) {
    const TrackRecord r =
        tracker.Process(testing::ImagelessFrameSet(rig, i, i % 10 == 5 ? 1 : -1));
    if (i % 10 == 5) {
      EXPECT_EQ(r.cameras[1].mode, "missing");
    }
    s.late_seen += r.cameras[2].mode == "late";
    // The adjustment's observations (the smoother's input): one per used camera, its final pixel
    // and the stage's a priori sigma.
    EXPECT_EQ(static_cast<int>(r.observations.size()), r.n_cameras) << i;
    for (const UsedObservation& o : r.observations) {
      EXPECT_TRUE(r.cameras[o.camera].used) << i;
      EXPECT_EQ(o.c, *r.cameras[o.camera].c) << i;
      EXPECT_EQ(o.r, *r.cameras[o.camera].r) << i;
      EXPECT_GT(o.sigma_px, 0.0) << i;
      if (i % 10 == 5) {
        EXPECT_NE(o.camera, 1) << i;
      }
    }
    if (!r.has_fix) continue;
    ++s.fixes;
    const double err = (r.xyz - TruthAt(i)).norm();
    if (r.bwb_axis) {
      ++s.with_axis;
      s.max_axis_err_rad = std::max(s.max_axis_err_rad,
                                    std::acos(std::min(1.0, std::abs(r.bwb_axis->dot(kBitDir)))));
    }
    // Frame 1 is detection mode, where the stand-ins' bit line belongs to a decoy: no chuck axis
    // is known yet and the centre stays the plain intersection's.
    if (i > 1) s.max_err_m = std::max(s.max_err_m, err);
    s.mean_err_m += err;
    if (r.tip) {
      ++s.with_tip;
      s.max_tip_err_m =
          std::max(s.max_tip_err_m, (*r.tip - (TruthAt(i) + 0.1 * kBitDir)).norm());
    }
  }
  s.mean_err_m /= std::max(1, s.fixes);
  if (timer) *timer = tracker.timer();
  return s;
}

TEST(Tracker, FollowsTheTrajectoryWithTipAndRecoversFromMissingAndLateCameras) {
  const Rig rig = ReadRig(testing::ConfigPath("room_rig.yaml"));
  TrackerOptions opt;
  // The stand-ins' noise is isotropic: so are the model's weights here.
  opt.bwb.along_sigma_scale = opt.bwb.across_sigma_scale = 1.0;
  opt.tip.bit_length_m = 0.1;
  opt.camera_timeout_ms = 60.0;
  StageTimer timer;
  const RunSummary s = RunTracker(rig, opt, &timer);
  EXPECT_EQ(s.fixes, 60);
  // 0.3 px of noise at ~3 m: sigma about 0.5 mm per coordinate.
  EXPECT_LT(s.max_err_m, 0.003);
  EXPECT_LT(s.max_tip_err_m, 0.01);
  EXPECT_GT(s.late_seen, 3);
  EXPECT_GT(s.with_tip, 40);
  EXPECT_GT(timer.samples().at("total").size(), 0u);
  EXPECT_GT(timer.samples().at("bwb model").size(), 0u);
  // Every fix after the first (see RunTracker) used the model, with the axis of the bit lines.
  EXPECT_EQ(s.with_axis, 59);
  EXPECT_LT(s.max_axis_err_rad, 0.02);
}

TEST(Tracker, WithoutTheBwbModelTheCentreIsTheTemplatesNotTheChucks) {
  const Rig rig = ReadRig(testing::ConfigPath("room_rig.yaml"));
  TrackerOptions opt;
  opt.tip.bit_length_m = 0.1;
  opt.camera_timeout_ms = 60.0;
  opt.bwb_model = false;
  const RunSummary s = RunTracker(rig, opt);
  EXPECT_EQ(s.fixes, 60);
  // The stand-ins' matches are offset by k r = 22 mm towards each camera (along the rays it does
  // not show): the plain intersection is off by several mm (7.6 mm mean measured).
  EXPECT_GT(s.mean_err_m, 0.005);
  EXPECT_EQ(s.with_axis, 0);
}

}  // namespace
}  // namespace collinear
