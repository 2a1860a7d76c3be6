// dozer-sweep SPEC (docs/results.md "Sweeps"): every scenario × set × feedforward × seed of a
// sweep spec as its own `dozer-sim --in-process` process, --jobs at a time, then runs.csv,
// table.csv, ratios.csv and table.md in --out, and the spec's goals checked.
// Exit codes: 0 every run ok (and with --check every goal met); 1 a run failed, crashed or timed
// out, or with --check a goal failed; 2 bad spec or arguments; 130 interrupted (SIGINT/SIGTERM:
// the running children are stopped, the tables are written for what finished).
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <chrono>
#include <cmath>
#include <algorithm>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "dozer/config/config.hpp"
#include "dozer/sweep/spec.hpp"
#include "dozer/sweep/stats.hpp"
#include "dozer/sweep/table.hpp"

extern char** environ;

namespace fs = std::filesystem;
namespace sweep = dozer::sweep;
using Clock = std::chrono::steady_clock;

namespace {

volatile sig_atomic_t g_stop = 0;
void on_signal(int) { g_stop = 1; }

std::string read_text(const fs::path& f) {
  std::ifstream in(f);
  std::ostringstream s;
  s << in.rdbuf();
  return s.str();
}

void write_text(const fs::path& f, const std::string& text) {
  std::ofstream out(f);
  out << text;
  if (!out) throw std::runtime_error("cannot write " + f.string());
}

// The last line of a log with text, without the progress line's carriage returns.
std::string last_line(const fs::path& log) {
  std::istringstream in(read_text(log));
  std::string line, last;
  while (std::getline(in, line)) {
    const auto cr = line.find_last_of('\r');
    if (cr != std::string::npos) line = line.substr(cr + 1);
    if (line.find_first_not_of(" \t") != std::string::npos) last = line;
  }
  return last.size() > 300 ? last.substr(0, 300) + "..." : last;
}

std::string clock_text(double s) {
  if (!std::isfinite(s) || s < 0) return "?";
  const long t = std::lround(s);
  char b[32];
  if (t >= 3600) {
    std::snprintf(b, sizeof b, "%ld:%02ld:%02ld", t / 3600, t / 60 % 60, t % 60);
  } else {
    std::snprintf(b, sizeof b, "%ld:%02ld", t / 60, t % 60);
  }
  return b;
}

std::string describe(const sweep::Run& r) {
  return r.scenario + " " + r.set + " ff " + r.feedforward + " seed " + std::to_string(r.seed);
}

// Progress on stderr: on a terminal one bar redrawn in place (done/total, failures, elapsed,
// ETA), failures printed above it; otherwise (CI logs) one line per finished run.
class Progress {
 public:
  Progress(std::size_t total, std::size_t jobs)
      : tty_(::isatty(STDERR_FILENO) == 1), total_(total), start_(Clock::now()) {
    std::fprintf(stderr, "dozer-sweep: %zu runs, %zu at a time\n", total, jobs);
  }
  void finished(const sweep::RunRecord& r) {
    ++done_;
    const bool ok = r.status == sweep::RunStatus::kOk;
    if (!ok) ++failed_;
    if (tty_) {
      if (!ok) {
        std::fprintf(stderr, "\r\033[K%s: %s (%s), log %s\n", describe(r.run).c_str(), to_string(r.status),
                     r.detail.c_str(), r.log.c_str());
      }
      draw();
    } else {
      const std::string why = ok ? "" : " (" + r.detail + "), log " + r.log;
      std::fprintf(stderr, "dozer-sweep: [%*zu/%zu] %s: %s %.1f s%s | failed %zu | elapsed %s | ETA %s\n",
                   width(), done_, total_, describe(r.run).c_str(), to_string(r.status), r.wall_s, why.c_str(),
                   failed_, clock_text(elapsed()).c_str(), clock_text(eta()).c_str());
    }
  }
  void tick() {
    if (!tty_) return;
    const auto now = Clock::now();
    if (now - last_draw_ < std::chrono::milliseconds(250)) return;
    draw();
  }
  void end() {
    if (tty_) {
      draw();
      std::fprintf(stderr, "\n");
    }
    std::fprintf(stderr, "dozer-sweep: %zu of %zu runs done, %zu failed, %s\n", done_, total_, failed_,
                 clock_text(elapsed()).c_str());
  }
  double elapsed() const { return std::chrono::duration<double>(Clock::now() - start_).count(); }

