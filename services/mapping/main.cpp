// dozer-mapping: lidar → Bayesian elevation map → nominal path (DESIGN §6). Current form: the
// service shell (config, DDS participant, Health with peer tracking, systemd notify) with the
// mapping core's parameters read and validated from the `mapping:` section; the DDS wiring of
// the core (services/mapping/core) comes next.
#include "dozer/mapping/config.hpp"
#include "dozer/service/shell.hpp"

namespace {

struct MappingConfig : dozer::service::CommonConfig {
  dozer::mapping::MappingParams mapping;
};

void read(const dozer::config::Node& n, MappingConfig& c) {
  dozer::service::read_common(n, c);
  n.get("mapping", c.mapping);
  n.expect(dozer::mapping::validate(c.mapping).empty(), "mapping", dozer::mapping::validate(c.mapping));
}

}  // namespace

int main(int argc, char** argv) {
  const dozer::service::Spec spec{"dozer-mapping", "config/mapping.yaml",
                                  "dozer-mapping: terrain mapping and nominal blade path"};
  return dozer::service::run<MappingConfig>(
      argc, argv, spec, [](dozer::service::Context<MappingConfig>&) -> std::shared_ptr<void> {
        return nullptr;
      });
}
