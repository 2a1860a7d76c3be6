// Cost of the CAN paths dozer-control runs every 5 ms cycle. Peer: the 5 ms control period —
// each benchmark reports `budget_ppm`, its CPU time per iteration in parts per million of that
// period.
#include <benchmark/benchmark.h>

#include "dozer/can/messages.hpp"
#include "dozer/can/safety.hpp"
#include "dozer/can/udp_tunnel.hpp"

namespace {

using namespace dozer::can;

void report_budget(benchmark::State& state) {
  // Inverted iteration-invariant rate = CPU seconds per iteration / value, with value = 5 ms / 1e6:
  // parts per million of the period (Google Benchmark prints it with an "s" suffix).
  state.counters["budget_ppm"] = benchmark::Counter(
      5e-3 / 1e6, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}

void BM_EncodeDecodeAngularRate(benchmark::State& state) {
  Frame f;
  AngularRate in{0.1, -0.2, 0.3, {}, {}, {}, 0.002};
  for (auto _ : state) {
    encode(in, f);
    AngularRate out;
    benchmark::DoNotOptimize(decode(f, out));
    benchmark::DoNotOptimize(out);
    in.w_x += 1e-9;
  }
  report_budget(state);
}
BENCHMARK(BM_EncodeDecodeAngularRate);

void BM_SealAndCheckValveCommand(benchmark::State& state) {
  SafetyRxChecker checker({spec::kLiftValveCommand.id, 50'000'000, 3});
  RollingCounter counter;
  Frame f;
  int64_t t = 1'000'000'000;
  for (auto _ : state) {
    encode(LiftValveCommand{0.25, true, ControlMode::kAutoLoading, counter.next()}, f);
    f.stamp_ns = t;
    benchmark::DoNotOptimize(checker.check(f, t));
    t += 5'000'000;
  }
  report_budget(state);
}
BENCHMARK(BM_SealAndCheckValveCommand);

// One control cycle's CAN intake: ARI + ACCS + track + HST + blade + joystick decoded.
void BM_DecodeCycleIntake(benchmark::State& state) {
  std::array<Frame, 6> frames;
  encode(AngularRate{}, frames[0]);
  encode(Acceleration{0, 0, 9.81, {}, {}, {}, {}}, frames[1]);
  encode(TrackSpeed{1.2, 1.2}, frames[2]);
  encode(HstPressure{2e7, 1e6, 2e7, 1e6}, frames[3]);
  encode(BladeJoint{-0.3, 0.0}, frames[4]);
  encode(OperatorJoystick{}, frames[5]);
  for (auto _ : state) {
    AngularRate a;
    Acceleration b;
    TrackSpeed c;
    HstPressure d;
    BladeJoint e;
    OperatorJoystick j;
    benchmark::DoNotOptimize(decode(frames[0], a));
    benchmark::DoNotOptimize(decode(frames[1], b));
    benchmark::DoNotOptimize(decode(frames[2], c));
    benchmark::DoNotOptimize(decode(frames[3], d));
    benchmark::DoNotOptimize(decode(frames[4], e));
    benchmark::DoNotOptimize(decode(frames[5], j));
  }
  report_budget(state);
}
BENCHMARK(BM_DecodeCycleIntake);

void BM_DatagramEncodeDecode(benchmark::State& state) {
  const auto n = static_cast<std::size_t>(state.range(0));
  std::array<Frame, tunnel::kMaxFramesPerDatagram> in{}, out{};
  for (std::size_t i = 0; i < n; ++i) encode(BladeJoint{0.01 * double(i), 0.0}, in[i]);
  std::array<uint8_t, tunnel::kMaxDatagramSize> buf{};
  for (auto _ : state) {
    const std::size_t size = tunnel::encode_datagram({in.data(), n}, 1, buf);
    tunnel::DecodedDatagram d;
    benchmark::DoNotOptimize(tunnel::decode_datagram({buf.data(), size}, out, d));
  }
  report_budget(state);
}
BENCHMARK(BM_DatagramEncodeDecode)->Arg(1)->Arg(8)->Arg(64);

// Real loopback round trip through the kernel: send one frame, drain it on the other endpoint.
void BM_UdpTunnelLoopback(benchmark::State& state) {
  UdpTunnel a({0, 0});
  UdpTunnel b({0, a.local_port()});
  a.set_peer_port(b.local_port());
  Frame f;
  encode(TrackSpeed{1.0, 1.0}, f);
  for (auto _ : state) {
    a.send(f);
    Frame in;
    while (!b.receive(in)) {
    }
  }
  report_budget(state);
}
BENCHMARK(BM_UdpTunnelLoopback);

}  // namespace

BENCHMARK_MAIN();
