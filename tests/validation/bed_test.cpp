// Many bodies: a bed of 2,000 adhesive ice spheres poured into a box settles.
#include <gtest/gtest.h>

#include <algorithm>
#include <memory>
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
        const Vec3 p(-half + (ix + 0.5) * pitch + jitter(rng), -half + (iy + 0.5) * pitch + jitter(rng),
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

// Renumbering the bodies along the space-filling curve (reorder_interval_builds)
// moves every body, its spheres, its wall contacts and its pairs' history to new
// indices. A bed dropped in random creation order onto a floor, spheres and
// two-sphere clumps with JKR contacts and loaded Mindlin springs, runs the same
// with a renumbering at every build as without: only the order the forces add
// up in differs, a round-off of 1e-16 r. Later in the pour a contact decided
// one step apart (a detachment, a slip) lifts any such difference to 1e-4 r in
// a few hundred steps (2,000-2,250 here), as a chaotic pour does, so the check
// ends before that; a lost or misplaced history shows at once.
TEST(Bed, RenumberingAlongTheCurveKeepsEveryContactAndItsHistory) {
  const double scale = 1e-3, r = 0.25e-3;
  MaterialProps ice{"ice", 9.7e9 * scale, 0.31, 920.0};
  InteractionTable table({ice});
  table.set(0, 0, {0.218 * std::pow(scale, 0.4), 0.3, 0.1, 1.0});
  auto bed = [&](uint32_t reorder_interval_builds) {
    SimulationConfig c;
    c.time_step_s = 0.2 * rayleigh_time_step_s(r, 920.0, ice.youngs_modulus_pa, 0.31);
    c.contact.restitution = contact::RestitutionKind::kHiga;
    c.neighbor_skin_m = 0.05 * r;  // a rebuild every few dozen steps
    c.threads = 1;
    c.reorder_interval_builds = reorder_interval_builds;
    auto sim = std::make_unique<Simulation>(c, table);
    const double half = 2e-3;
    sim->add_wall(Wall{PlaneWall{Vec3::Zero(), Vec3::UnitZ()}, 0});
    sim->add_wall(Wall{PlaneWall{Vec3(-half, 0, 0), Vec3::UnitX()}, 0});
    sim->add_wall(Wall{PlaneWall{Vec3(half, 0, 0), -Vec3::UnitX()}, 0});
    std::vector<Vec3> sites;
    for (int z = 0; z < 4; ++z) {
      for (int x = 0; x < 7; ++x) {
        for (int y = 0; y < 7; ++y) sites.emplace_back((x - 3) * 2.2 * r, (y - 3) * 2.2 * r, (2 + 2.2 * z) * r);
      }
    }
    std::shuffle(sites.begin(), sites.end(), std::mt19937_64(11));
    for (size_t k = 0; k < sites.size(); ++k) {
      const Vec3 v(0.02 * std::sin(3.0 * k), 0.02 * std::cos(5.0 * k), -0.05);
      if (k % 5 == 0) {
        sim->add_clump(sites[k], Quat(Eigen::AngleAxisd(0.7 * k, Vec3::UnitZ())), v,
                       {{Vec3(-0.5 * r, 0, 0), 0.5 * r}, {Vec3(0.5 * r, 0, 0), 0.5 * r}}, 0);
      } else {
        sim->add_sphere(sites[k], v, r, 0);
      }
    }
    return sim;
  };
  const auto plain = bed(0), renumbered = bed(1);
  double worst_pos_m = 0.0, worst_omega = 0.0, omega_scale = 0.0;
  size_t moved = 0;
  for (int chunk = 0; chunk < 8; ++chunk) {
    for (int i = 0; i < 250; ++i) plain->step(), renumbered->step();
    const Bodies& a = plain->bodies();
    const Bodies& b = renumbered->bodies();
    ASSERT_EQ(a.size(), b.size());
    std::vector<size_t> index_of(b.size());
    for (size_t k = 0; k < b.size(); ++k) index_of[b.id[k]] = k;
    moved = 0;
    for (size_t k = 0; k < a.size(); ++k) {
      const size_t m = index_of[a.id[k]];
      moved += m != k;
      worst_pos_m = std::max(worst_pos_m, (a.pos[k] - b.pos[m]).norm());
      worst_omega = std::max(worst_omega, (a.omega[k] - b.omega[m]).norm());
      omega_scale = std::max(omega_scale, a.omega[k].norm());
    }
    EXPECT_EQ(plain->stats().active_contacts, renumbered->stats().active_contacts) << "step " << plain->stats().steps;
  }
  std::printf("renumbered bed: %llu steps, %llu builds, %zu of %zu bodies renumbered, %u contacts, worst position "
              "difference %.3g r, worst spin difference %.3g of the largest spin %.3g rad/s\n",
              static_cast<unsigned long long>(renumbered->stats().steps),
              static_cast<unsigned long long>(renumbered->stats().neighbor_builds), moved,
              renumbered->bodies().size(), renumbered->stats().active_contacts, worst_pos_m / r,
              worst_omega / omega_scale, omega_scale);
  // The renumbering happened, often, over contacts that carry history.
  EXPECT_GT(renumbered->stats().neighbor_builds, 50u);
  EXPECT_GT(moved, renumbered->bodies().size() / 2);
  EXPECT_GT(renumbered->stats().active_contacts, 100u);
  EXPECT_LT(worst_pos_m, 1e-10 * r);
  EXPECT_LT(worst_omega, 1e-10 * omega_scale);
}
