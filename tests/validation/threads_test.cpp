// Two threads split the force pass into blocks of spheres holding equal shares
// of the spheres and of the listed pairs, two blocks a thread, and reduce the
// forces of their blocks' bodies (Simulation::compute_forces). A scene whose
// pairs crowd into a few of its spheres, as a pour's do, moves on two threads as
// on one: only the order the forces add up in differs.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>

#include "server/dem/simulation.h"
#include "server/dem/timestep.h"

using namespace snowpile::dem;

TEST(ForcePass, TwoThreadsSplitByPairsMoveAPourAsOneThreadDoes) {
  constexpr double kScale = 1e-3;
  const MaterialProps ice{"ice", 9.7e9 * kScale, 0.31, 920.0};
  const double r = 0.25e-3;
  auto pour = [&](int threads) {
    SimulationConfig c;
    c.time_step_s = 0.2 * rayleigh_time_step_s(r, ice.density_kg_m3, ice.youngs_modulus_pa, ice.poisson_ratio);
    c.contact.restitution = contact::RestitutionKind::kHiga;
    c.threads = threads;
    InteractionTable table({ice});
    // Frictionless: a contact at the sliding limit one step sooner on one thread
    // than on the other lifts round-off to 1e-6 r within 100 steps.
    table.set(0, 0, {0.218 * std::pow(kScale, 0.4), 0.0, 0.0, 1.0});
    auto sim = std::make_unique<Simulation>(c, table);
    sim->add_wall(Wall{PlaneWall{Vec3::Zero(), Vec3::UnitZ()}, 0});
    // First a heap of touching spheres (most of the pairs), then as many falling
    // far apart (few pairs): equal blocks of spheres would give one thread the heap.
    // Layers in the hollows of the one below (a stable stack; a simple cubic one
    // buckles and lifts round-off by 10^2 a ten steps), each sphere 1e-3 r into
    // its neighbours, near JKR's resting overlap.
    const double pitch = 1.999 * r;
    for (int z = 0; z < 5; ++z) {
      const double shift = (z % 2) * 0.5 * pitch;
      for (int x = 0; x < 6; ++x) {
        for (int y = 0; y < 6; ++y) {
          sim->add_sphere(Vec3(x * pitch + shift, y * pitch + shift, r + z * std::sqrt(0.5) * pitch), Vec3::Zero(), r, 0);
        }
      }
    }
    for (int k = 0; k < 180; ++k) {
      sim->add_sphere(Vec3((k % 6) * 3.0 * r, (k / 6 % 6) * 3.0 * r, (14 + 4.0 * (k / 36)) * r), Vec3(0, 0, -0.3), r, 0);
    }
    return sim;
  };
  // Three threads take the reduction's path for teams of any size (the buffers
  // read from the team's records, not copied in).
  const auto one = pour(1), two = pour(2), three = pour(3);
  double worst_m = 0.0, worst_three_m = 0.0;
  for (int i = 0; i < 600; ++i) {
    one->step(), two->step(), three->step();
    for (size_t b = 0; b < one->bodies().size(); ++b) {
      worst_m = std::max(worst_m, (one->bodies().pos[b] - two->bodies().pos[b]).norm());
      worst_three_m = std::max(worst_three_m, (one->bodies().pos[b] - three->bodies().pos[b]).norm());
    }
  }
  EXPECT_EQ(one->stats().active_contacts, 820u);  // the heap's, with the floor
  EXPECT_EQ(three->stats().active_contacts, 820u);
  // Measured 5.6e-15 r over the 600 steps. With the first row of the second
  // thread's first block left out it is 7.5e-4 r.
  EXPECT_LT(worst_m, 1e-12 * r);
  // Three threads: 7.2e-15 r; with the third thread's buffer left out of the
  // reduction, 0.05 r.
  EXPECT_LT(worst_three_m, 1e-12 * r);
}
