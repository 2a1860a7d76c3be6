#include "dozer/sim/operator_msg.hpp"

#include "dozer/dds/time.hpp"

namespace dozer::sim {

void to_msg(const OperatorEvent& e, std::int64_t stamp_ns, dozer_msgs::msg::OperatorCommand& m) {
  m.stamp(dozer::dds::to_msg(stamp_ns));
  m.seq(e.seq);
  m.engage(e.engage);
  m.target_c_Ld(static_cast<float>(e.target_c_ld));
  m.feedforward(e.feedforward);
}

}  // namespace dozer::sim
