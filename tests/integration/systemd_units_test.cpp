// deploy/systemd: every unit passes `systemd-analyze verify` without a single diagnostic,
// carries the settings the services depend on, and `systemd-analyze security --offline=yes`
// rates it at or below its documented exposure (docs/operations.md "systemd hardening").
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
#include <iostream>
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
  // Writes `text` as unit `name` with /usr/bin/<exe> replaced by the built binary (exe empty:
  // unchanged, for a unit that runs a system tool).
  std::string write(const std::string& name, std::string text, const std::string& exe) const {
    if (exe.empty()) {
      const auto path = (dir_ / name).string();
      std::ofstream(path) << text;
      return path;
    }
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

// ---- exposure (systemd-analyze security) -------------------------------------------------
// systemd's scale (analyze-security.c): 0.0 PERFECT, < 1.0 SAFE, < 5.0 OK, < 7.5 MEDIUM,
// < 9.0 EXPOSED, < 10.0 UNSAFE, 10.0 DANGEROUS. Each unit's limit is its documented exposure
// (docs/operations.md) plus a little: a change that drops a hardening line fails here.

// The overall exposure of the unit file at `path`, as systemd-analyze prints it ("→ Overall
// exposure level for NAME: 1.8 OK"); -1 with `out` set to its output when there is no such line.
double exposure(const std::string& path, std::string& out) {
  const auto r = run_command({"systemd-analyze", "security", "--offline=yes", "--no-pager", path},
                             milliseconds(30000));
  out = r.out + r.err;
  std::smatch m;
  if (!std::regex_search(out, m, std::regex("Overall exposure level for [^:]+: ([0-9]+\\.[0-9]) ([A-Z]+)"))) {
    return -1.0;
  }
  return std::stod(m[1]);
}

struct Exposure {
  std::string file;      // in deploy/systemd
  std::string scratch;   // the name it is analysed under (a template gets an instance)
  double at_most;        // documented exposure + margin
};
void PrintTo(const Exposure& e, std::ostream* os) { *os << e.file; }

class SystemdExposure : public testing::TestWithParam<Exposure> {};

TEST_P(SystemdExposure, IsAtMostItsDocumentedLevel) {
  const Exposure& e = GetParam();
  const auto text = read_file(std::string(DOZER_SOURCE_DIR) + "/deploy/systemd/" + e.file);
  ASSERT_FALSE(text.empty()) << e.file << " missing";
  ScratchUnits scratch;
  std::string out;
  const double level = exposure(scratch.write(e.scratch, text, ""), out);
  ASSERT_GE(level, 0.0) << out;
  EXPECT_LE(level, e.at_most) << out;
  EXPECT_LT(level, 5.0) << "not OK on systemd's scale\n" << out;
  std::cout << "[ exposure ] " << e.file << ": " << level << "\n";
}

INSTANTIATE_TEST_SUITE_P(Units, SystemdExposure,
                         testing::Values(Exposure{"dozer-control.service", "dozer-control.service", 2.0},
                                         Exposure{"dozer-mapping.service", "dozer-mapping.service", 1.2},
                                         Exposure{"dozer-can@.service", "dozer-can@can0.service", 1.3}),
                         [](const testing::TestParamInfo<Exposure>& param_info) {
                           const auto& f = param_info.param.file;
                           return f == "dozer-control.service" ? "Control"
                                  : f == "dozer-mapping.service" ? "Mapping" : "Can";
                         });

TEST(SystemdExposure, RisesWhenTheSystemCallFilterAndSandboxGo) {
  // The limits above are only worth something if the analysis sees the unit's lines: the
  // control unit without its SystemCallFilter=, RestrictAddressFamilies= and Protect* lines
  // must score far worse.
  auto text = read_file(std::string(DOZER_SOURCE_DIR) + "/deploy/systemd/dozer-control.service");
  std::string stripped;
  std::istringstream in(text);
  for (std::string line; std::getline(in, line);) {
    if (line.starts_with("SystemCallFilter=") || line.starts_with("RestrictAddressFamilies=") ||
        line.starts_with("Protect")) {
      continue;
    }
    stripped += line + "\n";
  }
  ScratchUnits scratch;
  std::string out;
  const double level = exposure(scratch.write("dozer-control.service", stripped, ""), out);
  ASSERT_GE(level, 0.0) << out;
  EXPECT_GT(level, 4.0) << out;
}

TEST(SystemdUnitCan, VerifiesWithoutDiagnosticsAndRunsWithOneCapability) {
  const auto text = read_file(std::string(DOZER_SOURCE_DIR) + "/deploy/systemd/dozer-can@.service");
  ASSERT_FALSE(text.empty());
  ScratchUnits scratch;
  EXPECT_EQ(verify(scratch.write("dozer-can@can0.service", text, "")), "");
  for (const std::string line : {"DynamicUser=yes", "AmbientCapabilities=CAP_NET_ADMIN",
                                 "CapabilityBoundingSet=CAP_NET_ADMIN", "RestrictAddressFamilies=AF_NETLINK",
                                 "IPAddressDeny=any"}) {
    EXPECT_NE(text.find("\n" + line + "\n"), std::string::npos) << line;
  }
}

TEST(SystemdUnitControl, HardeningLeavesWhatTheLoopNeeds) {
  const auto text = read_file(std::string(DOZER_SOURCE_DIR) + "/deploy/systemd/dozer-control.service");
  // SCHED_FIFO for the loop thread, SocketCAN, the serial GNSS receiver.
  EXPECT_EQ(text.find("\nRestrictRealtime="), std::string::npos);
  EXPECT_EQ(text.find("\nPrivateDevices=yes"), std::string::npos);
  EXPECT_NE(text.find("\nSystemCallFilter=sched_setscheduler sched_setaffinity\n"), std::string::npos);
  EXPECT_TRUE(std::regex_search(text, std::regex("\nRestrictAddressFamilies=[^\n]*AF_CAN")));
  EXPECT_NE(text.find("\nDeviceAllow=char-ttyUSB rw\n"), std::string::npos);
  EXPECT_NE(text.find("\nIPAddressAllow=localhost\n"), std::string::npos);
}

TEST(SystemdUnitMapping, HasNoRealTimeNoDevicesNoCapabilities) {
  const auto text = read_file(std::string(DOZER_SOURCE_DIR) + "/deploy/systemd/dozer-mapping.service");
  for (const std::string line : {"RestrictRealtime=yes", "PrivateDevices=yes", "CapabilityBoundingSet=",
                                 "MemoryDenyWriteExecute=yes", "IPAddressDeny=any"}) {
    EXPECT_NE(text.find("\n" + line + "\n"), std::string::npos) << line;
  }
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
