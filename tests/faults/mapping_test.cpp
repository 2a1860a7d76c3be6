// The mapping and process-robustness rows of the fault matrix (issue 12, items 4 and 5;
// docs/reliability.md "Mapping, processes and the map store"): dozer-sim + dozer-control +
// dozer-mapping, the real processes in one private network namespace, the `flat` pass engaged,
// the map store on a small tmpfs the test mounts (and unmounts) on a temporary folder. One
// process set, the cases in sequence:
//   mapping.store.second_writer  a second dozer-mapping on the same store is refused (exit 2)
//   mapping.state.forged         a second participant publishes VehicleState with future stamps,
//                                NaN poses, LOC_CONVERGING and a 1 km σ: none is fused, the pose
//                                history keeps taking the genuine states (frames keep integrating)
//   mapping.store.full_disk      the tmpfs fills up: write failures counted and in Health, tiles
//                                kept in memory, no crash; writes recover when space returns
//   mapping.kill9                kill -9 of dozer-mapping mid-pass and a restart: control keeps
//                                running (no FAULT), the store is restored, the data lost is the
//                                time since the newest stored update (≤ the store period)
//   mapping.worker_exception     an exception in the mapping worker (DOZER_FAULT_INJECT, the
//                                documented test hook): Health FAULT with the text, the store
//                                written, exit 1
//   mapping.worker_stall         the worker stops coming round (the hook's stall): Health FAULT,
//                                WATCHDOG=1 (to a NOTIFY_SOCKET the test holds) stops
// dozer-control starts under `chrt -f 10` (as a unit with CPUSchedulingPolicy=fifo would start
// it): only its 5 ms loop thread may run SCHED_FIFO.
#include <gtest/gtest.h>
#include <sys/mount.h>
#include <sys/socket.h>
#include <sys/statvfs.h>
#include <sys/un.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <mutex>
#include <sstream>
#include <thread>

#include "dozer_itest.hpp"
#include "fault_report.hpp"
#include "json.hpp"
#include "spy_json.hpp"

namespace dozer::itest {
namespace {

namespace fs = std::filesystem;
using faults::FaultCase;
using std::chrono::milliseconds;

constexpr const char* kGroup = "Mapping and processes";

FaultCase make_case(const std::string& id, const std::string& fault) {
  FaultCase c;
  c.id = id;
  c.group = kGroup;
  c.fault = fault;
  return c;
}

// A tmpfs of `size` mounted on `dir` for the test's lifetime.
class Tmpfs {
 public:
  Tmpfs(fs::path dir, const std::string& size) : dir_(std::move(dir)) {
    fs::create_directories(dir_);
    const std::string opts = "size=" + size + ",mode=0755";
    if (::mount("dozer-faults", dir_.c_str(), "tmpfs", 0, opts.c_str()) != 0) {
      throw std::runtime_error("mount tmpfs on " + dir_.string() + ": " + std::strerror(errno));
    }
  }
  ~Tmpfs() {
    if (::umount2(dir_.c_str(), MNT_DETACH) != 0) std::cerr << "umount " << dir_ << ": " << std::strerror(errno) << "\n";
  }
  Tmpfs(const Tmpfs&) = delete;
  Tmpfs& operator=(const Tmpfs&) = delete;

