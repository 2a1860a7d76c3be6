// Runner::LidarThread — the lidar cast on a second thread while the plant steps, with the same
// frames as LidarMode::kInline, delivered in the same step() (LidarMode::kThreaded, the in-process
// mode). Private to sim_runner.
//
// Determinism: the thread owns the lidar (its own random stream, the one kInline uses) and a
// snapshot of the terrain. For each step the stepping thread hands over the plant state and the
// surface heights of the nodes the step may have changed (Plant::take_changed_nodes: the strip
// behind the blade), in a ring of preallocated slots; the thread applies them to its snapshot
// before it casts that step's beams, so every beam sees the heights of its own step exactly, as
// inline. Terrain::cast_ray's hit depends on the heights only, not on the state of the max-pyramid
// bounds (they only skip squares the ray passes above; the crossing is clipped by the cell's own
// heights; terrain_test RayCastDoesNotDependOnTheBoundsState), so the snapshot may refresh its
// bounds when it likes. A second Lidar on the stepping
// thread advances the schedule alone (Lidar::step_schedule) and says in which step a frame
// completes; that step waits for the thread (join before use) and hands the frame to the sink on
// the stepping thread. No allocation per step once the slots are sized (the changed box of one
// step is a few hundred nodes; a larger one grows its slot once).
#pragma once

#include <atomic>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <thread>
#include <vector>

#include "dozer/sim/runner.hpp"
#include "dozer/sim/sensors/lidar.hpp"

namespace dozer::sim {

class Runner::LidarThread {
 public:
  LidarThread(const sensors::LidarParams& params,
              const MachineParams& machine,
              std::uint64_t seed,
              const Plant& plant);
  ~LidarThread();  // stops and joins the thread
  LidarThread(const LidarThread&) = delete;
  LidarThread& operator=(const LidarThread&) = delete;

  // Stepping thread, after each plant step: hands over the state and the nodes `box` of `terrain`
  // (the plant's) changed. Returns true when this step completes a frame: then frame() after
  // join(). Blocks only when every slot is in use.
  bool push(const PlantState& s, const Plant::NodeBox& box, const Terrain& terrain);
  // Blocks until every pushed step has been cast; rethrows what the thread threw.
  void join();
  // After the plant's worksite window moved (Plant::terrain_moves): join(), then the snapshot
  // becomes a copy of `terrain`. Before the next push().
  void resync(const Terrain& terrain);
  // The frame completed by the last step push() returned true for (valid after join(), until the
  // next push()).
  const sensors::LidarFrame& frame() const { return frame_; }

 private:
  struct Slot {
    PlantState state;
    Plant::NodeBox box;
    std::vector<double> z;  // surface heights of the box, row by row
  };
  static constexpr std::size_t kSlots = 32;  // > the steps of one frame (joined every frame)
  static constexpr std::uint64_t kRefreshEvery = 10;  // [steps] bounds refresh of the snapshot

  void run();
  void apply(const Slot& slot);

  sensors::Lidar schedule_;  // stepping thread: the schedule alone
  sensors::Lidar lidar_;     // lidar thread: casts
  Terrain terrain_;          // lidar thread: the snapshot
  sensors::LidarFrame frame_;
  std::vector<Slot> slots_;
  std::atomic<std::uint64_t> pushed_{0};  // slots handed over (stepping thread writes)
  std::atomic<std::uint64_t> done_{0};    // slots cast (lidar thread writes)
  std::atomic<bool> stop_{false};
  std::exception_ptr error_;  // written by the lidar thread before its last done_ store
  std::thread thread_;
};

}  // namespace dozer::sim
