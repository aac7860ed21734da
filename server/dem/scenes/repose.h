#pragma once
/// The angle-of-repose experiment (thesis chapter 3): particles fall from a square
/// hopper onto an ASA platform and build a pile that grows until it stops; then
/// the pile is measured.
#include <string>
#include <vector>

#include "server/dem/freezing/freezer.h"
#include "server/dem/insertion/hopper.h"
#include "server/dem/materials.h"
#include "server/dem/metrics/pile.h"
#include "server/dem/run_control.h"
#include "server/dem/simulation.h"

namespace snowpile::dem {

struct ReposeSceneConfig {
  double fall_height_m = 0.03;
  double platform_diameter_m = 0.025;
  double platform_thickness_m = 0.005;
  /// 0: the smooth disc and side walls. Above 0: one layer of fixed spheres of
  /// this radius and the particle material, tops at z = 0, instead of the walls.
  double platform_grain_radius_m = 0.0;
  double hopper_side_m = 0.025;
  std::vector<HopperType> types;
  MaterialProps particle;
  MaterialProps wall;
  PairInput particle_particle;
  PairInput particle_wall;
  SimulationConfig sim;
  FreezingConfig freezing;
  double max_time_s = 1.5;
  double mass_window_s = 0.1;
  double mass_change_fraction = 0.02;
  double settle_time_s = 0.1;
  double settle_speed_m_s = 1e-3;
  /// End the pour once the resting pile reaches the hopper (pile_reached_hopper): a
  /// shortcut, off unless asked for.
  bool stop_at_hopper = false;
  PileMeasureParams measure;
  double resting_speed_m_s = 0.05;
  uint64_t seed = 1;
  double insertion_interval_s = 1e-4;
  double removal_interval_s = 1e-3;
  double frame_interval_s = 0.0;  // 0: no frames
  /// Adaptive step: sim.time_step_s while the moving particles average at least
  /// `adaptive_coordination` contacts, this larger step below (0 or equal: off).
  double large_time_step_s = 0.0;
  double adaptive_coordination = 4.0;
  std::string output_dir;         // frames, final .vtp and .pvd go here when set
  /// Grains placed at rest before the pour begins, each of the particle type with
  /// its radius: a pile written by an earlier run, stepped again by a benchmark
  /// (dem_bench's BM_ThesisLastPile). Not a spec field.
  std::vector<PileSphere> initial_pile;
};

enum class ReposeStop { kStoppedGrowing, kMaxTime, kReachedHopper };

/// Whether a pile this high fills the space under the hopper: its top within a
/// grain diameter (the largest type's) of the outlet at fall_height_m. The grains
/// then land on its top, not its flank, and its angle is a column's side (the whole
/// thesis preset at full stiffness ended 30.3 mm high under a 30 mm fall).
bool pile_reached_hopper(double pile_height_m, double fall_height_m, double max_radius_m);

struct ReposeOutcome {
  AngleOfRepose angle;
  double pile_mass_kg = 0.0;
  size_t pile_particle_count = 0;
  double pile_height_m = 0.0;
  bool reached_hopper = false;  // pile_reached_hopper, of the pile measured at the end
  BulkDensity density;
  std::vector<std::pair<double, double>> profile;
  ReposeStop stop = ReposeStop::kMaxTime;
  double pour_time_s = 0.0;
  SimulationStats stats;
  uint64_t created = 0, deleted = 0, frozen_at_end = 0;
  std::vector<uint64_t> created_per_type;
  double first_arrival_time_s = -1.0;  // first particle to touch the platform
  double first_arrival_speed_m_s = 0.0;
  double first_arrival_radius_m = 0.0;
  double wall_time_s = 0.0;        // of every run that led here, resumed ones included
  TimeBreakdown time_breakdown;    // this process's wall time by section
  std::string particles_file;      // final .vtp when output_dir was set
  double resumed_from_s = -1.0;    // simulated time of the checkpoint resumed from, -1: none
  uint32_t checkpoints_written = 0;
  uint64_t large_steps = 0;  // steps taken at the adaptive larger step
};

/// The spheres of bodies resting on the platform: held up by it through a chain
/// of contacts, slower than the resting speed, centre of mass over the platform top.
std::vector<PileSphere> resting_pile(const Simulation& sim, double platform_radius_m, double resting_speed_m_s,
                                     double* pile_mass_kg = nullptr, size_t* bodies = nullptr);

/// Centres of the fixed spheres of a grain-covered platform (platform_grain_radius_m):
/// a hexagonal layer, tops at z = 0, centres within the platform radius.
std::vector<Vec3> platform_grain_centres(double platform_radius_m, double grain_radius_m);

ReposeOutcome run_repose(const ReposeSceneConfig& config, const RunControl& control = {});

}  // namespace snowpile::dem
