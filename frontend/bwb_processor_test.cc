// The camera stage's window-restricted detections made local (frontend/window_images.h): the
// detection around a predicted position (CameraFrontendOptions::local_detection) and
// BwbProcessor's re-search (refinement steps 3-4, local_research) make the window's grey pixels
// and the body mask around it only (or reuse a whole-frame detection's). Both must give exactly
// the whole frame's results (both options false, the reference): the stage's candidates, the
// tracking that follows, and the re-search in every window: around the target, around the
// drill-coloured and striped distractors of the cluttered room, at random places and at the
// image's corners, in RGB8 and BayerRG8 frames rendered here.
#include "frontend/bwb_processor.h"

#include <gtest/gtest.h>

#include <random>

#include "estimation/rig_io.h"
#include "frontend/rendered_sets.h"
#include "frontend/renderer.h"
#include "frontend/scene.h"
#include "frontend/trajectory.h"
#include "frontend/window_images.h"
#include "tests/test_support.h"

namespace collinear {
namespace {

struct Sequence {
  Scene scene;
  Rig rig;
  std::vector<TrajectorySample> samples;        // two consecutive frames
  std::vector<std::vector<cv::Mat>> images;     // [frame][camera]
};

// Two frames of the cluttered room's random walk (seed 2, as /work/scratch/cluttered300) where
// the drill moves, rendered without supersampling (the test needs pixels, not accuracy).
Sequence Render(PixelFormat format) {
  Sequence s;
  s.scene = ReadScene(testing::ConfigPath("scenes/room_cluttered.yaml"));
  s.rig = ReadRig(s.scene.rig_path);
  TrajectoryOptions t;
  t.seed = 2;
  t.frames = 40;
  const std::vector<TrajectorySample> all = MakeTrajectory(s.scene, s.rig, t);
  s.samples = {all[20], all[21]};
  RenderOptions o;
  o.format = format;
  o.supersampling = 1;
  o.seed = 2;
  Renderer renderer(s.scene, s.rig, o);
  for (const TrajectorySample& sample : s.samples) {
    s.images.emplace_back();
    renderer.Render(StillSceneState(sample), sample.frame, &s.images.back());
  }
  return s;
}

BwbProcessorOptions Options(const Sequence& s, bool local) {
  BwbProcessorOptions p;
  p.frontend.detector.templates = SceneTemplateBankOptions(s.scene, s.rig);
  p.local_research = local;
  p.frontend.local_detection = local;
  return p;
}

Frame MakeFrame(const Sequence& s, int frame, int camera, PixelFormat format) {
  Frame f;
  f.camera = s.rig.cameras[camera].name();
  f.frame_id = s.samples[frame].frame;
  f.t_ns = s.samples[frame].t_ns;
  f.format = format;
  f.image = s.images[frame][camera];
  return f;
}

// The windows to re-search in camera k at frame `frame`: a grid around the target's projection,
// the distractors' projections (drill-coloured and striped look-alikes), random pixels and the
// four corners.
std::vector<PixelPoint> Windows(const Sequence& s, int frame, int k, std::mt19937* rng) {
  const Camera& cam = s.rig.cameras[k];
  std::vector<PixelPoint> out;
  PixelPoint p;
  if (cam.ProjectToPixel(s.samples[frame].pose.position, &p) == ProjectionStatus::kOk) {
    for (int dr = -40; dr <= 40; dr += 20) {
      for (int dc = -40; dc <= 40; dc += 20) out.push_back({p.c + dc, p.r + dr});
    }
  }
  for (const Shape& shape : s.scene.objects) {
    if (shape.name.rfind("yellow", 0) != 0 && shape.name.rfind("striped", 0) != 0) continue;
    if (cam.ProjectToPixel(shape.origin, &p) == ProjectionStatus::kOk) out.push_back(p);
  }
  const ImageSize size = cam.image_size();
  std::uniform_real_distribution<double> uc(0.0, size.cols - 1.0), ur(0.0, size.rows - 1.0);
  for (int i = 0; i < 6; ++i) out.push_back({uc(*rng), ur(*rng)});
  out.push_back({0.0, 0.0});
  out.push_back({size.cols - 1.0, 0.0});
  out.push_back({0.0, size.rows - 1.0});
  out.push_back({size.cols - 1.0, size.rows - 1.0});
  return out;
}

// Re-searches every window with the local and the whole-frame processor: the same verdict and
// the same match, bit for bit. Returns how many windows found a candidate.
int CompareResearch(CameraProcessor* local, CameraProcessor* whole,
                    const std::vector<PixelPoint>& windows, const std::string& what) {
  int found = 0;
  for (const PixelPoint& w : windows) {
    CameraMatch a, b;
    const bool ok_a = local->Research(w, &a);
    const bool ok_b = whole->Research(w, &b);
    EXPECT_EQ(ok_a, ok_b) << what << " window at (" << w.c << ", " << w.r << ")";
    if (!ok_a || !ok_b) continue;
    ++found;
    EXPECT_EQ(a.pixel.c, b.pixel.c) << what << " window at (" << w.c << ", " << w.r << ")";
    EXPECT_EQ(a.pixel.r, b.pixel.r) << what << " window at (" << w.c << ", " << w.r << ")";
    EXPECT_EQ(a.score, b.score) << what << " window at (" << w.c << ", " << w.r << ")";
    EXPECT_EQ(a.sigma_px, b.sigma_px) << what;
  }
  return found;
}

void CheckWindowImages(const Sequence& s, PixelFormat format);

void CheckFormat(PixelFormat format) {
  const Sequence s = Render(format);
  CheckWindowImages(s, format);
  const int n = static_cast<int>(s.rig.cameras.size());
  std::mt19937 rng(5);
  int found_detected = 0, found_tracked = 0, tracked_frames = 0, tracked_ok = 0;
  for (int k = 0; k < n; ++k) {
    const Camera& cam = s.rig.cameras[k];
    const auto detector =
        std::make_shared<const Detector>(Options(s, true).frontend.detector);
    auto local = MakeBwbProcessor(cam, Options(s, true), detector);
    auto whole = MakeBwbProcessor(cam, Options(s, false), detector);
    // Both processors see frame i with the hint the tracker would give: the target's
    // projection and distance.
    auto process = [&](int i) {
      CameraHint hint;
      PixelPoint truth;
      if (cam.ProjectToPixel(s.samples[i].pose.position, &truth) == ProjectionStatus::kOk) {
        hint.predicted = truth;
        // In every other camera frame 0's prediction is 400 px off the target, far outside
        // the detection window, and the refinement then puts the target at its true
        // projection (as a re-search around the fix would): the verification there and the
        // next frame's tracking read grey pixels beyond the window's images (SetRefined adds
        // them).
        if (i == 0 && k % 2 == 1) {
          const double dc = truth.c < cam.image_size().cols / 2.0 ? 400.0 : -400.0;
          hint.predicted = PixelPoint{truth.c + dc, truth.r};
        }
      }
      hint.distance_m = (s.samples[i].pose.position - cam.center()).norm();
      const Frame f = MakeFrame(s, i, k, format);
      const CameraOutput a = local->Process(f, hint), b = whole->Process(f, hint);
      // The stage's own result: detection in the window's images (local_detection) and the
      // tracking after it give the whole frame's, bit for bit.
      EXPECT_EQ(a.mode, b.mode) << cam.name() << " frame " << i;
      EXPECT_EQ(a.status, b.status) << cam.name() << " frame " << i;
      EXPECT_EQ(a.candidates.size(), b.candidates.size()) << cam.name() << " frame " << i;
      for (size_t j = 0; j < std::min(a.candidates.size(), b.candidates.size()); ++j) {
        EXPECT_EQ(a.candidates[j].pixel.c, b.candidates[j].pixel.c) << cam.name() << " " << i;
        EXPECT_EQ(a.candidates[j].pixel.r, b.candidates[j].pixel.r) << cam.name() << " " << i;
        EXPECT_EQ(a.candidates[j].score, b.candidates[j].score) << cam.name() << " " << i;
        EXPECT_EQ(a.candidates[j].sigma_px, b.candidates[j].sigma_px) << cam.name() << " " << i;
      }
      EXPECT_EQ(a.bit_along.has_value(), b.bit_along.has_value()) << cam.name() << " " << i;
      if (a.bit_along && b.bit_along) {
        EXPECT_EQ(a.bit_along->c, b.bit_along->c) << cam.name() << " " << i;
        EXPECT_EQ(a.bit_along->r, b.bit_along->r) << cam.name() << " " << i;
      }
      return std::make_pair(a, truth);
    };
    // Frame 0 in detection mode around the target's projection.
    const auto [out0, truth0] = process(0);
    ASSERT_EQ(out0.mode, "detection");
    const std::string name = cam.name() + std::string(" ") + PixelFormatName(format);
    found_detected += CompareResearch(local.get(), whole.get(), Windows(s, 0, k, &rng),
                                      name + " detected frame");
    // Tracking from the detected candidate (as the refinement's feedback would put it), then
    // frame 1 is tracked: its re-search is the local one.
    CameraRefinement seed;
    seed.used = true;
    seed.pixel = out0.candidates.empty() ? truth0 : out0.candidates.front().pixel;
    if (k % 2 == 1) {
      // The pattern's NCC centre near the truth (a detection of the whole frame around it), so
      // that frame 1 tracks it.
      cv::Mat grey, rgb;
      ASSERT_TRUE(FrameGrey(MakeFrame(s, 0, k, format), &grey, &rgb));
      const cv::Rect around(static_cast<int>(truth0.c) - 40, static_cast<int>(truth0.r) - 40, 81, 81);
      const std::vector<Candidate> c = detector->Detect(
          grey, detector->ColourMask(rgb), (s.samples[0].pose.position - cam.center()).norm(),
          around);
      seed.pixel = c.empty() ? truth0 : c.front().point;
    }
    local->Feedback(seed);
    whole->Feedback(seed);
    const CameraOutput out1 = process(1).first;
    ASSERT_EQ(out1.mode, "tracking") << name;
    ++tracked_frames;
    tracked_ok += !out1.candidates.empty();
    found_tracked += CompareResearch(local.get(), whole.get(), Windows(s, 1, k, &rng),
                                     name + " tracked frame");
  }
  EXPECT_EQ(tracked_frames, n);
  EXPECT_GE(tracked_ok, n / 2) << "frame 1 tracked in the cameras seeded from their detection";
  // Not vacuous: windows around the target and the look-alikes find candidates in most cameras.
  EXPECT_GE(found_detected, n) << PixelFormatName(format);
  EXPECT_GE(found_tracked, n) << PixelFormatName(format);
  std::cout << PixelFormatName(format) << ": " << found_detected << " detected-frame and "
            << found_tracked << " tracked-frame re-searches found a candidate (compared with the whole frame's above)\n";
}

// WindowImages itself: the grey pixels it makes (the window and a template side around it, and
// AddGrey's) and the mask cells of the area it computed are the whole frame's, bit for bit.
void CheckWindowImages(const Sequence& s, PixelFormat format) {
  const auto detector = std::make_shared<const Detector>(Options(s, true).frontend.detector);
  const int k = detector->options().segmentation_cell_px;
  std::mt19937 rng(7);
  for (int cam = 0; cam < static_cast<int>(s.rig.cameras.size()); ++cam) {
    const Frame f = MakeFrame(s, 0, cam, format);
    ASSERT_TRUE(WindowImages::Applies(*detector, f));
    cv::Mat grey, rgb;
    ASSERT_TRUE(FrameGrey(f, &grey, &rgb));
    const cv::Mat mask = detector->ColourMask(rgb);
    WindowImages w;
    std::vector<PixelPoint> centres = Windows(s, 0, cam, &rng);
    for (const PixelPoint& p : centres) {
      const cv::Rect search(static_cast<int>(p.c) - 50, static_cast<int>(p.r) - 50, 101, 101);
      const cv::Rect window = search & cv::Rect(0, 0, grey.cols, grey.rows);
      ASSERT_TRUE(w.Make(f, *detector, search));
      if (window.empty()) continue;
      EXPECT_EQ(cv::countNonZero(w.grey()(window) != grey(window)), 0) << "camera " << cam;
      // Every body-colour cell of the window's cells is in the mask (the area holds them).
      const cv::Rect cells(window.x / k, window.y / k, window.width / k, window.height / k);
      if (!cells.empty()) {
        EXPECT_EQ(cv::countNonZero(w.mask()(cells) != mask(cells)), 0) << "camera " << cam;
      }
      // A region elsewhere, as SetRefined adds it.
      const cv::Rect other = cv::Rect(static_cast<int>(p.c) + 200, static_cast<int>(p.r) - 150,
                                      180, 180) &
                             cv::Rect(0, 0, grey.cols, grey.rows);
      ASSERT_TRUE(w.AddGrey(f, other));
      if (!other.empty()) {
        EXPECT_EQ(cv::countNonZero(w.grey()(other) != grey(other)), 0) << "camera " << cam;
      }
    }
  }
}

TEST(BwbProcessorResearch, LocalEqualsWholeFrameRgb8) { CheckFormat(PixelFormat::kRgb8); }
TEST(BwbProcessorResearch, LocalEqualsWholeFrameBayerRg8) { CheckFormat(PixelFormat::kBayerRg8); }

}  // namespace
}  // namespace collinear