 private:
  int width() const { return static_cast<int>(std::to_string(total_).size()); }
  double eta() const {
    if (done_ == 0) return -1.0;
    return elapsed() / static_cast<double>(done_) * static_cast<double>(total_ - done_);
  }
  void draw() {
    last_draw_ = Clock::now();
    constexpr int kBar = 30;
    const int fill = total_ ? static_cast<int>(kBar * done_ / total_) : kBar;
    std::string bar(static_cast<std::size_t>(fill), '#');
    bar.append(static_cast<std::size_t>(kBar - fill), '.');
    std::fprintf(stderr, "\r\033[K[%s] %zu/%zu  failed %zu  elapsed %s  ETA %s", bar.c_str(), done_, total_,
                 failed_, clock_text(elapsed()).c_str(), clock_text(eta()).c_str());
  }
  bool tty_;
  std::size_t total_, done_ = 0, failed_ = 0;
  Clock::time_point start_, last_draw_{};
};

struct Child {
  pid_t pid = -1;
  std::size_t index = 0;
  Clock::time_point start;
  bool killed = false;       // by the time limit
  bool interrupted = false;  // stopped by our SIGINT/SIGTERM
};

pid_t spawn(const std::string& exe, const std::vector<std::string>& args, const fs::path& log) {
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, STDIN_FILENO, "/dev/null", O_RDONLY, 0);
  posix_spawn_file_actions_addopen(&fa, STDOUT_FILENO, log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  posix_spawn_file_actions_adddup2(&fa, STDOUT_FILENO, STDERR_FILENO);
  std::vector<std::string> all{exe};
  all.insert(all.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : all) argv.push_back(a.data());
  argv.push_back(nullptr);
  pid_t pid = -1;
  const int rc = ::posix_spawn(&pid, exe.c_str(), &fa, nullptr, argv.data(), environ);
  posix_spawn_file_actions_destroy(&fa);
  if (rc != 0) throw std::runtime_error("cannot start " + exe + ": " + std::strerror(rc));
  return pid;
}

// A scenario path as dozer-sim will find it (its find_data_file: working directory, the source
// tree above build/bin, share/dozer beside bin); empty when none exists.
fs::path locate(const std::string& path, const fs::path& exe_dir) {
  const fs::path p(path);
  if (p.is_absolute()) return fs::exists(p) ? p : fs::path();
  for (const fs::path& c : {p, exe_dir / ".." / ".." / p, exe_dir / ".." / "share" / "dozer" / p})
    if (fs::is_regular_file(c)) return c;
  return {};
}

std::string join_command(int argc, char** argv) {
  std::string s = "dozer-sweep";
  for (int i = 1; i < argc; ++i) s += std::string(" ") + argv[i];
  return s;
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"dozer-sweep: closed-loop statistics over scenarios x override sets x feedforward x seeds "
               "(docs/results.md \"Sweeps\")"};
  std::string spec_file, out = "out/sweep", seeds_text, sim;
  unsigned hw = std::thread::hardware_concurrency();
  std::size_t jobs = hw ? hw : 2;
  double run_timeout = 900.0;
  bool check = false, fail_fast = false;
  std::vector<std::string> only_scenarios, only_sets;
  app.add_option("spec", spec_file, "sweep spec YAML (config/sweeps/*.yaml)")->required();
  app.add_option("--out", out, "output folder (runs/, runs.csv, table.csv, ratios.csv, table.md)")->capture_default_str();
  app.add_option("-j,--jobs", jobs, "dozer-sim processes at a time (default: the number of CPUs)")
      ->check(CLI::Range(1, 256));
  app.add_option("--seeds", seeds_text, "seeds instead of the spec's: 1-20, 1,2,7 or 1-3,9");
  app.add_option("--scenario", only_scenarios, "only this scenario of the spec (name; repeatable)");
  app.add_option("--set", only_sets, "only this set of the spec (name, baseline included; repeatable)");
  app.add_flag("--check", check, "exit 1 when a goal of the spec fails");
  app.add_flag("--fail-fast", fail_fast, "start no more runs after the first failed one (the rest: not-run)");
  app.add_option("--run-timeout", run_timeout, "kill a run after this many seconds of wall time")
      ->check(CLI::PositiveNumber)
      ->capture_default_str();
  app.add_option("--sim", sim, "dozer-sim executable (default: the one beside dozer-sweep)");
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    if (e.get_exit_code() == 0) return app.exit(e);
    std::fprintf(stderr, "dozer-sweep: error: %s (see --help)\n", e.what());
    return 2;
  }

  sweep::SweepSpec spec;
  std::vector<sweep::Run> runs;
  const fs::path exe_dir = fs::read_symlink("/proc/self/exe").parent_path();
  try {
    spec = sweep::load_spec(spec_file);
    if (!seeds_text.empty()) spec.seeds.values = sweep::parse_seeds(seeds_text);
    auto filter = [](std::vector<std::string> names, const std::vector<std::string>& only, const char* what) {
      for (const auto& o : only)
        if (std::find(names.begin(), names.end(), o) == names.end())
          throw std::invalid_argument(std::string("--") + what + " " + o + ": not in the spec");
      return names;
    };
    std::vector<std::string> names;
    for (const auto& p : spec.scenarios) names.push_back(sweep::scenario_name(p));
    filter(names, only_scenarios, "scenario");
    filter(sweep::set_names(spec), only_sets, "set");
    for (const auto& p : spec.scenarios)
      if (locate(p, exe_dir).empty())
        throw std::invalid_argument(spec_file + ": scenarios: " + p + ": no such file");
    for (auto& r : sweep::expand(spec)) {
      const bool s_ok = only_scenarios.empty() ||
                        std::find(only_scenarios.begin(), only_scenarios.end(), r.scenario) != only_scenarios.end();
      const bool t_ok = only_sets.empty() || std::find(only_sets.begin(), only_sets.end(), r.set) != only_sets.end();
      if (s_ok && t_ok) runs.push_back(std::move(r));
    }
    if (sim.empty()) sim = (exe_dir / "dozer-sim").string();
    if (::access(sim.c_str(), X_OK) != 0) throw std::invalid_argument("dozer-sim not found at " + sim + " (use --sim)");
    // The out folder: new, empty, or one an earlier sweep wrote (sweep.yaml), whose runs/ goes.
    const fs::path o(out);
    if (fs::exists(o) && !fs::is_empty(o)) {
      if (!fs::exists(o / "sweep.yaml"))
        throw std::invalid_argument("--out " + out + ": not empty and not a sweep's folder (no sweep.yaml)");
      fs::remove_all(o / "runs");
    }
    fs::create_directories(o);
    if (!(fs::exists(o / "sweep.yaml") && fs::equivalent(spec_file, o / "sweep.yaml")))
      fs::copy_file(spec_file, o / "sweep.yaml", fs::copy_options::overwrite_existing);
  } catch (const dozer::config::Error& e) {
    std::fprintf(stderr, "dozer-sweep: error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "dozer-sweep: error: %s\n", e.what());
    return 2;
  }

  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  ::sigaction(SIGINT, &sa, nullptr);
  ::sigaction(SIGTERM, &sa, nullptr);

  std::vector<sweep::RunRecord> records(runs.size());
  for (std::size_t i = 0; i < runs.size(); ++i) {
    records[i].run = runs[i];
    records[i].log = (runs[i].dir / "sim.log").string();
  }
  Progress progress(runs.size(), jobs);
  std::vector<Child> active;
  std::size_t next = 0;
  bool failed_once = false;
  const fs::path o(out);
  auto finish = [&](Child& c, int status) {
    sweep::RunRecord& r = records[c.index];
    r.wall_s = std::chrono::duration<double>(Clock::now() - c.start).count();
    if (c.interrupted) {
      r.status = sweep::RunStatus::kNotRun;
      r.detail = "interrupted";
    } else if (c.killed) {
      r.status = sweep::RunStatus::kTimedOut;
      r.code = SIGKILL;
      r.detail = "killed after " + clock_text(run_timeout);
    } else if (WIFSIGNALED(status)) {
      r.status = sweep::RunStatus::kCrashed;
      r.code = WTERMSIG(status);
      r.detail = std::string("signal ") + std::to_string(r.code) + " (" + strsignal(r.code) + ")";
    } else if (WEXITSTATUS(status) != 0) {
      r.status = sweep::RunStatus::kFailed;
      r.code = WEXITSTATUS(status);
      r.detail = "exit " + std::to_string(r.code) + ": " + last_line(o / r.log);
    } else {
      try {
        const fs::path summary = o / r.run.dir / "summary.json";
        if (!fs::exists(summary)) throw std::invalid_argument("no summary.json");
        r.figures = sweep::parse_summary(read_text(summary));
        r.status = sweep::RunStatus::kOk;
      } catch (const std::exception& e) {
        r.status = sweep::RunStatus::kNoSummary;
        r.detail = e.what();
      }
    }
    if (r.status != sweep::RunStatus::kOk) failed_once = true;
    progress.finished(r);
  };

  while (next < runs.size() || !active.empty()) {
    while (!g_stop && !(fail_fast && failed_once) && active.size() < jobs && next < runs.size()) {
      const std::size_t i = next++;
      const fs::path dir = o / runs[i].dir;
      Child c;
      c.index = i;
      c.start = Clock::now();
      try {
        fs::create_directories(dir);
        c.pid = spawn(sim, sweep::sim_arguments(spec, runs[i], dir), o / records[i].log);
        active.push_back(c);
      } catch (const std::exception& e) {
        records[i].status = sweep::RunStatus::kFailed;
        records[i].code = -1;
        records[i].detail = e.what();
        failed_once = true;
        progress.finished(records[i]);
      }
    }
    if ((g_stop || (fail_fast && failed_once)) && active.empty()) break;
    int status = 0;
    const pid_t pid = ::waitpid(-1, &status, WNOHANG);
    if (pid > 0) {
      for (auto it = active.begin(); it != active.end(); ++it) {
        if (it->pid != pid) continue;
        finish(*it, status);
        active.erase(it);
        break;
      }
      continue;
    }
    const auto now = Clock::now();
    for (auto& c : active) {
      if (g_stop && !c.interrupted) {
        ::kill(c.pid, SIGTERM);
        c.interrupted = true;
      } else if (!c.killed && std::chrono::duration<double>(now - c.start).count() > run_timeout) {
        ::kill(c.pid, SIGKILL);
        c.killed = true;
      }
    }
    progress.tick();
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  progress.end();
  for (auto& r : records)
    if (r.status == sweep::RunStatus::kNotRun) r.detail = g_stop ? "interrupted" : "not started (--fail-fast)";

  const auto groups = sweep::aggregate(records);
  const auto ratios = sweep::ratios(records, spec.ratio_figures);
  const auto goals = sweep::check_goals(spec, groups, ratios);
  sweep::MarkdownInfo info;
  info.title = "Sweep " + fs::path(spec_file).stem().string();
  info.command = join_command(argc, argv);
  info.seeds = spec.seeds.values.size();
  try {
    write_text(o / "runs.csv", sweep::runs_csv(records));
    write_text(o / "table.csv", sweep::table_csv(groups));
    write_text(o / "ratios.csv", sweep::ratios_csv(ratios));
    write_text(o / "table.md", sweep::table_md(groups, ratios, goals, info));
  } catch (const std::exception& e) {
    std::fprintf(stderr, "dozer-sweep: error: %s\n", e.what());
    return 1;
  }
  std::size_t goals_failed = 0;
  for (const auto& g : goals) {
    if (g.ok) continue;
    ++goals_failed;
    std::printf("%s\n", sweep::goal_line(g).c_str());
  }
  std::size_t runs_failed = 0;
  for (const auto& r : records) runs_failed += r.status == sweep::RunStatus::kOk ? 0 : 1;
  if (!goals.empty()) std::printf("goals: %zu checked, %zu failed\n", goals.size(), goals_failed);
  std::printf("runs: %zu, %zu failed; tables in %s (runs.csv, table.csv, ratios.csv, table.md)\n", records.size(),
              runs_failed, out.c_str());
  if (g_stop) return 130;
  if (runs_failed > 0) return 1;
  if (check && goals_failed > 0) return 1;
  return 0;
}
