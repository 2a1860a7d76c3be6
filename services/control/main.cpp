// dozer-control: the 5 ms blade control loop (DESIGN §7). First form: the service shell
// (config, DDS participant, Health with peer tracking, systemd notify).
#include "dozer/control/params.hpp"
#include "dozer/service/shell.hpp"

namespace {

struct ControlConfig : dozer::service::CommonConfig {
  dozer::control::ControlParams control;  // `control:` section (docs/control.md)
};

void read(const dozer::config::Node& n, ControlConfig& c) {
  dozer::service::read_common(n, c);
  n.get("control", c.control);
}

}  // namespace

int main(int argc, char** argv) {
  const dozer::service::Spec spec{"dozer-control", "config/control.yaml",
                                  "dozer-control: real-time blade control"};
  return dozer::service::run<ControlConfig>(
      argc, argv, spec, [](dozer::service::Context<ControlConfig>&) -> std::shared_ptr<void> {
        return nullptr;
      });
}
