// `collinear track` on a running live source stopped by SIGINT or SIGTERM: exit status 0, the
// report printed, and the CSV complete up to the last frame set processed (every line whole,
// as many as the report counts). The source is the virtual rig served in-process (virtual:),
// inside this test's private network namespace, tracked until the signal.
#include <gtest/gtest.h>

#include <signal.h>

#include <chrono>
#include <fstream>
#include <regex>
#include <thread>

#include "tests/track_fixtures.h"

namespace collinear {
namespace {

using testing::Lines;
using testing::ReadText;

const bool kIsolated = testing::EnterPrivateNetwork();

const std::string& Dataset() {
  static const std::string dir = testing::WriteTrackDataset("collinear_track_signal_", 2);
  return dir;
}

int CountFields(const std::string& line) {
  return static_cast<int>(std::count(line.begin(), line.end(), ',')) + 1;
}

void StopsCleanlyOn(int sig, const std::string& first_address) {
  if (!kIsolated) GTEST_SKIP() << "the virtual rig needs a private network namespace (root)";
  const std::string dir = testing::MakeTempDir("collinear_track_sig_");
  const std::string csv = dir + "/track.csv", log = dir + "/log", pid_file = dir + "/pid";
  int status = -1;
  std::thread run([&] {
    status = testing::RunCommand(testing::CollinearBinary() + " track --source=virtual:" +
                                 Dataset() + " --first_address=" + first_address +
                                 " --output=" + csv + " > " + log + " 2>&1 & echo $! > " +
                                 pid_file + "; wait $!");
  });
  // Until three frame sets are written (at most 60 s on a loaded machine).
  const auto start = std::chrono::steady_clock::now();
  while (Lines(ReadText(csv)).size() < 4 &&
         std::chrono::steady_clock::now() - start < std::chrono::seconds(60)) {
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  long pid = 0;
  std::ifstream(pid_file) >> pid;
  ASSERT_GT(pid, 0);
  const size_t before = Lines(ReadText(csv)).size();
  kill(static_cast<pid_t>(pid), sig);
  run.join();
  const std::string out = ReadText(log);
  ASSERT_GE(before, 4u) << "no frame sets within 60 s: " << out;
  EXPECT_EQ(status, 0) << out;
  // The report, with the count of frame sets processed.
  std::smatch m;
  ASSERT_TRUE(std::regex_search(out, m, std::regex("frame sets: (\\d+) in"))) << out;
  const size_t reported = std::stoul(m[1]);
  EXPECT_NE(out.find(std::string("stopped by ") + (sig == SIGINT ? "SIGINT" : "SIGTERM") +
                     " after " + std::to_string(reported) + " frame sets"),
            std::string::npos)
      << out;
  EXPECT_NE(out.find("cameras:\n  CAM0: in the fix in"), std::string::npos) << out;
  EXPECT_NE(out.find("GigE cameras:"), std::string::npos) << out;
  // The CSV: the header, then one whole line per frame set processed, ending in a newline.
  const std::string text = ReadText(csv);
  ASSERT_FALSE(text.empty());
  EXPECT_EQ(text.back(), '\n') << "the last line is cut";
  const std::vector<std::string> lines = Lines(text);
  EXPECT_EQ(lines.front(), "frame,t_ns,X,Y,Z,sX,sY,sZ,tip_X,tip_Y,tip_Z,n_cameras,latency_ms");
  EXPECT_EQ(lines.size(), reported + 1) << out;
  EXPECT_GE(lines.size(), before);
  for (size_t i = 1; i < lines.size(); ++i) {
    EXPECT_EQ(CountFields(lines[i]), 13) << "line " << i + 1 << ": " << lines[i];
    EXPECT_TRUE(std::regex_match(lines[i], std::regex("-?\\d+,\\d+,.*,\\d+,\\d+\\.\\d{3}")))
        << "line " << i + 1 << ": " << lines[i];
  }
}

TEST(TrackSignal, SigintStopsCleanlyWithACompleteCsvAndTheReport) {
  StopsCleanlyOn(SIGINT, "127.0.0.110");
}

TEST(TrackSignal, SigtermStopsCleanlyWithACompleteCsvAndTheReport) {
  StopsCleanlyOn(SIGTERM, "127.0.0.120");
}

}  // namespace
}  // namespace collinear
