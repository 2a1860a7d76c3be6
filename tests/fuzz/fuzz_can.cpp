// libFuzzer target: CAN frames from the bus (outside input) through every decoder and the safety
// checker. Input: 14-byte records {id u32 LE, flags (bit 0 extended, bit 1 RTR), dlc, data[8]},
// one frame each, 5 ms apart. Property: a decoded message re-encodes to a frame that decodes.
#include <cstddef>
#include <cstdint>
#include <cstdlib>
#include <cstring>

#include "dozer/can/messages.hpp"
#include "dozer/can/safety.hpp"

namespace {

using namespace dozer::can;

template <class T>
void check(const Frame& f) {
  T m{};
  if (decode(f, m) != DecodeStatus::kOk) return;
  Frame again;
  encode(m, again);
  T back{};
  if (decode(again, back) != DecodeStatus::kOk) std::abort();
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, std::size_t size) {
  SafetyRxChecker valve({spec::kLiftValveCommand.id, 50'000'000, 3});
  SafetyRxChecker joystick({spec::kOperatorJoystick.id, 50'000'000, 3});
  int64_t now = 1'000'000'000;
  for (std::size_t off = 0; off + 14 <= size; off += 14, now += 5'000'000) {
    Frame f;
    std::memcpy(&f.id, data + off, 4);  // little-endian hosts (x86-64, arm64)
    f.extended = (data[off + 4] & 1u) != 0;
    f.rtr = (data[off + 4] & 2u) != 0;
    f.id &= f.extended ? kExtendedIdMask : kStandardIdMask;
    f.dlc = static_cast<uint8_t>(data[off + 5] % 9);
    std::memcpy(f.data.data(), data + off + 6, 8);
    f.stamp_ns = now;
    (void)find_message(f);
    check<AngularRate>(f);
    check<Acceleration>(f);
    check<SlopeSensor>(f);
    check<TrackSpeed>(f);
    check<HstPressure>(f);
    check<BladeJoint>(f);
    check<OperatorJoystick>(f);
    check<LiftValveCommand>(f);
    check<LiftValveStatus>(f);
    (void)valve.check(f, now);
    (void)joystick.check(f, now);
  }
  const SafetyRxCounters& c = valve.counters();
  if (c.accepted + c.wrong_frame + c.corrupt + c.stale + c.repeated + c.skipped != size / 14) {
    std::abort();
  }
  return 0;
}
