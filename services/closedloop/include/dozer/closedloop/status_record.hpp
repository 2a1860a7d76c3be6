// The ControlRecord fields that come from dozer-control's ControlStatus message, named once:
// each as (IDL field name, ControlRecord member, the message's accessor). The in-process loop
// fills its records from the ControlStatus it builds with control_rt::to_msg (the message
// dozer-control publishes); load_run reads the same fields from dozer-spy's JSON of that message
// by their IDL names. The other ControlRecord fields (t, distance, engaged, z_edge_true,
// spool_true, path_age) come from the plant's truth and the path record, not from the message.
// Units: those of the IDL (docs/protocols.md); compute_us is the message's loop_compute_us [µs].
#pragma once

#include <type_traits>

#include "dozer/closedloop/summary.hpp"
#include "dozer_msgs/msg/ControlStatus.h"

namespace dozer::closedloop {

// f(name, member, get) for each field: `r.*member` takes `get(msg)`.
template <class F>
void for_each_status_field(F&& f) {
  using M = dozer_msgs::msg::ControlStatus;
  using R = ControlRecord;
  f("mode", &R::mode, [](const M& m) { return m.mode(); });
  f("subtask", &R::subtask, [](const M& m) { return m.subtask(); });
  f("c_L_raw", &R::c_L_raw, [](const M& m) { return m.c_L_raw(); });
  f("c_L_filtered", &R::c_L_filtered, [](const M& m) { return m.c_L_filtered(); });
  f("alpha", &R::alpha, [](const M& m) { return m.alpha(); });
  f("c_Ld", &R::c_Ld, [](const M& m) { return m.c_Ld(); });
  f("slip_left", &R::slip_left, [](const M& m) { return m.slip_left(); });
  f("slip_right", &R::slip_right, [](const M& m) { return m.slip_right(); });
  f("z_d", &R::z_d, [](const M& m) { return m.z_d(); });
  f("zdot_d", &R::zdot_d, [](const M& m) { return m.zdot_d(); });
  f("z_G", &R::z_G, [](const M& m) { return m.z_G(); });
  f("dzG_ds", &R::dzG_ds, [](const M& m) { return m.dzG_ds(); });
  f("z_edge", &R::z_edge, [](const M& m) { return m.z_edge(); });
  f("valve_command", &R::valve, [](const M& m) { return m.valve_command(); });
  f("feedforward_active", &R::feedforward_active, [](const M& m) { return m.feedforward_active(); });
  f("fault_flags", &R::faults, [](const M& m) { return m.fault_flags(); });
  f("loop_compute_us", &R::compute_us, [](const M& m) { return m.loop_compute_us(); });
}

// The message's fields into `r` (the others left as they are).
inline void from_status(const dozer_msgs::msg::ControlStatus& m, ControlRecord& r) {
  for_each_status_field([&](const char*, auto member, auto get) {
    using T = std::remove_reference_t<decltype(r.*member)>;
    r.*member = static_cast<T>(get(m));
  });
}

}  // namespace dozer::closedloop
