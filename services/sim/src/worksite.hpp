// Private to sim_plant: the worksite window of the plant's terrain (terrain.window > 0) and the
// procedural ground it is generated from (docs/simulator.md §1 "Worksite window").
#pragma once

#include "dozer/sim/plant.hpp"

#include <bitset>
#include <cstdint>
#include <unordered_map>

namespace dozer::sim {

// The square window of terrain.window [m] around the scenario's start, from the procedural
// ground (worksite_node).
Terrain build_window_terrain(const Scenario& s, std::uint64_t seed);

// Node (wx, wy) of the worksite lattice, at (x_min + wx·h, y_min + wy·h) in I, as the scenario
// makes it (profile, frozen depth, hashed roughness; beyond the extent its edge continues).
Terrain::NodeValues worksite_node(const TerrainSpec& t, std::uint64_t seed, long wx, long wy);

struct Plant::Worksite {
  static constexpr int kGroup = Terrain::kBlock;  // nodes of a saved group along x and y
  struct Group {
    Terrain::NodeValues v[kGroup * kGroup];
    std::bitset<kGroup * kGroup> held;
  };
  std::uint64_t seed = 0;
  long ox = 0, oy = 0;  // worksite lattice index of window node (0, 0)
  std::unordered_map<std::uint64_t, Group> saved;  // changed nodes outside the window
  std::size_t held = 0;                            // nodes held in `saved`
  double bank_out = 0.0;   // Σ bank height [m] of nodes that left − of nodes that came in
  double moved_out = 0.0;  // Σ max(0, initial − current) bank height [m] of the nodes outside
  std::uint64_t moves = 0;
};

}  // namespace dozer::sim