 private:
  fs::path dir_;
};

std::string faults_of(const JsonValue& health) {
  std::string out;
  if (const JsonValue* f = health.find("faults"); f != nullptr) {
    for (const auto& e : f->array) out += (out.empty() ? "" : "; ") + e.string;
  }
  return out;
}

// Health samples of one service from a dozer-spy echo running for the whole test.
class HealthLog {
 public:
  explicit HealthLog(const Process& spy) : spy_(spy) {}
  // Newest sample of `service` (by pid when pid > 0) satisfying `pred`, waiting up to `timeout`.
  template <class P>
  std::optional<std::pair<JsonValue, Clock::time_point>> wait(const std::string& service, P pred, Duration timeout,
                                                              double pid = 0) {
    const auto end = Clock::now() + timeout;
    for (;;) {
      update();
      for (std::size_t i = seen_from_; i < samples_.size(); ++i) {
        const auto& [h, t] = samples_[i];
        const JsonValue* s = h.find("service");
        if (s == nullptr || s->string != service) continue;
        if (pid > 0 && number(h, "pid") != pid) continue;
        if (pred(h)) return samples_[i];
      }
      if (Clock::now() >= end) return std::nullopt;
      std::this_thread::sleep_for(milliseconds(100));
    }
  }
  std::optional<JsonValue> newest(const std::string& service, double pid = 0) {
    update();
    for (std::size_t i = samples_.size(); i-- > 0;) {
      const JsonValue* s = samples_[i].first.find("service");
      if (s != nullptr && s->string == service && (pid <= 0 || number(samples_[i].first, "pid") == pid)) {
        return samples_[i].first;
      }
    }
    return std::nullopt;
  }
  // Later waits see only samples that arrive from now on.
  void mark() {
    update();
    seen_from_ = samples_.size();
  }

