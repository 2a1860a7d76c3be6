// itest_mapping_feeder: the simulator's plant (`gentle`) and lidar model in real time,
// publishing what dozer-mapping needs — rt/dozer/lidar/points (PointCloud2, 20 Hz) and
// rt/dozer/state/vehicle (the plant's true pose, 100 Hz) — over DDS from the loopback profile.
// Stands in for dozer-sim until that executable exists. Exits 0 after --seconds of plant time.
#include <chrono>
#include <cstdio>
#include <string>
#include <thread>

#include <CLI/CLI.hpp>

#include "dozer/dds/endpoint.hpp"
#include "dozer/dds/participant.hpp"
#include "dozer/dds/time.hpp"
#include "dozer/sim/plant.hpp"
#include "dozer/sim/sensors/lidar.hpp"
#include "dozer/sim/sensors/lidar_msg.hpp"
#include "dozer/sim/sim_config.hpp"
#include "dozer_msgs/msg/VehicleStatePubSubTypes.h"
#include "sensor_msgs/msg/PointCloud2PubSubTypes.h"

namespace {

void set_pose(geometry_msgs::msg::Pose& m, const Eigen::Vector3d& p, const Eigen::Quaterniond& q) {
  m.position().x(p.x());
  m.position().y(p.y());
  m.position().z(p.z());
  m.orientation().x(q.x());
  m.orientation().y(q.y());
  m.orientation().z(q.z());
  m.orientation().w(q.w());
}

}  // namespace

int main(int argc, char** argv) {
  double seconds = 10.0;
  int domain = 42;
  std::string scenario = "config/scenarios/gentle.yaml";
  CLI::App app{"publishes simulated lidar frames and vehicle states", "itest_mapping_feeder"};
  app.add_option("--seconds", seconds, "plant time to run [s]");
  app.add_option("--domain", domain, "DDS domain id");
  app.add_option("--scenario", scenario, "scenario file");
  CLI11_PARSE(app, argc, argv);

  namespace sim = dozer::sim;
  namespace dds = dozer::dds;
  const sim::ScenarioFile file = sim::load_scenario(scenario);
  const sim::MachineParams machine = sim::load_machine(file.machine);
  sim::Plant plant(machine, file.scenario, 2);
  sim::sensors::Lidar lidar(sim::sensors::LidarParams{}, machine, sim::sensors::make_rng(2, 11));
  sim::sensors::LidarFrame frame;

  dds::ParticipantOptions opts;
  opts.domain = domain;
  opts.name = "itest_mapping_feeder";
  dds::Participant participant(opts);
  dds::Writer<sensor_msgs::msg::PointCloud2PubSubType> lidar_writer(participant, "rt/dozer/lidar/points",
                                                                    "lidar_points");
  dds::Writer<dozer_msgs::msg::VehicleStatePubSubType> state_writer(participant, "rt/dozer/state/vehicle",
                                                                    "vehicle_state");
  sensor_msgs::msg::PointCloud2 cloud;
  dozer_msgs::msg::VehicleState state;
  const std::int64_t t0_ns = dds::now_ns();
  const auto wall0 = std::chrono::steady_clock::now();
  std::uint64_t frames = 0;
  std::uint64_t seq = 0;
  while (plant.state().t < seconds) {
    plant.step(0.01);
    const sim::PlantState& s = plant.state();
    const std::int64_t stamp = t0_ns + static_cast<std::int64_t>(s.t * 1e9);
    state.header().stamp(dds::to_msg(stamp));
    state.header().frame_id("I");
    state.seq(++seq);
    set_pose(state.pose_IV(), s.p_IV_I, s.q_IV);
    set_pose(state.pose_IE(), s.p_IE_I, s.q_IE);
    state.v_IV_I().x(s.v_IV_I.x());
    state.v_IV_I().y(s.v_IV_I.y());
    state.v_IV_I().z(s.v_IV_I.z());
    state.localization_status(dozer_msgs::msg::VehicleState_Constants::LOC_OK);
    state_writer.write(state);
    if (lidar.step(s, plant.terrain(), frame)) {
      sim::sensors::pack_point_cloud(frame, t0_ns + static_cast<std::int64_t>(frame.t0 * 1e9), {}, cloud);
      lidar_writer.write(cloud);
      ++frames;
    }
    std::this_thread::sleep_until(wall0 + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                              std::chrono::duration<double>(s.t)));
  }
  std::printf("feeder: %llu frames, %llu states in %.1f s\n", static_cast<unsigned long long>(frames),
              static_cast<unsigned long long>(seq), plant.state().t);
  return 0;
}
