#include "dozer/mapping/design_publisher.hpp"

#include <spdlog/spdlog.h>

#include <stdexcept>

#include "dozer/config/config.hpp"
#include "dozer/dds/time.hpp"
#include "dozer/design/msg.hpp"

namespace dozer::mapping {

namespace {

design::Tin load(const design::DesignFileConfig& c, const std::string& config_path) {
  try {
    return design::load_design(c);
  } catch (const config::Error&) {
    throw;  // a plane file's own error names its file, line and key
  } catch (const std::exception& e) {
    throw config::Error(config_path, 0, 0, "design.file", "design.file = " + c.file + ": " + e.what());
  }
}

}  // namespace

DesignPublisher::DesignPublisher(dds::Participant& participant, const design::DesignFileConfig& c,
                                 const std::string& config_path)
    : tin_(load(c, config_path)),
      writer_(participant, "rt/dozer/design/surface", "design_surface") {
  try {
    design::to_msg(tin_, design::content_id(tin_), c.file, msg_);
  } catch (const std::invalid_argument& e) {
    throw config::Error(config_path, 0, 0, "design.file", "design.file = " + c.file + ": " + e.what());
  }
  const design::Bounds b = design::bounds(tin_);
  spdlog::info("design: '{}' from {} ({} vertices, {} faces), x {:.1f} .. {:.1f} m, y {:.1f} .. {:.1f} m in I, "
               "id {:016x}",
               tin_.name, c.file, tin_.p_I.size(), tin_.faces.size(), b.x_min, b.x_max, b.y_min, b.y_max,
               msg_.design_id());
}

bool DesignPublisher::publish() {
  msg_.header().stamp(dds::to_msg(dds::now_ns()));
  msg_.seq(published_ + write_failed_ + 1);
  if (writer_.write(msg_)) {
    ++published_;
    return true;
  }
  ++write_failed_;
  return false;
}

}  // namespace dozer::mapping
