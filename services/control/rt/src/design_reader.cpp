#include "dozer/control_rt/design_reader.hpp"

#include <spdlog/spdlog.h>

#include <algorithm>

#include "dozer/control_rt/writers.hpp"
#include "dozer/dds/time.hpp"
#include "dozer/rt/periodic.hpp"

namespace dozer::control_rt {

using eprosima::fastdds::dds::SampleInfo;
using eprosima::fastdds::dds::StatusMask;

DesignReader::DesignReader(dds::Participant& participant,
                           const DesignCheckParams& params,
                           dds::WaitLoop& loop,
                           design::DesignExchange& exchange,
                           const DdsIntake& source)
    : source_(source),
      intake_(params, exchange),
      reader_(participant, "rt/dozer/design/surface", "design_surface") {
  loop.add(reader_.condition(StatusMask::data_available()), [this] { on_design(); });
}

void DesignReader::on_design() {
  dozer_msgs::msg::DesignSurface m;
  SampleInfo info;
  while (reader_.take(m, &info)) {
    const std::int64_t now_ns = dds::now_ns();
    const std::int64_t age_ns = std::max<std::int64_t>(0, now_ns - dds::to_ns(m.header().stamp()));
    const double t_loop = static_cast<double>(rt::monotonic_ns() - age_ns) * 1e-9;
    const std::uint64_t changes = intake_.counters().design_changes;
    const DesignVerdict v = intake_.on_design(m, now_ns, t_loop, source_.from_mapping(writer_id(info)));
    if (!v) {
      warn_.warn("design surface {} '{}' rejected ({}): {} [{} designs rejected so far]", m.seq(), m.name(),
                 to_string(v.reason), v.detail, intake_.counters().designs_rejected);
    } else if (intake_.counters().design_changes != changes) {
      const design::DesignGrid* g = intake_.current();
      if (g == nullptr) {
        spdlog::info("design surface cleared by {}", m.source());
      } else {
        spdlog::info("design surface '{}' from {} ({} vertices, {} faces): {} x {} nodes of {} m, {} inside, "
                     "rasterised in {:.1f} ms",
                     m.name(), m.source(), m.vertices().size(), m.faces().size(), g->nx(), g->ny(),
                     g->resolution(), g->nodes_inside(), intake_.counters().build_ms);
      }
    }
  }
}

void DesignReader::fill_health(service::HealthPublisher& h) const {
  const DesignIntakeCounters& c = intake_.counters();
  auto set = [&h](const char* name, std::uint64_t v) { h.set_counter(name, static_cast<std::int64_t>(v)); };
  set("designs_received", c.designs);
  set("designs_rejected", c.designs_rejected);
  set("designs_rejected_writer", c.designs_rejected_writer);
  set("designs_rejected_stamp", c.designs_rejected_stamp);
  set("designs_rejected_shape", c.designs_rejected_shape);
  set("designs_rejected_values", c.designs_rejected_values);
  set("designs_rejected_size", c.designs_rejected_size);
  set("design_changes", c.design_changes);
  h.set_gauge("design_build_ms", c.build_ms);
  const design::DesignGrid* g = intake_.current();
  h.set_gauge("design_nodes", g != nullptr ? static_cast<double>(g->nodes_inside()) : 0.0);
}

}  // namespace dozer::control_rt