 private:
  void update() {
    const auto lines = spy_.lines();
    for (; parsed_ < lines.size(); ++parsed_) {
      const auto& l = lines[parsed_];
      if (l.stream != Stream::kStdout || l.text.empty()) continue;
      auto v = parse_json(l.text);
      if (!v) continue;
      const JsonValue* d = v->find("data");
      samples_.emplace_back(d != nullptr ? *d : *v, l.arrived);
    }
  }
  const Process& spy_;
  std::size_t parsed_ = 0;
  std::size_t seen_from_ = 0;
  std::vector<std::pair<JsonValue, Clock::time_point>> samples_;
};

struct StoredTile {
  int tx = 0, ty = 0;
  double t_ref = 0.0;  // [s] Unix time of the tile's newest update (file header, offset 28)
};

// The tiles in the store (file_store.hpp's format: tx i32 @8, ty i32 @12, t_ref f64 @28).
std::vector<StoredTile> stored_tiles(const fs::path& dir) {
  std::vector<StoredTile> out;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    if (e.path().extension() != ".dzt") continue;
    std::ifstream in(e.path(), std::ios::binary);
    char h[48] = {};
    if (!in.read(h, sizeof h)) continue;
    StoredTile t;
    std::memcpy(&t.tx, h + 8, 4);
    std::memcpy(&t.ty, h + 12, 4);
    std::memcpy(&t.t_ref, h + 28, 8);
    out.push_back(t);
  }
  return out;
}

double newest_t_ref(const std::vector<StoredTile>& tiles) {
  double t = 0.0;
  for (const auto& x : tiles) t = std::max(t, x.t_ref);
  return t;
}

double unix_now() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

// Threads of `pid` by scheduling policy (field 41 of /proc/<pid>/task/<tid>/stat; 1 = FIFO).
int fifo_threads(pid_t pid, int* total) {
  int fifo = 0;
  *total = 0;
  std::error_code ec;
  for (const auto& e : fs::directory_iterator("/proc/" + std::to_string(pid) + "/task", ec)) {
    std::ifstream in(e.path() / "stat");
    std::string stat;
    std::getline(in, stat);
    const auto close = stat.rfind(')');
    if (close == std::string::npos) continue;
    std::istringstream rest(stat.substr(close + 2));
    std::string field;
    int index = 3;  // the field after ") " is the 3rd
    int policy = -1;
    while (rest >> field) {
      if (index == 41) {
        policy = std::stoi(field);
        break;
      }
      ++index;
    }
    ++*total;
    if (policy == 1) ++fifo;
  }
  return fifo;
}

// Peak resident memory [MiB] of `pid` (VmHWM).
double peak_rss_mib(pid_t pid) {
  std::ifstream in("/proc/" + std::to_string(pid) + "/status");
  std::string line;
  while (std::getline(in, line)) {
    if (line.rfind("VmHWM:", 0) == 0) return std::stod(line.substr(6)) / 1024.0;
  }
  return std::nan("");
}

// systemd's side of sd_notify: a datagram socket at `path` (NOTIFY_SOCKET), each message kept
// with its arrival time.
class NotifySocket {
 public:
  explicit NotifySocket(fs::path path) : path_(std::move(path)) {
    fd_ = ::socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    sockaddr_un a{};
    a.sun_family = AF_UNIX;
    std::snprintf(a.sun_path, sizeof a.sun_path, "%s", path_.c_str());
    fs::remove(path_);
    if (fd_ < 0 || ::bind(fd_, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0) {
      throw std::runtime_error("notify socket " + path_.string() + ": " + std::strerror(errno));
    }
    timeval tv{0, 100000};
    ::setsockopt(fd_, SOL_SOCKET, SO_RCVTIMEO, &tv, sizeof tv);
    reader_ = std::thread([this] {
      char buf[512];
      while (!stop_) {
        const ssize_t n = ::recv(fd_, buf, sizeof buf, 0);
        if (n <= 0) continue;
        std::lock_guard lock(mutex_);
        got_.emplace_back(std::string(buf, static_cast<std::size_t>(n)), Clock::now());
      }
    });
  }
  ~NotifySocket() {
    stop_ = true;
    reader_.join();
    ::close(fd_);
    fs::remove(path_);
  }
  // Arrival times of the messages containing `what`.
  std::vector<Clock::time_point> times(const std::string& what) const {
    std::lock_guard lock(mutex_);
    std::vector<Clock::time_point> out;
    for (const auto& [m, t] : got_) {
      if (m.find(what) != std::string::npos) out.push_back(t);
    }
    return out;
  }
  const fs::path& path() const { return path_; }

 private:
  fs::path path_;
  int fd_ = -1;
  std::atomic<bool> stop_{false};
  std::thread reader_;
  mutable std::mutex mutex_;
  std::vector<std::pair<std::string, Clock::time_point>> got_;
};

std::vector<std::string> mapping_command(const fs::path& store) {
  return service_command(kMapping, {"--set", "store.directory=" + store.string()});
}

TEST(MappingFaults, SecondWriterForgedStatesFullDiskKill9WorkerExceptionAndStall) {
  NetNamespace ns("mapfault");
  const fs::path root = fs::temp_directory_path() / ("dozer_faults_mapping_" + std::to_string(::getpid()));
  fs::remove_all(root);
  const fs::path store = root / "store";
  // 16 MiB: the flat pass's tiles (a few hundred KiB) fit many times; the filler takes the rest.
  Tmpfs tmpfs(store, "16m");

  Process health_spy("health-spy", {binary("dozer-spy"), "echo", "rt/dozer/health", "--timeout", "400"},
                     [&] {
                       auto o = in_namespace(ns);
                       o.transcript_on_failure = false;
                       return o;
                     }());
  HealthLog health(health_spy);
  // systemd's side for dozer-control: READY=1 and WATCHDOG=1 while its loop cycles.
  NotifySocket control_notify(root.string() + "-control.sock");
  Process control("dozer-control", [] {
    std::vector<std::string> argv{"chrt", "-f", "10"};
    const auto c = service_command(kControl);
    argv.insert(argv.end(), c.begin(), c.end());
    return argv;
  }(), in_namespace(ns, {"NOTIFY_SOCKET=" + control_notify.path().string(), "WATCHDOG_USEC=2000000"}));
  ASSERT_TRUE(control.wait_for_line(std::regex("rt loop running"), milliseconds(15000)));
  auto mapping = std::make_unique<Process>("dozer-mapping", mapping_command(store), in_namespace(ns));
  ASSERT_TRUE(mapping->wait_for_line(std::regex("map store: .* \\(0 tiles reloaded"), milliseconds(15000)));
  Process sim("dozer-sim",
              {binary("dozer-sim"), "--config", source_path("config/sim.yaml"), "--scenario",
               source_path("config/scenarios/flat.yaml"), "--duration", "110", "--out", (root / "sim").string(),
               "--set", "sim.realtime.fifo_priority=70", "--set", "sim.realtime.lock_memory=true"},
              in_namespace(ns));
  ASSERT_TRUE(control.wait_for_line(std::regex("mode STANDBY"), milliseconds(20000)));
  ASSERT_TRUE(sim.wait_for_line(std::regex("operator: engage at t="), milliseconds(30000)));
  ASSERT_TRUE(control.wait_for_line(std::regex("mode AUTO_(LOADING|CARRYING)"), milliseconds(10000)));
  ASSERT_TRUE(health.wait("dozer-mapping", [](const JsonValue& h) { return named(h, "counters", "frames_integrated") > 20; },
                          milliseconds(15000)))
      << "dozer-mapping integrates no lidar frames";

  // Only the loop thread runs SCHED_FIFO, although the process was started FIFO.
  {
    int total = 0;
    const int fifo = fifo_threads(control.pid(), &total);
    std::cout << "dozer-control: " << fifo << " of " << total << " threads SCHED_FIFO\n";
    EXPECT_EQ(fifo, 1) << "only the 5 ms loop thread may run SCHED_FIFO";
    EXPECT_GT(total, 3);
  }

  // --- mapping.store.second_writer ----------------------------------------------------------
  {
    FaultCase c = make_case("mapping.store.second_writer", "a second dozer-mapping started on the same map store");
    const auto t0 = Clock::now();
    Process second("dozer-mapping-2", mapping_command(store), in_namespace(ns));
    auto st = second.wait_exit(milliseconds(15000));
    const bool refused = st.has_value();
    if (!refused) st = second.stop(milliseconds(3000));  // two writers on one store
    second.wait_drained(milliseconds(2000));
    const std::string err = second.text(Stream::kStderr);
    const std::string expect = "in use by another process (pid " + std::to_string(mapping->pid()) + ")";
    c.detected = refused && st->exited && st->exit_code == 2 && err.find(expect) != std::string::npos;
    if (refused) c.t_detect_ms = ms_between(t0, st->when);
    c.mode = "first dozer-mapping unaffected";
    const auto at = err.find("map store " + store.string() + " is in use");
    std::string said = at == std::string::npos ? err.substr(0, 120) : err.substr(at, 150);
    said = said.substr(0, said.find('\n'));
    c.operator_sees = refused ? "exit 2: " + said : "nothing: both wrote the store";
    c.map_lost = refused ? "none" : "two writers overwrite each other's tiles";
    faults::record(c);
    EXPECT_TRUE(refused) << "the second dozer-mapping kept running on the same store";
    EXPECT_TRUE(st->exited && st->exit_code == 2) << st->describe();
    EXPECT_NE(err.find(expect), std::string::npos) << err;
    EXPECT_FALSE(mapping->exit_status().has_value()) << "the first dozer-mapping ended";
  }

  // --- mapping.state.forged -----------------------------------------------------------------
  {
    FaultCase c = make_case("mapping.state.forged", "2nd participant: VehicleState 100 Hz for 6 s, in turn stamped +1 year, NaN x, "
                         "LOC_CONVERGING, σx 1 km (pose 1 km away)");
    const auto before = health.newest("dozer-mapping", mapping->pid());
    ASSERT_TRUE(before);
    const double frames0 = named(*before, "counters", "frames_integrated");
    // The genuine states of dozer-control pass the gate once localized (the default bounds fit
    // the real EKF): nothing refused for covariance, validity or stamp so far.
    EXPECT_EQ(named(*before, "counters", "states_covariance"), 0.0);
    EXPECT_EQ(named(*before, "counters", "states_invalid"), 0.0);
    EXPECT_EQ(named(*before, "counters", "states_future"), 0.0);
    EXPECT_GT(named(*before, "counters", "states_used"), 100.0);
    std::cout << "genuine states before forging: " << named(*before, "counters", "states_used") << " used, "
              << named(*before, "counters", "states_not_localized") << " before LOC_OK\n";
    health.mark();
    const auto t0 = Clock::now();
    Process forge("fault_forge_state", {binary("fault_forge_state"), "--duration", "6"}, in_namespace(ns));
    ASSERT_TRUE(forge.wait_for_line(std::regex("forging"), milliseconds(10000)));
    const auto refused = health.wait(
        "dozer-mapping",
        [](const JsonValue& h) {
          return named(h, "counters", "states_future") > 0 && named(h, "counters", "states_invalid") > 0 &&
                 named(h, "counters", "states_covariance") > 0 && named(h, "counters", "states_not_localized") > 0;
        },
        milliseconds(8000), mapping->pid());
    const auto fe = forge.wait_exit(milliseconds(15000));
    ASSERT_TRUE(fe.has_value());
    // A frozen history's newest state is the forged one (a year ahead, 1 km away): the nominal
    // path is fitted from it and stays invalid. A history that kept the genuine states fits a
    // valid path within a path period or two.
    health.mark();
    const auto path_ok = health.wait(
        "dozer-mapping",
        [](const JsonValue& h) {
          const double age = named(h, "gauges", "path_age_s");
          return age >= 0.0 && age < 1.5 && faults_of(h).find("no nominal path") == std::string::npos;
        },
        milliseconds(5000), mapping->pid());
    const auto after = health.newest("dozer-mapping", mapping->pid());
    ASSERT_TRUE(after);
    const double frames = named(*after, "counters", "frames_integrated") - frames0;
    const double forged_s = ms_between(t0, Clock::now()) * 1e-3;
    // Forged poses 1 km away that got fused would put tiles there (tile ≈ 12.8 m: tx ≈ 78).
    health.mark();
    ASSERT_TRUE(health.wait("dozer-mapping", [](const JsonValue& h) { return named(h, "counters", "store_written") > 0; },
                            milliseconds(5000), mapping->pid()));
    std::this_thread::sleep_for(milliseconds(1500));  // one more store period
    int far = 0;
    for (const auto& t : stored_tiles(store)) far += (std::abs(t.tx) > 40 || std::abs(t.ty) > 40) ? 1 : 0;
    // The lidar runs at 10 Hz: over ≈ 7.5 s, well over 30 frames unless the history froze.
    c.detected = refused.has_value();
    if (refused) c.t_detect_ms = ms_between(t0, refused->second);
    c.mode = path_ok ? "AUTO (control unaffected), path valid" : "mapping: no valid path (history frozen)";
    c.operator_sees = "mapping Health: states_future/_invalid/_covariance/_not_localized counted";
    c.map_lost = "none";
    c.note = std::to_string(static_cast<int>(frames)) + " frames integrated in " +
             std::to_string(static_cast<int>(forged_s)) + " s while forging, " + std::to_string(far) +
             " tiles at the forged pose";
    faults::record(c);
    EXPECT_TRUE(refused.has_value()) << "mapping's Health does not count the refused states";
    EXPECT_GT(frames, 30) << "the pose history froze: " << frames << " frames integrated while forging";
    EXPECT_EQ(far, 0) << "a forged pose was fused";
    EXPECT_TRUE(path_ok.has_value()) << "no valid nominal path after the forging: the pose history froze on a forged state ("
                                     << (after ? faults_of(*after) : "") << ")";
    std::cout << "forged states: " << c.note << ", detected after " << c.t_detect_ms << " ms\n";
  }

  // --- mapping.store.full_disk --------------------------------------------------------------
  {
    FaultCase c = make_case("mapping.store.full_disk", "the map store's file system full for 5 s");
    const fs::path filler = store / "filler";
    health.mark();
    const auto t0 = Clock::now();
    run_command({"dd", "if=/dev/zero", "of=" + filler.string(), "bs=64k"}, milliseconds(20000));
    struct statvfs vfs {};
    ::statvfs(store.c_str(), &vfs);
    EXPECT_LT(vfs.f_bavail * vfs.f_bsize, 64U * 1024U) << "the filler did not fill the tmpfs";
    const auto failing = health.wait(
        "dozer-mapping",
        [](const JsonValue& h) {
          return named(h, "counters", "store_write_failed") > 0 &&
                 faults_of(h).find("map store: writes failing") != std::string::npos;
        },
        milliseconds(6000), mapping->pid());
    std::this_thread::sleep_for(milliseconds(3000));
    const auto during = health.newest("dozer-mapping", mapping->pid());
    fs::remove(filler);
    const auto t_space = Clock::now();
    health.mark();
    const auto recovered = health.wait(
        "dozer-mapping",
        [&](const JsonValue& h) {
          return during && named(h, "counters", "store_written") > named(*during, "counters", "store_written") &&
                 faults_of(h).find("map store") == std::string::npos;
        },
        milliseconds(6000), mapping->pid());
    EXPECT_FALSE(mapping->exit_status().has_value()) << "dozer-mapping died on a full disk";
    c.detected = failing.has_value();
    if (failing) c.t_detect_ms = ms_between(t0, failing->second);
    c.mode = "AUTO (control unaffected); mapping DEGRADED";
    c.operator_sees = failing ? "mapping Health: " + faults_of(failing->first).substr(0, 120) : "nothing";
    c.map_lost = "none (unsaved tiles kept in memory)";
    c.note = recovered ? "writes recovered " + std::to_string(static_cast<int>(ms_between(t_space, recovered->second))) +
                             " ms after space returned"
                       : "no recovery";
    if (during) c.note += ", " + std::to_string(static_cast<int>(named(*during, "counters", "store_write_failed"))) + " writes failed";
    faults::record(c);
    EXPECT_TRUE(failing.has_value()) << "write failures not in mapping's Health";
    EXPECT_TRUE(recovered.has_value()) << "no recovery after space returned";
    if (during) {
      EXPECT_GT(named(*during, "gauges", "tiles_published"), 0.0);
    }
    std::cout << "full disk: " << c.operator_sees << "; " << c.note << "\n";
  }

  // --- mapping.kill9 ------------------------------------------------------------------------
  {
    FaultCase c = make_case("mapping.kill9", "kill -9 of dozer-mapping mid-pass (engaged), restart after 2 s");
    const std::size_t control_lines = control.line_count();
    // The worst moment the test can find within 6 s: as soon as the store's newest update is
    // more than 2.2 s old (never, if the store is written every second), else at the end.
    const auto search_end = Clock::now() + milliseconds(6000);
    while (Clock::now() < search_end && unix_now() - newest_t_ref(stored_tiles(store)) <= 2.2) {
      std::this_thread::sleep_for(milliseconds(50));
    }
    mapping->kill_hard();
    const double t_kill = unix_now();
    const auto stored = stored_tiles(store);
    const double lost_s = t_kill - newest_t_ref(stored);
    ASSERT_FALSE(stored.empty());
    mapping.reset();
    std::this_thread::sleep_for(milliseconds(2000));
    mapping = std::make_unique<Process>("dozer-mapping", mapping_command(store), in_namespace(ns));
    const auto reload = mapping->wait_for_line(std::regex("map store: .* \\(([0-9]+) tiles reloaded, 0 rejected\\)"),
                                               milliseconds(15000));
    ASSERT_TRUE(reload) << "the restarted dozer-mapping did not reload its store";
    std::smatch m;
    std::regex_search(reload->text, m, std::regex("\\(([0-9]+) tiles reloaded"));
    const std::size_t reloaded = std::stoul(m[1]);
    const auto again = health.wait("dozer-mapping", [](const JsonValue& h) { return named(h, "counters", "frames_integrated") > 10; },
                                   milliseconds(15000), mapping->pid());
    bool control_faulted = false;
    const auto lines = control.lines();
    for (std::size_t i = control_lines; i < lines.size(); ++i) {
      if (lines[i].text.find("mode FAULT") != std::string::npos) control_faulted = true;
    }
    c.detected = true;  // control: the path goes stale, feedforward dropped; operator: peer lost
    c.mode = control_faulted ? "FAULT" : "AUTO (feedforward dropped while the path is stale)";
    c.operator_sees = "Health: peer lost dozer-mapping; restart reloads " + std::to_string(reloaded) + " tiles";
    char lost[64];
    std::snprintf(lost, sizeof lost, "%.2f s (store period 1 s)", lost_s);
    c.map_lost = lost;
    c.note = std::to_string(stored.size()) + " tiles stored at the kill";
    faults::record(c);
    EXPECT_FALSE(control.exit_status().has_value()) << "dozer-control ended";
    EXPECT_FALSE(control_faulted) << "control faulted because mapping died";
    EXPECT_EQ(reloaded, stored.size());
    EXPECT_TRUE(again.has_value()) << "the restarted dozer-mapping does not integrate";
    // The store period (1 s) plus the frame latency (pose wait ≤ 0.2 s) and a loaded machine's margin.
    EXPECT_LT(lost_s, 2.0) << "map data lost beyond the last unsaved second";
    std::cout << "kill -9: " << stored.size() << " tiles stored, newest update " << lost_s << " s before the kill, "
              << reloaded << " reloaded\n";
  }

  const double mapping_rss = peak_rss_mib(mapping->pid());
  const double control_rss = peak_rss_mib(control.pid());
  std::cout << "peak RSS: dozer-control " << control_rss << " MiB, dozer-mapping " << mapping_rss << " MiB\n";

  // --- mapping.worker_exception -------------------------------------------------------------
  {
    FaultCase c = make_case("mapping.worker_exception", "an exception in the mapping worker (DOZER_FAULT_INJECT after 40 frames)");
    const auto st = mapping->stop(milliseconds(5000));
    EXPECT_TRUE(st.exited && st.exit_code == 0) << st.describe();
    mapping.reset();
    mapping = std::make_unique<Process>("dozer-mapping", mapping_command(store),
                                        in_namespace(ns, {"DOZER_FAULT_INJECT=mapping_worker_throw_after_frames=40"}));
    ASSERT_TRUE(mapping->wait_for_line(std::regex("map store: .* tiles reloaded"), milliseconds(15000)));
    const auto failed = mapping->wait_for_line(std::regex("mapping worker failed"), milliseconds(20000));
    const double t_fail = unix_now();
    const auto ex = mapping->wait_exit(milliseconds(10000));
    ASSERT_TRUE(ex.has_value()) << "dozer-mapping did not end after its worker failed";
    mapping->wait_drained(milliseconds(2000));
    const auto fault_health = health.wait(
        "dozer-mapping",
        [](const JsonValue& h) {
          return number(h, "state") == 3.0 && faults_of(h).find("mapping worker failed") != std::string::npos;
        },
        milliseconds(3000), mapping->pid());
    const double lost_s = t_fail - newest_t_ref(stored_tiles(store));
    const bool saved = mapping->text().find("tiles written on shutdown") != std::string::npos;
    c.detected = failed.has_value();
    if (failed) c.t_detect_ms = ms_between(mapping->started(), failed->arrived);
    c.mode = "mapping exits 1 (systemd restarts it)";
    c.operator_sees = fault_health ? "mapping Health FAULT: " + faults_of(fault_health->first).substr(0, 120) : "nothing";
    char lost[64];
    std::snprintf(lost, sizeof lost, "%.2f s (store written on exit)", lost_s);
    c.map_lost = lost;
    faults::record(c);
    EXPECT_TRUE(failed.has_value()) << "no log line of the worker's failure";
    EXPECT_TRUE(ex->exited && ex->exit_code == 1) << ex->describe();
    EXPECT_TRUE(fault_health.has_value()) << "no Health FAULT with the failure's text";
    EXPECT_TRUE(saved) << "the store was not written before the exit";
    EXPECT_LT(lost_s, 0.8) << "map data lost although the store is written on exit";
    std::cout << "worker exception: exit " << ex->describe() << ", " << c.operator_sees << ", newest stored update "
              << lost_s << " s before the failure\n";
  }

  // --- mapping.worker_stall -----------------------------------------------------------------
  {
    FaultCase c = make_case("mapping.worker_stall",
                            "the mapping worker stops coming round (DOZER_FAULT_INJECT stall after 40 frames), "
                            "systemd watchdog 2 s");
    mapping.reset();
    NotifySocket notify(root / "notify.sock");
    mapping = std::make_unique<Process>(
        "dozer-mapping", mapping_command(store),
        in_namespace(ns, {"DOZER_FAULT_INJECT=mapping_worker_stall_after_frames=40", "NOTIFY_SOCKET=" + notify.path().string(),
                          "WATCHDOG_USEC=2000000"}));
    const auto stall = mapping->wait_for_line(std::regex("mapping worker stalls now"), milliseconds(20000));
    ASSERT_TRUE(stall) << "the worker did not reach the stall";
    const auto fault = health.wait(
        "dozer-mapping",
        [](const JsonValue& h) {
          return number(h, "state") == 3.0 && faults_of(h).find("mapping worker makes no progress") != std::string::npos;
        },
        milliseconds(5000), mapping->pid());
    std::this_thread::sleep_for(milliseconds(4000));
    const auto feeds = notify.times("WATCHDOG=1");
    std::size_t before = 0;
    std::size_t late = 0;  // fed more than 2.5 s after the stall: systemd would not have killed it
    Clock::time_point last = stall->arrived;
    for (const auto& t : feeds) {
      if (t <= stall->arrived) ++before;
      if (t > stall->arrived) last = std::max(last, t);
      if (t > stall->arrived + milliseconds(2500)) ++late;
    }
    const double fed_after_ms = ms_between(stall->arrived, last);
    c.detected = fault.has_value() && late == 0 && before > 0;
    if (fault) c.t_detect_ms = ms_between(stall->arrived, fault->second);
    c.mode = "watchdog starves; systemd kills and restarts mapping";
    c.operator_sees = fault ? "mapping Health FAULT: " + faults_of(fault->first).substr(0, 120) : "nothing";
    c.map_lost = "≤ 1 s (the last store period)";
    c.hang = late > 0;
    c.note = "last WATCHDOG=1 " + std::to_string(static_cast<int>(fed_after_ms)) + " ms after the stall, " +
             std::to_string(before) + " before it";
    faults::record(c);
    EXPECT_GT(before, 3U) << "the watchdog was not fed while the worker ran";
    EXPECT_EQ(late, 0U) << "the watchdog kept being fed although the worker stalled";
    EXPECT_TRUE(fault.has_value()) << "no Health FAULT for the stalled worker";
    std::cout << "worker stall: " << c.note << ", " << c.operator_sees << "\n";
    mapping->stop(milliseconds(5000));
  }

  // dozer-control fed its watchdog all along (its loop never stopped): a feed at least every
  // 0.5 s of its life.
  {
    const auto feeds = control_notify.times("WATCHDOG=1");
    ASSERT_FALSE(feeds.empty()) << "dozer-control never fed the watchdog";
    double gap_ms = ms_between(control.started(), feeds.front());
    for (std::size_t i = 1; i < feeds.size(); ++i) gap_ms = std::max(gap_ms, ms_between(feeds[i - 1], feeds[i]));
    std::cout << "dozer-control: " << feeds.size() << " WATCHDOG=1, longest gap " << gap_ms << " ms\n";
    EXPECT_FALSE(control_notify.times("READY=1").empty());
    EXPECT_LT(gap_ms, 1000.0) << "dozer-control's watchdog went unfed although its loop ran";
  }
  sim.stop(milliseconds(3000));
  const auto st_c = control.stop(milliseconds(3000));
  EXPECT_TRUE(st_c.exited && st_c.exit_code == 0) << st_c.describe();
  health_spy.stop(milliseconds(2000));
  fs::remove_all(root / "sim");
}

}  // namespace
}  // namespace dozer::itest
