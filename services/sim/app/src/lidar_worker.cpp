#include "lidar_worker.hpp"

namespace dozer::sim {

Runner::LidarWorker::LidarWorker(Runner& owner,
                                 const sensors::LidarParams& params,
                                 const MachineParams& machine,
                                 std::uint64_t seed,
                                 const Plant& plant)
    : owner_(owner),
      plant_(plant),
      lidar_(params,
             machine,
             sensors::make_rng(seed, static_cast<std::uint64_t>(sensors::Stream::kLidar))),
      terrain_(plant.terrain()),
      ring_(kCapacity) {
  lidar_.set_objects(plant.scenario().objects);
  thread_ = std::thread([this] { run(); });
}

Runner::LidarWorker::~LidarWorker() {
  {
    std::lock_guard<std::mutex> lk(mutex_);
    stop_ = true;
  }
  cv_.notify_one();
  thread_.join();
}

bool Runner::LidarWorker::push(const PlantState& s) {
  {
    std::lock_guard<std::mutex> lk(mutex_);
    if (count_ == kCapacity) return false;
    ring_[(head_ + count_) % kCapacity] = s;
    ++count_;
  }
  cv_.notify_one();
  return true;
}

bool Runner::LidarWorker::wait_idle(std::chrono::milliseconds limit) {
  std::unique_lock<std::mutex> lk(mutex_);
  return idle_cv_.wait_for(lk, limit, [this] { return stop_ || (count_ == 0 && !busy_); });
}

void Runner::LidarWorker::run() {
  PlantState s;
  for (;;) {
    {
      std::unique_lock<std::mutex> lk(mutex_);
      busy_ = false;
      if (count_ == 0) idle_cv_.notify_all();
      cv_.wait(lk, [this] { return stop_ || count_ > 0; });
      if (stop_) {
        idle_cv_.notify_all();
        return;
      }
      s = ring_[head_];
      head_ = (head_ + 1) % kCapacity;
      --count_;
      busy_ = true;
    }
    if (lidar_.step(s, terrain_, frame_)) {
      owner_.deliver_lidar(frame_);
      refresh(s);
    }
  }
}

void Runner::LidarWorker::refresh(const PlantState& s) {
  std::lock_guard<std::mutex> lk(terrain_mutex_);
  const Terrain& src = plant_.terrain();
  if (src.origin() != terrain_.origin()) {  // the worksite window moved: copy it all
    terrain_ = src;
    return;
  }
  const double x = s.p_IE_I.x();
  const double y = s.p_IE_I.y();
  const NodeIndex lo = src.nearest(x - kRefreshHalfWidth, y - kRefreshHalfWidth);
  const NodeIndex hi = src.nearest(x + kRefreshHalfWidth, y + kRefreshHalfWidth);
  for (int iy = lo.iy; iy <= hi.iy; ++iy) {
    for (int ix = lo.ix; ix <= hi.ix; ++ix) {
      const NodeIndex n{ix, iy};
      const double z = src.surface_at(n);
      if (z != terrain_.surface_at(n)) terrain_.set_node(n, z, src.frozen_at(n));
    }
  }
  terrain_.refresh_block_bounds();  // lowered cells: keep ray casting fast over the cut
}

}  // namespace dozer::sim
