// The force loop passes over the spheres with no listed pair and no wall they
// may touch (Simulation::compute_forces, docs/performance.md, seventeenth round).
// A sphere whose row it passes over must still meet what comes into its way: a
// wall added mid-flight, and a grain poured in below it.
#include <gtest/gtest.h>

#include <cmath>

#include "server/dem/simulation.h"
#include "server/dem/timestep.h"

using namespace snowpile::dem;

namespace {

constexpr double kScale = 1e-3;
constexpr double kRadiusM = 0.25e-3;
constexpr double kFallSpeedMS = 0.5;
constexpr double kRestitution = 0.6;
// At 0.2 of the Rayleigh step the impacts leave at 0.594 (plane) and 0.587
// (grain) of the approach speed: the step's error, which 0.02 bounds.
constexpr double kRestitutionTolerance = 0.02;

Simulation ice_scene() {
  const MaterialProps ice{"ice", 9.7e9 * kScale, 0.31, 920.0};
  SimulationConfig c;
  c.time_step_s = 0.2 * rayleigh_time_step_s(kRadiusM, ice.density_kg_m3, ice.youngs_modulus_pa, ice.poisson_ratio);
  c.contact.restitution = contact::RestitutionKind::kConstant;
  c.gravity_m_s2 = Vec3::Zero();
  InteractionTable table({ice});
  table.set(0, 0, {0.0, 0.3, 0.1, kRestitution});  // no adhesion: a bounce is a bounce
  return Simulation(c, table);
}

// Steps until the simulated time reaches `until_s`.
void run_until(Simulation& sim, double until_s) {
  while (sim.time_s() < until_s) sim.step();
}

}  // namespace

// A sphere falls from 10 r at 0.5 m/s. Halfway down, a plane is added half a
// step's travel under it: its row is idle then (no pair, and no wall when the
// list was built), and the plane must push it from the next step on, before
// any rebuild. It leaves upward at the restitution, exactly as from the same
// plane there from the start.
TEST(BusyRows, ASphereInFlightMeetsAWallAddedAfterTheListWasBuilt) {
  const double fall_s = 9.0 * kRadiusM / kFallSpeedMS;
  Simulation added_late = ice_scene();
  added_late.add_sphere(Vec3(0, 0, 10.0 * kRadiusM), Vec3(0, 0, -kFallSpeedMS), kRadiusM, 0);
  run_until(added_late, 0.5 * fall_s);
  const double gap_m = 0.5 * kFallSpeedMS * added_late.config().time_step_s;
  const Wall plane{PlaneWall{Vec3(0, 0, added_late.bodies().pos[0].z() - kRadiusM - gap_m), Vec3::UnitZ()}, 0};
  added_late.add_wall(plane);
  Simulation from_start = ice_scene();
  from_start.add_wall(plane);
  from_start.add_sphere(Vec3(0, 0, 10.0 * kRadiusM), Vec3(0, 0, -kFallSpeedMS), kRadiusM, 0);
  run_until(from_start, 2.0 * fall_s);
  run_until(added_late, 2.0 * fall_s);
  EXPECT_NEAR(added_late.bodies().vel[0].z() / kFallSpeedMS, kRestitution, kRestitutionTolerance)
      << "the sphere went through the wall";
  EXPECT_EQ(added_late.bodies().pos[0], from_start.bodies().pos[0]);
  EXPECT_EQ(added_late.bodies().vel[0], from_start.bodies().vel[0]);
}

// The same sphere, no wall, and a grain at rest below it: there from the start
// (listed once a rebuild finds the two close) or poured in 4 r below it when it
// is halfway down (listed when added). Either way it is struck head-on: the
// momentum is kept and the two part at the restitution times the impact speed
// (equal masses: the struck one leaves at 0.8 of it, the other keeps 0.2).
TEST(BusyRows, ASphereInFlightStrikesAGrainBelowIt) {
  for (const bool poured_late : {false, true}) {
    Simulation sim = ice_scene();
    const uint32_t falling = sim.add_sphere(Vec3(0, 0, 10.0 * kRadiusM), Vec3(0, 0, -kFallSpeedMS), kRadiusM, 0);
    const double fall_s = 9.0 * kRadiusM / kFallSpeedMS;
    uint32_t struck = 0;
    if (poured_late) {
      run_until(sim, 0.5 * fall_s);
      struck = sim.add_sphere(Vec3(0, 0, sim.bodies().pos[falling].z() - 4.0 * kRadiusM), Vec3::Zero(), kRadiusM, 0);
    } else {
      struck = sim.add_sphere(Vec3(0, 0, 1.0 * kRadiusM), Vec3::Zero(), kRadiusM, 0);
    }
    run_until(sim, 2.0 * fall_s);
    const double v_struck = sim.bodies().vel[struck].z(), v_falling = sim.bodies().vel[falling].z();
    EXPECT_NEAR(v_struck + v_falling, -kFallSpeedMS, 1e-12) << "momentum, poured late: " << poured_late;
    EXPECT_NEAR((v_falling - v_struck) / kFallSpeedMS, kRestitution, kRestitutionTolerance)
        << "went through the grain, poured late: " << poured_late;
  }
}
