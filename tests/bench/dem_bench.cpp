// Speed of the DEM core (label `bench`, not in the default suite):
//   ./build/tests/bench/dem_bench --benchmark_counters_tabular=true
// Counters: particle_steps_per_s (what the issue compares), contacts per particle,
// contact_steps_per_s (each touching pair once a step).
#include <benchmark/benchmark.h>

#include <omp.h>

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <random>
#include <thread>
#include <vector>

#include "server/dem/contact/effective.h"
#include "server/dem/contact/pair_model.h"
#include "server/dem/forces/drag.h"
#include "server/dem/io/particles_io.h"
#include "server/dem/neighbor/verlet_list.h"
#include "server/dem/parallel.h"
#include "server/dem/scenes/repose.h"
#include "server/dem/simulation.h"
#include "server/dem/timestep.h"
#include "server/jobs/presets.h"
#include "server/jobs/spec.h"

using namespace snowpile;
using namespace snowpile::dem;

namespace {

constexpr double kRadiusM = 300e-6;
constexpr double kScale = 1e-3;  // E/1000 with eq. 3.4, as the quick preset

// `count` things over the benchmark's time, as a rate.
benchmark::Counter per_second(double count) { return benchmark::Counter(count, benchmark::Counter::kIsRate); }

const MaterialProps kIce{"ice", 9.7e9 * kScale, 0.31, 920.0};

// Where each unit of work's time went (StepTimes since `before`, over `units`), in
// ns: the contact loop, the rest of the force pass (the reduction, body forces and
// closing kick), the drift and the neighbor list.
void add_section_counters(benchmark::State& state, const StepTimes& now, const StepTimes& before, double units) {
  const double ns_each = 1e9 / units;
  const double contacts_s = now.contacts_s - before.contacts_s;
  state.counters["contact_loop_ns"] = contacts_s * ns_each;
  state.counters["rest_of_force_ns"] = ((now.force_s - before.force_s) - contacts_s) * ns_each;
  state.counters["drift_ns"] = (now.drift_s - before.drift_s) * ns_each;
  state.counters["neighbor_ns"] = (now.neighbor_s - before.neighbor_s) * ns_each;
}

// Ice on ice at E/1000 with eq. 3.4's adhesion.
InteractionTable ice_table(double restitution = 1.0) {
  InteractionTable table({kIce});
  table.set(0, 0, {0.218 * std::pow(kScale, 0.4), 0.1, 0.1, restitution});
  return table;
}

// A scene of kRadiusM ice grains (ice_table), 0.2 of the Rayleigh step, on config
// `c`'s other settings.
Simulation ice_scene(SimulationConfig c) {
  c.time_step_s =
      0.2 * rayleigh_time_step_s(kRadiusM, kIce.density_kg_m3, kIce.youngs_modulus_pa, kIce.poisson_ratio);
  return Simulation(c, ice_table());
}

// The overlap at which a JKR contact of `pair` and effective radius r_eff_m carries
// no force: eq. 2.15 vanishes at a^3 = 9/4 a0^3, and eq. 2.16 gives its overlap.
double jkr_rest_overlap_m(const contact::PairParams& pair, double r_eff_m) {
  const contact::JkrAdhesion::Params p{pair.e_eff_pa, r_eff_m, pair.work_of_adhesion_j_m2};
  return contact::JkrAdhesion::overlap_m(p, std::cbrt(2.25) * contact::JkrAdhesion::zero_overlap_radius_m(p));
}

// A settled bed: spheres on a face-centred cubic lattice, each touching its
// twelve neighbours at the overlap where JKR carries no force (the bottom layer
// the floor likewise), in a box under gravity. At a spacing of exactly two radii
// round-off decided which neighbours touched: 5.6, 5.5 and 4.8 contacts a
// particle after the first step at 10^3, 10^4 and 10^5, and adhesion then drew
// the bed together while it was timed (docs/performance.md, nineteenth round).
// `shuffled`: created in random order, as a poured pile's grains are (each lands
// far in memory from its neighbours), instead of the lattice's own order;
// `reorder_interval_builds` as SimulationConfig's (0: bodies stay in that order).
Simulation settled_bed(size_t count, int threads, bool shuffled = false, uint32_t reorder_interval_builds = 0) {
  SimulationConfig c;
  c.contact.restitution = contact::RestitutionKind::kHiga;
  c.threads = threads;
  c.max_overlap_ratio = 0.2;
  c.reorder_interval_builds = reorder_interval_builds;
  Simulation sim = ice_scene(c);
  // A square base about as wide as the bed is deep.
  const contact::PairParams& ice_on_ice = sim.interactions().pair(0, 0);
  const double spacing_m =
      2.0 * kRadiusM - jkr_rest_overlap_m(ice_on_ice, contact::effective_radius(kRadiusM, kRadiusM));
  const double a = spacing_m * std::sqrt(2.0);  // FCC cube side for neighbours spacing_m apart
  const int cells = static_cast<int>(std::ceil(std::cbrt(count / 4.0)));
  const double half = 0.5 * cells * a + kRadiusM;
  sim.add_wall(Wall{PlaneWall{Vec3(0, 0, -(kRadiusM - jkr_rest_overlap_m(ice_on_ice, kRadiusM))), Vec3::UnitZ()}, 0});
  sim.add_wall(Wall{PlaneWall{Vec3(-half, 0, 0), Vec3::UnitX()}, 0});
  sim.add_wall(Wall{PlaneWall{Vec3(half, 0, 0), -Vec3::UnitX()}, 0});
  sim.add_wall(Wall{PlaneWall{Vec3(0, -half, 0), Vec3::UnitY()}, 0});
  sim.add_wall(Wall{PlaneWall{Vec3(0, half, 0), -Vec3::UnitY()}, 0});
  const Vec3 basis[4] = {Vec3(0, 0, 0), Vec3(0.5, 0.5, 0), Vec3(0.5, 0, 0.5), Vec3(0, 0.5, 0.5)};
  std::vector<Vec3> sites;
  for (int z = 0; sites.size() < count; ++z) {
    for (int x = 0; x < cells && sites.size() < count; ++x) {
      for (int y = 0; y < cells && sites.size() < count; ++y) {
        for (const auto& b : basis) {
          if (sites.size() == count) break;
          sites.push_back((Vec3(x, y, z) + b) * a - Vec3(0.5 * cells * a - 0.25 * a, 0.5 * cells * a - 0.25 * a, 0));
        }
      }
    }
  }
  if (shuffled) std::shuffle(sites.begin(), sites.end(), std::mt19937_64(7));
  for (const Vec3& p : sites) sim.add_sphere(p, Vec3::Zero(), kRadiusM, 0);
  for (int i = 0; i < 200; ++i) sim.step();  // contacts formed, first rebuilds done
  return sim;
}

void BM_SettledBed(benchmark::State& state) {
  const auto count = static_cast<size_t>(state.range(0));
  const int threads = static_cast<int>(state.range(1));
  Simulation sim = settled_bed(count, threads, state.range(2) != 0, static_cast<uint32_t>(state.range(3)));
  const uint64_t steps0 = sim.stats().particle_steps;
  const StepTimes times0 = sim.step_times();
  for (auto _ : state) sim.step();
  const double particle_steps = static_cast<double>(sim.stats().particle_steps - steps0);
  state.counters["particle_steps_per_s"] = per_second(particle_steps);
  // Where a particle-step's time goes.
  add_section_counters(state, sim.step_times(), times0, particle_steps);
  // The coordination number: a wall contact counts once, for its grain.
  state.counters["contacts_per_particle"] = sim.mean_coordination();
  // The beds differ in contacts a particle (a small bed has more of its grains on
  // its faces): a contact costs most of a step, so this rate shows what the size
  // alone does (the last step's contacts; a bed at rest keeps them).
  const double contacts = static_cast<double>(sim.stats().active_contacts);
  state.counters["contact_steps_per_s"] = per_second(contacts * particle_steps / static_cast<double>(count));
}
BENCHMARK(BM_SettledBed)
    ->ArgNames({"particles", "threads", "shuffled", "reorder"})
    ->Args({1000, 1, 0, 0})
    ->Args({1000, 2, 0, 0})
    ->Args({3000, 1, 0, 0})
    ->Args({3000, 2, 0, 0})
    ->Args({10000, 1, 0, 0})
    ->Args({100000, 1, 0, 0})
    ->Args({100000, 2, 0, 0})
    ->Args({10000, 2, 0, 0})
    ->Args({10000, 1, 1, 0})
    ->Args({100000, 1, 1, 0})
    ->Args({100000, 2, 1, 0})
    ->Args({100000, 1, 0, 20})
    ->Args({100000, 1, 1, 20})
    ->Args({100000, 2, 1, 20})
    ->Unit(benchmark::kMillisecond)
    ->MinTime(2.0);

// One neighbor-list build on its own: `count` grains of kRadiusM scattered at
// random through a cube at a solid fraction of 0.5, as in a pile, each reaching
// 0.1 r (a grain at rest) under a skin of 1.2 r (where the falling grains of a
// pour hold it: docs/performance.md, eighth round), so the cells are as wide
// as a pour's and hold as many grains.
void BM_NeighborRebuild(benchmark::State& state) {
  const auto count = static_cast<size_t>(state.range(0));
  const double side_m = std::cbrt(static_cast<double>(count) * (4.0 / 3.0) * M_PI * std::pow(kRadiusM, 3) / 0.5);
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> along(0.0, side_m);
  Spheres spheres;
  for (size_t k = 0; k < count; ++k) {
    const double z = along(rng), y = along(rng), x = along(rng);  // one by one: see Hopper::fill
    spheres.pos.emplace_back(x, y, z);
    spheres.offset.push_back(Vec3::Zero());
    spheres.radius.push_back(kRadiusM);
    spheres.body.push_back(static_cast<uint32_t>(k));
    spheres.material.push_back(0);
  }
  const std::vector<double> reach_m(count, 0.1 * kRadiusM);
  VerletList list(1.2 * kRadiusM);
  for (auto _ : state) list.rebuild(spheres, {}, reach_m, static_cast<int>(state.range(1)));
  state.counters["pairs_per_grain"] = static_cast<double>(list.pair_count()) / static_cast<double>(count);
  state.counters["grains_per_s"] = per_second(static_cast<double>(state.iterations() * count));
}
BENCHMARK(BM_NeighborRebuild)
    ->ArgNames({"particles", "threads"})
    ->Args({10000, 1})
    ->Args({10000, 2})
    ->Unit(benchmark::kMillisecond);

// The whole bed frozen (section 3.5.2): what a pile that has come to rest costs.
void BM_FrozenBed(benchmark::State& state) {
  const auto count = static_cast<size_t>(state.range(0));
  Simulation sim = settled_bed(count, 1);
  for (uint32_t b = 0; b < sim.bodies().size(); ++b) sim.freeze(b);
  for (auto _ : state) sim.step();
  state.counters["steps_per_s"] = per_second(static_cast<double>(state.iterations()));
}
BENCHMARK(BM_FrozenBed)->ArgNames({"particles"})->Arg(10000)->Unit(benchmark::kMillisecond)->MinTime(1.0);

// Grains falling apart, as most of a pour's are (no contact; the per-body passes,
// the rows and the rebuilds are the work): `count` spheres 3 r apart on a cubic
// lattice, falling at 0.5 m/s. `lanes`: SimulationConfig::lane_passes, the
// per-body passes over flat lanes (1) or body by body (0), the same bits
// (docs/performance.md, sixteenth round). `drag`: air drag off (0), or on with its
// factor computed every `drag` steps (SimulationConfig::drag_refresh_steps): 1,
// every step, whose cost a falling grain's step then mostly is (thirty-ninth
// round); 16, the specs' default since the forty-seventh round.
void BM_FallingGrains(benchmark::State& state) {
  const auto count = static_cast<size_t>(state.range(0));
  SimulationConfig c;
  c.threads = 1;
  c.lane_passes = state.range(1) != 0;
  c.drag_enabled = state.range(2) != 0;
  c.drag_refresh_steps = static_cast<uint32_t>(std::max<int64_t>(1, state.range(2)));
  Simulation sim = ice_scene(c);
  const int side = static_cast<int>(std::ceil(std::cbrt(static_cast<double>(count))));
  for (size_t k = 0; k < count; ++k) {
    const Vec3 site(static_cast<double>(k % side), static_cast<double>(k / side % side),
                    static_cast<double>(k / (side * side)));
    sim.add_sphere(3.0 * kRadiusM * site, Vec3(0, 0, -0.5), kRadiusM, 0);
  }
  for (auto _ : state) sim.step();
  state.counters["particle_steps_per_s"] = per_second(static_cast<double>(state.iterations() * count));
}
BENCHMARK(BM_FallingGrains)
    ->ArgNames({"particles", "lanes", "drag"})
    ->Args({10000, 0, 0})
    ->Args({10000, 1, 0})
    ->Args({10000, 1, 1})
    ->Args({10000, 1, 16})
    ->Args({10000, 0, 16})
    ->Args({1000, 1, 0})
    ->Args({1000, 1, 1})
    ->Args({1000, 1, 16})
    ->Unit(benchmark::kMillisecond)
    ->MinTime(1.0);

// Air drag on one body (eqs. 2.22-2.25): grains of the thesis's sizes falling at
// 0-1.5 m/s (Re up to about 100), one in ten at rest (Stokes).
void BM_DragForce(benchmark::State& state) {
  constexpr size_t kBodies = 4096;
  std::vector<Vec3> velocity(kBodies);
  std::vector<double> radius(kBodies);
  std::mt19937 rng(1);
  std::uniform_real_distribution<double> sideways(-0.05, 0.05), down(0.0, 1.5);
  for (size_t i = 0; i < kBodies; ++i) {
    if (i % 10 == 0) {
      velocity[i] = Vec3(sideways(rng) * 1e-3, 0, 0);
    } else {
      const double vz = -down(rng), vy = sideways(rng), vx = sideways(rng);  // one by one: see Hopper::fill
      velocity[i] = Vec3(vx, vy, vz);
    }
    radius[i] = 225e-6 + 190e-6 * static_cast<double>(i % 5) / 4.0;
  }
  const Drag drag{DragParams{}};
  for (auto _ : state) {
    Vec3 total = Vec3::Zero();
    for (size_t i = 0; i < kBodies; ++i) total += drag.force(velocity[i], radius[i]);
    benchmark::DoNotOptimize(total);
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations() * kBodies));
}
BENCHMARK(BM_DragForce)->Unit(benchmark::kMicrosecond);

