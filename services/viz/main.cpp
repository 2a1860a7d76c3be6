// dozer-viz: a non-real-time bridge from dozer's topics to the standard types the ecosystem's
// viewers draw (docs/visualization.md): rt/tf (REP-105 frames), rt/dozer/viz/path
// (nav_msgs/Path), rt/dozer/viz/elevation (foxglove_msgs/Grid), rt/dozer/viz/blade
// (geometry_msgs/PolygonStamped), rt/diagnostics (diagnostic_msgs/DiagnosticArray). It only reads
// dozer's topics; nothing it writes is read by dozer-mapping or dozer-control. One bridge thread
// (tf_rate) takes every sample and writes; the shell's wait-set only publishes Health.
#include <spdlog/spdlog.h>

#include <atomic>
#include <chrono>
#include <thread>
#include <map>

#include "dozer/dds/endpoint.hpp"
#include "dozer/dds/time.hpp"
#include "dozer/service/machine.hpp"
#include "dozer/service/shell.hpp"
#include "dozer/viz/config.hpp"
#include "dozer/viz/convert.hpp"
#include "diagnostic_msgs/msg/DiagnosticArrayPubSubTypes.h"
#include "dozer_msgs/msg/HealthPubSubTypes.h"
#include "dozer_msgs/msg/MapTilePubSubTypes.h"
#include "dozer_msgs/msg/NominalPathPubSubTypes.h"
#include "dozer_msgs/msg/VehicleStatePubSubTypes.h"
#include "foxglove_msgs/msg/GridPubSubTypes.h"
#include "geometry_msgs/msg/PolygonStampedPubSubTypes.h"
#include "nav_msgs/msg/PathPubSubTypes.h"
#include "tf2_msgs/msg/TFMessagePubSubTypes.h"

namespace {

namespace msg = dozer_msgs::msg;
using Clock = std::chrono::steady_clock;
using dozer::viz::VizConfig;

class VizApp {
 public:
  explicit VizApp(dozer::service::Context<VizConfig>& ctx)
      : cfg_(ctx.config),
        health_(ctx.health),
        state_reader_(ctx.participant, "rt/dozer/state/vehicle", "vehicle_state"),
        path_reader_(ctx.participant, "rt/dozer/reference/nominal_path", "nominal_path"),
        tile_reader_(ctx.participant, "rt/dozer/map/tiles", "map_tiles"),
        health_reader_(ctx.participant, "rt/dozer/health", "health"),
        tf_(ctx.participant, "rt/tf", "viz"),
        path_(ctx.participant, "rt/dozer/viz/path", "viz"),
        grid_(ctx.participant, "rt/dozer/viz/elevation", "viz"),
        blade_(ctx.participant, "rt/dozer/viz/blade", "viz"),
        diagnostics_(ctx.participant, "rt/diagnostics", "viz") {
    const auto m = dozer::service::load_machine(cfg_.machine, cfg_.machine_override, ctx.config_path);
    X_VS_ = m.mounts.lidar.X_VS();
    frames_.lidar = cfg_.viz.lidar_frame;  // so a viewer places the clouds by TF
    blade_width_ = m.blade.width;
    blade_height_ = m.blade.height;
    // Its own thread at tf_rate (the shell's wait-set keeps its own tick for Health); Health's
    // counters are set on the shell's thread when the bridge triggers health_guard_.
    ctx.loop.add(health_guard_, [this] { on_health(); });
    const auto tick = std::chrono::microseconds(static_cast<std::int64_t>(1e6 / cfg_.viz.tf_rate));
    thread_ = std::thread([this, tick, &sup = ctx.supervisor] {
      sup.guard("viz thread", [this, tick] {
        auto next = Clock::now();
        while (!stop_.load()) {
          on_tick();
          next += tick;
          std::this_thread::sleep_until(next);
        }
      });
    });
    spdlog::info("viz: rt/tf at {} Hz, elevation grid ±{} m every {} s, diagnostics every {} s",
                 cfg_.viz.tf_rate, cfg_.viz.grid_half_size, cfg_.viz.grid_period,
                 cfg_.viz.diagnostics_period);
  }

  ~VizApp() {
    stop_ = true;
    if (thread_.joinable()) thread_.join();
  }

 private:
  void on_health() {
    health_guard_.set_trigger_value(false);
    health_.set_counter("tiles_mirrored", tiles_mirrored_.load());
    health_.set_counter("tiles_rejected", tiles_rejected_.load());
    health_.set_counter("services_seen", services_seen_.load());
  }

