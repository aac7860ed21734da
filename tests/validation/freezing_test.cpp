// EDEM's dynamic domain (thesis section 3.5.2): still bodies freeze after the set
// number of checks and wake when a moving body touches them; with a domain box
// (fig. 3.10), none freezes inside it and none frozen outside it wakes.
#include <gtest/gtest.h>

#include "server/dem/freezing/freezer.h"
#include "server/dem/timestep.h"

using namespace snowpile::dem;

namespace {
constexpr double r = 300e-6;
const MaterialProps ice{"ice", 9.7e9 * 1e-3, 0.31, 920.0};

// 300 um ice grains at E/1000 without adhesion, Higa's restitution, 0.2 of Rayleigh.
SimulationConfig still_grain_config() {
  SimulationConfig c;
  c.time_step_s = 0.2 * rayleigh_time_step_s(r, 920.0, ice.youngs_modulus_pa, 0.31);
  c.contact.restitution = contact::RestitutionKind::kHiga;
  return c;
}

InteractionTable still_grain_table() {
  InteractionTable table({ice});
  table.set(0, 0, {0.0, 0.3, 0.1, 1.0});
  return table;
}
}  // namespace

TEST(Freezing, StillBodyFreezesAndAMovingOneWakesIt) {
  const SimulationConfig c = still_grain_config();
  const InteractionTable table = still_grain_table();
  Simulation sim(c, table);
  sim.add_wall(Wall{PlaneWall{Vec3::Zero(), Vec3::UnitZ()}, 0});
  sim.add_sphere(Vec3(0, 0, r), Vec3::Zero(), r, 0);
  FreezingConfig f;
  f.enabled = true;
  f.check_interval_s = 0.01;
  f.checks = 3;
  f.displacement_m = 0.01 * r;
  Freezer freezer(f, sim);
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

// Two grains settle on a floor, A inside a domain box 1 mm wide about the axis, B
// 3 mm out. Both are still for the checks, only B freezes; a third grain dropped
// on B then strikes it and B stays where it froze; without a box B wakes, as above.
TEST(Freezing, OutsideTheDomainBoxAStillBodyFreezesForGoodAndInsideItNone) {
  const SimulationConfig c = still_grain_config();
  const InteractionTable table = still_grain_table();
  for (const bool box : {true, false}) {
    Simulation sim(c, table);
    sim.add_wall(Wall{PlaneWall{Vec3::Zero(), Vec3::UnitZ()}, 0});
    const uint32_t inside = sim.add_sphere(Vec3(0, 0, r), Vec3::Zero(), r, 0);
    const uint32_t outside = sim.add_sphere(Vec3(3e-3, 0, r), Vec3::Zero(), r, 0);
    FreezingConfig f;
    f.enabled = true;
    f.displacement_m = 0.01 * r;
    f.domain_half_width_m = box ? 0.5e-3 : 0.0;
    f.domain_floor_m = -1e-3;
    Freezer freezer(f, sim);
    while (sim.time_s() < 0.06) {
      sim.step();
      freezer.update(sim);
    }
    EXPECT_EQ(sim.bodies().motion[inside], box ? Motion::kDynamic : Motion::kFrozen) << "box " << box;
    ASSERT_EQ(sim.bodies().motion[outside], Motion::kFrozen) << "box " << box;
    const Vec3 frozen_at = sim.bodies().pos[outside];
    const uint32_t dropped = sim.add_sphere(Vec3(3e-3 + 0.5 * r, 0, 3.0 * r), Vec3(0, 0, -0.5), r, 0);
    bool woke = false, touched = false;
    while (sim.time_s() < 0.08) {
      sim.step();
      freezer.update(sim);
      woke = woke || sim.bodies().motion[outside] == Motion::kDynamic;
      touched = touched || (sim.bodies().pos[dropped] - frozen_at).norm() < 2.0 * r;
    }
    EXPECT_TRUE(touched) << "box " << box;
    EXPECT_EQ(woke, !box) << "box " << box;
    if (box) {
      EXPECT_EQ(sim.bodies().pos[outside], frozen_at);
    }
  }
}

// EDEM's coordination number, which its adaptive step reads: contacts per moving
// body. B rests on the floor between A, on top of it, and C, frozen beside it on
// the same floor. A has one contact, B three (the floor, A and C), and C, frozen,
// is not averaged: (1 + 3) / 2 = 2. Counting each of the step's three contacts for
// two bodies over the two not frozen, as the adaptive step did, gives 3.
TEST(Freezing, CoordinationCountsTheContactsOfMovingBodiesOnly) {
  SimulationConfig c;
  c.time_step_s = 0.2 * rayleigh_time_step_s(r, 920.0, ice.youngs_modulus_pa, 0.31);
  InteractionTable table({ice});
  table.set(0, 0, {0.0, 0.3, 0.1, 0.5});
  Simulation sim(c, table);
  sim.add_wall(Wall{PlaneWall{Vec3::Zero(), Vec3::UnitZ()}, 0});
  const double z = 0.99 * r, gap = 1.98 * r;  // every touching pair overlaps by 1% of r
  sim.add_sphere(Vec3(0, 0, z), Vec3::Zero(), r, 0);
  sim.add_sphere(Vec3(0, 0, z + gap), Vec3::Zero(), r, 0);
  const uint32_t frozen = sim.add_sphere(Vec3(gap, 0, z), Vec3::Zero(), r, 0);
  sim.step();
  ASSERT_EQ(sim.stats().active_contacts, 4u);  // A-B, B-C, B-floor, C-floor
  sim.set_wake_speed(1.0);  // B presses on C at far less: C stays frozen
  sim.freeze(frozen);
  sim.step();
  ASSERT_EQ(sim.frozen_count(), 1u);
  ASSERT_EQ(sim.stats().active_contacts, 3u);  // a frozen grain's wall contact is not evaluated
  EXPECT_EQ(sim.mean_coordination(), 2.0);
}