// One contact law evaluation (contact::evaluate_contact), on its own: 4,096 JKR
// contacts of 200 um ice grains at E/1000, each breathing in and out around its
// own resting overlap (0.2 JKR overlap units either way, a 400-step period, with
// relative velocities and spins in phase), so that the warm-started root moves
// 1e-4 to 1e-3 of itself a step, as in a pile (docs/performance.md, fourteenth
// round). The same inputs every run, so that a change to the laws is timed
// without a change of trajectory. `matched`: the laws set to LAMMPS's
// (tests/bench/lammps/compare.sh); otherwise the defaults (end-point JKR, CDT
// rolling, Higa restitution) as the presets use.
void BM_ContactLaw(benchmark::State& state) {
  constexpr size_t kContacts = 4096;
  constexpr double kGrainRadiusM = 200e-6;
  constexpr int kPeriodSteps = 400;
  const MaterialProps& ice = kIce;
  const InteractionTable table = ice_table(0.6);
  const contact::PairParams& pair = table.pair(0, 0);
  contact::ContactOptions options;
  if (state.range(0) != 0) {
    options.jkr_detach = contact::JkrDetachRule::kMaxTension;
    options.friction_cap = contact::FrictionCapKind::kShiftedPulloff;
    options.tangential_slip = contact::TangentialSlipKind::kTotalForce;
    options.rolling = contact::RollingKind::kSds;
    options.sds_rolling_stiffness_n_m = 1.31;
    options.sds_rolling_damping_n_s_m = 8.5e-5;
    options.restitution = contact::RestitutionKind::kConstant;
  }
  const double r_eff_m = contact::effective_radius(kGrainRadiusM, kGrainRadiusM);
  const double mass_kg = ice.density_kg_m3 * 4.0 / 3.0 * kPi * std::pow(kGrainRadiusM, 3);
  const double inertia_kg_m2 = 0.4 * mass_kg * kGrainRadiusM * kGrainRadiusM;
  const double about_contact_kg_m2 = inertia_kg_m2 + mass_kg * kGrainRadiusM * kGrainRadiusM;
  const double dt_s =
      0.2 * rayleigh_time_step_s(kGrainRadiusM, ice.density_kg_m3, ice.youngs_modulus_pa, ice.poisson_ratio);
  const double overlap_unit_m =
      contact::JkrAdhesion::overlap_unit_m({pair.e_eff_pa, r_eff_m, pair.work_of_adhesion_j_m2});
  struct Breathing {
    double rest_overlap;  // JKR units
    double cos_phase, sin_phase;
    Vec3 velocity_m_s, spin_rad_s;  // amplitudes
  };
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> unit(-1.0, 1.0), rest(0.2, 2.5), phase(0.0, 2.0 * kPi);
  std::vector<contact::ContactInput> inputs(kContacts);
  std::vector<Breathing> breathing(kContacts);
  std::vector<contact::ContactState> states(kContacts);
  std::vector<Vec3> rolling_moments(kContacts, Vec3::Zero());
  for (size_t k = 0; k < kContacts; ++k) {
    auto& in = inputs[k];
    const double ny = unit(rng), nx = unit(rng);  // one by one: see Hopper::fill
    in.normal = Vec3(nx, ny, 1.0).normalized();
    in.r_eff_m = r_eff_m;
    in.m_eff_kg = contact::effective_mass(mass_kg, mass_kg);
    in.rolling_inertia_kg_m2 = 0.5 * about_contact_kg_m2;
    in.rolling_compliance = 2.0 * kGrainRadiusM / about_contact_kg_m2;
    in.dt_s = dt_s;
    const double p = phase(rng);
    const double rest_overlap = rest(rng);
    const double az = unit(rng), ay = unit(rng), ax = unit(rng);  // one by one: see Hopper::fill
    const double bz = unit(rng), by = unit(rng), bx = unit(rng);
    breathing[k] = {rest_overlap, std::cos(p), std::sin(p), 1e-4 * Vec3(ax, ay, az), 0.1 * Vec3(bx, by, bz)};
  }
  // Each step turns every contact's phase by one step of the period.
  const double turn_cos = std::cos(2.0 * kPi / kPeriodSteps), turn_sin = std::sin(2.0 * kPi / kPeriodSteps);
  for (auto _ : state) {
    Vec3 total = Vec3::Zero();
    for (size_t k = 0; k < kContacts; ++k) {
      auto& b = breathing[k];
      const double c = b.cos_phase * turn_cos - b.sin_phase * turn_sin;
      b.sin_phase = b.sin_phase * turn_cos + b.cos_phase * turn_sin;
      b.cos_phase = c;
      auto& in = inputs[k];
      in.overlap_m = (b.rest_overlap + 0.2 * b.sin_phase) * overlap_unit_m;
      in.lever_i_m = kGrainRadiusM - 0.5 * in.overlap_m;
      in.lever_j_m = in.lever_i_m;
      in.v_rel = b.cos_phase * b.velocity_m_s;
      in.slip_rel = in.v_rel;
      in.omega_rel = b.cos_phase * b.spin_rad_s;
      total += contact::evaluate_contact(options, pair, in, states[k], rolling_moments[k]).force_on_i;
    }
    benchmark::DoNotOptimize(total);
  }
  state.SetItemsProcessed(static_cast<int64_t>(state.iterations() * kContacts));
}
BENCHMARK(BM_ContactLaw)->ArgNames({"matched"})->Arg(0)->Arg(1)->Unit(benchmark::kMicrosecond);

