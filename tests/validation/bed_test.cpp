// Many bodies: a bed of 2,000 adhesive ice spheres poured into a box settles.
#include <gtest/gtest.h>

#include <random>

#include "server/dem/simulation.h"
#include "server/dem/timestep.h"

using namespace snowpile::dem;

TEST(Bed, TwoThousandSpheresSettleInABox) {
  // E/1000 with eq. 3.4 keeps this under a minute; the physics checked here (a
  // quiet, intact, lightly overlapped bed) does not depend on it.
  const double scale = 1e-3;
  MaterialProps ice{"ice", 9.7e9 * scale, 0.31, 920.0};
  SimulationConfig c;
  const double r_min = 0.45e-3, r_max = 0.55e-3;
  c.time_step_s = 0.2 * rayleigh_time_step_s(r_min, 920.0, ice.youngs_modulus_pa, 0.31);
  c.contact.restitution = contact::RestitutionKind::kHiga;
  InteractionTable table({ice});
  table.set(0, 0, {0.218 * std::pow(scale, 0.4), 0.3, 0.1, 1.0});
  Simulation sim(c, table);
  const double half = 5e-3;
  sim.add_wall(Wall{PlaneWall{Vec3::Zero(), Vec3::UnitZ()}, 0});
  sim.add_wall(Wall{PlaneWall{Vec3(-half, 0, 0), Vec3::UnitX()}, 0});
  sim.add_wall(Wall{PlaneWall{Vec3(half, 0, 0), -Vec3::UnitX()}, 0});
  sim.add_wall(Wall{PlaneWall{Vec3(0, -half, 0), Vec3::UnitY()}, 0});
  sim.add_wall(Wall{PlaneWall{Vec3(0, half, 0), -Vec3::UnitY()}, 0});
  std::mt19937_64 rng(7);
  std::uniform_real_distribution<double> radius(r_min, r_max), jitter(-0.02e-3, 0.02e-3);
  const double pitch = 2.0 * r_max + 0.05e-3;
  const int per_row = static_cast<int>(2 * half / pitch);
  int added = 0;
  for (int layer = 0; added < 2000; ++layer) {
    for (int ix = 0; ix < per_row && added < 2000; ++ix) {
      for (int iy = 0; iy < per_row && added < 2000; ++iy) {
        const double jitter_y = jitter(rng), jitter_x = jitter(rng);  // one by one: see Hopper::fill
        const Vec3 p(-half + (ix + 0.5) * pitch + jitter_x, -half + (iy + 0.5) * pitch + jitter_y,
                     r_max + layer * pitch);
        sim.add_sphere(p, Vec3::Zero(), radius(rng), 0);
        ++added;
      }
    }
  }
  // Settled: the kinetic energy has fallen by more than three orders of magnitude
  // from its peak during the pour (loose beds keep a few rattlers moving for a while).
  double ke = 0.0, ke_peak = 0.0;
  while (sim.time_s() < 0.5) {
    for (int i = 0; i < 2000; ++i) sim.step();
    ke = sim.kinetic_energy_j();
    ke_peak = std::max(ke_peak, ke);
    if (sim.time_s() > 0.15 && ke < 1e-4 * ke_peak) break;
  }
  std::printf("bed: %.3f s simulated, %llu steps, KE %.3g J (peak %.3g J), %u contacts, max overlap %.3g%% of R "
              "during the pour, %.3g%% at the end\n",
              sim.time_s(), static_cast<unsigned long long>(sim.stats().steps), ke, ke_peak, sim.stats().active_contacts,
              100 * sim.stats().max_overlap_ratio, 100 * sim.stats().last_max_overlap_ratio);
  EXPECT_LT(ke, 1e-3 * ke_peak);
  int outside = 0;
  for (const auto& p : sim.bodies().pos) {
    if (std::abs(p.x()) > half || std::abs(p.y()) > half || p.z() < 0.0 || p.z() > 0.1) ++outside;
  }
  EXPECT_EQ(outside, 0);
  EXPECT_EQ(sim.bodies().size(), 2000u);
  EXPECT_LT(sim.stats().last_max_overlap_ratio, 0.01);
}
