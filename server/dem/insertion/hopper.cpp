#include "server/dem/insertion/hopper.h"

#include <cmath>
#include <sstream>

namespace snowpile::dem {

Hopper::Hopper(HopperConfig config, uint64_t seed)
    : config_(std::move(config)), rng_(seed), created_per_type_(config_.types.size(), 0) {
  for (const auto& t : config_.types) {
    clump_templates_.push_back(t.clump ? three_sphere_clump(t.radius_m) : std::vector<MemberSphere>{});
    double bound = t.radius_m;
    for (const auto& m : clump_templates_.back()) bound = std::max(bound, m.center_m.norm() + m.radius_m);
    max_radius_m_ = std::max(max_radius_m_, bound);
  }
}

bool Hopper::free_at(const Simulation& sim, const Vec3& p, double bounding_radius_m) const {
  // Only spheres near the hopper plane can overlap a new particle.
  const auto& s = sim.spheres();
  const double reach = bounding_radius_m + max_radius_m_;
  for (size_t i = s.size(); i-- > 0;) {
    if (std::abs(s.pos[i].z() - p.z()) > reach) continue;
    const double d = bounding_radius_m + s.radius[i];
    if ((s.pos[i] - p).squaredNorm() < d * d) return false;
  }
  return true;
}

size_t Hopper::fill(Simulation& sim, double time_s) {
  std::uniform_real_distribution<double> u(-0.5, 0.5);
  std::normal_distribution<double> gauss(0.0, 1.0);
  size_t made = 0;
  for (size_t t = 0; t < config_.types.size(); ++t) {
    const auto& type = config_.types[t];
    const auto due = static_cast<uint64_t>(std::floor(type.rate_per_s * time_s));
    double bound = type.radius_m;
    for (const auto& m : clump_templates_[t]) bound = std::max(bound, m.center_m.norm() + m.radius_m);
    const double usable = std::max(0.0, config_.side_m - 2.0 * bound);
    while (created_per_type_[t] < due) {
      bool placed = false;
      for (int attempt = 0; attempt < config_.max_attempts && !placed; ++attempt) {
        // Drawn one by one: the order in which a call's arguments are evaluated is
        // unspecified (gcc goes last to first, clang first to last, so one seed made
        // two piles), and this is gcc's order, which every seed's pile was drawn in.
        const double dy = u(rng_) * usable;
        const double dx = u(rng_) * usable;
        const Vec3 p = config_.center + Vec3(dx, dy, 0.0);
        if (!free_at(sim, p, bound)) continue;
        if (type.clump) {
          const double qz = gauss(rng_), qy = gauss(rng_), qx = gauss(rng_), qw = gauss(rng_);
          const Quat q = Quat(qw, qx, qy, qz).normalized();
          sim.add_clump(p, q, Vec3::Zero(), clump_templates_[t], config_.material, static_cast<uint32_t>(t));
        } else {
          sim.add_sphere(p, Vec3::Zero(), type.radius_m, config_.material, static_cast<uint32_t>(t));
        }
        placed = true;
      }
      if (!placed) break;  // the plane is crowded: try again next time
      ++created_per_type_[t];
      ++created_;
      ++made;
    }
  }
  return made;
}

void Hopper::save_state(StateWriter& out) const {
  std::ostringstream rng;
  rng << rng_;
  out.put(rng.str());
  out.put(created_per_type_);
  out.put(created_);
}

void Hopper::load_state(StateReader& in) {
  std::string rng;
  in.get(rng);
  std::istringstream(rng) >> rng_;
  in.get(created_per_type_);
  in.get(created_);
}

}  // namespace snowpile::dem
