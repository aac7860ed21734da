// Where every body is one sphere, the drift, the kicks and the force reduction
// run over the 3-vectors as flat arrays of doubles (SimulationConfig::lane_passes).
// Each lane does the per-body code's operations in its order, so a scene moves
// to the last bit as under the per-body code: with dynamic, driven and frozen
// bodies, bodies added, removed, frozen, woken and renumbered along the way, on
// one thread and two, with drag and without, under either integrator.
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

struct Variant {
  int threads;
  bool synchronized_verlet;
  bool drag;
};

// A 3 x 3 x 2 heap of touching spheres on a floor, the middle one of its top
// layer frozen; 12 spheres falling onto it; a driven sphere sliding and spinning
// through the heap's side (it wakes the frozen one's neighbours' contacts).
std::unique_ptr<Simulation> scene(const Variant& v, bool lane_passes) {
  const MaterialProps ice{"ice", 9.7e9 * kScale, 0.31, 920.0};
  const double r = kRadiusM;
  SimulationConfig c;
  c.time_step_s = 0.2 * rayleigh_time_step_s(r, ice.density_kg_m3, ice.youngs_modulus_pa, ice.poisson_ratio);
  c.threads = v.threads;
  c.synchronized_verlet = v.synchronized_verlet;
  c.drag_enabled = v.drag;
  c.drag.air_velocity_m_s = Vec3(0.4, 0.0, 0.0);
  c.reorder_interval_builds = 2;
  c.lane_passes = lane_passes;
  c.parallel_work_min = 0;  // the team's reduction and passes on this small scene too
  InteractionTable table({ice});
  table.set(0, 0, {0.218 * std::pow(kScale, 0.4), 0.3, 0.1, 0.5});
  auto sim = std::make_unique<Simulation>(c, table);
  sim->add_wall(Wall{PlaneWall{Vec3::Zero(), Vec3::UnitZ()}, 0});
  const double pitch = 1.999 * r;
  for (int z = 0; z < 2; ++z) {
    for (int x = 0; x < 3; ++x) {
      for (int y = 0; y < 3; ++y) {
        sim->add_sphere(Vec3(x * pitch + z * 0.5 * pitch, y * pitch + z * 0.5 * pitch, r + z * std::sqrt(0.5) * pitch),
                        Vec3::Zero(), r, 0);
      }
    }
  }
  sim->freeze(13);
  for (int k = 0; k < 12; ++k) {
    sim->add_sphere(Vec3((k % 4) * 1.5 * r, (k / 4) * 1.5 * r, (7.0 + 2.5 * (k % 3)) * r), Vec3(0.05, 0.0, -0.4), r,
                    0);
  }
  const uint32_t driven = sim->add_sphere(Vec3(-2.5 * r, 2.0 * r, r), Vec3(0.2, 0.0, 0.0), r, 0, 0, Motion::kKinematic);
  sim->set_angular_velocity(driven, Vec3(0.0, 30.0, 5.0));
  return sim;
}

constexpr uint64_t kDrivenId = 30;  // after the 18 of the heap and the 12 falling

size_t index_of(const Simulation& sim, uint64_t id) {
  const auto& ids = sim.bodies().id;
  return std::find(ids.begin(), ids.end(), id) - ids.begin();
}

struct RunSummary {
  uint32_t most_contacts = 0;  // at once
  size_t frozen_before_the_second_freeze = 0;
};

// Along the way: a grain added, one removed, one of the heap frozen mid-run.
RunSummary run(Simulation& sim) {
  const double r = kRadiusM;
  RunSummary summary;
  for (int step = 0; step < 2000; ++step) {
    if (step == 200) sim.add_sphere(Vec3(0.75 * r, 0.75 * r, 16.0 * r), Vec3(0.0, 0.0, -0.5), r, 0);
    if (step == 450) sim.remove_bodies_if([&](uint32_t b) { return sim.bodies().id[b] == 20; });
    if (step == 1200) {
      summary.frozen_before_the_second_freeze = sim.frozen_count();
      sim.freeze(static_cast<uint32_t>(index_of(sim, 4)));
    }
    sim.step();
    summary.most_contacts = std::max(summary.most_contacts, sim.stats().active_contacts);
  }
  return summary;
}

void expect_same_bits(const Simulation& lanes, const Simulation& per_body) {
  const Bodies& a = lanes.bodies();
  const Bodies& b = per_body.bodies();
  ASSERT_EQ(a.size(), b.size());
  for (size_t k = 0; k < a.size(); ++k) {
    ASSERT_EQ(a.id[k], b.id[k]);
    ASSERT_EQ(a.motion[k], b.motion[k]) << "body id " << a.id[k];
    for (int c = 0; c < 3; ++c) {
      EXPECT_EQ(a.pos[k][c], b.pos[k][c]) << "body id " << a.id[k];
      EXPECT_EQ(a.vel[k][c], b.vel[k][c]) << "body id " << a.id[k];
      EXPECT_EQ(a.omega[k][c], b.omega[k][c]) << "body id " << a.id[k];
      EXPECT_EQ(a.ang_mom[k][c], b.ang_mom[k][c]) << "body id " << a.id[k];
      EXPECT_EQ(a.force[k][c], b.force[k][c]) << "body id " << a.id[k];
      EXPECT_EQ(a.torque[k][c], b.torque[k][c]) << "body id " << a.id[k];
      EXPECT_EQ(lanes.spheres().pos[k][c], per_body.spheres().pos[k][c]) << "body id " << a.id[k];
    }
  }
}

}  // namespace

TEST(LanePasses, MoveAMixedSceneToTheBitAsThePerBodyCode) {
  for (const Variant v : {Variant{1, true, false}, Variant{1, false, false}, Variant{1, true, true},
                          Variant{2, true, true}, Variant{2, false, false}}) {
    SCOPED_TRACE(testing::Message() << v.threads << " threads, synchronized " << v.synchronized_verlet << ", drag "
                                    << v.drag);
    const auto lanes = scene(v, true), per_body = scene(v, false);
    ASSERT_TRUE(lanes->lane_passes_apply());
    ASSERT_FALSE(per_body->lane_passes_apply());
    const RunSummary summary = run(*lanes);
    run(*per_body);
    // The scene did what it is for: the heap held its contacts, the frozen
    // grain was woken, the driven one moved.
    EXPECT_GT(summary.most_contacts, 40u);
    EXPECT_EQ(summary.frozen_before_the_second_freeze, 0u);
    const Bodies& bodies = lanes->bodies();
    const size_t driven = index_of(*lanes, kDrivenId);
    ASSERT_LT(driven, bodies.size());
    EXPECT_EQ(bodies.motion[driven], Motion::kKinematic);
    EXPECT_GT(bodies.pos[driven].x(), 0.0);
    expect_same_bits(*lanes, *per_body);
  }
}

TEST(LanePasses, AClumpTurnsThemOff) {
  auto sim = scene({1, true, false}, true);
  ASSERT_TRUE(sim->lane_passes_apply());
  sim->add_clump(Vec3(0.0, 0.0, 20.0 * kRadiusM), Quat::Identity(), Vec3::Zero(),
                 {{Vec3::Zero(), kRadiusM}, {Vec3(kRadiusM, 0.0, 0.0), kRadiusM}}, 0);
  EXPECT_FALSE(sim->lane_passes_apply());
  sim->step();
  sim->remove_bodies_if([&](uint32_t b) { return sim->bodies().sphere_count[b] > 1; });
  EXPECT_TRUE(sim->lane_passes_apply());
}
