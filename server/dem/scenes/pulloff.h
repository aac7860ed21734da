#pragma once
/// Pull-off test (thesis fig. 2.4): a sphere is driven at a slow constant speed
/// into a fixed sphere (or the wall) up to a preload, then pulled back until the
/// contact lets go. Records the force-overlap loop.
#include <vector>

#include "server/dem/materials.h"
#include "server/dem/run_control.h"
#include "server/dem/simulation.h"

namespace snowpile::dem {

struct PulloffScene {
  double radius_m = 300e-6;
  bool target_is_sphere = true;
  double preload_n = 0.0;  // 0: the pull-off force of the pair
  double pull_speed_m_s = 1e-4;
  MaterialProps particle;
  MaterialProps wall;
  PairInput pair;
  SimulationConfig sim;
  uint32_t curve_points = 400;
};

struct PulloffOutcome {
  double max_tensile_force_n = 0.0;
  double detachment_overlap_m = 0.0;
  double force_at_first_touch_n = 0.0;
  double theory_pulloff_force_n = 0.0;
  double theory_detachment_overlap_m = 0.0;
  std::vector<std::pair<double, double>> curve;  // (overlap m, force n)
  SimulationStats stats;
  double wall_time_s = 0.0;
  TimeBreakdown time_breakdown;    // this process's wall time by section
};

PulloffOutcome run_pulloff(const PulloffScene& scene, const RunControl& control = {});

}  // namespace snowpile::dem