// A pouring pile: the quick preset for its first `max_time` simulated seconds,
// against fall height (mm) and platform diameter (mm).
void BM_PouringPile(benchmark::State& state) {
  auto spec = jobs::parse_spec_json(jobs::presets().at("quick"));
  auto* r = spec.mutable_repose();
  r->set_fall_height_m(state.range(0) * 1e-3);
  r->set_platform_diameter_m(state.range(1) * 1e-3);
  r->set_hopper_side_m(state.range(1) * 1e-3);
  r->mutable_stop()->set_max_time_s(0.25);
  r->mutable_numerics()->set_threads(static_cast<uint32_t>(state.range(2)));
  const auto scene = jobs::to_repose_scene(jobs::canonicalize(spec), nullptr, "");
  double particle_steps = 0.0, wall = 0.0, pile = 0.0;
  for (auto _ : state) {
    const auto out = run_repose(scene);
    particle_steps += static_cast<double>(out.stats.particle_steps);
    wall += out.wall_time_s;
    pile = static_cast<double>(out.pile_particle_count);
  }
  state.counters["particle_steps_per_s"] = particle_steps / wall;
  state.counters["pile_particles"] = pile;
}
BENCHMARK(BM_PouringPile)
    ->ArgNames({"fall_mm", "platform_mm", "threads"})
    ->Args({20, 10, 1})
    ->Args({20, 10, 2})
    ->Args({10, 10, 1})
    ->Args({40, 10, 1})
    ->Args({20, 6, 1})
    ->Args({20, 15, 1})
    ->Args({20, 15, 2})
    ->Iterations(1)
    ->Unit(benchmark::kSecond);

