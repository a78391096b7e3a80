#include "alma/paths/data_dir.hpp"

#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <unistd.h>

namespace fs = std::filesystem;

namespace {

// A scratch data dir with config/robot/alma_c.urdf, removed at the end.
class DataDirTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("alma_paths_test_" + std::to_string(::getpid()));
    fs::create_directories(dir_ / "config" / "robot");
    std::ofstream(dir_ / "config" / "robot" / "alma_c.urdf") << "<robot name='x'/>";
  }
  void TearDown() override {
    ::unsetenv("ALMA_DATA_DIR");
    fs::remove_all(dir_);
  }
  fs::path dir_;
};

TEST_F(DataDirTest, EnvironmentWins) {
  ::setenv("ALMA_DATA_DIR", dir_.c_str(), 1);
  EXPECT_EQ(alma::paths::DataDir(), dir_.string());
  EXPECT_EQ(alma::paths::DefaultRobotUrdf(), (dir_ / "config/robot/alma_c.urdf").string());
}

TEST_F(DataDirTest, BuildTreeFallsBackToTheSourceTree) {
  // The test binary lives in <build>/tests, with no <build>/share/alma: the source tree is the data dir.
  ::unsetenv("ALMA_DATA_DIR");
  EXPECT_EQ(fs::path(alma::paths::DataDir()), fs::path(ALMA_SOURCE_DIR));
  EXPECT_TRUE(fs::exists(alma::paths::DefaultRobotUrdf()));
}

TEST_F(DataDirTest, ResolveRelativePaths) {
  ::setenv("ALMA_DATA_DIR", dir_.c_str(), 1);
  const fs::path cwd = fs::current_path();
  fs::current_path(fs::temp_directory_path());
  // Not in the current directory, present in the data dir.
  EXPECT_EQ(alma::paths::ResolveDataPath("config/robot/alma_c.urdf"), (dir_ / "config/robot/alma_c.urdf").string());
  // Missing everywhere: unchanged, so the caller's error names what the user gave.
  EXPECT_EQ(alma::paths::ResolveDataPath("config/robot/nope.urdf"), "config/robot/nope.urdf");
  // Absolute and empty: unchanged.
  EXPECT_EQ(alma::paths::ResolveDataPath("/abs/x.yaml"), "/abs/x.yaml");
  EXPECT_EQ(alma::paths::ResolveDataPath(""), "");
  // Present in the current directory: the current directory wins.
  fs::current_path(dir_ / "config");
  EXPECT_EQ(alma::paths::ResolveDataPath("robot/alma_c.urdf"), "robot/alma_c.urdf");
  fs::current_path(cwd);
}

}  // namespace
