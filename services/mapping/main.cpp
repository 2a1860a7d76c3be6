// dozer-mapping: lidar → Bayesian elevation map → nominal path (DESIGN §6). First form: the
// service shell (config, DDS participant, Health with peer tracking, systemd notify).
#include "dozer/service/shell.hpp"

namespace {

struct MappingConfig : dozer::service::CommonConfig {};

void read(const dozer::config::Node& n, MappingConfig& c) { dozer::service::read_common(n, c); }

}  // namespace

int main(int argc, char** argv) {
  const dozer::service::Spec spec{"dozer-mapping", "config/mapping.yaml",
                                  "dozer-mapping: terrain mapping and nominal blade path"};
  return dozer::service::run<MappingConfig>(
      argc, argv, spec, [](dozer::service::Context<MappingConfig>&) -> std::shared_ptr<void> {
        return nullptr;
      });
}