  void on_tick() {
    const auto now = Clock::now();
    msg::VehicleState s;
    bool new_state = false;
    while (state_reader_.take(s)) {
      state_ = s;
      new_state = true;
    }
    if (new_state) {
      if (dozer::viz::to_tf(state_, X_VS_, frames_, tf_msg_)) tf_.write(tf_msg_);
      if (dozer::viz::to_blade(state_, blade_width_, blade_height_, frames_, blade_msg_)) blade_.write(blade_msg_);
      have_state_ = true;
    }
    msg::NominalPath p;
    while (path_reader_.take(p)) {
      if (dozer::viz::to_path(p, cfg_.viz.path_step, frames_, path_msg_) || !p.valid()) path_.write(path_msg_);
    }
    msg::MapTile t;
    while (tile_reader_.take(t)) mirror_.on_tile(t);
    msg::Health h;
    while (health_reader_.take(h)) {
      services_[h.service().to_string() + "@" + h.host().to_string()] = {h, dozer::dds::now_ns()};
    }
    if (have_state_ && now - last_grid_ >= std::chrono::duration<double>(cfg_.viz.grid_period)) {
      last_grid_ = now;
      if (mirror_.to_grid(state_.pose_IV().position().x(), state_.pose_IV().position().y(),
                          cfg_.viz.grid_half_size, dozer::dds::now_ns(), frames_, grid_msg_)) {
        grid_.write(grid_msg_);
      }
    }
    if (now - last_diag_ >= std::chrono::duration<double>(cfg_.viz.diagnostics_period)) {
      last_diag_ = now;
      std::vector<msg::Health> hs;
      std::vector<std::int64_t> at;
      for (const auto& [key, e] : services_) {
        hs.push_back(e.first);
        at.push_back(e.second);
      }
      dozer::viz::to_diagnostics(hs, at, dozer::dds::now_ns(),
                                 static_cast<std::int64_t>(cfg_.viz.stale_after * 1e9), frames_, diag_msg_);
      diagnostics_.write(diag_msg_);
      tiles_mirrored_ = static_cast<std::int64_t>(mirror_.tiles());
      tiles_rejected_ = static_cast<std::int64_t>(mirror_.rejected());
      services_seen_ = static_cast<std::int64_t>(services_.size());
      health_guard_.set_trigger_value(true);
    }
  }

  VizConfig cfg_;
  dozer::service::HealthPublisher& health_;
  dozer::viz::Frames frames_;
  Eigen::Isometry3d X_VS_ = Eigen::Isometry3d::Identity();
  double blade_width_ = 0.0, blade_height_ = 0.0;
  dozer::dds::Reader<msg::VehicleStatePubSubType> state_reader_;
  dozer::dds::Reader<msg::NominalPathPubSubType> path_reader_;
  dozer::dds::Reader<msg::MapTilePubSubType> tile_reader_;
  dozer::dds::Reader<msg::HealthPubSubType> health_reader_;
  dozer::dds::Writer<tf2_msgs::msg::TFMessagePubSubType> tf_;
  dozer::dds::Writer<nav_msgs::msg::PathPubSubType> path_;
  dozer::dds::Writer<foxglove_msgs::msg::GridPubSubType> grid_;
  dozer::dds::Writer<geometry_msgs::msg::PolygonStampedPubSubType> blade_;
  dozer::dds::Writer<diagnostic_msgs::msg::DiagnosticArrayPubSubType> diagnostics_;
  dozer::viz::ElevationMirror mirror_;
  msg::VehicleState state_;
  bool have_state_ = false;
  std::map<std::string, std::pair<msg::Health, std::int64_t>> services_;
  tf2_msgs::msg::TFMessage tf_msg_;
  nav_msgs::msg::Path path_msg_;
  foxglove_msgs::msg::Grid grid_msg_;
  geometry_msgs::msg::PolygonStamped blade_msg_;
  diagnostic_msgs::msg::DiagnosticArray diag_msg_;
  Clock::time_point last_grid_{}, last_diag_{};
  eprosima::fastdds::dds::GuardCondition health_guard_;
  std::atomic<std::int64_t> tiles_mirrored_{0}, tiles_rejected_{0}, services_seen_{0};
  std::atomic<bool> stop_{false};
  std::thread thread_;  // last: started after every member above exists
};

}  // namespace

int main(int argc, char** argv) {
  const dozer::service::Spec spec{"dozer-viz", "config/viz.yaml",
                                  "dozer-viz: dozer's topics as standard ROS 2 / Foxglove types"};
  return dozer::service::run<VizConfig>(
      argc, argv, spec,
      [](dozer::service::Context<VizConfig>& ctx) -> std::shared_ptr<void> {
        return std::make_shared<VizApp>(ctx);
      });
}
