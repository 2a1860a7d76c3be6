#include "dozer/control_rt/design_intake.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <stdexcept>

#include "dozer/design/msg.hpp"
#include "dozer/dds/time.hpp"

namespace dozer::control_rt {

void read(const config::Node& n, DesignCheckParams& p) {
  const auto pos = config::Check{[](double v) { return std::isfinite(v) && v > 0.0; }, "must be finite and > 0"};
  n.get("max_future_stamp", p.max_future_stamp, pos);
  n.get("max_age", p.max_age, pos);
  n.get("max_abs_xy", p.max_abs_xy, pos);
  n.get("max_abs_z", p.max_abs_z, pos);
  n.get("resolution", p.resolution, config::Range{0.02, 10.0});
  n.get("max_nodes", p.max_nodes, config::Range{4, 1e9});
}

const char* to_string(DesignReject r) {
  switch (r) {
    case DesignReject::kNone:
      return "accepted";
    case DesignReject::kWriter:
      return "writer";
    case DesignReject::kStamp:
      return "stamp";
    case DesignReject::kShape:
      return "shape";
    case DesignReject::kValues:
      return "values";
    case DesignReject::kSize:
      return "size";
  }
  return "?";
}

DesignIntake::DesignIntake(const DesignCheckParams& p, design::DesignExchange& exchange)
    : p_(p), exchange_(exchange) {}

void DesignIntake::count(DesignReject r) {
  DesignIntakeCounters& c = counters_;
  if (r == DesignReject::kNone) return;
  ++c.designs_rejected;
  switch (r) {
    case DesignReject::kWriter:
      ++c.designs_rejected_writer;
      break;
    case DesignReject::kStamp:
      ++c.designs_rejected_stamp;
      break;
    case DesignReject::kShape:
      ++c.designs_rejected_shape;
      break;
    case DesignReject::kValues:
      ++c.designs_rejected_values;
      break;
    case DesignReject::kSize:
      ++c.designs_rejected_size;
      break;
    case DesignReject::kNone:
      break;
  }
}

DesignVerdict DesignIntake::check(const dozer_msgs::msg::DesignSurface& m, std::int64_t now_ns,
                                  bool from_mapping) const {
  char b[200];
  if (!from_mapping) return {DesignReject::kWriter, "not from the mapping participant"};
  const double age = static_cast<double>(now_ns - dds::to_ns(m.header().stamp())) * 1e-9;
  if (age > p_.max_age || -age > p_.max_future_stamp) {
    std::snprintf(b, sizeof b, "stamped %.3f s %s (limits %g s old, %g s ahead)", std::abs(age),
                  age > 0 ? "ago" : "ahead", p_.max_age, p_.max_future_stamp);
    return {DesignReject::kStamp, b};
  }
  const std::size_t nv = m.vertices().size();
  for (std::size_t f = 0; f < m.faces().size(); ++f) {
    const auto& t = m.faces()[f];
    if (t.a() >= nv || t.b() >= nv || t.c() >= nv || t.a() == t.b() || t.b() == t.c() || t.a() == t.c()) {
      std::snprintf(b, sizeof b, "face %zu = (%u %u %u) with %zu vertices", f, t.a(), t.b(), t.c(), nv);
      return {DesignReject::kShape, b};
    }
  }
  const auto& o = m.origin();
  if (!(std::isfinite(o.x()) && std::isfinite(o.y()) && std::isfinite(o.z()))) {
    return {DesignReject::kValues, "origin not finite"};
  }
  for (std::size_t i = 0; i < nv; ++i) {
    const auto& v = m.vertices()[i];
    const double x = o.x() + static_cast<double>(v.x()), y = o.y() + static_cast<double>(v.y()),
                 z = o.z() + static_cast<double>(v.z());
    if (!(std::abs(x) <= p_.max_abs_xy && std::abs(y) <= p_.max_abs_xy && std::abs(z) <= p_.max_abs_z)) {
      std::snprintf(b, sizeof b, "vertex %zu = (%g, %g, %g) outside |x|,|y| <= %g, |z| <= %g m", i, x, y, z,
                    p_.max_abs_xy, p_.max_abs_z);
      return {DesignReject::kValues, b};
    }
  }
  return {};
}

DesignVerdict DesignIntake::on_design(const dozer_msgs::msg::DesignSurface& m,
                                      std::int64_t now_ns,
                                      double t_loop,
                                      bool from_mapping) {
  ++counters_.designs;
  DesignVerdict v = check(m, now_ns, from_mapping);
  if (v) {
    const design::DesignGrid* cur = exchange_.published();
    if (m.faces().empty()) {
      if (cur != nullptr) ++counters_.design_changes;
      exchange_.publish(nullptr, t_loop);
    } else if (cur != nullptr && cur->id() == m.design_id()) {
      exchange_.confirm(t_loop);
    } else {
      design::from_msg(m, tin_);
      design::DesignGrid* g = exchange_.writable();
      const auto t0 = std::chrono::steady_clock::now();
      try {
        g->build(tin_, {p_.resolution, p_.max_nodes}, m.design_id());
        counters_.build_ms =
            std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
        exchange_.publish(g, t_loop);
        ++counters_.design_changes;
      } catch (const std::invalid_argument& e) {
        g->clear();
        v = {DesignReject::kSize, e.what()};
      }
    }
  }
  count(v.reason);
  return v;
}

}  // namespace dozer::control_rt
