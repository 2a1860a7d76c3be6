// Hands rasterised designs (grid.hpp) from one non-real-time producer thread to the real-time
// control loop: no lock, and nothing on the loop's side allocates or waits.
//
//   producer (dozer-control's wait-set thread):   DesignGrid* g = x.writable();
//                                                 g->build(tin, params, id);  // allocates
//                                                 x.publish(g, t);            // or x.confirm(t)
//   consumer (the 5 ms loop, every cycle):        DesignExchange::View v = x.acquire();
//
// Three grids: the one published, the one the loop holds, and one to write. writable() returns a
// grid that is neither, so the producer never writes what the loop reads; the loop marks the grid
// it takes (a hazard pointer: set, then re-check that it is still the published one), so a grid
// is only rewritten after the loop has moved on to a newer one. The grid the loop holds stays
// valid until its next acquire(). Times are the producer's to define (dozer-control: the loop's
// monotonic clock [s]).
#pragma once

#include <array>
#include <atomic>
#include <cstdint>
#include <memory>

#include "dozer/design/grid.hpp"
#include "dozer/time/never.hpp"

namespace dozer::design {

class DesignExchange {
 public:
  DesignExchange();
  ~DesignExchange();
  DesignExchange(const DesignExchange&) = delete;
  DesignExchange& operator=(const DesignExchange&) = delete;

  // Producer. A grid to fill that the loop neither holds nor may take next.
  DesignGrid* writable();
  // Makes `g` (from writable(), or nullptr: no design) the design; `t_confirmed` [s] is when
  // its source last confirmed it.
  void publish(DesignGrid* g, double t_confirmed);
  // The published design was confirmed again at `t` [s] (a re-publication of the same design).
  void confirm(double t) { confirmed_.store(t, std::memory_order_release); }
  // The published grid (producer side; nullptr: none).
  const DesignGrid* published() const { return published_.load(std::memory_order_acquire); }

  // Consumer (real-time safe: no allocation, lock or exception).
  struct View {
    const DesignGrid* grid = nullptr;  // nullptr: no design
    double t_confirmed = kNever;       // [s]
  };
  View acquire() noexcept;

 private:
  std::array<std::unique_ptr<DesignGrid>, 3> slots_;
  std::atomic<DesignGrid*> published_{nullptr};
  std::atomic<DesignGrid*> in_use_{nullptr};
  std::atomic<double> confirmed_{kNever};
};

}  // namespace dozer::design
