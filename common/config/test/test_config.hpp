// Config structs shared by the dozer::config tests: one of every supported member type.
#pragma once

#include <array>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "dozer/config/config.hpp"
#include "dozer/config/eigen.hpp"

namespace cfgtest {

namespace cfg = dozer::config;

enum class Mode { kOff, kStandby, kAuto };
constexpr cfg::EnumNames<Mode, 3> config_enum_names(Mode) {
  return {{{"off", Mode::kOff}, {"standby", Mode::kStandby}, {"auto", Mode::kAuto}}};
}

struct Traction {
  double c_Ld = 0.5;       // [-] target load coefficient
  double eps_plus = 0.1;   // [-]
  double eps_minus = 0.2;  // [-]
  bool operator==(const Traction&) const = default;
};
inline void read(const cfg::Node& n, Traction& c) {
  n.get("c_Ld", c.c_Ld, cfg::Range{0, 0.7});
  n.get("eps_plus", c.eps_plus, cfg::non_negative());
  n.get("eps_minus", c.eps_minus, cfg::non_negative());
  n.expect(c.eps_plus < c.eps_minus, "eps_plus", "must be < eps_minus");
}

struct Segment {
  std::string name;
  double length_m = 1.0;  // [m]
  bool operator==(const Segment&) const = default;
};
inline void read(const cfg::Node& n, Segment& c) {
  n.require("name", c.name);
  n.get("length_m", c.length_m, cfg::positive());
}

struct Control {
  Traction traction;
  Mode mode = Mode::kStandby;
  double period_s = 0.005;  // [s]
  int queue = 8;
  std::uint8_t priority = 80;
  bool feedforward = true;
  float gain = 1.5F;
  std::int64_t stamp_ns = 0;  // [ns]
  std::vector<double> gains{1.0, 2.0};
  std::array<double, 3> p_VE_V{0.0, 0.0, 0.0};       // [m]
  Eigen::Vector3d p_VS_V = Eigen::Vector3d::Zero();  // [m]
  std::optional<double> limit;
  std::optional<int> retries;
  std::vector<bool> flags;
  std::vector<Segment> segments;
  std::string level = "info";
  std::map<std::string, double> weights;
  bool operator==(const Control&) const = default;
};
inline void read(const cfg::Node& n, Control& c) {
  n.get("traction", c.traction);
  n.get("mode", c.mode);
  n.get("period_s", c.period_s, cfg::positive());
  n.get("queue", c.queue, cfg::Range{1, 64});
  n.get("priority", c.priority);
  n.get("feedforward", c.feedforward);
  n.get("gain", c.gain);
  n.get("stamp_ns", c.stamp_ns);
  n.get("gains", c.gains, cfg::Each{cfg::non_negative()});
  n.get("p_VE_V", c.p_VE_V);
  n.get("p_VS_V", c.p_VS_V, cfg::Each{cfg::Range{-10, 10}});
  n.get("limit", c.limit);
  n.get("retries", c.retries, cfg::Range{0, 5});
  n.get("flags", c.flags);
  n.get("segments", c.segments);
  n.get("level", c.level, cfg::OneOf{"trace", "debug", "info", "warn", "error"});
  n.get("weights", c.weights);
}

struct Dds {
  int domain = 42;
  std::string profile = "dozer_participant";
  bool operator==(const Dds&) const = default;
};
inline void read(const cfg::Node& n, Dds& c) {
  n.get("domain", c.domain, cfg::Range{0, 232});
  n.get("profile", c.profile, cfg::non_empty());
}

struct Root {
  Control control;
  Dds dds;
  bool operator==(const Root&) const = default;
};
inline void read(const cfg::Node& n, Root& c) {
  n.get("control", c.control);
  n.get("dds", c.dds);
}

// A struct with a required member, for "required inside an absent section".
struct Site {
  double lat_deg = 0;  // [deg]
};
inline void read(const cfg::Node& n, Site& c) {
  n.require("lat_deg", c.lat_deg);
}
struct WithSite {
  Site site;
  int x = 0;
};
inline void read(const cfg::Node& n, WithSite& c) {
  n.get("site", c.site);
  n.get("x", c.x);
}

// What load_string throws, or "no error".
template <class T = Root>
std::string error_of(std::string_view yaml) {
  try {
    (void)cfg::load_string<T>(yaml, "t.yaml");
  } catch (const cfg::Error& e) {
    return e.what();
  }
  return "no error";
}

}  // namespace cfgtest
