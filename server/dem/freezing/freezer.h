#pragma once
/// EDEM's dynamic domain (thesis section 3.5.2): every check interval, a body that
/// moved less than a set distance since the last check counts one more still
/// check; after `checks` of them it is frozen. Frozen bodies wake in the engine
/// when a moving body touches them.
#include <vector>

#include "server/dem/simulation.h"

namespace snowpile::dem {

struct FreezingConfig {
  bool enabled = false;
  double check_interval_s = 0.01;
  uint32_t checks = 3;
  double displacement_m = 2.25e-6;  // 1% of the smallest radius (225 um)
};

class Freezer {
 public:
  explicit Freezer(FreezingConfig config) : config_(config) {}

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