// The thesis run's last pile (tests/bench/thesis_full.sh's final.vtp, or the file
// SNOWPILE_THESIS_PILE names: a run at the whole Rayleigh step leaves the same
// column, a contact-step as dear, in a fifth of the time), its grains over the
// platform placed at rest and stepped by the thesis preset for 0.5 ms: a
// contact-step of the scene the preset spends its hours in. The whole run's average
// rate is the measure to compare: 46.4 ns of two threads' wall time
// (docs/performance.md, fortieth round).
void BM_ThesisLastPile(benchmark::State& state) {
  const char* named = std::getenv("SNOWPILE_THESIS_PILE");
  const char* home = std::getenv("HOME");
  const std::string path = named ? named : std::string(home ? home : ".") + "/thesis-run/output/1/final.vtp";
  if (!std::filesystem::exists(path)) {
    state.SkipWithError(("no thesis pile at " + path +
                         ": run tests/bench/thesis_full.sh (7 h of two threads; 1.4 h in a DIR of its own with --set "
                         "repose.numerics.time_step_fraction=1 --set repose.numerics.min_steps_per_contact=5), or set "
                         "SNOWPILE_THESIS_PILE")
                            .c_str());
    return;
  }
  auto spec = jobs::parse_spec_json(jobs::presets().at("thesis"));
  spec.mutable_repose()->mutable_stop()->set_max_time_s(0.0005);
  spec.mutable_repose()->mutable_numerics()->set_threads(static_cast<uint32_t>(state.range(0)));
  auto scene = jobs::to_repose_scene(jobs::canonicalize(spec), nullptr, "");
  // The pile and what falls onto it; grains that missed the platform are left out.
  const double kept_radius_m = 0.5 * scene.platform_diameter_m + 1e-3;
  for (const PileSphere& grain : read_particles(path)) {
    if (grain.pos.z() > 0.0 && std::hypot(grain.pos.x(), grain.pos.y()) < kept_radius_m) {
      scene.initial_pile.push_back(grain);
    }
  }
  ReposeOutcome out;
  for (auto _ : state) out = run_repose(scene);
  const auto contact_steps = static_cast<double>(out.stats.contact_steps);
  state.counters["grains"] = static_cast<double>(scene.initial_pile.size());
  state.counters["contacts_a_step"] = contact_steps / static_cast<double>(out.stats.steps);
  // Where a contact-step's wall time goes.
  const TimeBreakdown& times = out.time_breakdown;
  add_section_counters(state, times.step, StepTimes{}, contact_steps);
  state.counters["scene_and_other_ns"] = 1e9 * (times.scene_s + times.output_s + times.other_s) / contact_steps;
  state.counters["wall_ns"] = 1e9 * out.wall_time_s / contact_steps;
  state.counters["particle_steps_per_s"] = static_cast<double>(out.stats.particle_steps) / out.wall_time_s;
}
BENCHMARK(BM_ThesisLastPile)->ArgNames({"threads"})->Arg(1)->Arg(2)->Iterations(1)->Unit(benchmark::kSecond);

