// `collinear resect` end to end: the real binary, no initial EOP, against the room rig's truth.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <set>

#include "estimation/camera_model.h"
#include "tests/apps_fixtures.h"

namespace collinear {
namespace testing {
namespace {

constexpr double kSigmaPx = 0.5;

struct Scene {
  std::string dir, rig, control, observations;
  std::vector<SeenPoint> points;
};

// Control points spread over the room's volume, observed by every camera that sees them, with
// optional noise; the rig written without CAM1's eop when drop_eop.
Scene MakeScene(bool drop_eop, double noise_px, uint64_t seed) {
  const Rig rig = RoomRig();
  Scene s;
  s.dir = MakeTempDir("resect_");
  s.points = RandomSeenPoints(rig, 40, seed, {146.5, 244.5, 350.0}, {153.0, 248.5, 352.2});
  YAML::Node root = YAML::LoadFile(ConfigPath("room_rig.yaml"));
  if (drop_eop) root["cameras"][1].remove("eop");
  YAML::Emitter emitter;
  emitter << root;
  s.rig = WriteText(s.dir, "rig.yaml", emitter.c_str());
  std::string control = "point,X,Y,Z\n";
  std::string obs = "camera,point,c,r,sigma_px\n";
  std::mt19937_64 rng(seed + 1);
  std::normal_distribution<double> noise(0.0, noise_px > 0 ? noise_px : 1.0);
  for (const SeenPoint& p : s.points) {
    control += p.name + "," + Num17(p.xyz.x()) + "," + Num17(p.xyz.y()) + "," + Num17(p.xyz.z()) +
               "\n";
    for (size_t k = 0; k < p.cameras.size(); ++k) {
      const double dc = noise_px > 0 ? noise(rng) : 0.0, dr = noise_px > 0 ? noise(rng) : 0.0;
      obs += rig.cameras[p.cameras[k]].name() + "," + p.name + "," + Num17(p.pixels[k].c + dc) +
             "," + Num17(p.pixels[k].r + dr) + "," + Num17(kSigmaPx) + "\n";
    }
  }
  // A tie point that is not in the control file: ignored by the resection.
  obs += "CAM1,TIE,600,500,0.5\n";
  s.control = WriteText(s.dir, "control.csv", control);
  s.observations = WriteText(s.dir, "obs.csv", obs);
  return s;
}

Eop ReadEop(const YAML::Node& node) {
  Eop e;
  for (int i = 0; i < kNumEop; ++i) e[i] = node[EopName(i)].as<double>();
  return e;
}

Eigen::Matrix3d Rotation(const Eop& e) { return RotationMatrix(e.omega(), e.phi(), e.kappa()); }

int ObservationsOf(const Scene& s, int camera) {
  int n = 0;
  for (const SeenPoint& p : s.points) {
    for (int k : p.cameras) n += (k == camera);
  }
  return n;
}

TEST(AppsResect, RecoversTheTruthWithNoInitialEopAndWritesTheDocumentedKeys) {
  const Rig rig = RoomRig();
  const Camera& truth = rig.cameras[1];
  const Scene s = MakeScene(/*drop_eop=*/true, 0.0, 21);
  const std::string out = s.dir + "/cam1.yaml";
  std::string output;
  ASSERT_EQ(RunCollinear("resect --rig=" + s.rig + " --camera=CAM1 --control=" + s.control +
                             " --observations=" + s.observations + " --output=" + out,
                         &output),
            0)
      << output;
  const YAML::Node e = YAML::LoadFile(out);
  std::set<std::string> keys;
  for (const auto& kv : e) keys.insert(kv.first.as<std::string>());
  EXPECT_EQ(keys, (std::set<std::string>{"camera", "eop", "eop_sigma", "sigma0", "redundancy",
                                         "iterations", "n_observations", "residuals"}));
  EXPECT_EQ(e["camera"].as<std::string>(), "CAM1");
  const int n = ObservationsOf(s, 1);
  ASSERT_GE(n, 10);
  EXPECT_EQ(e["n_observations"].as<int>(), n);
  EXPECT_EQ(e["redundancy"].as<int>(), 2 * n - 6);
  EXPECT_GE(e["iterations"].as<int>(), 1);
  EXPECT_LE(e["iterations"].as<int>(), 20);
  EXPECT_LT(e["sigma0"].as<double>(), 1e-5);

  // Same rotation and centre as the truth (the angles may be on the other branch: no rig eop).
  const Eop eop = ReadEop(e["eop"]);
  EXPECT_LT((Rotation(eop) - truth.rotation()).cwiseAbs().maxCoeff(), 1e-9);
  for (int i = kEopXL; i <= kEopZL; ++i) {
    EXPECT_LT(std::abs(eop[i] - truth.eop()[i]) / std::abs(truth.eop()[i]), 1e-9) << EopName(i);
  }
  EXPECT_GE(eop.phi(), -M_PI / 2);
  EXPECT_LE(eop.phi(), M_PI / 2);

  // eop_sigma against sqrt(diag(N^-1)) from the numeric Jacobian of the projection.
  Eigen::MatrixXd j(2 * n, 6);
  int row = 0;
  for (const SeenPoint& p : s.points) {
    if (std::find(p.cameras.begin(), p.cameras.end(), 1) == p.cameras.end()) continue;
    j.middleRows(row, 2) = NumericJacobian(
        [&](const Eigen::VectorXd& x) {
          Camera c = truth;
          Eop v;
          for (int i = 0; i < 6; ++i) v[i] = x[i];
          c.set_eop(v);
          PhotoPoint m;
          EXPECT_EQ(c.ProjectToPhoto(p.xyz, &m), ProjectionStatus::kOk);
          return Eigen::Vector2d(m.x, m.y).eval();
        },
        Eigen::Map<const Eigen::Matrix<double, 6, 1>>(eop.data()), 1e-7);
    row += 2;
  }
  const Eigen::VectorXd expected = SigmasFromJacobian(j, kSigmaPx * truth.pixel_size_mm());
  const Eop sigma = ReadEop(e["eop_sigma"]);
  for (int i = 0; i < kNumEop; ++i) {
    EXPECT_NEAR(sigma[i] / expected[i], 1.0, 1e-5) << EopName(i);
  }

  ASSERT_TRUE(e["residuals"].IsSequence());
  EXPECT_EQ(static_cast<int>(e["residuals"].size()), n);
  for (const YAML::Node& r : e["residuals"]) {
    std::set<std::string> rk;
    for (const auto& kv : r) rk.insert(kv.first.as<std::string>());
    EXPECT_EQ(rk, (std::set<std::string>{"point", "vx_mm", "vy_mm", "vx_px", "vy_px"}));
    EXPECT_NE(r["point"].as<std::string>(), "TIE");
    EXPECT_LT(std::abs(r["vx_mm"].as<double>()), 1e-9);
    EXPECT_LT(std::abs(r["vy_mm"].as<double>()), 1e-9);
  }
  EXPECT_NE(output.find("1 of non-control points ignored"), std::string::npos) << output;
}

TEST(AppsResect, WithARigEopTheAnglesAreOnItsBranch) {
  // CAM1's printed phi (-1.09497969) is inside [-pi/2, pi/2] but its omega (5.078) and kappa
  // (6.609) are not in (-pi, pi]: the output must print the rig's own angles.
  const Rig rig = RoomRig();
  const Scene s = MakeScene(/*drop_eop=*/false, 0.0, 22);
  const std::string out = s.dir + "/cam1.yaml";
  ASSERT_EQ(RunCollinear("resect --quiet --rig=" + s.rig + " --camera=CAM1 --control=" +
                         s.control + " --observations=" + s.observations + " --output=" + out),
            0);
  const Eop eop = ReadEop(YAML::LoadFile(out)["eop"]);
  for (int i = 0; i < kNumEop; ++i) {
    EXPECT_LT(std::abs(eop[i] - rig.cameras[1].eop()[i]) / std::abs(rig.cameras[1].eop()[i]), 1e-9)
        << EopName(i);
  }
}

TEST(AppsResect, NoisyControlGivesErrorsWithinTheSigmasForEveryCamera) {
  const Rig rig = RoomRig();
  const Scene s = MakeScene(/*drop_eop=*/false, kSigmaPx, 23);
  double z2 = 0.0;
  for (int k = 0; k < 4; ++k) {
    const std::string name = rig.cameras[k].name();
    const std::string out = s.dir + "/" + name + ".yaml";
    std::string output;
    ASSERT_EQ(RunCollinear("resect --rig=" + s.rig + " --camera=" + name + " --control=" +
                               s.control + " --observations=" + s.observations +
                               " --output=" + out,
                           &output),
              0)
        << output;
    // The printed report carries the rig's values and the errors (Table 3.2 shape).
    EXPECT_NE(output.find("error/sigma"), std::string::npos) << output;
    const YAML::Node e = YAML::LoadFile(out);
    const Eop eop = ReadEop(e["eop"]), sigma = ReadEop(e["eop_sigma"]);
    for (int i = 0; i < kNumEop; ++i) {
      const double z = (eop[i] - rig.cameras[k].eop()[i]) / sigma[i];
      EXPECT_LT(std::abs(z), 4.5) << name << " " << EopName(i);
      z2 += z * z;
    }
    EXPECT_GT(e["sigma0"].as<double>(), 0.5) << name;
    EXPECT_LT(e["sigma0"].as<double>(), 1.5) << name;
    // Residuals in pixels are the mm ones over the pixel size; with 0.5 px noise their rms is
    // about 0.5 px times sqrt(redundancy / observations).
    double ss = 0.0;
    for (const YAML::Node& r : e["residuals"]) {
      const double vx = r["vx_mm"].as<double>(), vy = r["vy_mm"].as<double>();
      EXPECT_NEAR(r["vx_px"].as<double>(), vx / 0.0035, 1e-12 * (1 + std::abs(vx) / 0.0035));
      EXPECT_NEAR(r["vy_px"].as<double>(), vy / 0.0035, 1e-12 * (1 + std::abs(vy) / 0.0035));
      ss += (vx * vx + vy * vy) / (0.0035 * 0.0035);
    }
    const double n_obs = 2.0 * e["residuals"].size();
    const double expected_rms =
        kSigmaPx * e["sigma0"].as<double>() * std::sqrt(e["redundancy"].as<double>() / n_obs);
    EXPECT_NEAR(std::sqrt(ss / n_obs), expected_rms, 0.05 * expected_rms) << name;
  }
  EXPECT_GT(std::sqrt(z2 / 24), 0.4);
  EXPECT_LT(std::sqrt(z2 / 24), 1.7);
}

}  // namespace
}  // namespace testing
}  // namespace collinear
