#include "dozer/machine/machine_config.hpp"

#include <stdexcept>

#include "dozer/config/eigen.hpp"

namespace dozer::geometry {
void read(const config::Node& n, GeodeticOrigin& o) {
  n.get("lat_deg", o.lat_deg, config::Range{-90.0, 90.0});
  n.get("lon_deg", o.lon_deg, config::Range{-180.0, 180.0});
  n.get("h", o.h, config::Range{-1000.0, 10000.0});
}
}  // namespace dozer::geometry

namespace dozer::machine {

using config::Node;
using config::non_negative;
using config::positive;
using config::Range;

void read(const Node& n, Body& b) {
  n.get("mass", b.mass, Range{1000, 100000});
  n.get("cg_height", b.cg_height, positive());
  n.get("yaw_inertia", b.yaw_inertia, positive());
}
void read(const Node& n, Track& t) {
  n.get("length_on_ground", t.length_on_ground, positive());
  n.get("width", t.width, positive());
  n.get("gauge", t.gauge, positive());
  n.get("contact_centre_x_V", t.contact_centre_x_V);
  n.get("ground_z_V", t.ground_z_V);
  n.get("wheel_radius", t.wheel_radius, positive());
  n.get("speed_lag", t.speed_lag, positive());
  n.get("max_speed", t.max_speed, positive());
  n.get("samples_per_track", t.samples_per_track, Range{2, 50});
  n.get("suspension_frequency", t.suspension_frequency, positive());
  n.get("suspension_damping", t.suspension_damping, positive());
}
void read(const Node& n, Linkage& l) {
  n.get("p_VP", l.p_VP);
  n.get("r_PE", l.r_PE);
  n.get("p_VC", l.p_VC);
  n.get("r_PD", l.r_PD);
  n.get("arm_y", l.arm_y, positive());
  n.get("beta_min", l.beta_min, Range{-1.5, 1.5});
  n.get("beta_max", l.beta_max, Range{-1.5, 1.5});  // beta_min < beta_max: validate()
}
void read(const Node& n, Valve& v) {
  n.get("deadband", v.deadband, Range{0, 0.9});
  n.get("lag", v.lag, positive());
  n.get("rated_flow", v.rated_flow, positive());
  n.get("max_flow", v.max_flow, positive());
  n.get("piston_area", v.piston_area, positive());
  n.get("annulus_area", v.annulus_area, positive());
  n.get("cylinders", v.cylinders, Range{1, 8});
  n.get("command_timeout", v.command_timeout, positive());
}
void read(const Node& n, Hst& h) {
  n.get("gear_ratio", h.gear_ratio, positive());
  n.get("relative_displacement", h.relative_displacement, Range{0.01, 1});
  n.get("max_displacement", h.max_displacement, positive());
  n.get("hydromech_efficiency", h.hydromech_efficiency, Range{0.01, 1});
  n.get("pressure_lag", h.pressure_lag, positive());
  n.get("relief_pressure", h.relief_pressure, positive());
}
void read(const Node& n, Blade& b) {
  n.get("width", b.width, positive());
  n.get("height", b.height, positive());
  n.get("capacity", b.capacity, positive());
  n.get("r_E_top", b.r_E_top);
  n.get("mast_y", b.mast_y, non_negative());
  n.get("mast_height", b.mast_height, non_negative());
  n.get("mast_radius", b.mast_radius, non_negative());
  n.get("arm_radius", b.arm_radius, non_negative());
  n.get("r_E_arm", b.r_E_arm);
}
void read(const Node& n, LidarMount& l) {
  n.get("p_VS_V", l.p_VS_V, config::Each{Range{-20.0, 20.0}});
  n.get("rpy_VS", l.rpy_VS, config::Each{Range{-7.0, 7.0}});
}
void read(const Node& n, GnssMount& g) {
  n.get("p_VA_V", g.p_VA_V, config::Each{Range{-20.0, 20.0}});
  n.get("baseline_V", g.baseline_V);
  n.expect(g.baseline_V.norm() > 0.0, "baseline_V", "must not be zero");
}
void read(const Node& n, Mounts& m) {
  n.get("lidar", m.lidar);
  n.get("gnss", m.gnss);
}
void read(const Node& n, Box& b) {
  n.require("min", b.min);
  n.require("max", b.max);
  n.expect((b.min.array() <= b.max.array()).all(), "max", "must be >= min on every axis");
}
void read(const Node& n, SelfFilter& s) {
  const auto at_most_8 =
      config::Check{[](const std::vector<Box>& v) { return v.size() <= 8; }, "at most 8 boxes"};
  n.get("boxes_V", s.boxes_V, at_most_8);
  n.get("boxes_E", s.boxes_E, at_most_8);
}
void read(const Node& n, MachineDescription& m) {
  n.get("name", m.name);
  n.get("body", m.body);
  n.get("track", m.track);
  n.get("linkage", m.linkage);
  n.get("valve", m.valve);
  n.get("hst", m.hst);
  n.get("blade", m.blade);
  n.get("mounts", m.mounts);
  n.get("self_filter", m.self_filter);
  n.get("origin", m.origin);
}

namespace {

void validate_named(const MachineDescription& m, const std::string& source) {
  try {
    validate(m);
  } catch (const std::invalid_argument& e) {
    throw std::invalid_argument(source + ": " + e.what());
  }
}

}  // namespace

MachineDescription load_machine(const std::filesystem::path& file, const Override& override) {
  auto m = config::load_file<MachineDescription>(file);
  validate_named(m, file.string());
  return with_override(std::move(m), override);
}

MachineDescription with_override(MachineDescription m, const Override& override) {
  if (override.empty()) return m;
  // Read over the loaded values: keys absent from the override keep them.
  const config::detail::Document doc =
      config::detail::parse_string(YAML::Dump(override.node), override.source);
  config::read_document(doc, m);
  validate_named(m, override.source);
  return m;
}

Override load_override(const std::filesystem::path& config_file, const std::string& section) {
  // Only `section` is read, as its own text (the file's other sections belong to their readers),
  // so positions in messages count from the section's first key.
  const std::string name = config_file.string() + " (" + section + ")";
  YAML::Node root;
  try {
    root = YAML::LoadFile(config_file.string());
  } catch (const YAML::Exception& e) {
    throw config::Error(config_file.string(), e.mark.line + 1, e.mark.column + 1, "", e.msg);
  }
  if (!root.IsMap() || !root[section] || root[section].IsNull()) return {};
  const config::detail::Document doc =
      config::detail::parse_string(YAML::Dump(root[section]), name);
  Override o;
  config::detail::Codec<Override>::decode(doc.value(), o);
  o.source = name;
  return o;
}

}  // namespace dozer::machine

namespace dozer::config::detail {

void Codec<dozer::machine::Override>::decode(const Value& v, dozer::machine::Override& out) {
  // Keys, types and ranges now, where the message can point into the file; cross-field checks
  // (validate()) when it is applied to the machine it overrides.
  dozer::machine::MachineDescription probe;
  Codec<dozer::machine::MachineDescription>::decode(v, probe);
  out.node = YAML::Clone(v.node());
  out.source = v.path().empty() ? std::string("machine override") : v.path();
}

YAML::Node Codec<dozer::machine::Override>::encode(const dozer::machine::Override& o) {
  return o.empty() ? YAML::Node(YAML::NodeType::Map) : YAML::Clone(o.node);
}

}  // namespace dozer::config::detail
