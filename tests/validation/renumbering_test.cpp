// Renumbering bodies by neighbor-search cell (reorder_interval_builds)
// moves every body, its spheres, its wall contacts and its pairs' history to new
// indices: runs with and without it agree to round-off.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <random>

#include "server/dem/simulation.h"
#include "server/dem/timestep.h"

using namespace snowpile::dem;

namespace {

constexpr double kScale = 1e-3;  // E/1000 with eq. 3.4: fast, and the laws are the same
const MaterialProps kIce{"ice", 9.7e9 * kScale, 0.31, 920.0};

InteractionTable ice_table(double sliding_friction, double rolling_friction) {
  InteractionTable table({kIce});
  table.set(0, 0, {0.218 * std::pow(kScale, 0.4), sliding_friction, rolling_friction, 1.0});
  return table;
}

// One thread (the checks are about order, not threads), a fixed skin.
SimulationConfig config_for(double r, double skin_m, uint32_t reorder_interval_builds) {
  SimulationConfig c;
  c.time_step_s = 0.2 * rayleigh_time_step_s(r, kIce.density_kg_m3, kIce.youngs_modulus_pa, kIce.poisson_ratio);
  c.contact.restitution = contact::RestitutionKind::kHiga;
  c.neighbor_skin_m = skin_m;
  c.threads = 1;
  c.reorder_interval_builds = reorder_interval_builds;
  return c;
}

}  // namespace

