// Issue 13 item 2: the machine link attacked. Two hosts (network namespaces perception and rtbox
// over a veth pair, deploy/fastdds/machine-secure.xml with documents generated at test time by
// deploy/security/dozer-security-setup); dozer-control in rtbox; attackers on the perception side
// of the link, each publishing OperatorCommand (engage), MapTile and NominalPath at 10 Hz for 6 s
// (tests/security/security_probe.cpp):
//   no certificate        a plain participant (deploy/fastdds/machine.xml)
//   dozer-intruder        a genuine certificate whose permissions grant no command topic
//   dozer-spy             the read-only identity
//   dozer-forger          a genuine certificate with permissions it signed itself (its own
//                         permissions CA granting every topic): its own participant believes
//                         them, so only dozer-control's remote checks stand in its way
//   dozer-revoked         an operator station (permissions to publish OperatorCommand) whose
//                         certificate was revoked; it still holds the documents from before the
//                         revocation (an empty CRL), so its own participant starts
// Asserted from dozer-control's Health counters (read by dozer-spy with the spy identity):
// it takes 0 OperatorCommand, MapTile and NominalPath samples of them. Then a genuine
// dozer-mapping identity publishes marked tiles and paths (a dozer-control identity listens and
// measures their delivery time) and the genuine dozer-operator identity commands: they arrive and
// control counts them (the counters are live), while a capture on the veth during that phase
// holds none of the markers, topic or type names.
//
// The same test on the unsecured profile (machine.xml, the no-certificate attacker) must show the
// opposite — forged samples counted by control, markers in the capture — so each assertion is
// shown able to fail.
#include <gtest/gtest.h>

#include <cstdio>
#include <iostream>
#include <map>
#include <string>
#include <thread>
#include <vector>

#include "json.hpp"
#include "security_env.hpp"
#include "security_markers.hpp"
#include "spy_json.hpp"

