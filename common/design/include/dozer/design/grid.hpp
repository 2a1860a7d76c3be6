// A design surface rasterised for the 5 ms control loop: a regular grid of nodes in the
// worksite frame I, each with the design elevation z [m] and its gradient (∂z/∂x, ∂z/∂y) [1],
// NaN where no face of the TIN covers the node. Built once off the loop (build(): allocates),
// then read by the loop with at() — bilinear in z and in the gradient, no allocation, no lock,
// no exception.
//
// Accuracy: on a face the TIN is a plane and bilinear interpolation of its node values is exact;
// in a cell a crease (two faces with gradients differing by Δg) crosses, the bilinear value
// differs from the TIN by at most Δg·resolution/4 — above it in a valley (safe for "never cut
// below"), below it on a ridge (docs/design.md "Tolerances"). A point is inside the design only
// when all four nodes of its cell are: the design's edge recedes by at most one cell.
// Where faces overlap (a folded TIN) the highest wins (the conservative choice for a floor).
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "dozer/design/tin.hpp"

namespace dozer::design {

struct GridParams {
  double resolution = 0.25;          // [m] node spacing
  std::size_t max_nodes = 4u << 20;  // build() refuses a larger grid (12 bytes a node)
};

// The design at a point (at()).
struct DesignSample {
  bool valid = false;  // inside the design (all four nodes of the cell are)
  double z = 0.0;      // [m] elevation in I
  double dz_dx = 0.0;  // [1] gradient in I
  double dz_dy = 0.0;
};

class DesignGrid {
 public:
  DesignGrid() = default;
  // Rasterises `tin` (validate() first) over its plan bounding box. Throws
  // std::invalid_argument when the grid would exceed params.max_nodes (naming the size) or the
  // resolution is not finite and > 0. `id` identifies the design (content_id()); `name` is kept
  // for status and logs. Faces that are vertical or degenerate in plan are skipped (counted).
  void build(const Tin& tin, const GridParams& params, std::uint64_t id);
  void clear();  // no design

  // Real-time safe. Outside the grid, or in a cell with a node outside the TIN: valid = false.
  DesignSample at(double x, double y) const noexcept;

  bool empty() const { return nx_ == 0; }
  std::uint64_t id() const { return id_; }
  const std::string& name() const { return name_; }
  double resolution() const { return res_; }
  double x0() const { return x0_; }  // [m] node (0, 0) in I
  double y0() const { return y0_; }
  int nx() const { return nx_; }
  int ny() const { return ny_; }
  std::size_t nodes_inside() const { return inside_; }
  std::size_t faces_skipped() const { return skipped_; }
  // Node elevation [m] (NaN outside), for tests and figures.
  float z_node(int i, int j) const { return z_[index(i, j)]; }

 private:
  std::size_t index(int i, int j) const {
    return static_cast<std::size_t>(j) * static_cast<std::size_t>(nx_) + static_cast<std::size_t>(i);
  }
  std::uint64_t id_ = 0;
  std::string name_;
  double x0_ = 0.0, y0_ = 0.0, res_ = 1.0, inv_res_ = 1.0;
  int nx_ = 0, ny_ = 0;
  std::vector<float> z_, gx_, gy_;  // row-major, j (north) rows of i (east)
  std::size_t inside_ = 0, skipped_ = 0;
};

}  // namespace dozer::design
