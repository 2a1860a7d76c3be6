// bench_control: cost of one dozer-control cycle (DESIGN §7) and of its EKF parts.
//
// BM_ControlStep replays the live loop's inputs: the in-process closed loop runs the `gentle`
// scenario once (dozer::closedloop, the services' own configs), every cycle's ControlInputs is
// captured as the node handed it to its ControlStep (intake decode, operator and map-checked
// path included), and a fresh ControlStep with the live run's params steps through the whole
// run again, pass after pass — each cycle timed on its own with the monotonic clock. The replay
// must reproduce the live outputs bit for bit (else the case fails: the figure would not be the
// live loop's). Counters: p50_ns, p99_ns, max_ns over all cycles, p99_auto_ns over the cycles
// in AUTO, goal_ratio = 10 µs goal / p99 (issue 17: ≥ 1 is met), p99_budget_pct of the 5 ms.
// Pin to one core for stable figures: taskset -c 1 build/bin/bench_control
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <optional>
#include <string>
#include <vector>

#include "dozer/closedloop/closed_loop.hpp"
#include "dozer/control/control_step.hpp"

namespace {

using namespace dozer::control;
constexpr double kDt = 0.005;
constexpr double kBudgetNs = 5e6;
constexpr double kGoalP99Ns = 10e3;  // issue 17 deliverable 4

struct LiveOutput {  // what the replay must reproduce exactly
  double valve, z_d, zdot_d, c_L_filtered;
  Eigen::Vector3d p_IV_I;
  Mode mode;
  bool operator==(const LiveOutput&) const = default;
};
LiveOutput live_output(const ControlOutputs& o) {
  return {o.valve, o.z_d, o.zdot_d, o.c_L_filtered, o.p_IV_I, o.mode};
}

bool same_curve(const dozer::spline::PiecewiseCubic& a, const dozer::spline::PiecewiseCubic& b) {
  if (a.size() != b.size() || a.s_end() != b.s_end()) return false;
  for (std::size_t k = 0; k < a.size(); ++k) {
    const auto &x = a.segment(k), &y = b.segment(k);
    if (x.s0 != y.s0 || x.g0 != y.g0 || x.g1 != y.g1 || x.g2 != y.g2 || x.g3 != y.g3) return false;
  }
  return true;
}

struct LiveRun {
  ControlParams params;
  std::vector<ControlInputs> cycles;
  std::vector<LiveOutput> outputs;
  std::vector<dozer::spline::PiecewiseCubic> curves;  // every distinct curve the step saw
  std::string error;
};

// The gentle scenario in-process, once per process.
const LiveRun& live_run() {
  static const LiveRun run = [] {
    LiveRun r;
    const std::string root = DOZER_SOURCE_DIR;
    dozer::closedloop::ClosedLoopOptions o;
    o.scenario = root + "/config/scenarios/gentle.yaml";
    o.control_config = root + "/config/control.yaml";
    o.mapping_config = root + "/config/mapping.yaml";
    std::vector<int> curve_of;  // per cycle: index into r.curves, −1 none
    o.on_control_cycle = [&](const ControlInputs& in, const ControlStep& step) {
      if (r.cycles.empty()) r.params = step.params();
      r.cycles.push_back(in);
      r.outputs.push_back(live_output(step.output()));
      int c = -1;
      if (in.path.view.curve != nullptr) {
        if (r.curves.empty() || !same_curve(r.curves.back(), *in.path.view.curve))
          r.curves.push_back(*in.path.view.curve);
        c = static_cast<int>(r.curves.size()) - 1;
      }
      curve_of.push_back(c);
    };
    try {
      dozer::closedloop::run_closed_loop(o);
    } catch (const std::exception& e) {
      r.error = std::string("closed loop: ") + e.what();
    }
    for (std::size_t k = 0; k < r.cycles.size(); ++k)
      r.cycles[k].path.view.curve = curve_of[k] < 0 ? nullptr : &r.curves[static_cast<std::size_t>(curve_of[k])];
    return r;
  }();
  return run;
}

double quantile(std::vector<double>& v, double q) {
  if (v.empty()) return 0.0;
  const std::size_t i = std::min(v.size() - 1, static_cast<std::size_t>(q * static_cast<double>(v.size())));
  std::nth_element(v.begin(), v.begin() + static_cast<std::ptrdiff_t>(i), v.end());
  return v[i];
}

void BM_ControlStep(benchmark::State& state) {
  const LiveRun& run = live_run();
  if (!run.error.empty() || run.cycles.empty()) {
    state.SkipWithError(run.error.empty() ? "closed loop gave no cycles" : run.error.c_str());
    return;
  }
  const std::size_t n = run.cycles.size();
  std::optional<ControlStep> step(std::in_place, run.params);
  std::vector<double> ns, ns_auto;
  ns.reserve(static_cast<std::size_t>(state.max_iterations));
  ns_auto.reserve(static_cast<std::size_t>(state.max_iterations));
  std::size_t k = 0, passes = 0, mismatch = n;
  for (auto _ : state) {
    if (k == n) {  // next pass: a fresh controller, as at the service's start
      state.PauseTiming();
      step.emplace(run.params);
      k = 0;
      ++passes;
      state.ResumeTiming();
    }
    const auto t0 = std::chrono::steady_clock::now();
    const ControlOutputs& out = step->step(run.cycles[k]);
    benchmark::DoNotOptimize(&out);
    const auto t1 = std::chrono::steady_clock::now();
    const double dt_ns = std::chrono::duration<double, std::nano>(t1 - t0).count();
    ns.push_back(dt_ns);
    if (out.mode == Mode::kAutoLoading || out.mode == Mode::kAutoCarrying) ns_auto.push_back(dt_ns);
    if (mismatch == n && !(live_output(out) == run.outputs[k])) mismatch = k;
    ++k;
  }
  if (mismatch != n) {
    const std::string e = "replay differs from the live run at cycle " + std::to_string(mismatch);
    state.SkipWithError(e.c_str());
    return;
  }
  const double auto_fraction = ns.empty() ? 0.0 : static_cast<double>(ns_auto.size()) / static_cast<double>(ns.size());
  const double p50 = quantile(ns, 0.5), p99 = quantile(ns, 0.99);
  const double p99_auto = quantile(ns_auto, 0.99);
  const double max = ns.empty() ? 0.0 : *std::max_element(ns.begin(), ns.end());
  state.counters["p50_ns"] = p50;
  state.counters["p99_ns"] = p99;
  state.counters["p99_auto_ns"] = p99_auto;
  state.counters["max_ns"] = max;
  state.counters["goal_ratio"] = p99 > 0.0 ? kGoalP99Ns / p99 : 0.0;
  state.counters["p99_budget_pct"] = 100.0 * p99 / kBudgetNs;
  state.counters["auto_fraction"] = auto_fraction;
  state.counters["cycles_per_pass"] = static_cast<double>(n);
  // The sentence on stderr: stdout carries only the reporter's format (--benchmark_format).
  std::fprintf(stderr,
               "ControlStep: p50 %.0f ns, p99 %.0f ns (in AUTO %.0f ns), max %.0f ns over %zu live cycles x %zu passes "
               "(%.0f %% in AUTO); goal p99 <= %.0f ns: goal_ratio %.2f; %.3f %% of the 5 ms budget\n",
               p50, p99, p99_auto, max, n, passes + 1, 100.0 * auto_fraction, kGoalP99Ns,
               p99 > 0.0 ? kGoalP99Ns / p99 : 0.0, 100.0 * p99 / kBudgetNs);
}
// Five passes over the gentle run (19 000 cycles each).
BENCHMARK(BM_ControlStep)->Unit(benchmark::kNanosecond)->Iterations(95000);

void BM_EkfPredict(benchmark::State& state) {
  Localization loc;
  loc.initialize(Localization::State{}, true);
  ImuInput imu;
  imu.w_V = Eigen::Vector3d(0.01, -0.02, 0.03);
  imu.f_V = Eigen::Vector3d(0.1, 0.0, 9.81);
  for (auto _ : state) {
    loc.predict(imu, kDt);
    benchmark::DoNotOptimize(loc.covariance().data());
  }
}
BENCHMARK(BM_EkfPredict);

void BM_EkfGnssUpdate(benchmark::State& state) {
  Localization loc;
  loc.initialize(Localization::State{}, true);
  GnssFix f;
  f.quality = FixQuality::kRtkFixed;
  f.sigma_enu.setConstant(0.015);
  f.p_IA_I = LocalizationParams{}.r_VA_V;
  ImuInput imu;
  imu.f_V = Eigen::Vector3d(0.0, 0.0, 9.81);
  for (auto _ : state) {
    loc.predict(imu, kDt);  // keeps P from collapsing; subtract BM_EkfPredict for the update alone
    benchmark::DoNotOptimize(loc.update_gnss(f));
  }
}
BENCHMARK(BM_EkfGnssUpdate);

void BM_EkfHeadingAndNhcUpdate(benchmark::State& state) {
  Localization loc;
  loc.initialize(Localization::State{}, true);
  ImuInput imu;
  imu.f_V = Eigen::Vector3d(0.0, 0.0, 9.81);
  for (auto _ : state) {
    loc.predict(imu, kDt);
    benchmark::DoNotOptimize(loc.update_heading({0.0, 0.003}));
    benchmark::DoNotOptimize(loc.update_nonholonomic());
  }
}
BENCHMARK(BM_EkfHeadingAndNhcUpdate);

}  // namespace

BENCHMARK_MAIN();
