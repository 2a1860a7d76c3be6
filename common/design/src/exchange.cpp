#include "dozer/design/exchange.hpp"

namespace dozer::design {

static_assert(std::atomic<double>::is_always_lock_free);
static_assert(std::atomic<DesignGrid*>::is_always_lock_free);

DesignExchange::DesignExchange() {
  for (auto& s : slots_) s = std::make_unique<DesignGrid>();
}

DesignExchange::~DesignExchange() = default;

DesignGrid* DesignExchange::writable() {
  const DesignGrid* pub = published_.load(std::memory_order_seq_cst);
  const DesignGrid* held = in_use_.load(std::memory_order_seq_cst);
  for (auto& s : slots_) {
    if (s.get() != pub && s.get() != held) return s.get();
  }
  return nullptr;  // unreachable with three slots: at most two are excluded
}

void DesignExchange::publish(DesignGrid* g, double t_confirmed) {
  confirmed_.store(t_confirmed, std::memory_order_release);
  published_.store(g, std::memory_order_seq_cst);
}

DesignExchange::View DesignExchange::acquire() noexcept {
  DesignGrid* g = published_.load(std::memory_order_seq_cst);
  for (;;) {
    in_use_.store(g, std::memory_order_seq_cst);
    DesignGrid* again = published_.load(std::memory_order_seq_cst);
    if (again == g) break;
    g = again;  // published meanwhile: take the newer one (the producer publishes rarely)
  }
  return {g, confirmed_.load(std::memory_order_acquire)};
}

}  // namespace dozer::design
