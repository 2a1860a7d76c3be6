// bench_control: cost of one dozer-control cycle (DESIGN §7) and of its EKF parts.
// BM_ControlStep reports p50_ns / p99_ns of single cycles (each timed with the monotonic clock)
// and their ratio against the 5 ms budget; goal p99 ≤ 20 µs (0.4 % of the budget).
// Pin to one core for stable figures: taskset -c 1 build/bin/bench_control
#include <benchmark/benchmark.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <vector>

#include "dozer/control/control_step.hpp"
#include "synthetic.hpp"

namespace {

using namespace dozer::control;
constexpr double kDt = 0.005;
constexpr double kBudgetNs = 5e6;

struct Inputs {
  std::vector<ControlInputs> cycles;
  dozer::spline::PiecewiseCubic curve;
};

// Pre-generated cycles (synthetic IMU 200 Hz, GNSS + heading 10 Hz, CAN every cycle), so the
// benchmark times the control step only.
Inputs make_inputs(int n) {
  Inputs in;
  dozer::spline::Segment segs[64];
  for (int i = 0; i < 64; ++i) segs[i] = {0.2 * i, 0.01 * i, 0.05, 0.01, -0.001};
  in.curve.assign(segs, 64, 12.8);
  dozer::control::test::Synthetic sim({}, 5);
  in.cycles.resize(static_cast<std::size_t>(n));
  for (int k = 0; k < n; ++k) {
    ControlInputs& c = in.cycles[static_cast<std::size_t>(k)];
    c.t = (k + 1) * kDt;
    c.imu[0] = {c.t, sim.step(kDt)};
    c.imu_count = 1;
    if ((k + 1) % 20 == 0) {
      c.gnss_new = c.heading_new = true;
      c.gnss = sim.gnss(LocalizationParams{}.r_VA_V, 0.015);
      c.heading = sim.heading(0.003);
    }
    c.can.t_lift = c.can.t_hst = c.can.t_rpm = c.t;
    c.can.beta = 0.1 + 0.02 * std::sin(0.5 * c.t);
    c.can.beta_rate = 0.01 * std::cos(0.5 * c.t);
    c.can.dp_left = c.can.dp_right = 12e6 + 3e6 * std::sin(0.2 * c.t);
    c.can.omega_left = c.can.omega_right = 0.42 / 0.33;
    c.op.engage = true;
    c.op.c_Ld = 0.55;
    c.path.view.curve = &in.curve;
    c.path.view.start_I = sim.truth().p_IV_I.head<2>();
    c.path.view.t_fit = std::floor(c.t);
    c.path.valid = true;
  }
  return in;
}

void BM_ControlStep(benchmark::State& state) {
  const Inputs inputs = make_inputs(24000);
  ControlStep step;
  std::size_t k = 0;
  // Start-up (initialization, engage) outside the timing.
  for (; k < 2000; ++k) benchmark::DoNotOptimize(step.step(inputs.cycles[k]));
  std::vector<double> ns;
  ns.reserve(1 << 20);
  for (auto _ : state) {
    if (k == inputs.cycles.size()) k = 2000;  // time keeps running backwards once: harmless
    const auto t0 = std::chrono::steady_clock::now();
    benchmark::DoNotOptimize(step.step(inputs.cycles[k++]));
    const auto t1 = std::chrono::steady_clock::now();
    if (ns.size() < ns.capacity()) ns.push_back(std::chrono::duration<double, std::nano>(t1 - t0).count());
  }
  std::sort(ns.begin(), ns.end());
  const double p50 = ns.empty() ? 0.0 : ns[ns.size() / 2];
  const double p99 = ns.empty() ? 0.0 : ns[std::min(ns.size() - 1, ns.size() * 99 / 100)];
  state.counters["p50_ns"] = p50;
  state.counters["p99_ns"] = p99;
  state.counters["p99_budget_pct"] = 100.0 * p99 / kBudgetNs;
  state.counters["auto"] = step.output().mode == Mode::kAutoLoading || step.output().mode == Mode::kAutoCarrying;
  // The sentence on stderr: stdout carries only the reporter's format (--benchmark_format).
  std::fprintf(stderr, "ControlStep: p50 %.0f ns, p99 %.0f ns = %.3f %% of the 5 ms budget (goal p99 <= 20000 ns, 0.4 %%)\n",
               p50, p99, 100.0 * p99 / kBudgetNs);
}
BENCHMARK(BM_ControlStep)->Unit(benchmark::kNanosecond)->Iterations(20000);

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
