// The tracker's drill path (TrackerOptions::drill_model): stand-in camera stages that track the
// BWB model's apparent centre and measure the drill from the exact model plus noise
// (tests/drill_fixtures.h). The drill adjustment replaces the fix's centre, covariance and tip,
// the cameras are re-anchored on the adjusted model's projection, a wrong camera is dropped, a
// single measured camera uses the previous fix as its prior, and without the measurement the
// old path stands.
#include <gtest/gtest.h>

#include <functional>

#include <Eigen/LU>
#include <random>

#include "estimation/rig_io.h"
#include "frontend/tracker.h"
#include "tests/drill_fixtures.h"
#include "tests/frame_set_fixtures.h"
#include "tests/test_support.h"

namespace collinear {
namespace {

Eigen::Vector3d TruthAt(int64_t frame) {
  return {149.5 + 0.3 * std::sin(0.05 * frame), 246.7 + 0.3 * std::cos(0.03 * frame),
          351.3 + 0.1 * std::sin(0.07 * frame)};
}
Eigen::Vector3d AxisAt(int64_t frame) {
  return Eigen::Vector3d(0.6 + 0.1 * std::sin(0.1 * frame), 0.7, -0.2).normalized();
}
constexpr double kBitLength = 0.30;

struct StandInSettings {
  double offset_px = 0.0;            // the drill samples shifted by this (a wrong measurement)
  int64_t measure_until = 1 << 30;   // MeasureDrill succeeds up to this frame
  double width_px = 0.0;  // the chuck's silhouette half-width's noise, px; 0: not measured
  // MeasureDrill fails in these frames (the drill hidden), and everywhere when its 3D guess is
  // farther than max_guess_error_m from the truth (the measurement searches ~10 px around it).
  int64_t blind_from = 1 << 30, blind_until = -1;
  double max_guess_error_m = 0.03;
  // From this frame on the stage's match is the image of truth + lock_offset_m (a wrong lock on
  // a distractor), until the tracker sends it back to detection; lock_until and later: truth.
  int64_t lock_from = 1 << 30, lock_until = -1;
  Eigen::Vector3d lock_offset_m = Eigen::Vector3d::Zero();
  // No candidate at all in these frames.
  int64_t lost_from = 1 << 30, lost_until = -1;
};

class DrillStandIn : public CameraProcessor {
 public:
  DrillStandIn(const Camera& cam, int k, const StandInSettings& settings)
      : cam_(cam), k_(k), settings_(settings), rng_(20 + k) {}
  CameraOutput Process(const Frame& frame, const CameraHint&) override {
    frame_ = frame.frame_id;
    CameraOutput out;
    out.mode = "tracking";
    if (frame_ >= settings_.lost_from && frame_ <= settings_.lost_until) return out;
    const bool locked = frame_ >= settings_.lock_from && frame_ <= settings_.lock_until &&
                        !sent_back_;
    const Eigen::Vector3d seen = TruthAt(frame_) + (locked ? settings_.lock_offset_m
                                                           : Eigen::Vector3d::Zero());
    PixelPoint truth, along;
    PredictBwbPixel(cam_, seen, AxisAt(frame_), BwbModelOptions(), &truth);
    CameraMatch m;
    m.pixel = {truth.c + noise_(rng_), truth.r + noise_(rng_)};
    m.score = 0.9;
    m.sigma_px = 0.3;
    m.from_tracking = true;
    out.candidates.push_back(m);
    cam_.ProjectToPixel(seen + 0.1 * AxisAt(frame_), &along);
    out.bit_along = PixelPoint{along.c + m.pixel.c - truth.c, along.r + m.pixel.r - truth.r};
    return out;
  }
  bool Research(const PixelPoint&, CameraMatch*) override { return false; }
  void Feedback(const CameraRefinement& r) override {
    fed_back = r.used && r.pixel ? r.pixel : std::nullopt;
    // Sent back to detection during the lock: detection finds the drill again.
    if (!fed_back && frame_ >= settings_.lock_from) sent_back_ = true;
  }
  bool MeasureDrill(const Eigen::Vector3d& centre, const Eigen::Vector3d& axis,
                    DrillImageObservation* out, std::string* why) override {
    guess_centre = centre;
    guess_axis = axis;
    if (frame_ > settings_.measure_until ||
        (frame_ >= settings_.blind_from && frame_ <= settings_.blind_until)) {
      *why = "stand-in: not measured";
      return false;
    }
    if ((centre - TruthAt(frame_)).norm() > settings_.max_guess_error_m) {
      *why = "stand-in: the guess is too far from the drill";
      return false;
    }
    DrillGeometry g;
    g.bit_length_m = kBitLength;
    *out = testing::SimulateDrill(cam_, k_, TruthAt(frame_), AxisAt(frame_), g,
                                  testing::DrillNoise{0.2, 0.1, 1.0, settings_.width_px}, &rng_,
                                  true);
    for (DrillAxisSample& s : out->axis) s.pixel.c += settings_.offset_px;
    for (DrillEdgeSample& e : out->edges) e.pixel.c += settings_.offset_px;
    out->camera = -1;  // the tracker sets it
    return true;
  }

