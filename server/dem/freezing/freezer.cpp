#include "server/dem/freezing/freezer.h"

#include <algorithm>

namespace snowpile::dem {

Freezer::Freezer(FreezingConfig config, Simulation& sim) : config_(config) {
  sim.set_wake_speed(config_.displacement_m / config_.check_interval_s);
  sim.set_wake_on_contact(!config_.has_domain());
}

size_t Freezer::update(Simulation& sim) {
  if (!config_.enabled) return 0;
  if (next_check_s_ < 0.0) next_check_s_ = sim.time_s() + config_.check_interval_s;
  if (sim.time_s() < next_check_s_) return 0;
  next_check_s_ += config_.check_interval_s;
  const auto& bodies = sim.bodies();
  const size_t n = bodies.size();
  // Tracks are kept by id: the engine may renumber bodies between checks.
  std::vector<Track> next;
  next.reserve(n);
  size_t frozen = 0;
  const double limit2 = config_.displacement_m * config_.displacement_m;
  for (size_t b = 0; b < n; ++b) {
    const auto it = std::lower_bound(tracks_.begin(), tracks_.end(), bodies.id[b],
                                     [](const Track& t, uint64_t id) { return t.id < id; });
    const bool seen = it != tracks_.end() && it->id == bodies.id[b];
    uint32_t still = 0;
    const bool may_freeze = !config_.has_domain() || !config_.in_domain(bodies.pos[b]);
    if (seen && may_freeze && bodies.motion[b] == Motion::kDynamic &&
        (bodies.pos[b] - it->pos).squaredNorm() < limit2) {
      still = it->still + 1;
      if (still >= config_.checks) {
        sim.freeze(static_cast<uint32_t>(b));
        ++frozen;
      }
    }
    next.push_back({bodies.id[b], bodies.pos[b], still});
  }
  std::sort(next.begin(), next.end(), [](const Track& a, const Track& b) { return a.id < b.id; });
  tracks_.swap(next);
  return frozen;
}

void Freezer::save_state(StateWriter& out) const {
  out.put(next_check_s_);
  out.put(static_cast<uint64_t>(tracks_.size()));
  for (const auto& t : tracks_) out.put(t.id), out.put(t.pos), out.put(t.still);
}

void Freezer::load_state(StateReader& in) {
  in.get(next_check_s_);
  uint64_t n = 0;
  in.get(n);
  if (n > in.remaining()) throw CheckpointError("checkpoint is corrupt: more tracks than bytes");
  tracks_.resize(n);
  for (auto& t : tracks_) in.get(t.id), in.get(t.pos), in.get(t.still);
}

}  // namespace snowpile::dem
