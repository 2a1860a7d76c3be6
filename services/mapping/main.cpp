// dozer-mapping: lidar → Bayesian elevation map → nominal path (DESIGN §6). The shell
// (common/service) gives config, participant, Health and clean shutdown; MappingService
// (services/mapping/app) is the wiring, MappingPipeline the work.
#include "dozer/mapping/machine_model.hpp"
#include "dozer/mapping/service.hpp"
#include "dozer/mapping/service_config.hpp"
#include "dozer/service/machine.hpp"
#include "dozer/service/shell.hpp"

int main(int argc, char** argv) {
  const dozer::service::Spec spec{"dozer-mapping", "config/mapping.yaml",
                                  "dozer-mapping: terrain mapping and nominal blade path"};
  return dozer::service::run<dozer::mapping::ServiceConfig>(
      argc, argv, spec, [](dozer::service::Context<dozer::mapping::ServiceConfig>& ctx) -> std::shared_ptr<void> {
        const auto machine =
            dozer::service::load_machine(ctx.config.machine, ctx.config.machine_override, ctx.config_path);
        dozer::mapping::apply(machine, ctx.config.mapping);
        ctx.config.design.frame.origin = machine.origin;  // the design's frame is I (docs/design.md)
        return std::make_shared<dozer::mapping::MappingService>(ctx);
      });
}
