// `collinear track`'s smoother flags through the real binary: bad values exit with status 2 and
// name the flag, before any source is opened.
#include <gtest/gtest.h>

#include "tests/apps_fixtures.h"

namespace collinear {
namespace testing {
namespace {

void ExpectRejected(const std::string& flags, const std::vector<std::string>& expected) {
  std::string output;
  // The source does not exist: a smoother flag that were checked only later would report it.
  EXPECT_EQ(RunCollinear("track --source=dataset:/nonexistent/dataset " + flags, &output), 2)
      << flags << "\n" << output;
  for (const std::string& e : expected) {
    EXPECT_NE(output.find(e), std::string::npos) << "'" << e << "' missing from: " << output;
  }
  EXPECT_EQ(output.find("/nonexistent/dataset"), std::string::npos) << output;
}

TEST(AppsSmoother, BadSmootherFlagsExitWithStatus2NamingTheFlag) {
  ExpectRejected("--smoother=kalman", {"smoother", "kalman"});
  ExpectRejected("--smoother=window --window=1", {"--window", "window must be >= 2", "got 1"});
  ExpectRejected("--smoother=window --smoother_accel_sigma=0", {"--smoother_accel_sigma"});
}

TEST(AppsSmoother, TrackHelpListsTheSmootherFlags) {
  std::string output;
  EXPECT_EQ(RunCollinear("track --help", &output), 0) << output;
  EXPECT_NE(output.find("--smoother=none|window"), std::string::npos) << output;
}

}  // namespace
}  // namespace testing
}  // namespace collinear