// What a step's team of two costs on this host before any work: a region, one
// barrier and the region's end (a small step on two threads opens two regions,
// the drift's and the force pass's, with two barriers in the second), on
// snowpile's team (ThreadTeam) and, for comparison, on libgomp's fork and join,
// which the passes used until the thirty-eighth round; and the time a cache line
// takes to go from one thread to the other and back. They move with the host's
// spells, which decide whether two threads pay on a small scene
// (docs/performance.md, thirty-seventh and thirty-eighth rounds): run these
// first when two-thread timings disagree.
void BM_TeamRegionAndBarrier(benchmark::State& state) {
  for (auto _ : state) parallel_team(2, [](int) { team_barrier(); });
}
BENCHMARK(BM_TeamRegionAndBarrier)->Unit(benchmark::kMicrosecond)->MinTime(1.0);

void BM_OpenMpForkAndBarrier(benchmark::State& state) {
  for (auto _ : state) {
#pragma omp parallel num_threads(2)
    {
#pragma omp barrier
    }
  }
}
BENCHMARK(BM_OpenMpForkAndBarrier)->Unit(benchmark::kMicrosecond)->MinTime(1.0);

// Two callers at once, each with a team of two, on the 2-core machine: the
// daemon's two job workers pouring side by side, or two processes. Each region
// holds about 10 us of work a thread and a barrier, as a small step's force pass
// does; 2,000 regions a caller. Here a thread that polls keeps its core from the
// thread it waits for (docs/performance.md, thirty-eighth round).
double busy_work(int t) {
  double x = t + 1.0;
  for (int k = 0; k < 4000; ++k) x = x * 0.999999 + 1e-9;
  return x;
}
constexpr int kRegionsACaller = 2000;

