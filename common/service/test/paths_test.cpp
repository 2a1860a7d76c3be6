// find_data_file: defaults found in the working directory, the source tree of a build
// directory, /etc/dozer and <prefix>/share/dozer (dozer/service/paths.hpp).
#include <gtest/gtest.h>
#include <unistd.h>

#include <fstream>

#include "dozer/service/paths.hpp"
#include "dozer/service/shell.hpp"

namespace {

namespace fs = std::filesystem;
using dozer::service::data_file_candidates;
using dozer::service::find_data_file;
using dozer::service::SearchDirs;

void touch(const fs::path& p) {
  fs::create_directories(p.parent_path());
  std::ofstream(p) << "x: 1\n";
}

// A fresh directory under the system temp dir, removed at the end; the test runs inside it.
class PathsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const auto* info = ::testing::UnitTest::GetInstance()->current_test_info();
    root_ = fs::temp_directory_path() /
            ("dozer_paths_" + std::string(info->name()) + "_" + std::to_string(getpid()));
    fs::remove_all(root_);
    fs::create_directories(root_ / "cwd");
    old_cwd_ = fs::current_path();
    fs::current_path(root_ / "cwd");
  }
  void TearDown() override {
    fs::current_path(old_cwd_);
    fs::remove_all(root_);
  }
  // An installed layout under root_: <root>/usr/bin, <root>/etc/dozer, <root>/usr/share/dozer.
  SearchDirs installed() const { return {root_ / "usr" / "bin", root_ / "etc" / "dozer"}; }

  fs::path root_;
  fs::path old_cwd_;
};

TEST_F(PathsTest, WorkingDirectoryWinsOverInstalledCopies) {
  touch("config/mapping.yaml");
  touch(root_ / "etc/dozer/mapping.yaml");
  EXPECT_EQ(find_data_file("config/mapping.yaml", installed()), fs::path("config/mapping.yaml"));
}

TEST_F(PathsTest, InstalledConfigComesFromSysconfdir) {
  touch(root_ / "etc/dozer/mapping.yaml");
  touch(root_ / "usr/share/dozer/config/mapping.yaml");
  EXPECT_EQ(find_data_file("config/mapping.yaml", installed()), root_ / "etc/dozer/mapping.yaml");
}

TEST_F(PathsTest, InstalledDataComesFromShareWhenNotInSysconfdir) {
  touch(root_ / "usr/share/dozer/config/scenarios/flat.yaml");
  EXPECT_EQ(find_data_file("config/scenarios/flat.yaml", installed()),
            root_ / "usr/share/dozer/config/scenarios/flat.yaml");
}

TEST_F(PathsTest, BuildTreeExecutableFindsItsSourceTree) {
  // <root>/src/build/bin/x with <root>/src/build/CMakeCache.txt: the source tree is <root>/src.
  touch(root_ / "src/build/CMakeCache.txt");
  touch(root_ / "src/config/control.yaml");
  const SearchDirs dirs{root_ / "src/build/bin", ""};
  EXPECT_EQ(find_data_file("config/control.yaml", dirs), root_ / "src/config/control.yaml");
  // Without the cache file the directory is not taken for a build tree.
  fs::remove(root_ / "src/build/CMakeCache.txt");
  EXPECT_EQ(find_data_file("config/control.yaml", dirs), fs::path("config/control.yaml"));
}

TEST_F(PathsTest, MissingEverywhereReturnsThePathGiven) {
  EXPECT_EQ(find_data_file("config/nothing.yaml", installed()), fs::path("config/nothing.yaml"));
}

TEST_F(PathsTest, AbsolutePathIsTheOnlyCandidate) {
  const auto c = data_file_candidates("/opt/x.yaml", installed());
  ASSERT_EQ(c.size(), 1u);
  EXPECT_EQ(c[0], fs::path("/opt/x.yaml"));
}

TEST_F(PathsTest, SysconfdirOnlyForConfigFolder) {
  // "deploy/fastdds/x.xml" is not under config/: no /etc/dozer candidate.
  for (const auto& c : data_file_candidates("deploy/fastdds/x.xml", installed())) {
    EXPECT_EQ(c.string().find("etc/dozer"), std::string::npos) << c;
  }
}

// The shell's default --config from a directory without config/: the test binary lives in
// <build>/test-bin and <build> holds CMakeCache.txt, so the process's own search directories
// offer <build>/../config/mapping.yaml, and the shell takes its default through that lookup.
TEST_F(PathsTest, ShellDefaultConfigFromAnyWorkingDirectory) {
  const auto candidates = data_file_candidates("config/mapping.yaml", dozer::service::default_search_dirs());
  const fs::path beside_build = fs::weakly_canonical(fs::path(DOZER_BINARY_DIR) / ".." / "config/mapping.yaml");
  bool offered = false;
  for (const auto& c : candidates) offered = offered || fs::weakly_canonical(c) == beside_build;
  EXPECT_TRUE(offered) << "the build tree's source config is a candidate";

  const dozer::service::Spec spec{"dozer-test", "config/mapping.yaml", "test"};
  char arg0[] = "dozer-test";
  char* argv[] = {arg0};
  const auto p = dozer::service::detail::parse_command_line(1, argv, spec);
  EXPECT_EQ(p.config_path, find_data_file("config/mapping.yaml"));

  // An explicit --config is taken literally, even when it does not exist here.
  char arg1[] = "--config";
  char arg2[] = "config/mapping.yaml";
  char* argv2[] = {arg0, arg1, arg2};
  EXPECT_EQ(dozer::service::detail::parse_command_line(3, argv2, spec).config_path,
            "config/mapping.yaml");
}

}  // namespace
