#pragma once
/// EDEM's dynamic domain (thesis section 3.5.2): every check interval, a body that
/// moved less than a set distance since the last check counts one more still
/// check; after `checks` of them it is frozen. Without a domain box, frozen bodies
/// wake in the engine when a moving body touches them. With one (fig. 3.10), no
/// body inside the box freezes, and one frozen outside it stays frozen: EDEM
/// unfreezes a particle only when it re-enters the domain, which a body at rest
/// outside a fixed box never does.
#include <cmath>
#include <vector>

#include "server/dem/simulation.h"

namespace snowpile::dem {

struct FreezingConfig {
  bool enabled = false;
  double check_interval_s = 0.01;
  uint32_t checks = 3;
  double displacement_m = 2.25e-6;  // 1% of the smallest radius (225 um)
  /// The domain box: |x|, |y| up to this half width about the pour axis and z from
  /// the floor up. 0: no domain.
  double domain_half_width_m = 0.0;
  double domain_floor_m = 0.0;
  bool has_domain() const { return domain_half_width_m > 0.0; }
  bool in_domain(const Vec3& p) const {
    return std::abs(p.x()) <= domain_half_width_m && std::abs(p.y()) <= domain_half_width_m && p.z() >= domain_floor_m;
  }
};

class Freezer {
 public:
  /// Also sets how `sim` wakes what this freezes: a frozen body wakes when a
  /// neighbour moves faster than it could while counting as still, or, with a
  /// domain box, never.
  Freezer(FreezingConfig config, Simulation& sim);

  /// Call after each step; checks when an interval has passed. Returns the number
  /// of bodies frozen at this call.
  size_t update(Simulation& sim);

  void save_state(StateWriter& out) const;
  void load_state(StateReader& in);

 private:
  FreezingConfig config_;
  double next_check_s_ = -1.0;
  struct Track {
    uint64_t id;
    Vec3 pos;
    uint32_t still;
  };
  std::vector<Track> tracks_;  // by increasing body id
};

}  // namespace snowpile::dem
