// Two threads split the force pass into blocks of spheres holding equal shares
// of the spheres and of the listed pairs, two blocks a thread, and reduce the
// forces of their blocks' bodies (Simulation::compute_forces). A scene whose
// pairs crowd into a few of its spheres, as a pour's do, moves on two threads as
// on one: only the order the forces add up in differs.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <memory>

#include "server/dem/simulation.h"
#include "server/dem/timestep.h"

using namespace snowpile::dem;

namespace {

constexpr double kScale = 1e-3;
constexpr double kRadiusM = 0.25e-3;

// A heap of touching spheres (most of the pairs), `side` by `side` by `layers`,
// then `falling` spheres far apart above it (few pairs): equal blocks of spheres
// would give one thread the heap. Layers sit in the hollows of the one below (a
// stable stack; a simple cubic one buckles and lifts round-off by 10^2 a ten
// steps), each sphere 1e-3 r into its neighbours, near JKR's resting overlap.
// The falling ones start `drop_height_radii` above the floor, in layers of
// `side` by `side`, 3 r apart and 4 r above each other. Every `reorder_interval_builds`
// builds the bodies are sorted by cell (0: never). The team takes every step, however
// small the scene, unless `parallel_work_min` says otherwise.
std::unique_ptr<Simulation> pour(int threads, int side, int layers, int falling, double drop_height_radii,
                                 uint32_t reorder_interval_builds = 0, size_t parallel_work_min = 0) {
  const MaterialProps ice{"ice", 9.7e9 * kScale, 0.31, 920.0};
  const double r = kRadiusM;
  SimulationConfig c;
  c.time_step_s = 0.2 * rayleigh_time_step_s(r, ice.density_kg_m3, ice.youngs_modulus_pa, ice.poisson_ratio);
  c.contact.restitution = contact::RestitutionKind::kHiga;
  c.threads = threads;
  c.reorder_interval_builds = reorder_interval_builds;
  c.parallel_work_min = parallel_work_min;
  InteractionTable table({ice});
  // Frictionless: a contact at the sliding limit one step sooner on one thread
  // than on the other lifts round-off to 1e-6 r within 100 steps.
  table.set(0, 0, {0.218 * std::pow(kScale, 0.4), 0.0, 0.0, 1.0});
  auto sim = std::make_unique<Simulation>(c, table);
  sim->add_wall(Wall{PlaneWall{Vec3::Zero(), Vec3::UnitZ()}, 0});
  const double pitch = 1.999 * r;
  for (int z = 0; z < layers; ++z) {
    const double shift = (z % 2) * 0.5 * pitch;
    for (int x = 0; x < side; ++x) {
      for (int y = 0; y < side; ++y) {
        sim->add_sphere(Vec3(x * pitch + shift, y * pitch + shift, r + z * std::sqrt(0.5) * pitch), Vec3::Zero(), r, 0);
      }
    }
  }
  const int per_layer = side * side;
  for (int k = 0; k < falling; ++k) {
    sim->add_sphere(Vec3((k % side) * 3.0 * r, (k / side % side) * 3.0 * r,
                         (drop_height_radii + 4.0 * (k / per_layer)) * r),
                    Vec3(0, 0, -0.3), r, 0);
  }
  return sim;
}

// The largest distance between the same body in two runs.
double largest_gap_m(const Simulation& a, const Simulation& b) {
  double worst_m = 0.0;
  for (size_t k = 0; k < a.bodies().size(); ++k) {
    worst_m = std::max(worst_m, (a.bodies().pos[k] - b.bodies().pos[k]).norm());
  }
  return worst_m;
}

}  // namespace

