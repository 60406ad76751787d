// The per-camera health summary on hand-made records: counts, outages, recovery, reasons.
#include "frontend/camera_health.h"

#include <gtest/gtest.h>

namespace collinear {
namespace {

// Records of two cameras; `a` and `b` give each set's status ("" healthy).
std::vector<TrackRecord> Records(const std::vector<std::string>& a,
                                 const std::vector<std::string>& b) {
  std::vector<TrackRecord> out;
  for (size_t i = 0; i < a.size(); ++i) {
    TrackRecord r;
    r.frame = static_cast<int64_t>(i);
    for (const std::string* s : {&a[i], &b[i]}) {
      CameraTrackState c;
      c.camera = s == &a[i] ? "CAM0" : "CAM1";
      c.status = *s;
      c.used = s->empty();
      r.cameras.push_back(c);
    }
    out.push_back(r);
  }
  return out;
}

TEST(CameraHealth, CountsOutagesReasonsAndRecovery) {
  const std::string m = "missing: no frame from the source in time";
  const std::vector<TrackRecord> records =
      Records({"", m, m, m, "", "", "frame 100.0 ms older than the others' (out of step)",
               "frame 400.0 ms older than the others' (out of step)", "", ""},
              {"", "", "", "", "", "", "", "", m, m});
  const std::vector<CameraHealth> h = SummarizeCameraHealth(records);
  ASSERT_EQ(h.size(), 2u);
  EXPECT_EQ(h[0].camera, "CAM0");
  EXPECT_EQ(h[0].sets, 10);
  EXPECT_EQ(h[0].used, 5);
  EXPECT_EQ(h[0].degraded, 5);
  EXPECT_EQ(h[0].outages, 2);
  EXPECT_EQ(h[0].longest_outage, 3);
  EXPECT_TRUE(h[0].recovered);
  EXPECT_EQ(h[0].last_outage_end, 8);
  // The two out-of-step statuses differ only in their numbers: one kind, with the last text.
  ASSERT_EQ(h[0].reasons.size(), 2u);
  const auto& step = h[0].reasons.at("frame # ms older than the others' (out of step)");
  EXPECT_EQ(step.first, 2);
  EXPECT_EQ(step.second, "frame 400.0 ms older than the others' (out of step)");
  EXPECT_EQ(h[0].reasons.at(m).first, 3);

  EXPECT_EQ(h[1].degraded, 2);
  EXPECT_EQ(h[1].outages, 1);
  EXPECT_FALSE(h[1].recovered) << "the run ended inside the outage";
  EXPECT_EQ(h[1].last_outage_end, -1);

  const std::string text = FormatCameraHealth(h);
  EXPECT_NE(text.find("  CAM0: in the fix in 5 of 10 frame sets; DEGRADED in 5 (2 outages, "
                      "longest 3 sets; recovered by itself)\n    3 x " + m + "\n    2 x frame "
                      "400.0 ms older than the others' (out of step)\n"),
            std::string::npos)
      << text;
  EXPECT_NE(text.find("CAM1: in the fix in 8 of 10 frame sets; DEGRADED in 2 (1 outage, longest "
                      "2 sets; still degraded at the end)"),
            std::string::npos)
      << text;
  EXPECT_EQ(FormatCameraHealth(SummarizeCameraHealth(Records({"", ""}, {"", ""}))),
            "cameras:\n  CAM0: in the fix in 2 of 2 frame sets, never degraded\n  CAM1: in the fix "
            "in 2 of 2 frame sets, never degraded\n");
}

}  // namespace
}  // namespace collinear
