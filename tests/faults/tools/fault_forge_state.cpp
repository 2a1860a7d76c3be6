// fault_forge_state: a second DDS participant that publishes forged VehicleState samples on
// rt/dozer/state/vehicle (profile vehicle_state), as an untrusted writer on the domain would,
// for the mapping fault cases (tests/faults/mapping_test.cpp, docs/reliability.md).
//
//   fault_forge_state [--kinds future,nan,converging,covariance] [--rate HZ] [--duration S]
//                     [--offset-x M] [--domain N]
//
// Every sample carries a pose `offset-x` metres east of the worksite origin (so a forged pose
// that got fused shows up as map tiles far from the machine) and one of the kinds in turn:
//   future      LOC_OK, plausible covariance, stamped one year ahead
//   nan         LOC_OK, stamp now, position x NaN
//   converging  LOC_CONVERGING, stamp now, otherwise plausible
//   covariance  LOC_OK, stamp now, position variance 1e6 m² (σ 1 km)
// Prints "forging <kinds> at <rate> Hz" once the writer exists and "forged <n>" at the end.
// Exit 0 after `duration`, 2 on bad arguments.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <limits>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include "dozer/dds/endpoint.hpp"
#include "dozer/dds/participant.hpp"
#include "dozer/dds/time.hpp"
#include "dozer_msgs/msg/VehicleStatePubSubTypes.h"

namespace {

int usage(const char* why) {
  std::fprintf(stderr, "fault_forge_state: %s\n", why);
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  std::vector<std::string> kinds{"future", "nan", "converging", "covariance"};
  double rate = 100.0;
  double duration = 10.0;
  double offset_x = 1000.0;
  int domain = 42;
  for (int i = 1; i < argc; ++i) {
    const std::string a = argv[i];
    if (i + 1 >= argc) return usage(("missing value after " + a).c_str());
    const std::string v = argv[++i];
    if (a == "--kinds") {
      kinds.clear();
      std::stringstream ss(v);
      std::string k;
      while (std::getline(ss, k, ',')) {
        if (k != "future" && k != "nan" && k != "converging" && k != "covariance") {
          return usage(("unknown kind " + k).c_str());
        }
        kinds.push_back(k);
      }
      if (kinds.empty()) return usage("no kinds");
    } else if (a == "--rate") {
      rate = std::atof(v.c_str());
    } else if (a == "--duration") {
      duration = std::atof(v.c_str());
    } else if (a == "--offset-x") {
      offset_x = std::atof(v.c_str());
    } else if (a == "--domain") {
      domain = std::atoi(v.c_str());
    } else {
      return usage(("unknown option " + a).c_str());
    }
  }
  if (!(rate > 0.0 && rate <= 1000.0) || !(duration > 0.0 && duration <= 600.0)) return usage("rate or duration out of range");

  dozer::dds::ParticipantOptions o;
  o.domain = domain;
  o.name = "fault_forge_state";
  dozer::dds::Participant participant(o);
  dozer::dds::Writer<dozer_msgs::msg::VehicleStatePubSubType> writer(participant, "rt/dozer/state/vehicle",
                                                                      "vehicle_state");
  std::string list;
  for (const auto& k : kinds) list += (list.empty() ? "" : ",") + k;
  std::printf("forging %s at %g Hz\n", list.c_str(), rate);
  std::fflush(stdout);

  namespace C = dozer_msgs::msg::VehicleState_Constants;
  const auto period = std::chrono::duration_cast<std::chrono::steady_clock::duration>(std::chrono::duration<double>(1.0 / rate));
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                                          std::chrono::duration<double>(duration));
  auto next = std::chrono::steady_clock::now();
  std::uint64_t n = 0;
  dozer_msgs::msg::VehicleState m;
  while (std::chrono::steady_clock::now() < end) {
    const std::string& kind = kinds[n % kinds.size()];
    std::int64_t stamp = dozer::dds::now_ns();
    m = dozer_msgs::msg::VehicleState{};
    m.header().frame_id("I");
    m.seq(n);
    m.pose_IV().position().x(offset_x);
    m.pose_IV().position().y(0.0);
    m.pose_IV().position().z(1.0);
    m.pose_IV().orientation().w(1.0);
    m.pose_IE().position().x(offset_x + 4.0);
    m.pose_IE().orientation().w(1.0);
    const double diag[6] = {1e-4, 1e-4, 4e-4, 1e-5, 1e-5, 1e-4};
    for (std::size_t i = 0; i < 6; ++i) m.pose_covariance()[7 * i] = diag[i];
    m.localization_status(C::LOC_OK);
    m.gnss_quality(C::GNSS_RTK_FIXED);
    if (kind == "future") stamp += 365LL * 86400LL * 1'000'000'000LL;
    if (kind == "nan") m.pose_IV().position().x(std::numeric_limits<double>::quiet_NaN());
    if (kind == "converging") m.localization_status(C::LOC_CONVERGING);
    if (kind == "covariance") m.pose_covariance()[0] = 1e6;
    m.header().stamp(dozer::dds::to_msg(stamp));
    writer.write(m);
    ++n;
    next += period;
    std::this_thread::sleep_until(next);
  }
  std::printf("forged %llu\n", static_cast<unsigned long long>(n));
  return 0;
}
