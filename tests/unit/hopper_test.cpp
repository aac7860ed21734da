// The hopper's random draws in a fixed order. The order in which a call's
// arguments are evaluated is unspecified in C++: gcc evaluates them last to
// first, clang first to last, and a hopper that drew x and y inside one
// constructor call put every grain of a seed at (y, x) under clang, so one
// seed made two different piles (docs/performance.md, twenty-second round).
// These tests spell the draws out one by one, in the order every seed's pile
// has been drawn in, so either compiler must match them.
#include <gtest/gtest.h>

#include <random>

#include "server/dem/clump.h"
#include "server/dem/insertion/hopper.h"

using namespace snowpile::dem;

namespace {

constexpr double kRadiusM = 200e-6;
constexpr double kSideM = 6e-3;
const Vec3 kCenter(1e-3, -2e-3, 0.015);

Simulation empty_scene() { return Simulation(SimulationConfig{}, InteractionTable({MaterialProps{"ice"}})); }

}  // namespace

TEST(Hopper, DrawsAGrainsYBeforeItsXSoThatASeedMakesOnePileWithAnyCompiler) {
  Simulation sim = empty_scene();
  Hopper hopper(HopperConfig{kCenter, kSideM, {HopperType{kRadiusM, 1.0}}}, 7);
  ASSERT_EQ(hopper.fill(sim, 1.0), 1u);

  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> u(-0.5, 0.5);
  const double usable_m = kSideM - 2.0 * kRadiusM;
  const double dy = u(rng) * usable_m;
  const double dx = u(rng) * usable_m;
  ASSERT_NE(dx, dy);
  EXPECT_EQ(sim.bodies().pos[0], Vec3(kCenter + Vec3(dx, dy, 0.0)));
}

TEST(Hopper, DrawsAClumpsOrientationFromZToWAfterItsPosition) {
  Simulation sim = empty_scene();
  Hopper hopper(HopperConfig{kCenter, kSideM, {HopperType{kRadiusM, 1.0, true}}}, 11);
  ASSERT_EQ(hopper.fill(sim, 1.0), 1u);

  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> u(-0.5, 0.5);
  std::normal_distribution<double> gauss(0.0, 1.0);
  const double usable_m = kSideM - 2.0 * hopper.max_radius_m();
  const double dy = u(rng) * usable_m;
  const double dx = u(rng) * usable_m;
  const double qz = gauss(rng), qy = gauss(rng), qx = gauss(rng), qw = gauss(rng);
  // The same clump added by hand at the drawn pose: every member where the
  // hopper's are, to the bit.
  Simulation expected = empty_scene();
  expected.add_clump(kCenter + Vec3(dx, dy, 0.0), Quat(qw, qx, qy, qz).normalized(), Vec3::Zero(),
                     three_sphere_clump(kRadiusM), 0, 0);
  ASSERT_EQ(sim.spheres().size(), 3u);
  ASSERT_EQ(expected.spheres().size(), 3u);
  for (size_t s = 0; s < 3; ++s) EXPECT_EQ(sim.spheres().pos[s], expected.spheres().pos[s]) << "member " << s;
  // Drawn the other way round (w to z), the members land elsewhere: the test
  // can tell the orders apart.
  Simulation reversed = empty_scene();
  reversed.add_clump(kCenter + Vec3(dx, dy, 0.0), Quat(qz, qy, qx, qw).normalized(), Vec3::Zero(),
                     three_sphere_clump(kRadiusM), 0, 0);
  EXPECT_NE(sim.spheres().pos[0], reversed.spheres().pos[0]);
}