// Renumbering the bodies by neighbor-search cell (reorder_interval_builds)
// moves every body, its spheres, its wall contacts and its pairs' history to new
// indices. A bed dropped in random creation order onto a floor, spheres and
// two-sphere clumps with JKR contacts and loaded Mindlin springs, runs the same
// with a renumbering at every build as without: only the order the forces add
// up in differs, a round-off of 1e-16 r. Later in the pour a contact decided
// one step apart (a detachment, a slip) lifts any such difference to 1e-4 r in
// a few hundred steps (2,000-2,250 here), as a chaotic pour does, so the check
// ends before that; a lost or misplaced history shows at once.
TEST(Renumbering, ABedDroppedInRandomOrderKeepsEveryContactAndItsHistory) {
  const double r = 0.25e-3;
  auto bed = [&](uint32_t reorder_interval_builds) {
    // A thin skin: a rebuild every few dozen steps.
    auto sim = std::make_unique<Simulation>(config_for(r, 0.05 * r, reorder_interval_builds), ice_table(0.3, 0.1));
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
  EXPECT_LT(worst_pos_m, 1e-12 * r);  // measured 7e-14 r; a lost history is 1e-2 r
  EXPECT_LT(worst_omega, 1e-10 * omega_scale);  // measured 4e-12
}

// A grain stuck by JKR to the side of a fixed grain that is carried sideways
// (a kinematic body): its weight, tangential to the contact, loads the
// tangential and rolling springs. Both start in one cell of the sort, the
// loose grain first; once it crosses into the next cell ahead, the sort puts
// the carrier first, and the pair's history must be kept from the other side
// (its springs change sign). With and without renumbering the grain hangs the
// same to round-off; left unturned, the springs push it the wrong way (checked
// by breaking it).
TEST(Renumbering, AGrainHangingOnACarriedGrainKeepsItsLoadedSpringsWhenTheirOrderFlips) {
  const double r = 0.25e-3, u = 0.0005, skin = 0.01 * r;
  const double cell = 2.0 * r + skin;  // the sort's cell with a fixed skin
  const Vec3 carrier_start(4.0 * cell + 0.005 * r, 4.5 * cell, 4.5 * cell);
  const Vec3 grain_start = carrier_start + Vec3(1.999 * r, 0, 0);  // 0.006 r short of the next cell
  auto hanging = [&](uint32_t reorder_interval_builds) {
    SimulationConfig c = config_for(r, skin, reorder_interval_builds);
    c.contact.rolling = contact::RollingKind::kEpsd;
    auto sim = std::make_unique<Simulation>(c, ice_table(0.5, 0.5));
    sim->add_sphere(Vec3::Zero(), Vec3::Zero(), r, 0, 0, Motion::kKinematic);  // pins the sort's grid
    sim->add_sphere(grain_start, Vec3(u, 0, 0), r, 0);
    sim->add_sphere(carrier_start, Vec3(u, 0, 0), r, 0, 0, Motion::kKinematic);
    return sim;
  };
  const auto plain = hanging(0), renumbered = hanging(1);
  const uint64_t grain_id = renumbered->bodies().id[1];
  uint64_t flipped_at_step = 0;
  for (int i = 0; i < 8000; ++i) {
    plain->step(), renumbered->step();
    if (!flipped_at_step && renumbered->bodies().id[1] != grain_id) flipped_at_step = renumbered->stats().steps;
    ASSERT_EQ(renumbered->stats().active_contacts, 1u) << "the grain must stay on, step " << i;
  }
  const size_t k = renumbered->bodies().id[1] == grain_id ? 1 : 2;
  const double sag_m = grain_start.z() - plain->bodies().pos[1].z();
  const double worst_pos_m = (plain->bodies().pos[1] - renumbered->bodies().pos[k]).norm();
  const double worst_omega = (plain->bodies().omega[1] - renumbered->bodies().omega[k]).norm();
  std::printf("hanging grain: %llu steps, %llu builds, order flipped at step %llu, carried %.3g r, sagged %.3g r, "
              "position difference %.3g r, spin difference %.3g rad/s\n",
              static_cast<unsigned long long>(renumbered->stats().steps),
              static_cast<unsigned long long>(renumbered->stats().neighbor_builds),
              static_cast<unsigned long long>(flipped_at_step), (plain->bodies().pos[2] - carrier_start).norm() / r,
              sag_m / r, worst_pos_m / r, worst_omega);
  EXPECT_GT(flipped_at_step, 0u);
  EXPECT_LT(flipped_at_step, 6000u);
  // Measured 0 for both; unturned springs put the grain 4e-4 r off (its spin
  // stays within 1e-14 rad/s even then, so the position is what tells).
  EXPECT_LT(worst_pos_m, 1e-12 * r);
  EXPECT_LT(worst_omega, 1e-12);
}

// The step forms the velocities the dashpots see (synchronized Verlet's
// estimate) in its drift pass, before the neighbor list's rebuild, whose curve
// sort may renumber the bodies. Grains dropped onto a floor one by one, each at
// the corner the sort puts first: every sort after an addition moves the newest
// grain to index 0 and all the others one on, while they bounce. With the sort
// at every build the bounces must stay those of the unsorted run to round-off;
// an estimate left in the old order hands each grain its neighbour's velocity
// (checked by breaking it).
TEST(Renumbering, TheDashpotsKeepTheirOwnGrainsVelocitiesThroughASortThatMovesEveryGrain) {
  const double r = 0.25e-3;
  auto drop = [&](uint32_t reorder_interval_builds) {
    auto sim = std::make_unique<Simulation>(config_for(r, 0.05 * r, reorder_interval_builds), ice_table(0.3, 0.1));
    sim->add_wall(Wall{PlaneWall{Vec3::Zero(), Vec3::UnitZ()}, 0});
    return sim;
  };
  const auto plain = drop(0), renumbered = drop(1);
  uint64_t sorts_moving_all = 0;
  double worst_pos_m = 0.0;
  for (int grain = 0; grain < 12; ++grain) {
    // Lower and farther out in x and y than every grain before it: the sort's
    // first cell.
    const Vec3 at(-3.0 * r * grain, -3.0 * r * grain, 1.3 * r);
    const Vec3 v(0.0, 0.0, -0.05 - 0.01 * grain);
    plain->add_sphere(at, v, r, 0);
    renumbered->add_sphere(at, v, r, 0);
    const uint64_t newest = renumbered->bodies().id.back();
    for (int i = 0; i < 150; ++i) plain->step(), renumbered->step();
    sorts_moving_all += grain > 0 && renumbered->bodies().id.front() == newest;
    std::vector<size_t> index_of(renumbered->bodies().size());
    for (size_t k = 0; k < index_of.size(); ++k) index_of[renumbered->bodies().id[k]] = k;
    const Bodies& a = plain->bodies();
    const Bodies& b = renumbered->bodies();
    for (size_t k = 0; k < a.size(); ++k) {
      worst_pos_m = std::max(worst_pos_m, (a.pos[k] - b.pos[index_of[a.id[k]]]).norm());
    }
  }
  std::printf("dropped grains: %llu steps, %llu builds, %llu of 11 additions moved to the front, worst position "
              "difference %.3g r\n",
              static_cast<unsigned long long>(renumbered->stats().steps),
              static_cast<unsigned long long>(renumbered->stats().neighbor_builds),
              static_cast<unsigned long long>(sorts_moving_all), worst_pos_m / r);
  EXPECT_GE(sorts_moving_all, 10u);
  EXPECT_LT(worst_pos_m, 1e-12 * r);  // measured 0 (each grain touches the floor alone); broken, 0.025 r
}
