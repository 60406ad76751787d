// collinear compare-trackers on a tiny rendered stereo sequence (10 frames of the book
// trajectory, clean): the table and the per-frame CSV, scored here against truth.csv; bad flags.
#include <gtest/gtest.h>

#include <algorithm>
#include <cstdio>
#include <fstream>
#include <sstream>

#include "apps/compare_trackers_test_util.h"
#include "frontend/geometry_stage.h"
#include "tests/test_support.h"

namespace collinear {
namespace {

std::string Bin() { return testing::CollinearBinary(); }

const std::string& TinyBook() {
  static const std::string dir = [] {
    const std::string d = testing::MakeTempDir("compare_trackers_") + "/book10";
    std::string out;
    const int rc = testing::RunCommand(
        Bin() + " render --scene=configs/scenes/stereo.yaml --trajectory=book --frames=10 "
                "--noise_dn=0 --shot_noise=0 --quiet --output=" + d, &out);
    EXPECT_EQ(rc, 0) << out;
    return d;
  }();
  return dir;
}

TEST(CompareTrackersTest, TableAndPerFrameCsvAgainstTruth) {
  const std::string dir = TinyBook();
  const std::string csv = dir + "_per_frame.csv";
  std::string out;
  ASSERT_EQ(testing::RunCommand(Bin() + " compare-trackers --quiet=false --source=dataset:" + dir +
                                    " --windows=2,5 --output=" + csv + " --report=" + dir +
                                    "_table.txt",
                                &out),
            0)
      << out;
  EXPECT_NE(out.find("lk+intersection"), std::string::npos) << out;
  EXPECT_NE(out.find("true total motion"), std::string::npos) << out;
  const testing::TrackedRuns runs = testing::ReadPerFrame(csv);
  const auto truth = ReadTruth(dir + "/truth.csv");
  ASSERT_EQ(truth.size(), 10u);
  const auto lk = runs.find({"lk+intersection", 0});
  ASSERT_NE(lk, runs.end());
  ASSERT_EQ(lk->second.size(), 10u);
  // The start is the truth; every later frame a fix within 5 mm (clean images, 18 mm per frame
  // at about 2.2 m: 1 px is about 1.7 mm there).
  EXPECT_LT((lk->second[0].X - truth.at(0).bwb).norm(), 1e-8);
  const testing::Score s = testing::ScoreRun(lk->second, truth, 5e-3);
  EXPECT_EQ(s.success, 9) << "rmse " << s.rmse_m;
  if (HaveGeometryTracker()) {
    for (int w : {2, 5}) {
      const auto g = runs.find({"geometry-ceres", w});
      ASSERT_NE(g, runs.end()) << "window " << w;
      EXPECT_EQ(g->second.size(), 10u);
    }
  } else {
    EXPECT_EQ(runs.size(), 1u);
  }
  std::ifstream table(dir + "_table.txt");
  std::stringstream ss;
  ss << table.rdbuf();
  EXPECT_NE(ss.str().find("lk+intersection"), std::string::npos);
}

TEST(CompareTrackersTest, BadFlagsAreInputErrors) {
  const std::string dir = TinyBook();
  std::string out;
  EXPECT_EQ(testing::RunCommand(Bin() + " compare-trackers --source=dataset:" + dir + " --windows=1", &out), 2) << out;
  EXPECT_NE(out.find("windows"), std::string::npos) << out;
  EXPECT_EQ(testing::RunCommand(Bin() + " compare-trackers --source=gige:1.2.3.4", &out), 2) << out;
  EXPECT_EQ(testing::RunCommand(Bin() + " compare-trackers --source=dataset:" + dir + " --target=1,2", &out), 2) << out;
  EXPECT_NE(out.find("target"), std::string::npos) << out;
  EXPECT_EQ(testing::RunCommand(Bin() + " compare-trackers", &out), 2) << out;
  // The chuck model needs a drill dataset; an unknown model is named.
  EXPECT_EQ(testing::RunCommand(Bin() + " compare-trackers --source=dataset:" + dir +
                                    " --geometry_model=chuck", &out), 2) << out;
  EXPECT_NE(out.find("drill"), std::string::npos) << out;
  EXPECT_EQ(testing::RunCommand(Bin() + " compare-trackers --source=dataset:" + dir +
                                    " --geometry_model=patch", &out), 2) << out;
  EXPECT_NE(out.find("geometry_model"), std::string::npos) << out;
  EXPECT_EQ(testing::RunCommand(Bin() + " compare-trackers --source=dataset:" + dir +
                                    " --lk_interpolation=cubic", &out), 2) << out;
  EXPECT_NE(out.find("lk_interpolation"), std::string::npos) << out;
  EXPECT_EQ(testing::RunCommand(Bin() + " compare-trackers --source=dataset:" + dir +
                                    " --lk_motion=joint,triangulate", &out), 2) << out;
  EXPECT_NE(out.find("lk_motion"), std::string::npos) << out;
  EXPECT_EQ(testing::RunCommand(Bin() + " compare-trackers --source=dataset:" + dir +
                                    " --geometry_patch_half=0", &out), 2) << out;
  EXPECT_NE(out.find("patch_half_px"), std::string::npos) << out;
}

// --lk_interpolation reaches the LK path: Catmull-Rom tracks the clean book as well as the
// default (every frame within 5 mm) and gives other fixes than bilinear interpolation.
TEST(CompareTrackersTest, LkInterpolationOption) {
  const std::string dir = TinyBook();
  const auto truth = ReadTruth(dir + "/truth.csv");
  std::vector<std::vector<testing::TrackedFrame>> lk;
  for (const char* method : {"bilinear", "catmull_rom"}) {
    const std::string csv = dir + "_lk_" + method + ".csv";
    std::string out;
    ASSERT_EQ(testing::RunCommand(Bin() + " compare-trackers --source=dataset:" + dir +
                                      " --windows=2 --lk_interpolation=" + method +
                                      " --output=" + csv, &out), 0) << out;
    const testing::TrackedRuns runs = testing::ReadPerFrame(csv);
    const auto it = runs.find({"lk+intersection", 0});
    ASSERT_NE(it, runs.end()) << method;
    ASSERT_EQ(it->second.size(), 10u) << method;
    EXPECT_EQ(testing::ScoreRun(it->second, truth, 5e-3).success, 9) << method;
    lk.push_back(it->second);
  }
  double largest_m = 0.0;
  for (size_t f = 1; f < 10; ++f) largest_m = std::max(largest_m, (lk[0][f].X - lk[1][f].X).norm());
  std::printf("largest bilinear - catmull-rom LK fix difference: %.4f mm\n", 1e3 * largest_m);
  EXPECT_GT(largest_m, 1e-7);  // the option changes the LK fixes
  EXPECT_LT(largest_m, 5e-3);
}

// --lk_motion adds the like-for-like contenders (frontend/lk_motion.h): each tracks the clean
// book (every frame within 5 mm, as LK); the re-seeded equal-weight one starts its first step
// from the same 2D points as LkPointTracker, so frame 1 is the same fix; tracking from geometry
// on LK's windows stays within 0.05 mm of LK on this sharp render (measured 0.013 mm; 0.004 mm on
// lens-blurred renders, apps/compare_trackers_long_test).
TEST(CompareTrackersTest, LkMotionContenders) {
  const std::string dir = TinyBook();
  const auto truth = ReadTruth(dir + "/truth.csv");
  const std::string csv = dir + "_lk_motion.csv";
  std::string out;
  ASSERT_EQ(testing::RunCommand(Bin() + " compare-trackers --source=dataset:" + dir +
                                    " --windows=2 --lk_motion=joint,reseeded_equal,"
                                    "reseeded_gradient --output=" + csv, &out), 0) << out;
  const testing::TrackedRuns runs = testing::ReadPerFrame(csv);
  const auto& lk = runs.at({"lk+intersection", 0});
  ASSERT_EQ(lk.size(), 10u);
  for (const char* name : {"geometry-lk", "lk-reseeded", "lk-reseeded-gw"}) {
    const auto it = runs.find({name, 0});
    ASSERT_NE(it, runs.end()) << name;
    ASSERT_EQ(it->second.size(), 10u) << name;
    EXPECT_EQ(testing::ScoreRun(it->second, truth, 5e-3).success, 9) << name;
  }
  EXPECT_LT((runs.at({"lk-reseeded", 0})[1].X - lk[1].X).norm(), 1e-8);
  double largest_m = 0.0;
  for (size_t f = 1; f < 10; ++f) {
    largest_m = std::max(largest_m, (runs.at({"geometry-lk", 0})[f].X - lk[f].X).norm());
  }
  std::printf("largest |geometry-lk - LK|: %.4f mm\n", 1e3 * largest_m);
  EXPECT_LT(largest_m, 0.05e-3);
}

}  // namespace
}  // namespace collinear
