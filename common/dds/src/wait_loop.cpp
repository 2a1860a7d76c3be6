#include "dozer/dds/wait_loop.hpp"

#include <fastdds/dds/core/condition/StatusCondition.hpp>

namespace dozer::dds {

using namespace eprosima::fastdds::dds;

WaitLoop::WaitLoop() { wait_set_.attach_condition(stop_); }

WaitLoop::~WaitLoop() {
  clear();
  wait_set_.detach_condition(stop_);
}

void WaitLoop::clear() {
  for (auto& e : entries_) wait_set_.detach_condition(*e.condition);
  entries_.clear();
  tick_ = nullptr;
}

void WaitLoop::add(Condition& condition, std::function<void()> handler) {
  wait_set_.attach_condition(condition);
  entries_.push_back({&condition, std::move(handler)});
}

void WaitLoop::every(std::chrono::milliseconds period, std::function<void()> tick) {
  period_ = period;
  tick_ = std::move(tick);
}

std::size_t WaitLoop::run() {
  using clock = std::chrono::steady_clock;
  std::size_t dispatches = 0;
  auto next_tick = clock::now() + period_;
  if (tick_) tick_();
  ConditionSeq active;
  while (!stopped()) {
    const auto now = clock::now();
    const auto wait = next_tick > now ? next_tick - now : clock::duration::zero();
    const auto ns = std::chrono::duration_cast<std::chrono::nanoseconds>(wait).count();
    const eprosima::fastrtps::Duration_t timeout(static_cast<int32_t>(ns / 1'000'000'000),
                             static_cast<uint32_t>(ns % 1'000'000'000));
    active.clear();
    wait_set_.wait(active, timeout);  // RETCODE_TIMEOUT is the tick
    if (stopped()) break;
    for (Condition* c : active) {
      for (auto& e : entries_) {
        if (e.condition == c) {
          // A StatusCondition stays triggered until its status is read; the handler must read it.
          e.handler();
          ++dispatches;
        }
      }
    }
    if (tick_ && clock::now() >= next_tick) {
      tick_();
      next_tick += period_;
      if (next_tick < clock::now()) next_tick = clock::now() + period_;
    }
  }
  return dispatches;
}

void WaitLoop::stop() { stop_.set_trigger_value(true); }

bool WaitLoop::stopped() const { return stop_.get_trigger_value(); }

}  // namespace dozer::dds
