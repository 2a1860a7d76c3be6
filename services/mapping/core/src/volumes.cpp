#include "dozer/mapping/volumes.hpp"

#include <algorithm>
#include <climits>
#include <cmath>
#include <utility>
#include <vector>

namespace dozer::mapping {

std::string validate(const VolumeParams& p) {
  auto bad = [](const char* key, double v, const char* what) {
    return std::string(key) + " = " + std::to_string(v) + ": " + what;
  };
  if (!(p.swell >= 1.0 && p.swell <= 2.0)) return bad("swell", p.swell, "in [1, 2]");
  if (!(p.min_change >= 0.0 && p.min_change < 1.0)) return bad("min_change", p.min_change, "in [0, 1) m");
  if (!(p.approach >= 0.0)) return bad("approach", p.approach, ">= 0 m");
  if (!(p.swath_half_width > 0.0)) return bad("swath_half_width", p.swath_half_width, "> 0 m");
  if (!(p.window > 0.0 && p.window <= 200.0)) return bad("window", p.window, "in (0, 200] m");
  if (!(p.start_speed > 0.0)) return bad("start_speed", p.start_speed, "> 0 m/s");
  if (!(p.reverse_speed > 0.0)) return bad("reverse_speed", p.reverse_speed, "> 0 m/s");
  if (!(p.speed_tau > 0.0)) return bad("speed_tau", p.speed_tau, "> 0 s");
  if (!(p.repose_angle > 0.1 && p.repose_angle < 1.2)) return bad("repose_angle", p.repose_angle, "in (0.1, 1.2) rad");
  if (!(p.spike > 0.0)) return bad("spike", p.spike, "> 0 m");
  if (!(p.heap_back >= 0.0 && p.heap_back <= 5.0)) return bad("heap_back", p.heap_back, "in [0, 5] m");
  return {};
}

PassDetector::Event PassDetector::on_state(const VehicleSample& s) {
  if (!have_) {
    have_ = true;
    p_prev_ = s.p_IV_I;
    t_prev_ = s.t;
    return Event::kNone;
  }
  const double dt = s.t - t_prev_;
  if (!(dt > 0.0)) return Event::kNone;
  const Eigen::Vector3d x_V = s.q_IV * Eigen::Vector3d::UnitX();
  const double v = (s.p_IV_I - p_prev_).dot(x_V) / dt;
  const double a = 1.0 - std::exp(-dt / p_.speed_tau);
  v_ += (v - v_) * a;
  p_prev_ = s.p_IV_I;
  t_prev_ = s.t;
  if (v_ < -p_.reverse_speed) backed_ = true;
  if (v_ > p_.start_speed && (!in_pass_ || backed_)) {
    in_pass_ = true;
    backed_ = false;
    return Event::kPassStart;
  }
  return Event::kNone;
}

VolumeSurvey::VolumeSurvey(double resolution, const VolumeParams& p)
    : res_(resolution), p_(p), detector_(p) {}

std::optional<PassVolume> VolumeSurvey::on_state(const ElevationMap& map, const AsBuiltLayer& layer,
                                                 const VehicleSample& s) {
  if (!p_.enabled) return std::nullopt;
  last_ = s;
  std::optional<PassVolume> closed;
  if (detector_.on_state(s) == PassDetector::Event::kPassStart) {
    if (active_) closed = close(map, layer, s.t);
    active_ = true;
    t_start_ = s.t;
    const Eigen::Vector3d x_V = s.q_IV * Eigen::Vector3d::UnitX();
    heading_ = Eigen::Vector2d(x_V.x(), x_V.y());
    if (heading_.norm() > 1e-6) heading_.normalize();
    front_ = s;
    front_s_ = s.p_IE_I.head<2>().dot(heading_);
    ref_.clear();
    first_update_ = true;
    update(map, layer);
    first_update_ = false;
  } else if (active_) {
    const double sf = s.p_IE_I.head<2>().dot(heading_);
    if (sf > front_s_) {
      front_s_ = sf;
      front_ = s;
    }
  }
  return closed;
}

void VolumeSurvey::update(const ElevationMap& map, const AsBuiltLayer& layer) {
  if (!p_.enabled || !active_ || !last_ || !front_) return;
  // Relative to the front: the edge farthest along the pass so far (backing up does not move
  // it, so the cut behind it keeps its reference while the lidar looks at it).
  const Eigen::Vector2d e = front_->p_IE_I.head<2>();
  const Eigen::Vector2d left(-heading_.y(), heading_.x());
  const Eigen::Vector2d here = last_->p_IE_I.head<2>();
  const CellIndex a = index_of(here - Eigen::Vector2d::Constant(p_.window), res_);
  const CellIndex b = index_of(here + Eigen::Vector2d::Constant(p_.window), res_);
  for (std::int32_t iy = a.iy; iy <= b.iy; ++iy) {
    for (std::int32_t ix = a.ix; ix <= b.ix; ++ix) {
      const CellIndex c{ix, iy};
      auto it = ref_.find(key(c));
      if (it != ref_.end() && it->second.frozen) continue;
      const Eigen::Vector2d d = center_of(c, res_) - e;
      const bool near = d.dot(heading_) < p_.approach && std::abs(d.dot(left)) < p_.swath_half_width;
      const std::optional<float> z = height(map, layer, c);
      if (!z) continue;  // not seen yet: no reference yet
      if (it == ref_.end()) {
        // First seen with the edge (and its pile) already near: what it was before is unknown,
        // and its change is not counted (the pile's face is often the first return there).
        ref_.emplace(key(c), Ref{*z, near, !near || first_update_});
      } else {
        it->second.z = *z;
        it->second.frozen = near;
      }
    }
  }
}

PassVolume VolumeSurvey::close(const ElevationMap& map, const AsBuiltLayer& layer, double t) {
  PassVolume v;
  v.pass = pass_++;
  v.t_start = t_start_;
  v.t_end = t;
  const double area = res_ * res_;
  Eigen::Vector2d stop_e = Eigen::Vector2d::Zero();
  Eigen::Vector2d stop_fwd = heading_;
  if (front_) {
    stop_e = front_->p_IE_I.head<2>();
    const Eigen::Vector3d x = front_->q_IV * Eigen::Vector3d::UnitX();
    stop_fwd = Eigen::Vector2d(x.x(), x.y());
    if (stop_fwd.norm() > 1e-6) stop_fwd.normalize();
  }
  const Eigen::Vector2d stop_left(-stop_fwd.y(), stop_fwd.x());
  // Cells the lidar never saw before the edge came near (the scanner's 70 columns leave lines of
  // cells between their returns at 5–10 m; the pile shadows a strip ahead of it) take the mean
  // of the valid references within two cells (at least 3 of them): the ground before the pass
  // is smooth at that scale.
  auto is_spike = [&](const CellIndex& c, float z, const auto& height_of) {
    float top = -1e30F;
    int n = 0;
    for (int dy = -2; dy <= 2; ++dy) {
      for (int dx = -2; dx <= 2; ++dx) {
        if (dx == 0 && dy == 0) continue;
        if (auto h = height_of(CellIndex{c.ix + dx, c.iy + dy})) {
          top = std::max(top, *h);
          ++n;
        }
      }
    }
    return n >= 3 && z - top > static_cast<float>(p_.spike);
  };
  // Any height the lidar gave a cell during the pass, also one first seen near the edge.
  auto any_ref = [&](const CellIndex& c) -> std::optional<float> {
    const auto it = ref_.find(key(c));
    if (it == ref_.end()) return std::nullopt;
    return it->second.z;
  };
  auto raw_ref = [&](const CellIndex& c) -> std::optional<float> {
    const auto it = ref_.find(key(c));
    if (it == ref_.end() || !it->second.valid) return std::nullopt;
    return it->second.z;
  };
  // A height more than `spike` above every known one (at least 3) within two cells is not
  // ground: loose soil stands no steeper than its angle of repose, and a pushed pile's vertical
  // face has its crest cells beside each other. Such single cells are airborne dust the lidar
  // hit a few times where it saw nothing else (the simulator's dust box in front of the blade:
  // references of 0.8–2.9 m over ground at 0 in design_pad_gentle's later passes); they count as
  // not seen.
  std::unordered_map<std::uint64_t, bool> spikes;
  for (const auto& [k, r] : ref_) {
    if (!r.valid) continue;
    const CellIndex c{static_cast<std::int32_t>(static_cast<std::uint32_t>(k >> 32)),
                      static_cast<std::int32_t>(static_cast<std::uint32_t>(k & 0xffffffffU))};
    if (is_spike(c, r.z, any_ref)) spikes.emplace(k, true);
  }
  auto valid_ref = [&](const CellIndex& c) -> std::optional<float> {
    if (spikes.count(key(c)) != 0U) return std::nullopt;
    return raw_ref(c);
  };
  std::int32_t ix0 = INT32_MAX, ix1 = INT32_MIN, iy0 = INT32_MAX, iy1 = INT32_MIN;
  for (const auto& [k, r] : ref_) {
    const auto ix = static_cast<std::int32_t>(static_cast<std::uint32_t>(k >> 32));
    const auto iy = static_cast<std::int32_t>(static_cast<std::uint32_t>(k & 0xffffffffU));
    ix0 = std::min(ix0, ix);
    ix1 = std::max(ix1, ix);
    iy0 = std::min(iy0, iy);
    iy1 = std::max(iy1, iy);
  }
  struct Compared {
    CellIndex c;
    float ref;
    bool interpolated;
  };
  std::vector<Compared> cells;
  for (std::int32_t iy = iy0; iy <= iy1 && ix0 <= ix1; ++iy) {
    for (std::int32_t ix = ix0; ix <= ix1; ++ix) {
      const CellIndex c{ix, iy};
      if (auto r = valid_ref(c)) {
        cells.push_back({c, *r, false});
        continue;
      }
      double sum = 0.0;
      int n = 0;
      for (int dy = -2; dy <= 2; ++dy) {
        for (int dx = -2; dx <= 2; ++dx) {
          if (auto r = valid_ref({ix + dx, iy + dy})) {
            sum += static_cast<double>(*r);
            ++n;
          }
        }
      }
      if (n >= 3) cells.push_back({c, static_cast<float>(sum / n), true});
    }
  }
  // The as-built height of every compared cell, and whether it lies where the pass left its
  // pile: ahead of the edge's farthest position less heap_back (the pile's face, vertical
  // against the blade, slumps back into the space the blade left), inside the swath.
  struct After {
    CellIndex c;
    float ref;
    float z;
    float z_est;
    bool interpolated;
    bool heap;
    double ahead;    // [m] along the stop heading from the stop edge
    double across;   // [m] to its left
  };
  std::vector<After> after;
  after.reserve(cells.size());
  for (const auto& [c, ref_z, interpolated] : cells) {
    const std::optional<float> z = height(map, layer, c);
    if (!z) continue;
    const Eigen::Vector2d d = center_of(c, res_) - stop_e;
    const double ahead = d.dot(stop_fwd);
    const double across = d.dot(stop_left);
    const bool heap = front_ && ahead > -p_.heap_back && std::abs(across) < p_.swath_half_width;
    after.push_back({c, ref_z, *z, *z, interpolated, heap, ahead, across});
  }
  // The heap's lee side faces away from the machine, which stood behind it: the lidar sees its
  // face and crest, not the slope beyond. Every heap cell that rose (a visible part of the pile)
  // bounds the ground ahead of it in its strip along the pass from below: loose soil stands no
  // steeper than its angle of repose. The completed height is the highest such bound where it is
  // above the as-built (the least soil the visible heap implies).
  const double slope = std::tan(p_.repose_angle);
  std::vector<std::size_t> seeds;
  for (std::size_t i = 0; i < after.size(); ++i) {
    if (after[i].heap && after[i].z - after[i].ref >= static_cast<float>(p_.min_change)) seeds.push_back(i);
  }
  for (After& a : after) {
    if (!a.heap) continue;
    for (const std::size_t i : seeds) {
      const After& s = after[i];
      if (s.ahead >= a.ahead || std::abs(s.across - a.across) > 0.5 * res_) continue;
      a.z_est = std::max(a.z_est, static_cast<float>(static_cast<double>(s.z) - slope * (a.ahead - s.ahead)));
    }
  }
  // The completed heap stays the surface there for the passes after this one while the lidar
  // sees nothing new in its cells (height()).
  for (const After& a : after) {
    const std::optional<float> seen = layer.height(map, a.c);
    if (seen && a.z_est > *seen + static_cast<float>(p_.min_change)) {
      carry_[key(a.c)] = Carried{a.z_est, *seen};
    } else {
      carry_.erase(key(a.c));
    }
  }
  if (record_) records_.emplace_back();
  for (const After& a : after) {
    ++v.cells;
    if (record_) records_.back().push_back({a.c, a.ref, a.z, a.z_est, a.interpolated});
    const double dz_est = static_cast<double>(a.z_est) - static_cast<double>(a.ref);
    if (dz_est >= p_.min_change) {
      v.placed_est_loose_m3 += dz_est * area;
      if (a.heap) v.carried_est_loose_m3 += dz_est * area;
    }
    const double dz = static_cast<double>(a.z) - static_cast<double>(a.ref);
    if (std::abs(dz) < p_.min_change) continue;
    ++v.cells_changed;
    if (dz < 0.0) {
      v.cut_bank_m3 += -dz * area;
    } else {
      v.placed_loose_m3 += dz * area;
      if (a.heap) v.carried_loose_m3 += dz * area;
    }
  }
  v.placed_bank_m3 = v.placed_loose_m3 / p_.swell;
  // Cells first surveyed in a later pass (its new ground) join the initial surface then.
  for (const auto& [k, r] : ref_) {
    if (r.valid) initial_.try_emplace(k, r.z);
  }
  done_.push_back(v);
  ref_.clear();
  return v;
}

std::optional<float> VolumeSurvey::height(const ElevationMap& map, const AsBuiltLayer& layer, const CellIndex& c) const {
  const std::optional<float> z = layer.height(map, c);
  if (!z) return z;
  const auto it = carry_.find(key(c));
  if (it == carry_.end() || std::abs(*z - it->second.seen) >= static_cast<float>(p_.min_change)) return z;
  return it->second.z;
}

std::optional<PassVolume> VolumeSurvey::finish(const ElevationMap& map, const AsBuiltLayer& layer, double t) {
  if (!p_.enabled || !active_) return std::nullopt;
  active_ = false;
  return close(map, layer, t);
}

}  // namespace dozer::mapping
