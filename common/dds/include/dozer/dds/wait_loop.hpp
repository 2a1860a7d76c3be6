#pragma once
// A wait-set loop: dispatches triggered conditions to handlers on the calling thread until
// stop() triggers its guard condition (from any thread, e.g. a StopSignal).

#include <chrono>
#include <fastdds/dds/core/condition/Condition.hpp>
#include <fastdds/dds/core/condition/GuardCondition.hpp>
#include <fastdds/dds/core/condition/WaitSet.hpp>
#include <functional>
#include <vector>

namespace dozer::dds {

class WaitLoop {
 public:
  WaitLoop();
  ~WaitLoop();
  WaitLoop(const WaitLoop&) = delete;
  WaitLoop& operator=(const WaitLoop&) = delete;

  // Calls `handler` on the loop's thread whenever `condition` triggers. Add before run().
  void add(eprosima::fastdds::dds::Condition& condition, std::function<void()> handler);
  // Calls `tick` every `period` (and after each dispatch if the period elapsed), on the loop's
  // thread. One per loop; the loop's wait never exceeds `period`.
  void every(std::chrono::milliseconds period, std::function<void()> tick);
  // Runs until stop(). Returns the number of dispatches made.
  std::size_t run();
  // Thread-safe; makes run() return promptly.
  void stop();
  bool stopped() const;
  // Detaches every added condition and drops the handlers (and what they captured). Call it
  // after run() returns and before the conditions' owners are destroyed.
  void clear();

 private:
  struct Entry {
    eprosima::fastdds::dds::Condition* condition;
    std::function<void()> handler;
  };
  eprosima::fastdds::dds::WaitSet wait_set_;
  eprosima::fastdds::dds::GuardCondition stop_;
  std::vector<Entry> entries_;
  std::chrono::milliseconds period_{1000};
  std::function<void()> tick_;
};

}  // namespace dozer::dds