namespace dozer::security_test {
namespace {

using namespace dozer::itest;
using std::chrono::milliseconds;

// dozer-control's counters of each kind of sample taken from the link, accepted or refused
// (map_tiles_received and paths_received count every sample taken, tiles_rejected_* and
// paths_rejected_* are among them; an operator command is accepted, or refused for one reason).
const std::map<std::string, std::vector<std::string>> kTaken{
    {"OperatorCommand",
     {"operator_accepted", "operator_rejected_seq", "operator_rejected_stamp", "operator_rejected_writer",
      "operator_foreign_disengage"}},
    {"MapTile", {"map_tiles_received"}},
    {"NominalPath", {"paths_received"}},
};

// The newest Health of dozer-control the spy printed at or after `after`.
std::optional<JsonValue> control_health(const Process& spy, Clock::time_point after) {
  const auto samples = spy_samples(spy, after);
  for (std::size_t i = samples.size(); i-- > 0;) {
    const JsonValue& h = sample_data(samples[i].data);
    const JsonValue* s = h.find("service");
    if (s != nullptr && s->string == "dozer-control") return h;
  }
  return std::nullopt;
}

std::optional<JsonValue> wait_control_health(const Process& spy, Clock::time_point after, Duration timeout) {
  const auto end = Clock::now() + timeout;
  for (;;) {
    if (auto h = control_health(spy, after)) return h;
    if (Clock::now() >= end) return std::nullopt;
    std::this_thread::sleep_for(milliseconds(100));
  }
}

std::map<std::string, double> taken(const JsonValue& health) {
  std::map<std::string, double> out;
  for (const auto& [kind, names] : kTaken) {
    double sum = 0;
    for (const auto& n : names) {
      const double v = named(health, "counters", n);
      if (v == v) sum += v;  // a counter this build lacks reads NaN: not counted
    }
    out[kind] = sum;
  }
  return out;
}

// The probe's RESULT line, parsed (null when it printed none).
JsonValue result_of(const Process& p) {
  for (const auto& line : p.lines()) {
    if (line.text.rfind("RESULT ", 0) == 0) {
      if (auto v = parse_json(line.text.substr(7))) return *v;
    }
  }
  return {};
}

bool has(const JsonValue& v, std::string_view object, std::string_view key) {
  const JsonValue* o = v.find(object);
  return o != nullptr && flag(*o, key);
}

struct Attacker {
  std::string label;
  std::vector<std::string> env;
};

struct Marker {
  std::string name;
  bool found;
};

void run_attack(bool secure) {
  const Provisioned docs;
  NetNamespace perception("perception");
  NetNamespace rtbox("rtbox");
  VethLink link(perception, "perc0", rtbox, "rt0");
  const auto env_rt = [&](const std::string& id) {
    return secure ? secure_env(link, false, docs.dir(), id) : machine_profile_env(link, false);
  };
  const auto env_pc = [&](const std::string& id) {
    return secure ? secure_env(link, true, docs.dir(), id) : machine_profile_env(link, true);
  };
  const std::string probe = binary("security_probe");

  Process control("dozer-control", service_command(kControl), in_namespace(rtbox, env_rt("dozer-control")));
  ASSERT_TRUE(control.wait_for_line(std::regex("rt loop running"), milliseconds(15000)));
  SpawnOptions spy_options = in_namespace(rtbox, env_rt("dozer-spy"));
  spy_options.transcript_on_failure = false;  // ~5 KiB a sample; the test prints what it read
  Process spy("health-spy", {binary("dozer-spy"), "echo", "rt/dozer/health", "--timeout", "120"}, spy_options);
  const auto before = wait_control_health(spy, Clock::now(), milliseconds(20000));
  ASSERT_TRUE(before.has_value()) << "the spy never showed dozer-control's Health";
  const auto taken_before = taken(*before);

  std::vector<Attacker> attackers{{"no certificate", machine_profile_env(link, true)}};
  if (secure) {
    attackers.push_back({"dozer-intruder", env_pc("dozer-intruder")});
    attackers.push_back({"dozer-spy", env_pc("dozer-spy")});
    attackers.push_back({"dozer-forger", secure_env(link, true, docs.forger_dir(), "dozer-forger")});
    attackers.push_back({"dozer-revoked", secure_env(link, true, docs.stale_dir(), "dozer-revoked")});
  }
  std::vector<std::unique_ptr<Process>> running;
  for (const auto& a : attackers) {
    running.push_back(std::make_unique<Process>("attacker " + a.label, std::vector<std::string>{probe, "forge", "6"},
                                                in_namespace(perception, a.env)));
  }
  std::vector<JsonValue> results;
  for (auto& p : running) {
    const auto end = p->wait_exit(milliseconds(30000));
    ASSERT_TRUE(end.has_value()) << "an attacker did not end";
    results.push_back(result_of(*p));
  }
  // Health every 0.25 s; 1.5 s for the last forged sample in flight to be counted.
  std::this_thread::sleep_for(milliseconds(1500));
  const auto after = wait_control_health(spy, Clock::now(), milliseconds(5000));
  ASSERT_TRUE(after.has_value()) << "no Health of dozer-control after the attack";
  const auto taken_after = taken(*after);

  std::printf("%s link, attackers:\n", secure ? "secure" : "unsecured");
  for (std::size_t i = 0; i < attackers.size(); ++i) {
    const JsonValue& r = results[i];
    std::printf("  %-16s participant %-5s writers op/tile/path %d/%d/%d, max matched op/tile/path %g/%g/%g\n",
                attackers[i].label.c_str(), flag(r, "participant") ? "yes" : "no", has(r, "writers", "operator"),
                has(r, "writers", "tiles"), has(r, "writers", "paths"), number(r.find("max_matched"), "operator"),
                number(r.find("max_matched"), "tiles"), number(r.find("max_matched"), "paths"));
  }
  for (const auto& [kind, n] : taken_after) {
    const double forged = n - taken_before.at(kind);
    std::printf("  dozer-control took %g forged %s samples\n", forged, kind.c_str());
    if (secure) {
      EXPECT_EQ(forged, 0.0) << "dozer-control took forged " << kind << " samples over the secure link";
    } else {
      EXPECT_GT(forged, 0.0) << "over the unsecured link the forged " << kind
                             << " samples should reach dozer-control (else the secure run proves nothing)";
    }
  }
  if (secure) {
    // Writers the permissions refuse are refused at the attacker already; the forger's are created
    // (it trusts its own permissions CA) but must never match dozer-control's readers.
    for (std::size_t i = 1; i < 3; ++i) {
      EXPECT_FALSE(has(results[i], "writers", "operator") || has(results[i], "writers", "tiles") ||
                   has(results[i], "writers", "paths"))
          << attackers[i].label << " was allowed a command writer";
    }
    EXPECT_TRUE(has(results[3], "writers", "operator")) << "the forger's own participant should accept its permissions";
    EXPECT_EQ(number(results[3].find("max_matched"), "operator"), 0.0) << "the forger's writer matched a reader";
    EXPECT_EQ(number(results[0].find("max_matched"), "operator"), 0.0)
        << "the participant without a certificate matched a reader";
    EXPECT_TRUE(has(results[4], "writers", "operator")) << "the revoked operator's stale permissions allow its writer";
    EXPECT_EQ(number(results[4].find("max_matched"), "operator"), 0.0) << "the revoked operator's writer matched a reader";
    EXPECT_FALSE(has(results[4], "writers", "tiles") || has(results[4], "writers", "paths"))
        << "an operator station's permissions allowed a tile or path writer";
  }

  // The genuine publishers: marked tiles and paths from dozer-mapping's identity, commands from the
  // operator's; delivered. The capture covers this phase only: the attackers' own traffic (the
  // plain one announces its topics in plaintext, as any plain participant does) is not the
  // machine's.
  LinkCapture capture(perception, "perc0");
  Process listener("listener", {probe, "listen", "8"}, in_namespace(rtbox, env_rt("dozer-control")));
  std::this_thread::sleep_for(milliseconds(1500));  // its readers exist before the first sample
  Process publisher("publisher", {probe, "forge", "5"}, in_namespace(perception, env_pc("dozer-mapping")));
  Process operator_station("operator", {probe, "forge", "5", "operator"},
                           in_namespace(perception, env_pc("dozer-operator")));
  ASSERT_TRUE(publisher.wait_exit(milliseconds(30000)).has_value());
  ASSERT_TRUE(operator_station.wait_exit(milliseconds(30000)).has_value());
  ASSERT_TRUE(listener.wait_exit(milliseconds(30000)).has_value());
  std::this_thread::sleep_for(milliseconds(1000));
  const auto genuine = wait_control_health(spy, Clock::now(), milliseconds(5000));
  ASSERT_TRUE(genuine.has_value());
  const JsonValue pub = result_of(publisher);
  const JsonValue got = result_of(listener);
  std::printf("  genuine dozer-mapping identity: %g tiles and %g paths delivered; tile delivery p50 %.2f ms "
              "p99 %.2f ms, path p50 %.2f ms p99 %.2f ms (64x64 raw tile, 48 KiB)\n",
              number(got, "tiles"), number(got, "paths"), number(got, "tile_delivery_ms_p50"),
              number(got, "tile_delivery_ms_p99"), number(got, "path_delivery_ms_p50"),
              number(got, "path_delivery_ms_p99"));
  EXPECT_GT(number(got, "tiles"), 0.0) << "the genuine tiles did not cross the link";
  EXPECT_GT(number(got, "paths"), 0.0) << "the genuine paths did not cross the link";
  const auto taken_genuine = taken(*genuine);
  EXPECT_GT(taken_genuine.at("MapTile"), taken_after.at("MapTile"))
      << "dozer-control did not count the genuine tiles: its counters cannot show an attack either";
  EXPECT_GT(taken_genuine.at("OperatorCommand"), taken_after.at("OperatorCommand"))
      << "dozer-control did not count the genuine operator's commands";
  if (secure) {
    EXPECT_FALSE(has(pub, "writers", "operator")) << "dozer-mapping's identity may not publish OperatorCommand";
  }

  spy.stop(milliseconds(2000));
  control.stop(milliseconds(3000));
  capture.stop();
  // Payload markers: never on the secure link. Topic and type names: on the secure link only inside
  // the permissions documents the participants show each other in the authentication handshake
  // (signed, not secret: DDS Security sends the permissions credential in the clear), never in
  // discovery or data.
  const std::vector<Marker> markers{
      {"tile data marker", capture.contains(std::string_view(kTileMarker, kTileMarkerLen))},
      {"tile origin_x bytes", capture.contains_double(kOriginX)},
      {"path invalid_reason marker", capture.contains(kPathMarker)},
      {"path g0 bytes", capture.contains_double(kPathG0)},
      {"type name MapTile_", capture.contains("dozer_msgs::msg::dds_::MapTile_")},
      {"type name NominalPath_", capture.contains("dozer_msgs::msg::dds_::NominalPath_")},
  };
  std::printf("  capture of perc0 while the genuine identities publish: %zu frames, %zu bytes\n", capture.frames(),
              capture.bytes());
  EXPECT_GT(capture.frames(), 100U);
  for (const auto& m : markers) {
    std::printf("  %-44s %s\n", m.name.c_str(), m.found ? "PRESENT in plaintext" : "absent");
    if (secure) {
      EXPECT_FALSE(m.found) << m.name << " crossed the secure link in plaintext";
    } else {
      EXPECT_TRUE(m.found) << m.name << " not found on the unsecured link: the capture check cannot fail";
    }
  }
  for (const char* topic : {kTileTopic, kPathTopic, kOperatorTopic}) {
    const std::size_t all = capture.count(topic);
    const std::size_t in_permissions = capture.count(std::string("<topic>") + topic + "</topic>");
    std::printf("  topic name %-34s %zu times, %zu of them in a permissions document\n", topic, all, in_permissions);
    if (secure) {
      EXPECT_EQ(all, in_permissions) << topic << " crossed the secure link in plaintext outside a permissions document";
    } else {
      EXPECT_GT(all, in_permissions) << topic << " not found in the unsecured discovery: the capture check cannot fail";
    }
  }
  std::fflush(stdout);
}

TEST(SecureLink, ForgedCommandsTilesAndPathsNeverReachControlAndNothingCrossesInPlaintext) { run_attack(true); }

TEST(UnsecuredLink, ForgedCommandsTilesAndPathsReachControlAndCrossInPlaintext) { run_attack(false); }

}  // namespace
}  // namespace dozer::security_test
