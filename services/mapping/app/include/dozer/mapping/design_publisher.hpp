// dozer-mapping's design surface (issue 16, docs/design.md): the design file named by
// config/mapping.yaml `design.file` (LandXML 1.2 TIN or plane YAML; common/design) loaded once at
// start into the worksite frame I (the machine file's geodetic origin) and published on
// rt/dozer/design/surface (transient-local: a late or restarted dozer-control gets it at once),
// again every `publish.design_period` with a new stamp, so control can tell a live source from a
// stale one. Not real-time.
#pragma once

#include <atomic>
#include <cstdint>
#include <string>

#include "dozer/dds/endpoint.hpp"
#include "dozer/dds/participant.hpp"
#include "dozer/design/load.hpp"
#include "dozer/design/tin.hpp"
#include "dozer_msgs/msg/DesignSurfacePubSubTypes.h"

namespace dozer::mapping {

class DesignPublisher {
 public:
  // Loads and converts the design (frame.origin must be set). A file that cannot be read or is
  // malformed, or a design too large for the topic, throws config::Error naming `design.file`,
  // the file and the element (exit code 2).
  DesignPublisher(dds::Participant& participant, const design::DesignFileConfig& c,
                  const std::string& config_path);
  // Publishes the design stamped now (seq + 1); false when the writer refused it. One thread.
  bool publish();

  const design::Tin& tin() const { return tin_; }
  std::uint64_t design_id() const { return msg_.design_id(); }
  std::uint64_t published() const { return published_; }
  std::uint64_t write_failed() const { return write_failed_; }

 private:
  design::Tin tin_;
  dozer_msgs::msg::DesignSurface msg_;
  dds::Writer<dozer_msgs::msg::DesignSurfacePubSubType> writer_;
  std::atomic<std::uint64_t> published_{0}, write_failed_{0};  // worker writes, Health reads
};

}  // namespace dozer::mapping