// Two callers, each opening kRegionsACaller regions through `region(work)`.
template <class Region>
void two_callers_at_once(benchmark::State& state, const Region& region) {
  std::atomic<double> sink{0.0};
  auto work = [&sink](int t) { sink.store(busy_work(t), std::memory_order_relaxed); };
  auto pour = [&] {
    for (int k = 0; k < kRegionsACaller; ++k) region(work);
  };
  for (auto _ : state) {
    std::thread a(pour), b(pour);
    a.join();
    b.join();
  }
  state.counters["s_a_region"] = benchmark::Counter(kRegionsACaller, benchmark::Counter::kIsIterationInvariantRate |
                                                                           benchmark::Counter::kInvert);
}

void BM_TwoTeamsAtOnce(benchmark::State& state) {
  two_callers_at_once(state, [](const auto& work) {
    parallel_team(2, [&](int t) {
      work(t);
      team_barrier();
    });
  });
}
BENCHMARK(BM_TwoTeamsAtOnce)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0);

void BM_TwoOpenMpTeamsAtOnce(benchmark::State& state) {
  two_callers_at_once(state, [](const auto& work) {
#pragma omp parallel num_threads(2)
    {
      work(omp_get_thread_num());
#pragma omp barrier
    }
  });
}
BENCHMARK(BM_TwoOpenMpTeamsAtOnce)->Unit(benchmark::kMillisecond)->UseRealTime()->MinTime(2.0);

void BM_CacheLineRoundTrip(benchmark::State& state) {
  constexpr int kTrips = 10000;
  alignas(64) std::atomic<int> token{0};
  int team = 2;
  for (auto _ : state) {
    token.store(0, std::memory_order_relaxed);
#pragma omp parallel num_threads(2)
    {
      // A team of one (OMP_THREAD_LIMIT=1) would wait for itself for ever.
#pragma omp single
      team = omp_get_num_threads();
      const int me = omp_get_thread_num();
      // Thread 0 passes the token on at even counts, thread 1 at odd ones.
      for (int k = 0; k < kTrips && team == 2; ++k) {
        const int mine = 2 * k + me;
        while (token.load(std::memory_order_acquire) != mine) {
        }
        token.store(mine + 1, std::memory_order_release);
      }
    }
    if (team != 2) {
      state.SkipWithError("no team of two threads");
      break;
    }
  }
  state.counters["s_a_round_trip"] =
      benchmark::Counter(kTrips, benchmark::Counter::kIsIterationInvariantRate | benchmark::Counter::kInvert);
}
BENCHMARK(BM_CacheLineRoundTrip)->Unit(benchmark::kMillisecond)->MinTime(1.0);

}  // namespace

BENCHMARK_MAIN();
