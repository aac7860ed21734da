#pragma once
/// Impact test (thesis fig. 3.9): one sphere or clump hits a wall or a resting
/// sphere; measures restitution, rebound spin, contact time and overlap.
#include "server/dem/materials.h"
#include "server/dem/run_control.h"
#include "server/dem/simulation.h"

namespace snowpile::dem {

struct ImpactScene {
  double radius_m = 300e-6;
  bool clump = false;
  bool target_is_sphere = false;
  double target_radius_m = 300e-6;
  double normal_speed_m_s = 0.5;
  double tangential_speed_m_s = 0.0;
  double angular_speed_rad_s = 0.0;  // about the axis that makes the contact point move with v_t
  MaterialProps particle;
  MaterialProps wall;
  PairInput pair;  // particle against its target
  SimulationConfig sim;
  double max_time_s = 1e-3;
};

struct ImpactOutcome {
  double normal_restitution = 0.0;
  double tangential_restitution = 0.0;
  double rebound_angular_speed_rad_s = 0.0;
  double contact_duration_s = 0.0;
  double max_overlap_m = 0.0;
  bool stuck = false;
  double normal_impulse_n_s = 0.0;
  double tangential_impulse_n_s = 0.0;
  double energy_lost_j = 0.0;
  SimulationStats stats;
  double wall_time_s = 0.0;
  TimeBreakdown time_breakdown;    // this process's wall time by section
};

ImpactOutcome run_impact(const ImpactScene& scene, const RunControl& control = {});

}  // namespace snowpile::dem
