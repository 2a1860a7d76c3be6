#include "dozer/service/machine.hpp"

#include <stdexcept>

#include "dozer/service/paths.hpp"

namespace dozer::service {

machine::MachineDescription load_machine(const std::string& machine,
                                         const machine::Override& override,
                                         const std::string& config_path) {
  try {
    return machine::load_machine(find_data_file(machine), override);
  } catch (const std::invalid_argument& e) {
    throw config::Error(config_path, 0, 0, "machine",
                        std::string("machine = ") + machine + ": " + e.what());
  }
}

}  // namespace dozer::service
