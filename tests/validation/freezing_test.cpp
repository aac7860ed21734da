// EDEM's dynamic domain (thesis section 3.5.2): still bodies freeze after the set
// number of checks and wake when a moving body touches them.
#include <gtest/gtest.h>

#include "server/dem/freezing/freezer.h"
#include "server/dem/timestep.h"

using namespace snowpile::dem;

TEST(Freezing, StillBodyFreezesAndAMovingOneWakesIt) {
  const MaterialProps ice{"ice", 9.7e9 * 1e-3, 0.31, 920.0};
  SimulationConfig c;
  const double r = 300e-6;
  c.time_step_s = 0.2 * rayleigh_time_step_s(r, 920.0, ice.youngs_modulus_pa, 0.31);
  c.contact.restitution = contact::RestitutionKind::kHiga;
  InteractionTable table({ice});
  table.set(0, 0, {0.0, 0.3, 0.1, 1.0});
  Simulation sim(c, table);
  sim.add_wall(Wall{PlaneWall{Vec3::Zero(), Vec3::UnitZ()}, 0});
  sim.add_sphere(Vec3(0, 0, r), Vec3::Zero(), r, 0);
  FreezingConfig f;
  f.enabled = true;
  f.check_interval_s = 0.01;
  f.checks = 3;
  f.displacement_m = 0.01 * r;
  Freezer freezer(f);
  sim.set_wake_speed(f.displacement_m / f.check_interval_s);
  // Settles within a few milliseconds, then needs three still checks.
  while (sim.time_s() < 0.06) {
    sim.step();
    freezer.update(sim);
  }
  ASSERT_EQ(sim.bodies().motion[0], Motion::kFrozen);
  const Vec3 frozen_at = sim.bodies().pos[0];
  // A second sphere dropped on it wakes it: the frozen one must move again.
  sim.add_sphere(Vec3(0.5 * r, 0, 3.0 * r), Vec3(0, 0, -0.5), r, 0);
  bool woke = false;
  while (sim.time_s() < 0.08) {
    sim.step();
    freezer.update(sim);
    woke = woke || sim.bodies().motion[0] == Motion::kDynamic;
  }
  EXPECT_TRUE(woke);
  EXPECT_GT((sim.bodies().pos[0] - frozen_at).norm(), 1e-9);
}
