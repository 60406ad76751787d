// `collinear track` on the virtual rig (virtual:, served in-process inside this test's private
// network namespace): every JSON line carries the end-to-end latency from the set's trigger, at
// least the tracker's own; the report gives its median / p99 and the parts besides the tracker
// (transfer, queue wait); the source's queue of sets is half a second long at the set rate.
#include <gtest/gtest.h>

#include <regex>
#include <string>

#include "tests/track_fixtures.h"

namespace collinear {
namespace {

using testing::Lines;
using testing::ReadText;

const bool kIsolated = testing::EnterPrivateNetwork();

TEST(TrackLive, EndToEndLatencyIsInEveryLineAndAtLeastTheTrackersOwn) {
  if (!kIsolated) GTEST_SKIP() << "the virtual rig needs a private network namespace (root)";
  const std::string data = testing::WriteTrackDataset("collinear_track_e2e_", 2);
  const std::string dir = testing::MakeTempDir("collinear_track_e2e_out_");
  const std::string json = dir + "/track.jsonl", report = dir + "/report.txt";
  const int status = testing::RunCommand(
      testing::CollinearBinary() + " track --source=virtual:" + data +
      " --first_address=127.0.0.130 --track_fps=20 --frames=20 --json --report=" +
      report + " > " + json + " 2> " + dir + "/log");
  ASSERT_EQ(status, 0) << ReadText(dir + "/log");
  const std::regex latencies("\"latency_ms\":([0-9.]+),\"e2e_latency_ms\":([0-9.]+)");
  int lines = 0;
  for (const std::string& line : Lines(ReadText(json))) {
    if (line.empty() || line[0] != '{') continue;
    ++lines;
    std::smatch m;
    ASSERT_TRUE(std::regex_search(line, m, latencies)) << line;
    const double own_ms = std::stod(m[1]), e2e_ms = std::stod(m[2]);
    EXPECT_GE(e2e_ms, own_ms) << line;
    EXPECT_LT(e2e_ms, 10000.0) << "trigger and result on the same host clock: " << line;
  }
  EXPECT_EQ(lines, 20);
  const std::string text = ReadText(report);
  std::smatch m;
  ASSERT_TRUE(std::regex_search(
      text, m,
      std::regex("latency frame set -> 3D: median ([0-9.]+) ms, p99 [0-9.]+ ms\n"
                 "latency trigger -> 3D \\(end to end, 20 sets\\): median ([0-9.]+) ms")))
      << text;
  EXPECT_GE(std::stod(m[2]), std::stod(m[1]));
  EXPECT_NE(text.find("end to end = transfer (trigger -> last frame in) median "),
            std::string::npos)
      << text;
  // 20 Hz: half a second of sets is 10 (at least 5).
  EXPECT_NE(text.find("(queue of 10 sets full)"), std::string::npos) << text;
}

}  // namespace
}  // namespace collinear
