// dozer-control's design input (issue 16, docs/design.md; docs/control.md "Design intake"):
// DesignSurface samples (rt/dozer/design/surface, from dozer-mapping) bounded, aged and
// attributed like every other DDS input, then rasterised off the loop and handed to it through
// design::DesignExchange. No DDS endpoints here (design_reader.hpp has the reader): the service's
// wait-set thread and tests call it. Not real-time: it converts, rasterises and allocates.
// Frames and units: vertices in I [m]; stamps Unix [ns]; `t_loop` on the loop's clock [s].
//
// Checks, in order (the first failure is the verdict; the design in use stays):
//   1. writer: the mapping participant (DdsIntake::from_mapping: the pinned tile writer's
//      participant, or anyone while none is pinned or it is gone)          → kWriter
//   2. stamp within [now − max_age, now + max_future_stamp]                 → kStamp
//   3. shape: faces index existing vertices, no face repeats a vertex       → kShape
//   4. values: origin and vertices finite, |x|, |y| ≤ max_abs_xy, |z| ≤ max_abs_z → kValues
//   5. size: the grid at `resolution` fits max_nodes                         → kSize
// Accepted: the same design_id as the one in use only confirms it (its age restarts); a new
// design_id is rasterised into a free grid and published; no faces clears the design.
#pragma once

#include <cstdint>
#include <string>

#include "dozer/config/config.hpp"
#include "dozer/design/exchange.hpp"
#include "dozer/design/grid.hpp"
#include "dozer/design/tin.hpp"
#include "dozer_msgs/msg/DesignSurface.h"

namespace dozer::control_rt {

// `design_check:` of config/control.yaml.
struct DesignCheckParams {
  double max_future_stamp = 1.0;  // [s] stamped later than now + this: refused
  double max_age = 15.0;          // [s] older on arrival: refused (mapping re-publishes every 5 s)
  double max_abs_xy = 20000.0;    // [m] |x|, |y| of every vertex in I
  double max_abs_z = 1000.0;      // [m] |z| of every vertex in I
  double resolution = 0.25;       // [m] grid node spacing of the rasterised design
  std::size_t max_nodes = 4u << 20;  // grid nodes at most (12 bytes each; three grids resident)
};
void read(const config::Node& n, DesignCheckParams& p);

enum class DesignReject : std::uint8_t { kNone, kWriter, kStamp, kShape, kValues, kSize };
const char* to_string(DesignReject r);

struct DesignVerdict {
  DesignReject reason = DesignReject::kNone;
  std::string detail;
  explicit operator bool() const { return reason == DesignReject::kNone; }
};

struct DesignIntakeCounters {
  std::uint64_t designs = 0;           // samples taken
  std::uint64_t designs_rejected = 0;  // refused, any reason (the sum of the next five)
  std::uint64_t designs_rejected_writer = 0, designs_rejected_stamp = 0, designs_rejected_shape = 0,
                designs_rejected_values = 0, designs_rejected_size = 0;
  std::uint64_t design_changes = 0;    // a new design (or a clear) handed to the loop
  double build_ms = 0.0;               // [ms] the last rasterisation
};

class DesignIntake {
 public:
  DesignIntake(const DesignCheckParams& p, design::DesignExchange& exchange);
  // `from_mapping`: rule 1's answer for this sample's writer; `t_loop` [s]: its stamp on the
  // loop's clock (the confirmation time the loop ages the design with).
  DesignVerdict on_design(const dozer_msgs::msg::DesignSurface& msg,
                          std::int64_t now_ns,
                          double t_loop,
                          bool from_mapping);
  const DesignIntakeCounters& counters() const { return counters_; }
  // The design in use (nullptr: none) — the producer's view.
  const design::DesignGrid* current() const { return exchange_.published(); }

 private:
  DesignVerdict check(const dozer_msgs::msg::DesignSurface& msg, std::int64_t now_ns, bool from_mapping) const;
  void count(DesignReject r);

  DesignCheckParams p_;
  design::DesignExchange& exchange_;
  DesignIntakeCounters counters_;
  design::Tin tin_;  // scratch
};

}  // namespace dozer::control_rt
