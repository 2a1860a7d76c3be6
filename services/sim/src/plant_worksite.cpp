// The plant on a worksite larger than one grid: the terrain window that follows the machine
// (terrain.window > 0) and the operator who drives a route (scenario `route:`).
// docs/simulator.md §1 "Worksite window", §8 "Route".
#include "dozer/sim/route.hpp"
#include "worksite.hpp"

#include <algorithm>
#include <cmath>

namespace dozer::sim {
namespace {

constexpr double kPi = 3.141592653589793;

std::uint64_t splitmix(std::uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}

// N(0, 1) of lattice point (i, j): Box–Muller on two hashes of (seed, i, j).
double lattice_normal(std::uint64_t seed, long i, long j) {
  const std::uint64_t h = splitmix(seed ^ splitmix(static_cast<std::uint64_t>(i) * 0x100000001B3ull ^
                                                   splitmix(static_cast<std::uint64_t>(j))));
  const std::uint64_t g = splitmix(h);
  constexpr double kScale = 1.0 / 9007199254740992.0;  // 2^-53
  const double u1 = (static_cast<double>(h >> 11) + 1.0) * kScale;
  const double u2 = static_cast<double>(g >> 11) * kScale;
  return std::sqrt(-2.0 * std::log(u1)) * std::cos(2.0 * kPi * u2);
}

long floor_div(long a, long b) { return a >= 0 ? a / b : -((-a + b - 1) / b); }

// Window side in nodes: whole blocks plus the closing node.
int window_nodes(const TerrainSpec& t) {
  const int k = Terrain::kBlock;
  const auto cells = static_cast<int>(std::ceil(t.window / t.cell_size / k)) * k;
  return cells + 1;
}

// Lattice index of the window's node (0, 0) that centres it on the contact centre (x, y), a
// multiple of kBlock.
long window_origin(double x, double lo, double h, int n) {
  const long centre = std::lround((x - lo) / h);
  return floor_div(centre - (n - 1) / 2 + Terrain::kBlock / 2, Terrain::kBlock) * Terrain::kBlock;
}

double bank(const Terrain::NodeValues& v, double swell) {
  return (v.surface - v.frozen - v.loose) + v.loose / swell;
}

Terrain::NodeValues values(const Terrain& t, NodeIndex n) {
  return {t.surface_at(n), t.frozen_at(n), t.loose_at(n)};
}

bool same(const Terrain::NodeValues& a, const Terrain::NodeValues& b) {
  return a.surface == b.surface && a.frozen == b.frozen && a.loose == b.loose;
}

std::uint64_t group_key(long gx, long gy) {
  return (static_cast<std::uint64_t>(static_cast<std::uint32_t>(gx)) << 32) |
         static_cast<std::uint32_t>(gy);
}

}  // namespace

Terrain::NodeValues worksite_node(const TerrainSpec& t, std::uint64_t seed, long wx, long wy) {
  const double x = std::clamp(t.x_min + static_cast<double>(wx) * t.cell_size, t.x_min, t.x_max);
  const double y = std::clamp(t.y_min + static_cast<double>(wy) * t.cell_size, t.y_min, t.y_max);
  const double z_smooth = profile_height(t, x);
  Terrain::NodeValues v;
  v.frozen = z_smooth - frozen_depth_at(t, x);
  v.surface = z_smooth;
  if (t.roughness > 0.0) {
    // Bilinear between N(0, roughness²) values on a lattice of roughness_length from (x_min,
    // y_min), each a hash of its lattice point: the same ground wherever the window is.
    const double fx = (x - t.x_min) / t.roughness_length;
    const double fy = (y - t.y_min) / t.roughness_length;
    const auto i = static_cast<long>(std::floor(fx));
    const auto j = static_cast<long>(std::floor(fy));
    const double ax = fx - static_cast<double>(i);
    const double ay = fy - static_cast<double>(j);
    const double n00 = lattice_normal(seed, i, j), n10 = lattice_normal(seed, i + 1, j);
    const double n01 = lattice_normal(seed, i, j + 1), n11 = lattice_normal(seed, i + 1, j + 1);
    v.surface += t.roughness * ((n00 * (1 - ax) + n10 * ax) * (1 - ay) +
                                (n01 * (1 - ax) + n11 * ax) * ay);
  }
  v.frozen = std::min(v.frozen, v.surface);
  return v;
}

Terrain build_window_terrain(const Scenario& s, std::uint64_t seed) {
  const TerrainSpec& t = s.terrain;
  const int n = window_nodes(t);
  const long ox = window_origin(s.start_I.x(), t.x_min, t.cell_size, n);
  const long oy = window_origin(s.start_I.y(), t.y_min, t.cell_size, n);
  Terrain terrain({t.x_min + static_cast<double>(ox) * t.cell_size,
                   t.y_min + static_cast<double>(oy) * t.cell_size},
                  t.cell_size, n, n, 0.0);
  for (int iy = 0; iy < n; ++iy) {
    for (int ix = 0; ix < n; ++ix) {
      const Terrain::NodeValues v = worksite_node(t, seed, ox + ix, oy + iy);
      terrain.set_node({ix, iy}, v.surface, v.frozen);
    }
  }
  terrain.refresh_block_bounds();
  return terrain;
}

void Plant::init_worksite(std::uint64_t seed) {
  const TerrainSpec& t = scenario_.terrain;
  if (t.window > 0.0) {
    worksite_ = std::make_unique<Worksite>();
    worksite_->seed = seed;
    worksite_->ox = std::lround((terrain_.origin().x() - t.x_min) / t.cell_size);
    worksite_->oy = std::lround((terrain_.origin().y() - t.y_min) / t.cell_size);
  }
  if (scenario_.route.passes > 0) {
    route_ = std::make_unique<RouteFollower>(scenario_.route, scenario_.start_I.head<2>(),
                                             scenario_.start_yaw, scenario_.driver.initial_beta);
    state_.operator_engage = false;
  }
}

std::uint64_t Plant::terrain_moves() const { return worksite_ ? worksite_->moves : 0; }
std::size_t Plant::nodes_held_outside() const { return worksite_ ? worksite_->held : 0; }
std::size_t Plant::worksite_bytes() const {
  if (!worksite_) return 0;
  return worksite_->saved.size() * (sizeof(Worksite::Group) + 2 * sizeof(void*) + 8);
}
double Plant::outside_bank_volume() const {
  return worksite_ ? worksite_->bank_out * terrain_.cell_area() : 0.0;
}
double Plant::outside_moved_volume() const {
  return worksite_ ? worksite_->moved_out * terrain_.cell_area() : 0.0;
}

// Keeps the contact centre within window/8 of the window's centre: moves the window by whole
// blocks onto it. The nodes that leave are kept if they differ from the initial ground (a cut,
// a windrow), the nodes that come in are those kept or the procedural ground, so driving back
// finds the worksite as it was left. Volume sums carry the nodes outside (total_bank_volume
// stays conserved across a move).
void Plant::move_window() {
  Worksite& w = *worksite_;
  const TerrainSpec& t = scenario_.terrain;
  const double h = t.cell_size;
  const int n = terrain_.nx();
  const Eigen::Vector2d centre = terrain_.origin() + 0.5 * h * Eigen::Vector2d(n - 1, n - 1);
  const double limit = t.window / 8.0;
  if (std::abs(x_ - centre.x()) <= limit && std::abs(y_ - centre.y()) <= limit) return;
  const long dx = window_origin(x_, t.x_min, h, n) - w.ox;
  const long dy = window_origin(y_, t.y_min, h, n) - w.oy;
  if (dx == 0 && dy == 0) return;
  const double swell = scenario_.soil.swell;
  constexpr int G = Worksite::kGroup;
  auto slot = [&](long wx, long wy, bool create) -> std::pair<Worksite::Group*, int> {
    const std::uint64_t key = group_key(floor_div(wx, G), floor_div(wy, G));
    const int bit = static_cast<int>((wy - floor_div(wy, G) * G) * G + (wx - floor_div(wx, G) * G));
    auto it = w.saved.find(key);
    if (it == w.saved.end()) {
      if (!create) return {nullptr, bit};
      it = w.saved.emplace(key, Worksite::Group{}).first;
    }
    return {&it->second, bit};
  };
  // Leaving nodes: kept when changed, counted outside.
  for (int iy = 0; iy < n; ++iy) {
    for (int ix = 0; ix < n; ++ix) {
      const bool stays = ix - dx >= 0 && ix - dx < n && iy - dy >= 0 && iy - dy < n;
      if (stays) continue;
      const NodeIndex nd{ix, iy};
      const Terrain::NodeValues cur = values(terrain_, nd);
      const Terrain::NodeValues ini = values(initial_terrain_, nd);
      w.bank_out += bank(cur, swell);
      w.moved_out += std::max(0.0, bank(ini, swell) - bank(cur, swell));
      if (same(cur, ini)) continue;
      auto [g, bit] = slot(w.ox + ix, w.oy + iy, true);
      if (!g->held.test(static_cast<std::size_t>(bit))) ++w.held;
      g->v[bit] = cur;
      g->held.set(static_cast<std::size_t>(bit));
    }
  }
  const long nox = w.ox + dx, noy = w.oy + dy;
  const std::uint64_t seed = w.seed;
  initial_terrain_.shift(static_cast<int>(dx), static_cast<int>(dy), [&](NodeIndex nd) {
    return worksite_node(t, seed, nox + nd.ix, noy + nd.iy);
  });
  terrain_.shift(static_cast<int>(dx), static_cast<int>(dy), [&](NodeIndex nd) {
    const long wx = nox + nd.ix, wy = noy + nd.iy;
    const Terrain::NodeValues ini = values(initial_terrain_, nd);
    Terrain::NodeValues v = ini;
    auto [g, bit] = slot(wx, wy, false);
    if (g != nullptr && g->held.test(static_cast<std::size_t>(bit))) {
      v = g->v[bit];
      g->held.reset(static_cast<std::size_t>(bit));
      --w.held;
      if (g->held.none()) w.saved.erase(group_key(floor_div(wx, G), floor_div(wy, G)));
    }
    w.bank_out -= bank(v, swell);
    w.moved_out -= std::max(0.0, bank(ini, swell) - bank(v, swell));
    return v;
  });
  w.ox = nox;
  w.oy = noy;
  ++w.moves;
  changed_ = NodeBox{};
}

// The route's operator: steering by pure pursuit, engage in the work sections, and outside them
// the blade held at the route's target by the operator's own lever on the valve (manual
// hydraulics take precedence over the controller's neutral command while AUTO is off). At the end
// of each pass: stop, leave the pile, lift the blade, back up, turn (as the multi-pass operator
// leaves its pile before backing up; driving on over it, the lifted blade dug into the ground
// behind the heap and the machine stalled).
void Plant::apply_route() {
  const OperatorScript& d = scenario_.driver;
  const RouteFollower::Command c =
      route_->update({x_, y_}, yaw_, d.speed, d.reverse_speed, machine_.track.gauge);
  route_done_ = c.done;
  engage_route_ = c.engage && !c.done;
  if (c.done) {
    track_cmd_ = {0.0, 0.0};
    return;
  }
  if (c.hold) {
    track_cmd_ = {0.0, 0.0};
    if (!standing()) return;
    if (c.leave_pile) {
      if (!route_pile_left_) {
        release_pile();
        route_pile_left_ = true;
      }
      if (operator_lever(c.beta_target)) return;  // still lifting
    }
    route_pile_left_ = false;
    route_->next_leg();
    return;
  }
  const double v = c.reverse ? -d.reverse_speed : d.speed;
  track_cmd_ = {v - 0.5 * c.track_speed_difference, v + 0.5 * c.track_speed_difference};
  if (!c.engage) operator_lever(c.beta_target);
}

}  // namespace dozer::sim
