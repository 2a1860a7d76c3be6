// Runner::LidarWorker — the lidar on its own thread (LidarMode::kWorker, dozer-sim's real-time
// mode). Private to sim_runner.
#pragma once

#include <chrono>
#include <condition_variable>
#include <cstddef>
#include <cstdint>
#include <mutex>
#include <thread>
#include <vector>

#include "dozer/sim/runner.hpp"
#include "dozer/sim/sensors/lidar.hpp"

namespace dozer::sim {

// Casts the lidar on its own thread. The stepping thread hands over each step's state; the
// worker casts the beams that fell due with it against its own copy of the terrain, which it
// refreshes around the blade (where the soil changes) after each frame, under terrain_mutex()
// (held by the stepping thread while the plant steps). Frames go to Runner::deliver_lidar on
// the worker's thread.
class Runner::LidarWorker {
 public:
  LidarWorker(Runner& owner,
              const sensors::LidarParams& params,
              const MachineParams& machine,
              std::uint64_t seed,
              const Plant& plant);
  ~LidarWorker();  // stops and joins the thread
  LidarWorker(const LidarWorker&) = delete;
  LidarWorker& operator=(const LidarWorker&) = delete;

  // False when the worker is kCapacity states behind (the state is dropped).
  bool push(const PlantState& s);
  // Blocks until every state pushed so far has been cast and its frame delivered, or `limit`
  // passed (false).
  bool wait_idle(std::chrono::milliseconds limit);
  std::mutex& terrain_mutex() { return terrain_mutex_; }

 private:
  static constexpr std::size_t kCapacity = 512;
  static constexpr double kRefreshHalfWidth = 6.0;  // [m] square around the edge

  void run();
  void refresh(const PlantState& s);

  Runner& owner_;
  const Plant& plant_;
  sensors::Lidar lidar_;
  Terrain terrain_;
  sensors::LidarFrame frame_;
  std::mutex terrain_mutex_;
  std::mutex mutex_;
  std::condition_variable cv_;
  std::condition_variable idle_cv_;  // signalled when the ring is empty and no state is in hand
  std::vector<PlantState> ring_;
  std::size_t head_ = 0;
  std::size_t count_ = 0;
  bool busy_ = false;  // a state taken from the ring is being cast
  bool stop_ = false;
  std::thread thread_;
};

}  // namespace dozer::sim
