// deploy/systemd: both units pass `systemd-analyze verify` without a single diagnostic, and
// carry the settings the services depend on.
//
// verify checks that ExecStart's binary exists, and /usr/bin/dozer-* is not installed on a
// build machine. So each unit is copied to a scratch directory with only the ExecStart path
// rewritten to the binary in this build tree (which must exist: building the test builds it);
// every other line is verified exactly as shipped. systemd-analyze exits 0 even for unknown
// keys or unparsable values (it logs and ignores them), so any output at all is a failure.
#include <gtest/gtest.h>
#include <stdlib.h>

#include <filesystem>
#include <regex>
#include <fstream>
#include <sstream>

#include "process.hpp"

namespace dozer::itest {
namespace {

using std::chrono::milliseconds;

std::string read_file(const std::string& path) {
  std::ifstream in(path);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

class ScratchUnits {
 public:
  ScratchUnits() {
    std::string templ = "/tmp/dozer-units-XXXXXX";
    if (::mkdtemp(templ.data()) == nullptr) {
      throw std::runtime_error("mkdtemp failed");
    }
    dir_ = templ;
  }
  ~ScratchUnits() {
    std::error_code ec;
    std::filesystem::remove_all(dir_, ec);
  }
  // Writes `text` as unit `name` with /usr/bin/<exe> replaced by the built binary.
  std::string write(const std::string& name, std::string text, const std::string& exe) const {
    const std::string installed = "ExecStart=/usr/bin/" + exe + " ";
    const auto at = text.find(installed);
    if (at == std::string::npos) {
      throw std::runtime_error(name + " has no '" + installed + "'");
    }
    text.replace(at, installed.size(),
                 "ExecStart=" + std::string(DOZER_BINARY_DIR) + "/bin/" + exe + " ");
    const auto path = (dir_ / name).string();
    std::ofstream(path) << text;
    return path;
  }

 private:
  std::filesystem::path dir_;
};

// All diagnostics of systemd-analyze verify for one unit file (empty: clean).
std::string verify(const std::string& unit_path) {
  const auto r = run_command({"systemd-analyze", "verify", "--man=no", unit_path}, milliseconds(30000));
  std::string diagnostics = r.out + r.err;
  if (!r.ok()) {
    diagnostics += "(" + r.status.describe() + ")\n";
  }
  return diagnostics;
}

struct Unit {
  std::string file;
  std::string exe;
};
void PrintTo(const Unit& u, std::ostream* os) { *os << u.file; }

class SystemdUnit : public testing::TestWithParam<Unit> {
 protected:
  std::string text_ =
      read_file(std::string(DOZER_SOURCE_DIR) + "/deploy/systemd/" + GetParam().file);
};

TEST_P(SystemdUnit, VerifiesWithoutDiagnostics) {
  ASSERT_FALSE(text_.empty()) << GetParam().file << " missing";
  ScratchUnits scratch;
  const auto path = scratch.write(GetParam().file, text_, GetParam().exe);
  EXPECT_EQ(verify(path), "");
}

TEST_P(SystemdUnit, HasTheServiceContract) {
  for (const std::string line :
       {"Type=notify", "WatchdogSec=2s", "Restart=on-failure", "User=dozer",
        "EnvironmentFile=/etc/default/dozer", "RestartPreventExitStatus=2"}) {
    EXPECT_NE(text_.find("\n" + line + "\n"), std::string::npos) << GetParam().file << ": " << line;
  }
  const std::string exec = "\nExecStart=/usr/bin/" + GetParam().exe + " --config /etc/dozer/" +
                           (GetParam().exe == "dozer-control" ? "control" : "mapping") + ".yaml\n";
  EXPECT_NE(text_.find(exec), std::string::npos) << GetParam().file;
}

INSTANTIATE_TEST_SUITE_P(Units, SystemdUnit,
                         testing::Values(Unit{"dozer-mapping.service", "dozer-mapping"},
                                         Unit{"dozer-control.service", "dozer-control"}),
                         [](const testing::TestParamInfo<Unit>& param_info) {
                           return param_info.param.exe == "dozer-control" ? "Control" : "Mapping";
                         });

TEST(SystemdUnitControl, OnlyTheLoopThreadRunsRealTime) {
  const auto text = read_file(std::string(DOZER_SOURCE_DIR) + "/deploy/systemd/dozer-control.service");
  // The loop thread raises itself to rt.fifo_priority (80): the unit allows exactly that.
  for (const std::string line : {"LimitRTPRIO=80", "CPUAffinity=1", "LimitMEMLOCK=infinity"}) {
    EXPECT_NE(text.find("\n" + line + "\n"), std::string::npos) << line;
  }
  // A unit-wide policy would make every thread (DDS, decoding, publishing) FIFO.
  for (const std::string key : {"CPUSchedulingPolicy=", "CPUSchedulingPriority=", "Nice=-"}) {
    EXPECT_EQ(text.find("\n" + key), std::string::npos) << key;
  }
}

// MemoryMax=<n>M|G in [min_mib, max_mib] (bytes as systemd reads it).
void expect_memory_max(const std::string& file, double min_mib, double max_mib) {
  const auto text = read_file(std::string(DOZER_SOURCE_DIR) + "/deploy/systemd/" + file);
  std::smatch m;
  ASSERT_TRUE(std::regex_search(text, m, std::regex("\nMemoryMax=([0-9]+)([MG])\n"))) << file << ": no MemoryMax";
  const double mib = std::stod(m[1]) * (m[2] == "G" ? 1024.0 : 1.0);
  EXPECT_GE(mib, min_mib) << file;
  EXPECT_LE(mib, max_mib) << file;
}

TEST(SystemdUnitControl, HasAMemoryLimit) {
  // Measured peak RSS 137 MiB (tests/faults/mapping_test.cpp prints it); all of it locked.
  expect_memory_max("dozer-control.service", 256, 1024);
  const auto text = read_file(std::string(DOZER_SOURCE_DIR) + "/deploy/systemd/dozer-control.service");
  EXPECT_NE(text.find("\nMemorySwapMax=0\n"), std::string::npos);
}

TEST(SystemdUnitMapping, HasAMemoryLimitSizedFromItsMeasuredUse) {
  expect_memory_max("dozer-mapping.service", 512, 2048);
}

TEST(SystemdUnitControl, VerifyReportsAMisspelledKeyAndABadValue) {
  // The check above is only worth something if verify's diagnostics reach it.
  auto text = read_file(std::string(DOZER_SOURCE_DIR) + "/deploy/systemd/dozer-control.service");
  ScratchUnits scratch;
  auto broken = text;
  broken.replace(broken.find("WatchdogSec="), 12, "WatchdogSecs=");
  broken.replace(broken.find("MemoryMax=512M"), 14, "MemoryMax=512Mo");
  const auto diagnostics = verify(scratch.write("dozer-control.service", broken, "dozer-control"));
  EXPECT_NE(diagnostics.find("WatchdogSecs"), std::string::npos) << diagnostics;
  EXPECT_NE(diagnostics.find("512Mo"), std::string::npos) << diagnostics;
}

TEST(SystemdSysusers, DeclaresTheServiceUser) {
  const auto text = read_file(std::string(DOZER_SOURCE_DIR) + "/deploy/systemd/dozer.sysusers");
  EXPECT_TRUE(std::regex_search(text, std::regex("\nu +dozer +- ")));
  const auto defaults = read_file(std::string(DOZER_SOURCE_DIR) + "/deploy/systemd/dozer.default");
  for (const std::string key : {"DOZER_FASTDDS_PROFILE=", "DOZER_LOCAL_ADDRESS=", "DOZER_PEER_ADDRESS="}) {
    EXPECT_NE(defaults.find("\n" + key), std::string::npos) << key;
  }
}

}  // namespace
}  // namespace dozer::itest