  std::optional<PixelPoint> fed_back;
  Eigen::Vector3d guess_centre = Eigen::Vector3d::Zero();
  Eigen::Vector3d guess_axis = Eigen::Vector3d::Zero();

 private:
  Camera cam_;
  int k_;
  StandInSettings settings_;
  std::mt19937 rng_;
  std::normal_distribution<double> noise_{0.0, 0.3};
  int64_t frame_ = 0;
  bool sent_back_ = false;
};

struct DrillRun {
  std::vector<TrackRecord> records;
  std::vector<std::vector<std::optional<PixelPoint>>> fed_back;  // per frame, per camera
};

DrillRun RunTracker(const TrackerOptions& opt, const std::vector<StandInSettings>& settings,
               int frames = 30) {
  const Rig rig = ReadRig(testing::ConfigPath("room_rig.yaml"));
  std::vector<std::unique_ptr<CameraProcessor>> stages;
  std::vector<DrillStandIn*> ins;
  for (int k = 0; k < 4; ++k) {
    auto s = std::make_unique<DrillStandIn>(rig.cameras[k], k, settings[k]);
    ins.push_back(s.get());
    stages.push_back(std::move(s));
  }
  Tracker tracker(rig, std::move(stages), opt);
  DrillRun run;
  for (int64_t i = 1; i <= frames; ++i) {
    run.records.push_back(tracker.Process(testing::ImagelessFrameSet(rig, i)));
    run.fed_back.emplace_back();
    for (DrillStandIn* in : ins) run.fed_back.back().push_back(in->fed_back);
  }
  return run;
}

TrackerOptions Options() {
  TrackerOptions opt;
  opt.bwb.along_sigma_scale = opt.bwb.across_sigma_scale = 1.0;
  opt.tip.bit_length_m = kBitLength;
  opt.drill.geometry.bit_length_m = kBitLength;
  opt.camera_timeout_ms = 0.0;
  return opt;
}

TEST(TrackerDrill, TheDrillAdjustmentMakesTheFixAndReanchorsTheCameras) {
  const Rig rig = ReadRig(testing::ConfigPath("room_rig.yaml"));
  const DrillRun run = RunTracker(Options(), std::vector<StandInSettings>(4));
  double max_err = 0.0, max_tip_err = 0.0;
  for (size_t i = 0; i < run.records.size(); ++i) {
    const TrackRecord& r = run.records[i];
    const int64_t f = static_cast<int64_t>(i) + 1;
    ASSERT_TRUE(r.has_fix) << f;
    ASSERT_EQ(r.method, "drill") << f;
    EXPECT_EQ(r.drill_measured, 4);
    EXPECT_EQ(r.drill_cameras, 4);
    EXPECT_EQ(r.n_cameras, 4);
    ASSERT_TRUE(r.tip && r.bwb_axis);
    max_err = std::max(max_err, (r.xyz - TruthAt(f)).norm());
    max_tip_err = std::max(max_tip_err, (*r.tip - (TruthAt(f) + kBitLength * AxisAt(f))).norm());
    EXPECT_LT((*r.bwb_axis - AxisAt(f)).norm(), 0.01) << f;
    EXPECT_GT(r.covariance(0, 0), 0.0);
    for (int k = 0; k < 4; ++k) {
      EXPECT_EQ(r.cameras[k].drill, "used") << f;
      // Re-anchored: the stage is told the projection of the adjusted model's apparent centre.
      ASSERT_TRUE(run.fed_back[i][k]) << f;
      PixelPoint want;
      ASSERT_EQ(PredictBwbPixel(rig.cameras[k], r.xyz, *r.bwb_axis, BwbModelOptions(), &want),
                ProjectionStatus::kOk);
      EXPECT_NEAR(run.fed_back[i][k]->c, want.c, 1e-9);
      EXPECT_NEAR(run.fed_back[i][k]->r, want.r, 1e-9);
    }
  }
  // 0.2 / 0.1 px samples at ~3 m: a fraction of a millimetre.
  EXPECT_LT(max_err, 0.5e-3);
  EXPECT_LT(max_tip_err, 1.5e-3);
}

TEST(TrackerDrill, AWrongCameraIsDropped) {
  std::vector<StandInSettings> s(4);
  s[2].offset_px = 6.0;
  const DrillRun run = RunTracker(Options(), s, 10);
  for (size_t i = 0; i < run.records.size(); ++i) {
    const TrackRecord& r = run.records[i];
    ASSERT_EQ(r.method, "drill");
    EXPECT_EQ(r.drill_cameras, 3);
    EXPECT_EQ(r.cameras[2].drill.rfind("dropped: ", 0), 0u) << r.cameras[2].drill;
    EXPECT_LT((r.xyz - TruthAt(static_cast<int64_t>(i) + 1)).norm(), 1e-3);
  }
}

TEST(TrackerDrill, OneMeasuredCameraUsesThePreviousDrillFixAsItsPrior) {
  // Only CAM1 measures from frame 6 on. Without the other cameras' matches as BWB centres
  // (drill_single_bwb_centres, below).
  std::vector<StandInSettings> s(4);
  for (int k : {0, 2, 3}) s[k].measure_until = 5;
  TrackerOptions opt = Options();
  opt.drill_single_bwb_centres = false;
  const DrillRun run = RunTracker(opt, s, 8);
  for (size_t i = 0; i < run.records.size(); ++i) {
    const TrackRecord& r = run.records[i];
    const int64_t f = static_cast<int64_t>(i) + 1;
    ASSERT_TRUE(r.has_fix) << f;
    // Frame 6 leans on frame 5's four-camera fix; frame 7's prior would be frame 6's
    // single-camera fix, which gives none (such chains run away in depth): the old path's fix.
    if (f >= 7) {
      EXPECT_EQ(r.method, "") << f;
      EXPECT_EQ(r.cameras[1].drill, "measured, but one camera without a centre prior") << f;
      continue;
    }
    if (f == 6) {
      // The single camera's drill fix competes with the fix re-made from the four template
      // matches' rays and the track's prediction; the more precise one wins, here the latter.
      EXPECT_EQ(r.method, "drill track") << f;
      EXPECT_EQ(r.cameras[1].drill,
                "not used: the drill track's fix is more precise than this single camera's");
    } else {
      ASSERT_EQ(r.method, "drill") << f;
      EXPECT_EQ(r.drill_cameras, 4) << f;
    }
    const Eigen::Vector3d e = r.xyz - TruthAt(f);
    // Consistent with its covariance (chi^2(3) far tail), and within a few mm.
    EXPECT_LT(e.dot(r.covariance.inverse() * e), 16.0) << f;
    EXPECT_LT(e.norm(), 0.01) << f;
  }
  // Without an earlier drill fix one camera cannot make one: the old path's fix stands.
  std::vector<StandInSettings> only(4);
  for (int k : {0, 2, 3}) only[k].measure_until = 0;
  const DrillRun alone = RunTracker(opt, only, 3);
  for (const TrackRecord& r : alone.records) {
    EXPECT_TRUE(r.has_fix);
    EXPECT_EQ(r.method, "");
    EXPECT_EQ(r.drill_measured, 1);
    EXPECT_EQ(r.cameras[1].drill, "measured, but one camera without a centre prior");
  }
}

TEST(TrackerDrill, OneMeasuredCameraTakesTheOtherCamerasMatchesAsBwbCentres) {
  // Only CAM1 measures from frame 3 on: the refinement's three other matches join its drill
  // fix as BWB centres with the template path's sigma, every frame, no centre prior needed.
  std::vector<StandInSettings> s(4);
  for (int k : {0, 2, 3}) s[k].measure_until = 2;
  const DrillRun run = RunTracker(Options(), s, 8);
  for (size_t i = 2; i < run.records.size(); ++i) {
    const TrackRecord& r = run.records[i];
    const int64_t f = static_cast<int64_t>(i) + 1;
    ASSERT_EQ(r.method, "drill") << f;
    EXPECT_EQ(r.drill_cameras, 1) << f;
    EXPECT_EQ(r.n_cameras, 4) << f;
    EXPECT_EQ(r.cameras[1].drill, "used") << f;
    EXPECT_EQ(r.cameras[0].drill, "used (BWB centre)") << f;
    const Eigen::Vector3d e = r.xyz - TruthAt(f);
    EXPECT_LT(e.dot(r.covariance.inverse() * e), 16.0) << f;
    EXPECT_LT(e.norm(), 0.005) << f;
  }
}

// Frames 11-14: CAM0 and CAM1 lock onto something 70 mm from the drill (both consistently, so
// the refinement intersects the wrong point), CAM2 and CAM3 lose it, and the drill measurement
// fails everywhere. The tracker must not follow the wrong lock: the fix is re-made from the
// drill track's prediction (its sigma honest), the locked cameras are sent back to detection,
// and from frame 15 on the drill fixes resume on the drill.
TEST(TrackerDrill, AWrongLockInTwoCamerasDoesNotTakeTheTrack) {
  std::vector<StandInSettings> s(4);
  for (StandInSettings& c : s) c.blind_from = 11, c.blind_until = 14;
  for (int k : {0, 1}) {
    s[k].lock_from = 11;
    s[k].lock_until = 20;
    s[k].lock_offset_m = Eigen::Vector3d(0.05, -0.04, 0.03);  // 71 mm
  }
  for (int k : {2, 3}) s[k].lost_from = 11, s[k].lost_until = 14;
  const DrillRun run = RunTracker(Options(), s, 20);
  for (size_t i = 0; i < run.records.size(); ++i) {
    const TrackRecord& r = run.records[i];
    const int64_t f = static_cast<int64_t>(i) + 1;
    ASSERT_TRUE(r.has_fix) << f;
    const Eigen::Vector3d e = r.xyz - TruthAt(f);
    if (f <= 10 || f >= 15) {
      EXPECT_EQ(r.method, "drill") << f;
      EXPECT_LT(e.norm(), 1e-3) << f;
      continue;
    }
    // Frame 11: re-made from the prediction; 12-14: the re-detected cameras' template fix.
    EXPECT_EQ(r.method, f == 11 ? "drill track" : "") << f;
    // The prediction carried at constant velocity: a few mm on this smooth motion, and an
    // honest covariance (chi^2(3) far tail), tens of mm.
    EXPECT_LT(e.norm(), 0.01) << f;
    EXPECT_LT(e.dot(r.covariance.inverse() * e), 16.0) << f;
    EXPECT_LT(std::sqrt(r.covariance.trace()), 0.1) << f;
    if (f == 11) {
      for (int k : {0, 1}) {
        EXPECT_NE(r.cameras[k].status.find("back to detection"), std::string::npos)
            << r.cameras[k].status;
        EXPECT_FALSE(r.cameras[k].used);
      }
    }
    ASSERT_TRUE(r.tip && r.tip_covariance) << f;
  }
}

// With the chuck's silhouette width one camera makes a monocular fix: chained after the
// four-camera fixes (the previous fix as its prior), and alone from the first frame. Every fix a
// drill fix of `cameras(f)`, consistent with its covariance (chi^2(3) far tail), and not run
// away (within max_error_m).
void ExpectMonocularRun(const std::vector<StandInSettings>& s, int frames,
                        const std::function<int(int64_t)>& cameras, double max_error_m) {
  // Without the other cameras' matches as BWB centres: the camera's own image alone.
  TrackerOptions opt = Options();
  opt.drill_single_bwb_centres = false;
  const DrillRun run = RunTracker(opt, s, frames);
  for (size_t i = 0; i < run.records.size(); ++i) {
    const TrackRecord& r = run.records[i];
    const int64_t f = static_cast<int64_t>(i) + 1;
    ASSERT_TRUE(r.has_fix) << f << ": " << r.cameras[1].drill << " / " << r.cameras[1].status;
    ASSERT_EQ(r.method, "drill") << f;
    EXPECT_EQ(r.drill_cameras, cameras(f)) << f;
    if (cameras(f) == 1) {
      EXPECT_EQ(r.cameras[1].drill, "used") << f;
    }
    const Eigen::Vector3d e = r.xyz - TruthAt(f);
    EXPECT_LT(e.dot(r.covariance.inverse() * e), 16.0) << f;
    EXPECT_LT(e.norm(), max_error_m) << f;
  }
}

// The other cameras lose the drill altogether (no match either: with their matches the fix re-made
// from the rays wins, its covariance being smaller).
TEST(TrackerDrill, OneCameraWithTheChuckWidthChainsMonocularFixes) {
  std::vector<StandInSettings> s(4);
  for (int k : {0, 2, 3}) s[k].measure_until = 5, s[k].lost_from = 6, s[k].lost_until = 1 << 30;
  // The stand-in's 3D guess check is for lateral misses; a monocular fix's error lies along the
  // camera's ray, which hardly moves the image guess.
  for (StandInSettings& one : s) one.width_px = 0.15, one.max_guess_error_m = 0.2;
  ExpectMonocularRun(s, 12, [](int64_t f) { return f <= 5 ? 4 : 1; }, 0.05);
}

TEST(TrackerDrill, WithoutTheDrillModelTheOldPathStands) {
  TrackerOptions opt = Options();
  opt.drill_model = false;
  const DrillRun run = RunTracker(opt, std::vector<StandInSettings>(4), 10);
  for (const TrackRecord& r : run.records) {
    EXPECT_TRUE(r.has_fix);
    EXPECT_EQ(r.method, "");
    EXPECT_EQ(r.drill_measured, 0);
    for (const CameraTrackState& c : r.cameras) EXPECT_EQ(c.drill, "");
  }
}

}  // namespace
}  // namespace collinear
