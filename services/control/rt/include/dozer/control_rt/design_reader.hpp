// dozer-control's DesignSurface reader on the shell's wait-set thread (docs/design.md): takes
// rt/dozer/design/surface samples, checks them through DesignIntake (the writer rule is the
// nominal path's: the mapping participant, DdsIntake::from_mapping), rasterises accepted new
// designs and publishes them to the RT loop's design::DesignExchange; logs each new design once
// and refusals at most once a second; Health counters (fill_health). Not real-time.
#pragma once

#include "dozer/control_rt/dds_intake.hpp"
#include "dozer/control_rt/design_intake.hpp"
#include "dozer/dds/endpoint.hpp"
#include "dozer/dds/participant.hpp"
#include "dozer/dds/wait_loop.hpp"
#include "dozer/log/rate_limit.hpp"
#include "dozer/service/shell.hpp"
#include "dozer_msgs/msg/DesignSurfacePubSubTypes.h"

namespace dozer::control_rt {

class DesignReader {
 public:
  // `source`: the DDS intake whose pinned mapping writer the design must come from (read on the
  // same wait-set thread).
  DesignReader(dds::Participant& participant,
               const DesignCheckParams& params,
               dds::WaitLoop& loop,
               design::DesignExchange& exchange,
               const DdsIntake& source);
  DesignReader(const DesignReader&) = delete;
  DesignReader& operator=(const DesignReader&) = delete;

  const DesignIntake& intake() const { return intake_; }
  // Health counters designs_received, designs_rejected(_reason), design_changes, gauges
  // design_build_ms, design_nodes (0: none). Wait-set thread.
  void fill_health(service::HealthPublisher& h) const;

 private:
  void on_design();

  const DdsIntake& source_;
  DesignIntake intake_;
  dds::Reader<dozer_msgs::msg::DesignSurfacePubSubType> reader_;
  log::RateLimit warn_;
};

}  // namespace dozer::control_rt
