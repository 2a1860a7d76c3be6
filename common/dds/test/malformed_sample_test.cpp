// A sample whose bytes do not decode must be dropped by the reader, not thrown into the
// service (issue 13 item 5, found by tests/fuzz: the generated PubSubType::deserialize catches
// only fastcdr's NotEnoughMemoryException, and read_encapsulation throws BadParamException on a
// bad encapsulation header, so one forged sample from any participant terminated the reading
// service). Real participants on the loopback profile: a writer whose type spoils the first byte
// of every sample it serializes, and a good writer, on one topic.
#include <gtest/gtest.h>

#include <chrono>
#include <thread>

#include "dozer/dds/endpoint.hpp"
#include "dozer/dds/participant.hpp"
#include "dozer/dds/test_support.hpp"
#include "dozer/dds/time.hpp"
#include "dozer_msgs/msg/HealthPubSubTypes.h"

namespace {

using namespace std::chrono_literals;
using dozer::dds::Participant;

const std::string kLoopback = std::string(DOZER_SOURCE_DIR) + "/deploy/fastdds/loopback.xml";

// Serializes as Health does, then writes 0xFF over the encapsulation's first byte.
class SpoiledHealthPubSubType : public dozer_msgs::msg::HealthPubSubType {
 public:
  bool serialize(void* data, eprosima::fastrtps::rtps::SerializedPayload_t* payload) override {
    if (!HealthPubSubType::serialize(data, payload)) return false;
    payload->data[0] = 0xFF;
    return true;
  }
};

TEST(MalformedSample, IsDroppedAndCountedAndTheGoodSamplesStillArrive) {
  const std::uint64_t before = dozer::dds::malformed_samples();
  Participant bad_side(dozer::dds::testing::loopback_options("dozer-forger", kLoopback));
  Participant good_side(dozer::dds::testing::loopback_options("dozer-pub", kLoopback));
  Participant sub_side(dozer::dds::testing::loopback_options("dozer-sub", kLoopback));
  dozer::dds::Writer<SpoiledHealthPubSubType> bad(bad_side, "rt/dozer/health", "health");
  dozer::dds::Writer<dozer_msgs::msg::HealthPubSubType> good(good_side, "rt/dozer/health", "health");
  dozer::dds::Reader<dozer_msgs::msg::HealthPubSubType> reader(sub_side, "rt/dozer/health", "health");
  ASSERT_TRUE(dozer::dds::testing::wait_until(
      [&] { return bad.matched() == 1 && good.matched() == 1; }, 5s));
  // Best effort: both write every 20 ms until the reader has taken three good samples and
  // refused three spoiled ones.
  dozer_msgs::msg::Health forged, genuine;
  forged.service("dozer-forger");
  genuine.service("dozer-pub");
  int good_taken = 0;
  EXPECT_TRUE(dozer::dds::testing::wait_until(
      [&] {
        bad.write(forged);
        good.write(genuine);
        std::this_thread::sleep_for(20ms);
        dozer_msgs::msg::Health got;
        while (reader.take(got)) {
          EXPECT_EQ(got.service(), "dozer-pub");
          ++good_taken;
        }
        return good_taken >= 3 && dozer::dds::malformed_samples() - before >= 3;
      },
      10s));
  EXPECT_GE(good_taken, 3);
  EXPECT_GE(dozer::dds::malformed_samples() - before, 3u);
}

}  // namespace
