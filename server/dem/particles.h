#pragma once
/// Particle state as structures of arrays. A body is a rigid sphere or a clump of
/// member spheres; contacts are found between member spheres of different bodies.
#include <cstdint>
#include <vector>

#include "server/dem/types.h"

namespace snowpile::dem {

enum class Motion : uint8_t {
  kDynamic,    // integrated from forces
  kKinematic,  // moves at its prescribed velocity, ignores forces
  kFrozen,     // not integrated (section 3.5.2) until disturbed
};

/// Rigid bodies: centre of mass, velocity, orientation, angular momentum.
struct Bodies {
  std::vector<Vec3> pos, vel, force, torque;
  std::vector<Vec3> omega;        // world frame, derived from ang_mom
  std::vector<Vec3> ang_mom;      // world frame
  std::vector<Quat> orientation;  // body frame -> world frame
  std::vector<Vec3> inertia;      // principal moments, body frame
  std::vector<double> mass;
  std::vector<double> inv_mass;     // 1 / mass: the step and the contacts multiply, not divide
  std::vector<double> inv_inertia;  // 1 / scalar moment of inertia (mean principal moment)
  std::vector<double> volume_radius;  // radius of the sphere of equal volume (drag)
  // The drag's factor of the last refresh (Drag::factor_n_s_m: the force is it
  // times v_air - v), held for SimulationConfig::drag_refresh_steps steps.
  std::vector<double> drag_factor_n_s_m;
  std::vector<Motion> motion;
  std::vector<uint32_t> first_sphere, sphere_count;
  std::vector<uint32_t> type;  // particle type index (for output and metrics)
  std::vector<uint64_t> id;    // unique, increasing with creation; the bodies' order may differ (reordering)

  size_t size() const { return pos.size(); }
  bool is_clump(size_t b) const { return sphere_count[b] > 1; }
};

/// Member spheres: what contact detection sees.
struct Spheres {
  std::vector<Vec3> pos;     // world frame, updated after each drift
  std::vector<Vec3> offset;  // body frame, from the body's centre of mass
  std::vector<double> radius;
  std::vector<uint32_t> body;
  std::vector<uint16_t> material;

  size_t size() const { return pos.size(); }
};

}  // namespace snowpile::dem
