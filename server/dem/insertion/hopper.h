#pragma once
/// The hopper of the angle-of-repose scene (thesis section 3.3.1): a virtual
/// square factory plane that creates particles of each type at its own rate, at
/// random positions (random orientations for clumps), at rest, never overlapping
/// a particle already there.
#include <random>
#include <vector>

#include "server/dem/clump.h"
#include "server/dem/simulation.h"

namespace snowpile::dem {

struct HopperType {
  double radius_m;        // volume-equivalent radius
  double rate_per_s;
  bool clump = false;     // the 3-sphere particle of fig. 4.8
};

struct HopperConfig {
  Vec3 center;            // centre of the square plane
  double side_m;
  std::vector<HopperType> types;
  uint16_t material = 0;
  int max_attempts = 50;  // random placements tried per particle before it waits a step
};

class Hopper {
 public:
  Hopper(HopperConfig config, uint64_t seed);

  /// Creates every particle due by `time_s`; returns how many were created now.
  size_t fill(Simulation& sim, double time_s);

  uint64_t created() const { return created_; }
  uint64_t created_of_type(size_t t) const { return created_per_type_[t]; }
  const HopperConfig& config() const { return config_; }
  /// Largest distance from a new particle's centre to its surface (clumps included).
  double max_radius_m() const { return max_radius_m_; }

  /// Its random stream and counts, for checkpoints.
  void save_state(StateWriter& out) const;
  void load_state(StateReader& in);

 private:
  bool free_at(const Simulation& sim, const Vec3& p, double bounding_radius_m) const;

  HopperConfig config_;
  std::mt19937_64 rng_;
  std::vector<uint64_t> created_per_type_;
  std::vector<std::vector<MemberSphere>> clump_templates_;
  uint64_t created_ = 0;
  double max_radius_m_ = 0.0;
};

}  // namespace snowpile::dem
