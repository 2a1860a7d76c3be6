// Cost of the GNSS intake dozer-control runs: split + parse of a 10 Hz GGA/HDT/GST burst, and
// the writer dozer-sim uses. Peer: the 5 ms control period — `budget_ppm` is the CPU time per
// iteration in parts per million of that period.
#include <benchmark/benchmark.h>

#include "dozer/nmea/nmea.hpp"

namespace {

using namespace dozer::nmea;

void report_budget(benchmark::State& state) {
  // Inverted iteration-invariant rate = CPU seconds per iteration / value, with value = 5 ms / 1e6:
  // parts per million of the period (Google Benchmark prints it with an "s" suffix).
  state.counters["budget_ppm"] = benchmark::Counter(
      5e-3 / 1e6, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}

constexpr std::string_view kBurst =
    "$GNGGA,092725.00,6128.51234567,N,02351.23456789,E,4,14,0.62,123.456,M,18.234,M,1.2,0031*64\r\n"
    "$GPHDT,274.07,T*03\r\n"
    "$GPGST,172814.0,0.006,0.023,0.020,273.6,0.023,0.020,0.031*6A\r\n";

void BM_SplitAndParseBurst(benchmark::State& state) {
  LineSplitter split;
  Parser parser;
  for (auto _ : state) {
    split.feed(kBurst, [&](std::string_view line) {
      Sentence s;
      benchmark::DoNotOptimize(parser.parse(line, s));
      benchmark::DoNotOptimize(s);
    });
  }
  report_budget(state);
}
BENCHMARK(BM_SplitAndParseBurst);

void BM_WriteGga(benchmark::State& state) {
  Gga g;
  g.time_of_day_s = 33445.5;
  g.has_position = true;
  g.lat_deg = 61.475205;
  g.lon_deg = 23.853909;
  g.quality = FixQuality::kRtkFixed;
  g.satellites = 14;
  g.hdop = 0.62;
  g.altitude_msl_m = 123.456;
  g.geoid_separation_m = 18.234;
  g.age_of_differential_s = 1.2;
  std::array<char, 160> buf{};
  for (auto _ : state) {
    benchmark::DoNotOptimize(write(g, buf));
    g.lat_deg += 1e-9;
  }
  report_budget(state);
}
BENCHMARK(BM_WriteGga);

}  // namespace

BENCHMARK_MAIN();
