// Renderer accuracy against independent measurements: the intensity-weighted centroid of control
// targets and a stripe-profile fit of the BWB, compared with the projection of the truth through
// the camera model (what truth_2d.csv holds) on clean images.
#include "frontend/renderer.h"

#include <algorithm>
#include <complex>
#include <cmath>
#include <cstdio>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "estimation/errors.h"
#include "estimation/rig_io.h"
#include "frontend/scene.h"
#include "tests/render_fixtures.h"
#include "tests/test_support.h"

namespace collinear {
namespace {

RenderOptions Clean(PixelFormat format = PixelFormat::kMono8) {
  RenderOptions o = testing::NoiseFreeRender();
  o.format = format;
  return o;
}

Rig OneCamera(const std::string& rig_file, const std::string& name) {
  const Rig rig = ReadRig(testing::ConfigPath(rig_file));
  Rig one;
  one.cameras = {rig.cameras.at(rig.FindCamera(name))};
  return one;
}

double Bilinear(const cv::Mat& img, double c, double r) {
  const int x = static_cast<int>(std::floor(c)), y = static_cast<int>(std::floor(r));
  const double fx = c - x, fy = r - y;
  auto at = [&](int xx, int yy) { return static_cast<double>(img.at<uint8_t>(yy, xx)); };
  return (1 - fx) * (1 - fy) * at(x, y) + fx * (1 - fy) * at(x + 1, y) +
         (1 - fx) * fy * at(x, y + 1) + fx * fy * at(x + 1, y + 1);
}

// Area centroid of a closed polygon (the projected outline of a disc): the true centre of the
// target's image, which differs from the projected centre by the perspective (eccentricity) bias.
Eigen::Vector2d PolygonCentroid(const std::vector<Eigen::Vector2d>& p) {
  double a = 0, cx = 0, cy = 0;
  for (size_t i = 0; i < p.size(); ++i) {
    const Eigen::Vector2d& u = p[i];
    const Eigen::Vector2d& v = p[(i + 1) % p.size()];
    const double cr = u.x() * v.y() - v.x() * u.y();
    a += cr;
    cx += (u.x() + v.x()) * cr;
    cy += (u.y() + v.y()) * cr;
  }
  return {cx / (3 * a), cy / (3 * a)};
}

double PolygonArea(const std::vector<Eigen::Vector2d>& p) {
  double a = 0;
  for (size_t i = 0; i < p.size(); ++i) {
    const Eigen::Vector2d& u = p[i];
    const Eigen::Vector2d& v = p[(i + 1) % p.size()];
    a += u.x() * v.y() - v.x() * u.y();
  }
  return std::abs(0.5 * a);
}

bool InsidePolygon(const std::vector<Eigen::Vector2d>& p, double x, double y) {
  bool in = false;
  for (size_t i = 0, j = p.size() - 1; i < p.size(); j = i++) {
    if ((p[i].y() > y) != (p[j].y() > y) &&
        x < (p[j].x() - p[i].x()) * (y - p[i].y()) / (p[j].y() - p[i].y()) + p[i].x()) {
      in = !in;
    }
  }
  return in;
}

TEST(RendererTest, ControlTargetCentroidsMatchTheirProjections) {
  const Scene scene = ReadScene(testing::ConfigPath("scenes/room.yaml"));
  const Rig rig = OneCamera("room_rig.yaml", "CAM1");
  Renderer renderer(scene, rig, Clean());
  SceneState empty;
  empty.moving_objects = false;
  std::vector<cv::Mat> images;
  renderer.Render(empty, 0, &images);
  const cv::Mat& img = images[0];
  const Camera& cam = rig.cameras[0];
  int measured = 0, unbiased = 0;
  double worst_geometric = 0, worst_truth = 0;
  for (const ControlTarget& t : scene.control_targets) {
    if ((cam.center() - t.center).normalized().dot(t.normal) < 0.3) continue;
    const Eigen::Matrix3d f =
        Eigen::Quaterniond::FromTwoVectors(Eigen::Vector3d::UnitZ(), t.normal).toRotationMatrix();
    auto outline = [&](double radius, std::vector<Eigen::Vector2d>* poly) {
      for (int i = 0; i < 720; ++i) {
        const double a = 2 * M_PI * i / 720;
        PixelPoint px;
        if (cam.ProjectToPixel(t.center + radius * (std::cos(a) * f.col(0) +
                                                    std::sin(a) * f.col(1)),
                               &px) != ProjectionStatus::kOk) {
          return false;
        }
        poly->push_back({px.c, px.r});
      }
      return true;
    };
    std::vector<Eigen::Vector2d> white, window;
    if (!outline(scene.target_radius_m, &white) ||
        !outline(0.5 * (scene.target_radius_m + scene.target_ring_radius_m), &window)) {
      continue;
    }
    double x0 = 1e9, y0 = 1e9, x1 = -1e9, y1 = -1e9;
    for (const auto& p : window) {
      x0 = std::min(x0, p.x());
      y0 = std::min(y0, p.y());
      x1 = std::max(x1, p.x());
      y1 = std::max(y1, p.y());
    }
    if (x0 < 2 || y0 < 2 || x1 > img.cols - 3 || y1 > img.rows - 3) continue;
    const double white_area = PolygonArea(white);
    if (white_area < 3.14159 * 4 * 4) continue;  // at least 4 px radius
    // The target must be unoccluded: probe its centre.
    PixelPoint centre;
    ASSERT_EQ(cam.ProjectToPixel(t.center, &centre), ProjectionStatus::kOk);
    const RayHit hit = renderer.CastPixel(0, centre, empty);
    if (hit.shape != t.name) continue;
    // Intensity-weighted centroid over the window, weights above the black ring's level.
    double black = 255;
    std::vector<std::array<double, 3>> px;
    for (int y = static_cast<int>(std::floor(y0)); y <= static_cast<int>(std::ceil(y1)); ++y) {
      for (int x = static_cast<int>(std::floor(x0)); x <= static_cast<int>(std::ceil(x1)); ++x) {
        if (!InsidePolygon(window, x, y)) continue;
        const double v = img.at<uint8_t>(y, x);
        black = std::min(black, v);
        px.push_back({double(x), double(y), v});
      }
    }
    double sw = 0, sx = 0, sy = 0;
    for (const auto& p : px) {
      const double w = std::max(0.0, p[2] - black);
      sw += w;
      sx += w * p[0];
      sy += w * p[1];
    }
    const Eigen::Vector2d m(sx / sw, sy / sw);
    const Eigen::Vector2d geometric = PolygonCentroid(white);
    const Eigen::Vector2d truth(centre.c, centre.r);
    ++measured;
    const double eg = (m - geometric).norm();
    worst_geometric = std::max(worst_geometric, eg);
    EXPECT_LT(eg, 0.05) << t.name << " measured (" << m.x() << ", " << m.y()
                        << ") vs image-region centroid (" << geometric.x() << ", "
                        << geometric.y() << ")";
    if ((geometric - truth).norm() < 0.01) {
      ++unbiased;
      const double et = (m - truth).norm();
      worst_truth = std::max(worst_truth, et);
      EXPECT_LT(et, 0.05) << t.name << " measured vs projected centre";
    }
  }
  EXPECT_GE(measured, 10);
  EXPECT_GE(unbiased, 5);
  std::cout << "targets measured " << measured << ", worst vs image-region centroid "
            << worst_geometric << " px; " << unbiased
            << " with eccentricity < 0.01 px, worst vs projected centre " << worst_truth
            << " px\n";
}

// A scene with a uniform room and the drill only, for the stripe-profile measurement.
Scene DrillOnlyScene() {
  Scene scene = ReadScene(testing::ConfigPath("scenes/room.yaml"));
  scene.control_targets.clear();
  scene.objects.clear();
  scene.cone_target.reset();
  for (Material& m : scene.room.faces) {
    m.texture = TextureKind::kSolid;
    m.albedo = {0.3, 0.3, 0.3};
  }
  return scene;
}

// 50% crossing of a sampled profile between lo and hi, searching from index a towards b.
double Crossing(const std::vector<double>& v, int a, int b, double level) {
  const int step = b > a ? 1 : -1;
  for (int i = a; i != b; i += step) {
    const double p = v[i], q = v[i + step];
    if ((p - level) * (q - level) <= 0 && p != q) return i + step * (level - p) / (q - p);
  }
  return std::nan("");
}

TEST(RendererTest, BwbStripeCentreMatchesProjection) {
  const Scene scene = DrillOnlyScene();
  for (const char* name : {"CAM1", "CAM3"}) {
    const Rig rig = OneCamera("room_rig.yaml", name);
    const Camera& cam = rig.cameras[0];
    Renderer renderer(scene, rig, Clean());
    for (const Eigen::Vector3d& p : {Eigen::Vector3d(149.8, 246.6, 351.3),
                                     Eigen::Vector3d(149.6, 247.3, 350.9)}) {
      SceneState state;
      state.target.position = p;
      // Bit perpendicular to the line of sight: the stripe edges project symmetrically about
      // the projected BWB centre.
      state.target.direction = (p - cam.center()).cross(Eigen::Vector3d::UnitZ()).normalized();
      state.target_end = state.target;
      std::vector<cv::Mat> images;
      renderer.Render(state, 0, &images);
      const cv::Mat& img = images[0];
      PixelPoint c, a, b;
      ASSERT_EQ(cam.ProjectToPixel(p, &c), ProjectionStatus::kOk);
      ASSERT_TRUE(c.c > 50 && c.r > 50 && c.c < img.cols - 50 && c.r < img.rows - 50)
          << name << " sees the BWB at (" << c.c << ", " << c.r << ")";
      const double w = scene.drill.stripe_width_m;
      ASSERT_EQ(cam.ProjectToPixel(p - 2.2 * w * state.target.direction, &a),
                ProjectionStatus::kOk);
      ASSERT_EQ(cam.ProjectToPixel(p + 2.2 * w * state.target.direction, &b),
                ProjectionStatus::kOk);
      // Profile along the projected axis.
      const Eigen::Vector2d pa(a.c, a.r), pb(b.c, b.r);
      const int n = 2000;
      std::vector<double> prof(n + 1);
      for (int i = 0; i <= n; ++i) {
        const Eigen::Vector2d q = pa + (pb - pa) * (double(i) / n);
        prof[i] = Bilinear(img, q.x(), q.y());
      }
      const double hi = *std::max_element(prof.begin() + n / 3, prof.begin() + 2 * n / 3);
      const double lo_a = *std::min_element(prof.begin() + n / 6, prof.begin() + n / 2);
      const double lo_b = *std::min_element(prof.begin() + n / 2, prof.begin() + 5 * n / 6);
      const double e1 = Crossing(prof, n / 2, n / 6, 0.5 * (hi + lo_a));
      const double e2 = Crossing(prof, n / 2, 5 * n / 6, 0.5 * (hi + lo_b));
      ASSERT_TRUE(std::isfinite(e1) && std::isfinite(e2));
      const Eigen::Vector2d along = pa + (pb - pa) * (0.5 * (e1 + e2) / n);
      // Refine: intensity-weighted centroid of the white stripe, in a window smooth across the
      // axis (cos^2 taper, 0.8 chuck radii) and covering half of each black stripe along it,
      // re-centred on the estimate twice. Coverage-proportional (anti-aliased) edges make the
      // centroid the stripe's area centre, the projected BWB centre in this symmetric view.
      const Eigen::Vector2d dir = (pb - pa).normalized();
      const Eigen::Vector2d nrm(-dir.y(), dir.x());
      const double px_per_m = (pb - pa).norm() / (4.4 * w);
      const double half_across = 0.8 * scene.drill.bwb_radius_m * px_per_m;
      const double half_along = 1.0 * w * px_per_m;
      Eigen::Vector2d measured = along;
      for (int iter = 0; iter < 3; ++iter) {
        double black = 255;
        std::vector<std::array<double, 4>> px;
        const int r0 = static_cast<int>(measured.y() - 2 * half_along - 2);
        const int r1 = static_cast<int>(measured.y() + 2 * half_along + 2);
        const int c0 = static_cast<int>(measured.x() - 2 * half_along - 2);
        const int c1 = static_cast<int>(measured.x() + 2 * half_along + 2);
        for (int y = r0; y <= r1; ++y) {
          for (int x = c0; x <= c1; ++x) {
            const Eigen::Vector2d q = Eigen::Vector2d(x, y) - measured;
            const double u = q.dot(dir), v = q.dot(nrm);
            if (std::abs(u) > half_along || std::abs(v) > half_across) continue;
            const double taper = std::pow(std::cos(0.5 * M_PI * v / half_across), 2);
            const double value = img.at<uint8_t>(y, x);
            black = std::min(black, value);
            px.push_back({double(x), double(y), value, taper});
          }
        }
        double sw = 0, sx = 0, sy = 0;
        for (const auto& p : px) {
          const double wgt = std::max(0.0, p[2] - black) * p[3];
          sw += wgt;
          sx += wgt * p[0];
          sy += wgt * p[1];
        }
        measured = {sx / sw, sy / sw};
      }
      const double err = (measured - Eigen::Vector2d(c.c, c.r)).norm();
      EXPECT_LT(err, 0.05) << name << " measured (" << measured.x() << ", " << measured.y()
                           << ") truth (" << c.c << ", " << c.r << ")";
      std::cout << name << ": BWB centre measured - truth = " << err << " px (BWB length "
                << (pb - pa).norm() / 2.2 * 1.5 << " px)\n";
    }
  }
}

TEST(RendererTest, OutputFormatsAgreeWithEachOther) {
  // Mono8 is the luminance of RGB8; BayerRG8 takes R, G, B from RGB8 in the RGGB mosaic.
  const Scene scene = ReadScene(testing::ConfigPath("scenes/room.yaml"));
  const Rig rig = OneCamera("room_rig.yaml", "CAM2");
  SceneState state;
  state.target = scene.mockup_positions.at(0);
  state.target_end = state.target;
  std::vector<cv::Mat> rgb, mono, bayer;
  Renderer(scene, rig, Clean(PixelFormat::kRgb8)).Render(state, 0, &rgb);
  Renderer(scene, rig, Clean(PixelFormat::kMono8)).Render(state, 0, &mono);
  Renderer(scene, rig, Clean(PixelFormat::kBayerRg8)).Render(state, 0, &bayer);
  ASSERT_EQ(rgb[0].type(), CV_8UC3);
  ASSERT_EQ(mono[0].type(), CV_8UC1);
  int bad_bayer = 0, bad_mono = 0;
  for (int y = 0; y < rgb[0].rows; ++y) {
    for (int x = 0; x < rgb[0].cols; ++x) {
      const cv::Vec3b c = rgb[0].at<cv::Vec3b>(y, x);
      const int ch = (y % 2 == 0) ? (x % 2 == 0 ? 0 : 1) : (x % 2 == 0 ? 1 : 2);
      bad_bayer += bayer[0].at<uint8_t>(y, x) != c[ch];
      const double lum = 0.299 * c[0] + 0.587 * c[1] + 0.114 * c[2];
      bad_mono += std::abs(mono[0].at<uint8_t>(y, x) - lum) > 1.01;
    }
  }
  EXPECT_EQ(bad_bayer, 0);
  EXPECT_EQ(bad_mono, 0);
  // The drill is yellow: in RGB8 its body has R, G >> B.
  PixelPoint body;
  const Eigen::Vector3d body_point = state.target.position - 0.15 * state.target.direction;
  ASSERT_EQ(rig.cameras[0].ProjectToPixel(body_point, &body), ProjectionStatus::kOk);
  const RayHit h = Renderer(scene, rig, Clean()).CastPixel(0, body, state);
  if (h.shape == "body") {
    const cv::Vec3b c = rgb[0].at<cv::Vec3b>(static_cast<int>(std::lround(body.r)),
                                             static_cast<int>(std::lround(body.c)));
    EXPECT_GT(c[0], 2 * c[2]);
    EXPECT_GT(c[1], 2 * c[2]);
  }
}

TEST(RendererTest, NoiseIsSeededAndHasTheRequestedSigma) {
  const Scene scene = DrillOnlyScene();
  const Rig rig = OneCamera("room_rig.yaml", "CAM0");
  RenderOptions noisy = Clean();
  noisy.read_noise_dn = 2.0;
  noisy.shot_noise_gain = 0.0;
  SceneState empty;
  empty.moving_objects = false;
  std::vector<cv::Mat> a, b, c, clean;
  Renderer(scene, rig, noisy).Render(empty, 7, &a);
  Renderer(scene, rig, noisy).Render(empty, 7, &b);
  Renderer(scene, rig, noisy).Render(empty, 8, &c);
  Renderer(scene, rig, Clean()).Render(empty, 7, &clean);
  EXPECT_EQ(cv::countNonZero(a[0] != b[0]), 0) << "same seed and frame: same image";
  EXPECT_GT(cv::countNonZero(a[0] != c[0]), a[0].total() / 2) << "another frame: other noise";
  cv::Mat diff;
  a[0].convertTo(diff, CV_64F);
  cv::Mat ref;
  clean[0].convertTo(ref, CV_64F);
  diff -= ref;
  cv::Scalar mean, stddev;
  cv::meanStdDev(diff, mean, stddev);
  // Quantisation adds 1/12 DN^2 of variance to the 4 DN^2 of the read noise.
  EXPECT_NEAR(stddev[0], std::sqrt(4.0 + 1.0 / 12), 0.05);
  EXPECT_NEAR(mean[0], 0.0, 0.02);
}

TEST(RendererTest, LightLevelScalesTheImage) {
  Scene scene = DrillOnlyScene();
  scene.light.level = 1.0;
  scene.light.changes = {{10.0, 0.5, 0.0}};
  const Rig rig = OneCamera("room_rig.yaml", "CAM0");
  Renderer renderer(scene, rig, Clean());
  SceneState a, b;
  a.moving_objects = b.moving_objects = false;
  a.t_s = 0.0;
  b.t_s = 20.0;
  std::vector<cv::Mat> ia, ib;
  renderer.Render(a, 0, &ia);
  renderer.Render(b, 0, &ib);
  const double ma = cv::mean(ia[0])[0], mb = cv::mean(ib[0])[0];
  EXPECT_NEAR(mb / ma, 0.5, 0.01) << ma << " " << mb;
}

TEST(RendererTest, MotionBlurSpreadsTheMovingDrillOnly) {
  const Scene scene = DrillOnlyScene();
  const Rig rig = OneCamera("room_rig.yaml", "CAM1");
  RenderOptions blur = Clean();
  blur.motion_blur_samples = 4;
  SceneState still;
  still.target.position = {149.8, 246.6, 351.3};
  still.target.direction = {0, 1, 0};
  still.target_end = still.target;
  std::vector<cv::Mat> sharp, blurred_still, blurred_moving;
  Renderer(scene, rig, Clean()).Render(still, 0, &sharp);
  Renderer blurred(scene, rig, blur);
  blurred.Render(still, 0, &blurred_still);
  // Four equal samples average to the sharp image.
  EXPECT_EQ(cv::countNonZero(sharp[0] != blurred_still[0]), 0);
  SceneState moving = still;
  moving.target_end.position += Eigen::Vector3d(0.0, 0.0, 0.05);
  blurred.Render(moving, 0, &blurred_moving);
  const int changed = cv::countNonZero(sharp[0] != blurred_moving[0]);
  EXPECT_GT(changed, 100);
  // Only around the drill: a small part of the frame.
  EXPECT_LT(changed, static_cast<int>(sharp[0].total() / 50));
}

TEST(RendererTest, BadOptionsAreRefused) {
  const Scene scene = DrillOnlyScene();
  const Rig rig = OneCamera("room_rig.yaml", "CAM0");
  RenderOptions o;
  o.supersampling = 0;
  std::string error;
  EXPECT_FALSE(o.Check(&error));
  EXPECT_NE(error.find("supersampling"), std::string::npos);
  EXPECT_THROW(Renderer(scene, rig, o), InputError);
}

TEST(RendererTest, NewOptionsAreChecked) {
  std::string error;
  RenderOptions o;
  o.texture_supersampling = 9;
  EXPECT_FALSE(o.Check(&error));
  EXPECT_NE(error.find("texture_supersampling"), std::string::npos);
  o = RenderOptions();
  o.psf_sigma_px = -0.1;
  EXPECT_FALSE(o.Check(&error));
  EXPECT_NE(error.find("psf_sigma_px"), std::string::npos);
  o = RenderOptions();
  o.psf_samples = 1;
  EXPECT_FALSE(o.Check(&error));
  EXPECT_NE(error.find("psf_samples"), std::string::npos);
  o = RenderOptions();
  o.float_output = true;
  o.format = PixelFormat::kRgb8;
  EXPECT_FALSE(o.Check(&error));
  EXPECT_NE(error.find("float_output"), std::string::npos);
}

// The float output is the Mono8 image before rounding: rounding it gives the Mono8 image back,
// and it does carry fractions.
SceneState FirstMockup(const Scene& scene) {
  SceneState state;
  state.target = scene.mockup_positions.at(0);
  state.target_end = state.target;
  return state;
}

TEST(RendererTest, FloatOutputIsTheUnroundedMono8Image) {
  const Scene scene = ReadScene(testing::ConfigPath("scenes/room.yaml"));
  const Rig rig = OneCamera("room_rig.yaml", "CAM2");
  const SceneState state = FirstMockup(scene);
  RenderOptions f = Clean();
  f.float_output = true;
  std::vector<cv::Mat> mono, fl;
  Renderer(scene, rig, Clean()).Render(state, 0, &mono);
  Renderer(scene, rig, f).Render(state, 0, &fl);
  ASSERT_EQ(fl[0].type(), CV_32FC1);
  int bad = 0, fractional = 0;
  for (int y = 0; y < fl[0].rows; ++y) {
    for (int x = 0; x < fl[0].cols; ++x) {
      const float v = fl[0].at<float>(y, x);
      bad += std::abs(std::clamp(v, 0.0f, 255.0f) - mono[0].at<uint8_t>(y, x)) > 0.5f + 1e-3f;
      fractional += std::abs(v - std::nearbyint(v)) > 0.05f;
    }
  }
  EXPECT_EQ(bad, 0);
  EXPECT_GT(fractional, fl[0].rows * fl[0].cols / 2);
}

// The lens blur (psf_sigma_px) integrates a normalised kernel: the mean grey level stays, while
// the steepest step between neighbouring pixels drops to about that of a Gaussian-blurred edge
// (contrast / (sqrt(2 pi) sigma') with sigma'^2 = sigma^2 + 1/12 for the pixel box: 0.38 of the
// contrast at sigma 1), where the sharp render steps by nearly the full contrast.
TEST(RendererTest, LensBlurKeepsTheMeanAndSoftensEdges) {
  const Scene scene = ReadScene(testing::ConfigPath("scenes/room.yaml"));
  const Rig rig = OneCamera("room_rig.yaml", "CAM2");
  const SceneState state = FirstMockup(scene);
  RenderOptions sharp = Clean(), blurred = Clean();
  sharp.float_output = blurred.float_output = true;
  blurred.psf_sigma_px = 1.0;
  blurred.psf_samples = 2;
  std::vector<cv::Mat> a, b;
  Renderer(scene, rig, sharp).Render(state, 0, &a);
  Renderer(scene, rig, blurred).Render(state, 0, &b);
  ASSERT_EQ(b[0].type(), CV_32FC1);
  EXPECT_NEAR(cv::mean(b[0])[0], cv::mean(a[0])[0], 0.003 * cv::mean(a[0])[0]);
  auto steepest = [](const cv::Mat& m) {
    float s = 0.0f;
    for (int y = 0; y < m.rows; ++y) {
      for (int x = 0; x + 1 < m.cols; ++x) {
        s = std::max(s, std::abs(m.at<float>(y, x + 1) - m.at<float>(y, x)));
      }
    }
    return s;
  };
  double lo, hi;
  cv::minMaxLoc(a[0], &lo, &hi);
  const float sa = steepest(a[0]), sb = steepest(b[0]);
  std::printf("steepest step: sharp %.1f, blurred %.1f DN (image range %.1f..%.1f)\n", sa, sb, lo, hi);
  EXPECT_GT(sa, 0.6 * (hi - lo));
  EXPECT_LT(sb, 0.42 * (hi - lo));
}


// ---------------------------------------------------------------- sub-pixel shift consistency
// A window of a camera: the pixels [c0, c0 + cols) x [r0, r0 + rows) of cam (c0, r0 may carry
// fractions) as a camera of its own. Only the principal point moves, so that every pixel sees
// the ray of cam's pixel (c + c0, r + r0), lens distortion included (it is about the principal
// point): a render of the window is cam's image sampled on a grid shifted by (c0, r0).
Camera Window(const Camera& cam, double c0, double r0, int cols, int rows) {
  Camera w(cam.name() + "_window", cam.iop(), cam.eop(), ImageSize{cols, rows},
           cam.pixel_size_mm());
  const PhotoPoint a = cam.PixelToPhoto(PixelPoint{c0, r0});
  const PhotoPoint b = w.PixelToPhoto(PixelPoint{0.0, 0.0});
  Iop iop = cam.iop();
  iop.xo() += b.x - a.x;
  iop.yo() += b.y - a.y;
  w.set_iop(iop);
  return w;
}

// img sampled at (c + dc, r + dr) by band-limited (sinc) interpolation: a DFT along each axis
// of the mirror-extended image (period 2 n, continuous, so the periodic extension adds no
// jump). Exact for a band-limited image up to the mirror's slope discontinuity at the borders,
// whose effect decays away from them; the lens-blurred renders are band-limited to ~1e-5 at
// the Nyquist frequency (sigma 1.5 px).
cv::Mat SincShift(const cv::Mat& img, double dc, double dr) {
  auto shift_rows = [](const cv::Mat& in, double d) {
    const int n = in.cols, big = 2 * n;
    cv::Mat ext(in.rows, big, CV_64FC2);
    for (int y = 0; y < in.rows; ++y) {
      for (int x = 0; x < big; ++x) {
        ext.at<cv::Vec2d>(y, x) = {in.at<double>(y, x < n ? x : big - 1 - x), 0.0};
      }
    }
    cv::Mat spec;
    cv::dft(ext, spec, cv::DFT_ROWS);
    for (int y = 0; y < in.rows; ++y) {
      for (int k = 0; k < big; ++k) {
        const int f = k <= big / 2 ? k : k - big;
        const std::complex<double> z(spec.at<cv::Vec2d>(y, k)[0], spec.at<cv::Vec2d>(y, k)[1]);
        // The Nyquist bin is shared by +-f: its real (cosine) part keeps the result real.
        const std::complex<double> phase =
            2 * f == big ? std::complex<double>(std::cos(M_PI * d), 0.0)
                         : std::polar(1.0, 2.0 * M_PI * f * d / big);
        const std::complex<double> r = z * phase;
        spec.at<cv::Vec2d>(y, k) = {r.real(), r.imag()};
      }
    }
    cv::Mat back;
    cv::idft(spec, back, cv::DFT_ROWS | cv::DFT_SCALE);
    cv::Mat out(in.rows, n, CV_64F);
    for (int y = 0; y < in.rows; ++y) {
      for (int x = 0; x < n; ++x) out.at<double>(y, x) = back.at<cv::Vec2d>(y, x)[0];
    }
    return out;
  };
  cv::Mat d;
  img.convertTo(d, CV_64F);
  const cv::Mat rows_done = shift_rows(d, dc);
  return cv::Mat(shift_rows(cv::Mat(rows_done.t()), dr).t());
}

// The lens-blur mode's edge integral (issue 6 §3, Table 4.4's limit found in session 4): the
// book's marker, a black/white quadrant saddle (~190 DN of contrast), rendered by two windows
// of CAM4 whose pixel grids differ by (delta, delta) px must be the same image shifted by delta:
// window B = window A sampled at (c + delta, r + delta), compared with SincShift of window A
// over the 15 x 15 patch at the saddle (what the trackers follow). Before: the PSF's grid cells
// were point-sampled at their centres, a first-order error in the spacing h = 1/psf_samples at
// sharp edges: exact for delta a multiple of h (the grids coincide), 4-5 DN rms for delta = h/2.
// After (psf_exact_edges): every cell integrated over its area with the boundary's sub-cell
// position; measured (sigma 1.5 px, 2 samples/px; the printout has the numbers).
// delta = h (grids coincide) checks the sinc reference itself.
TEST(RendererTest, LensBlurredMarkerMovedBySubPixelIsTheShiftedRender) {
  const Scene scene = ReadScene(testing::ConfigPath("scenes/stereo.yaml"));
  const Camera cam = OneCamera("stereo_rig.yaml", "CAM4").cameras[0];
  SceneState state;
  state.target.position = Eigen::Vector3d(146.726187, 246.223044, 351.503914);  // Table 4.4's end
  state.target.direction = Eigen::Vector3d(1.0, -0.12, 0.05).normalized();    // the cover normal
  state.target_end = state.target;
  PixelPoint saddle;
  ASSERT_EQ(cam.ProjectToPixel(state.target.position, &saddle), ProjectionStatus::kOk);
  constexpr int kSize = 128, kHalfPatch = 7;
  const double c0 = std::round(saddle.c) - kSize / 2, r0 = std::round(saddle.r) - kSize / 2;
  const int pc = static_cast<int>(std::round(saddle.c - c0));
  const int pr = static_cast<int>(std::round(saddle.r - r0));
  auto rms_at_saddle = [&](bool exact, double delta, double* range) {
    Rig rig;
    rig.cameras = {Window(cam, c0, r0, kSize, kSize),
                   Window(cam, c0 + delta, r0 + delta, kSize, kSize)};
    // The windows are pure shifts of the camera (an independent check of Window).
    PixelPoint pa, pb;
    EXPECT_EQ(rig.cameras[0].ProjectToPixel(state.target.position, &pa), ProjectionStatus::kOk);
    EXPECT_EQ(rig.cameras[1].ProjectToPixel(state.target.position, &pb), ProjectionStatus::kOk);
    EXPECT_NEAR(pa.c, saddle.c - c0, 1e-9);
    EXPECT_NEAR(pa.r, saddle.r - r0, 1e-9);
    EXPECT_NEAR(pb.c, saddle.c - c0 - delta, 1e-9);
    EXPECT_NEAR(pb.r, saddle.r - r0 - delta, 1e-9);
    RenderOptions o = Clean();
    o.float_output = true;
    o.psf_sigma_px = 1.5;
    o.psf_samples = 2;
    o.psf_exact_edges = exact;
    std::vector<cv::Mat> img;
    Renderer(scene, rig, o).Render(state, 0, &img);
    const cv::Mat shifted = SincShift(img[0], delta, delta);
    double sse = 0.0, lo = 1e9, hi = -1e9;
    for (int r = pr - kHalfPatch; r <= pr + kHalfPatch; ++r) {
      for (int c = pc - kHalfPatch; c <= pc + kHalfPatch; ++c) {
        const double e = img[1].at<float>(r, c) - shifted.at<double>(r, c);
        sse += e * e;
        lo = std::min(lo, static_cast<double>(img[1].at<float>(r, c)));
        hi = std::max(hi, static_cast<double>(img[1].at<float>(r, c)));
      }
    }
    *range = hi - lo;
    const double rms = std::sqrt(sse / ((2 * kHalfPatch + 1) * (2 * kHalfPatch + 1)));
    std::printf("%s PSF cells, shift %.3f px: rms %.4f DN at the saddle (patch range %.0f DN)\n",
                exact ? "area-integrated" : "point-sampled", delta, rms, *range);
    return rms;
  };
  double range = 0.0;
  // The grids coincide: both paths, and the reference, are consistent.
  EXPECT_LT(rms_at_saddle(false, 0.5, &range), 0.05);
  EXPECT_GT(range, 150.0);  // the saddle is in the patch
  EXPECT_LT(rms_at_saddle(true, 0.5, &range), 0.05);
  // Half a cell: point sampling fails, the area integral holds.
  EXPECT_GT(rms_at_saddle(false, 0.25, &range), 1.0);
  EXPECT_LT(rms_at_saddle(true, 0.25, &range), 0.05);
  EXPECT_LT(rms_at_saddle(true, 0.1, &range), 0.05);
}

}  // namespace
}  // namespace collinear