TEST(ForcePass, TwoThreadsSplitByPairsMoveAPourAsOneThreadDoes) {
  const double r = kRadiusM;
  // Three threads take the reduction's path for teams of any size (the buffers
  // read from the team's records, not copied in).
  const auto one = pour(1, 6, 5, 180, 14.0), two = pour(2, 6, 5, 180, 14.0), three = pour(3, 6, 5, 180, 14.0);
  double worst_m = 0.0, worst_three_m = 0.0;
  for (int i = 0; i < 600; ++i) {
    one->step(), two->step(), three->step();
    ASSERT_EQ(two->step_threads(), 2);
    ASSERT_EQ(three->step_threads(), 3);
    worst_m = std::max(worst_m, largest_gap_m(*one, *two));
    worst_three_m = std::max(worst_three_m, largest_gap_m(*one, *three));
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

TEST(ForcePass, TwoThreadsShareThePerBodyPassesOfALargePourAsOneThreadDoes) {
  // The drift, the kick and the rebuild check run on every thread of the step,
  // as the force pass does, each over the bodies of its blocks of the force loop
  // (Simulation::body_ranges).
  const double r = kRadiusM;
  const auto one = pour(1, 16, 12, 1200, 26.0, 2), two = pour(2, 16, 12, 1200, 26.0, 2);
  ASSERT_EQ(two->step_threads(), 2);
  double worst_m = 0.0;
  for (int i = 0; i < 300; ++i) {
    one->step(), two->step();
    worst_m = std::max(worst_m, largest_gap_m(*one, *two));
  }
  // The falling spheres keep the list moving: it is rebuilt inside the run (5
  // builds), every second build sorts the bodies by cell, so they are no
  // longer in the order they were added.
  EXPECT_GT(two->stats().neighbor_builds, 2u);
  EXPECT_FALSE(std::is_sorted(two->bodies().id.begin(), two->bodies().id.end()));
  EXPECT_EQ(one->stats().active_contacts, two->stats().active_contacts);
  // Measured 1.1e-14 r over the 300 steps. Here the second thread's back block is
  // empty (the first thread takes the front of the heap and the falling spheres).
  // With the second thread's front block left out of every per-body pass: 24 r;
  // with the first thread's back block left out of the reduction: 0.013 r; with
  // the rebuild check on two threads never asking for a build: one build, 24 r.
  EXPECT_LT(worst_m, 1e-12 * r);
}

TEST(ForcePass, ASmallStepRunsOnOneThreadAndTheTeamTakesOverAsTheSceneGrows) {
  // Below SimulationConfig::parallel_work_min bodies and listed pairs (the
  // default) a step runs on one thread whatever the run's threads: a run on two
  // then has the one-thread run's bits. Spheres added mid-run bring in the team,
  // its row split and its buffers, and the run goes on as one thread's does but
  // for round-off.
  const double r = kRadiusM;
  const size_t parallel_work_min = SimulationConfig{}.parallel_work_min;
  const auto one = pour(1, 4, 4, 0, 0.0, 0, parallel_work_min), two = pour(2, 4, 4, 0, 0.0, 0, parallel_work_min);
  for (int i = 0; i < 100; ++i) {
    one->step(), two->step();
    ASSERT_EQ(two->step_threads(), 1);
  }
  EXPECT_EQ(largest_gap_m(*one, *two), 0.0);
  // 2,000 spheres 3 r apart, far above the heap: the scene passes the threshold.
  for (auto* sim : {one.get(), two.get()}) {
    for (int k = 0; k < 2000; ++k) {
      sim->add_sphere(Vec3((k % 20) * 3.0 * r, (k / 20 % 20) * 3.0 * r, (30.0 + 4.0 * (k / 400)) * r),
                      Vec3(0, 0, -0.3), r, 0);
    }
  }
  ASSERT_GE(two->bodies().size() + two->listed_pairs(), parallel_work_min);
  double worst_m = 0.0;
  for (int i = 0; i < 200; ++i) {
    one->step(), two->step();
    ASSERT_EQ(two->step_threads(), 2);
    worst_m = std::max(worst_m, largest_gap_m(*one, *two));
  }
  EXPECT_EQ(one->stats().active_contacts, two->stats().active_contacts);
  EXPECT_LT(worst_m, 1e-12 * r);
}
