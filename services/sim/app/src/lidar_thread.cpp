#include "lidar_thread.hpp"

#include <algorithm>

namespace dozer::sim {

Runner::LidarThread::LidarThread(const sensors::LidarParams& params,
                                 const MachineParams& machine,
                                 std::uint64_t seed,
                                 const Plant& plant)
    : schedule_(params, machine, sensors::make_rng(seed, 0)),
      lidar_(params,
             machine,
             sensors::make_rng(seed, static_cast<std::uint64_t>(sensors::Stream::kLidar))),
      terrain_(plant.terrain()),
      slots_(kSlots) {
  lidar_.set_objects(plant.scenario().objects);
  // The strip one step changes: blade width plus windrows, two cells deep, at any heading.
  const double h = terrain_.cell_size();
  const double reach = 0.5 * plant.machine().blade.width + plant.scenario().soil.windrow_width;
  const auto side = static_cast<std::size_t>((2.0 * reach + 4.0 * h) / h) + 4;
  for (Slot& s : slots_) s.z.reserve(side * side);
  thread_ = std::thread([this] { run(); });
}

Runner::LidarThread::~LidarThread() {
  // The thread waits for pushed_ to change: bump it with no slot behind (stop_ is checked first).
  stop_.store(true, std::memory_order_release);
  pushed_.fetch_add(1, std::memory_order_release);
  pushed_.notify_all();
  thread_.join();
}

bool Runner::LidarThread::push(const PlantState& s,
                               const Plant::NodeBox& box,
                               const Terrain& terrain) {
  const std::uint64_t k = pushed_.load(std::memory_order_relaxed);
  for (std::uint64_t d = done_.load(std::memory_order_acquire); k - d >= kSlots;
       d = done_.load(std::memory_order_acquire)) {
    done_.wait(d, std::memory_order_acquire);
  }
  Slot& slot = slots_[k % kSlots];
  slot.state = s;
  slot.box = box;
  slot.z.clear();
  if (!box.empty()) {
    for (int iy = box.lo.iy; iy <= box.hi.iy; ++iy) {
      for (int ix = box.lo.ix; ix <= box.hi.ix; ++ix)
        slot.z.push_back(terrain.surface_at({ix, iy}));
    }
  }
  pushed_.store(k + 1, std::memory_order_release);
  pushed_.notify_one();
  return schedule_.step_schedule(s.t);
}

void Runner::LidarThread::join() {
  const std::uint64_t target = pushed_.load(std::memory_order_relaxed);
  for (std::uint64_t d = done_.load(std::memory_order_acquire); d < target;
       d = done_.load(std::memory_order_acquire)) {
    done_.wait(d, std::memory_order_acquire);
  }
  if (error_) std::rethrow_exception(error_);
}

void Runner::LidarThread::resync(const Terrain& terrain) {
  join();
  terrain_ = terrain;  // the thread is idle until the next push (released by pushed_)
}

void Runner::LidarThread::apply(const Slot& slot) {
  if (slot.box.empty()) return;
  std::size_t i = 0;
  for (int iy = slot.box.lo.iy; iy <= slot.box.hi.iy; ++iy) {
    for (int ix = slot.box.lo.ix; ix <= slot.box.hi.ix; ++ix, ++i) {
      const NodeIndex n{ix, iy};
      if (slot.z[i] != terrain_.surface_at(n))
        terrain_.set_node(n, slot.z[i], terrain_.frozen_at(n));
    }
  }
}

void Runner::LidarThread::run() {
  std::uint64_t k = 0;
  for (;;) {
    std::uint64_t p = pushed_.load(std::memory_order_acquire);
    while (p == k) {
      if (stop_.load(std::memory_order_acquire)) return;
      pushed_.wait(p, std::memory_order_acquire);
      p = pushed_.load(std::memory_order_acquire);
    }
    if (stop_.load(std::memory_order_acquire)) return;
    for (; k < p; ++k) {
      const Slot& slot = slots_[k % kSlots];
      if (!error_) {
        try {
          apply(slot);
          // Tight bounds over the cut keep casting fast; the hits do not depend on them, so once
          // every kRefreshEvery steps is enough (a refresh reads ~17² nodes per lowered block).
          if (k % kRefreshEvery == 0) terrain_.refresh_block_bounds();
          lidar_.step(slot.state, terrain_, frame_);
        } catch (...) {
          error_ = std::current_exception();
        }
      }
      done_.store(k + 1, std::memory_order_release);
      done_.notify_one();
    }
  }
}

}  // namespace dozer::sim
