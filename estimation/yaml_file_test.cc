// LoadYamlFile (estimation/yaml_file.h): a parsed file, and InputErrors naming the file, the
// line and the caller's words.
#include "estimation/yaml_file.h"

#include <gtest/gtest.h>

#include <fstream>

#include "estimation/errors.h"
#include "tests/test_support.h"

namespace collinear {
namespace {

TEST(LoadYamlFileTest, ParsesAndNamesTheFileAndLineOfItsErrors) {
  const std::string dir = testing::MakeTempDir("yaml_file_test");
  const std::string good = dir + "/good.yaml", bad = dir + "/bad.yaml";
  std::ofstream(good) << "a: 1\nb: [2, 3]\n";
  std::ofstream(bad) << "a: 1\nb: [2, 3\n";
  const YAML::Node y = LoadYamlFile(good, "cannot open it");
  EXPECT_EQ(y["a"].as<int>(), 1);
  EXPECT_EQ(y["b"][1].as<int>(), 3);
  try {
    LoadYamlFile(dir + "/absent.yaml", "cannot open the test file");
    ADD_FAILURE() << "no InputError for a missing file";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), dir + "/absent.yaml");
    EXPECT_EQ(e.line(), 0);
    EXPECT_NE(std::string(e.what()).find("cannot open the test file"), std::string::npos);
  }
  try {
    LoadYamlFile(bad, "cannot open it");
    ADD_FAILURE() << "no InputError for malformed YAML";
  } catch (const InputError& e) {
    EXPECT_EQ(e.file(), bad);
    EXPECT_GE(e.line(), 2);  // the unclosed sequence of line 2 (yaml-cpp reports where it ends)
    EXPECT_NE(std::string(e.what()).find("malformed YAML"), std::string::npos);
  }
}

}  // namespace
}  // namespace collinear
