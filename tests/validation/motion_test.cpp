// Free motion against closed-form results: terminal speed under drag, rolling
// deceleration, a torque-free spinning clump, long-run energy bounds.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <memory>
#include <optional>
#include <random>
#include <utility>

#include "server/dem/contact/jkr_adhesion.h"
#include "server/dem/simulation.h"
#include "server/dem/timestep.h"

using namespace snowpile::dem;

namespace {
const MaterialProps kIce{"ice", 9.7e9, 0.31, 920.0};
const MaterialProps kAsa{"asa", 2.0e9, 0.35, 1070.0};

// Still air's drag on a sphere of radius r falling at v > 0, 0.5 rho C_D(Re) pi
// R^2 v^2 with eq. 2.23 written out here again.
double drag_force_n(double r, double v) {
  const double rho_air = 1.351, mu_air = 16.55e-6;
  const double re = rho_air * v * 2.0 * r / mu_air;
  const double cd = re <= 0.5 ? 24.0 / re : re < 1000.0 ? 24.0 / re * (1.0 + 0.15 * std::pow(re, 0.687)) : 0.44;
  return 0.5 * rho_air * cd * kPi * r * r * v * v;
}

// Terminal speed from m g = drag_force_n, solved by bisection.
double terminal_speed(double r, double density) {
  const double weight = density * 4.0 / 3.0 * kPi * r * r * r * 9.81;
  double lo = 0.0, hi = 100.0;
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    (drag_force_n(r, mid) < weight ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}
}  // namespace

TEST(Drag, TerminalSpeedOfEachThesisSize) {
  for (double r : {225e-6, 300e-6, 350e-6, 367e-6, 415e-6}) {  // table 3.1
    SimulationConfig c;
    c.drag_enabled = true;
    c.time_step_s = 2e-5;
    c.energy_check_interval_steps = 0;  // drag takes energy out; nothing to check
    Simulation sim(c, InteractionTable({kIce}));
    sim.add_sphere(Vec3::Zero(), Vec3::Zero(), r, 0);
    const double v_t = terminal_speed(r, 920.0);
    // Approach to terminal speed is exponential with time scale ~ v_t/g; run 15 of them.
    const int steps = static_cast<int>(15.0 * v_t / 9.81 / c.time_step_s);
    for (int i = 0; i < steps; ++i) sim.step();
    EXPECT_NEAR(-sim.bodies().vel[0].z(), v_t, 0.01 * v_t) << "R = " << r;
  }
}

namespace {
// The speed where a fall from rest first reaches `height_m` below its start, linear
// between the two steps around it. `advance` takes one step and returns the depth
// and the speed; a fall that has not got there in ten times free fall's time (a
// drag pushing up, say) gives NaN, which every comparison fails.
template <class Advance>
double speed_at_depth(Advance advance, double height_m, double step_s) {
  const auto max_steps = static_cast<long>(10.0 * std::sqrt(2.0 * height_m / 9.81) / step_s);
  double z = 0.0, v = 0.0;
  for (long step = 0; step < max_steps; ++step) {
    const auto [z_next, v_next] = advance();
    if (z_next >= height_m) return v + (v_next - v) * (height_m - z) / (z_next - z);
    z = z_next;
    v = v_next;
  }
  return std::nan("");
}

// Speed after falling `height_m` from rest under gravity and drag_force_n,
// integrated here by classical Runge-Kutta on a step a tenth of the scene's.
double speed_after_fall(double r, double density, double height_m) {
  const double g = 9.81;
  const double mass = density * 4.0 / 3.0 * kPi * r * r * r;
  auto accel = [&](double v) { return v <= 0.0 ? g : g - drag_force_n(r, v) / mass; };
  const double h = 2.4e-7;
  double z = 0.0, v = 0.0;
  return speed_at_depth(
      [&] {
        const double k1v = accel(v), k1z = v;
        const double k2v = accel(v + 0.5 * h * k1v), k2z = v + 0.5 * h * k1v;
        const double k3v = accel(v + 0.5 * h * k2v), k3z = v + 0.5 * h * k2v;
        const double k4v = accel(v + h * k3v), k4z = v + h * k3v;
        z += h / 6.0 * (k1z + 2.0 * k2z + 2.0 * k3z + k4z);
        v += h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
        return std::pair{z, v};
      },
      height_m, h);
}

// The same fall in a Simulation with the drag's factor refreshed every
// `refresh_steps` steps, on quick's step at E/1000 (2.4 us).
double simulated_speed_after_fall(double r, double height_m, uint32_t refresh_steps) {
  SimulationConfig c;
  c.drag_enabled = true;
  c.drag_refresh_steps = refresh_steps;
  c.time_step_s = 2.4e-6;
  c.energy_check_interval_steps = 0;
  Simulation sim(c, InteractionTable({kIce}));
  sim.add_sphere(Vec3::Zero(), Vec3::Zero(), r, 0);
  return speed_at_depth(
      [&] {
        sim.step();
        return std::pair{-sim.bodies().pos[0].z(), -sim.bodies().vel[0].z()};
      },
      height_m, c.time_step_s);
}
}  // namespace

// The drag's factor held for 16 steps (the specs' default drag_refresh_steps)
// against the closed-form fall through quick's 20 mm, on quick's step (32 times
// full stiffness's). A factor held K steps lags the speed by g K dt / 2 on
// average; the drag D ~ m g (v/v_t)^2 changes by d ln D / d ln v ~ 0.4 of that
// at Re ~ 20, so the speed at the platform gains about 0.4 g^2 (K dt / 2) h / v_t^2:
// 8 10^-6 of itself for R = 225 um, 2.5 10^-6 for 415 um. The bound on the
// holding, 2 10^-5, is two and a half times that and a thousandth of the drag's
// own 2.6-6.8%; a factor held 1,000 steps breaks it. Computed every step, the
// fall is the closed form's to 10^-7.
TEST(Drag, AFactorHeldSixteenStepsFallsAsTheClosedFormDoes) {
  for (double r : {225e-6, 300e-6, 415e-6}) {  // table 3.1's smallest, middle, largest
    const double reference = speed_after_fall(r, 920.0, 0.02);
    const double free_fall = std::sqrt(2.0 * 9.81 * 0.02);
    ASSERT_LT(reference, 0.975 * free_fall) << "R = " << r;  // the drag matters here
    const double every_step = simulated_speed_after_fall(r, 0.02, 1);
    const double held = simulated_speed_after_fall(r, 0.02, 16);
    const double held_too_long = simulated_speed_after_fall(r, 0.02, 1000);
    EXPECT_NEAR(every_step, reference, 1e-6 * reference) << "R = " << r;
    EXPECT_NEAR(held, reference, 2e-5 * reference) << "R = " << r;
    // The bound can fail: a factor held 1,000 steps misses it.
    EXPECT_GT(std::abs(held_too_long - reference), 2e-5 * reference) << "R = " << r;
    std::printf("R = %g m: closed form %.7f, every step %.7f, held 16 %.7f, held 1000 %.7f m/s\n", r, reference,
                every_step, held, held_too_long);
  }
}

namespace {
// A sphere rolling without slip on a flat wall: returns the deceleration fitted
// over the middle of its roll.
double rolling_deceleration(contact::RollingKind model, double work_of_adhesion, contact::FrictionCapKind cap,
                            double v0, double& equilibrium_normal_force) {
  SimulationConfig c;
  c.contact.adhesion = work_of_adhesion > 0.0 ? contact::AdhesionKind::kJkr : contact::AdhesionKind::kNone;
  c.contact.rolling = model;
  c.contact.friction_cap = cap;
  c.contact.restitution = contact::RestitutionKind::kConstant;
  const double r = 300e-6;
  c.time_step_s = 0.2 * rayleigh_time_step_s(r, 920.0, 9.7e9, 0.31);
  InteractionTable table({kIce, kAsa});
  table.set(0, 1, {work_of_adhesion, 0.5, 0.1, 0.3});
  Simulation sim(c, table);
  sim.add_wall(Wall{PlaneWall{Vec3::Zero(), Vec3::UnitZ()}, 1});
  sim.add_sphere(Vec3(0, 0, r), Vec3::Zero(), r, 0);
  // Settle on the wall first.
  for (int i = 0; i < 40000; ++i) sim.step();
  equilibrium_normal_force = sim.bodies().mass[0] * 9.81;
  sim.set_velocity(0, Vec3(v0, 0, 0));
  sim.set_angular_velocity(0, Vec3(0, v0 / r, 0));
  // Sample v(t) until it has slowed to a third of v0; fit a line over the middle.
  std::vector<std::pair<double, double>> samples;
  const double t0 = sim.time_s();
  while (sim.bodies().vel[0].x() > v0 / 3.0 && sim.time_s() - t0 < 2.0) {
    sim.step();
    if (sim.bodies().vel[0].x() < 0.9 * v0) samples.emplace_back(sim.time_s(), sim.bodies().vel[0].x());
  }
  double st = 0, sv = 0, stt = 0, stv = 0;
  for (auto [t, v] : samples) {
    st += t;
    sv += v;
    stt += t * t;
    stv += t * v;
  }
  const double n = static_cast<double>(samples.size());
  return -(n * stv - st * sv) / (n * stt - st * st);
}
}  // namespace

TEST(Rolling, EachModelDeceleratesAtItsAnalyticRate) {
  // Rolling without slip under a constant resisting moment mu_r N R:
  // a = mu_r N / (m (1 + 2/5)) = (5/7) mu_r N / m.
  double n_eq = 0.0;
  for (auto model : {contact::RollingKind::kCdt, contact::RollingKind::kEpsd}) {
    const double a = rolling_deceleration(model, 0.0, contact::FrictionCapKind::kRepulsivePart, 0.01, n_eq);
    const double expected = 5.0 / 7.0 * 0.1 * 9.81;
    EXPECT_NEAR(a, expected, 0.02 * expected) << static_cast<int>(model);
  }
  // Eq. 2.20: the adhesive CDT caps at |F_n + 2 F_c| with F_n = m g at rest.
  const double w = 0.117, r = 300e-6;
  const double fc = 1.5 * kPi * w * r;
  const double a = rolling_deceleration(contact::RollingKind::kCdtAdhesive, w, contact::FrictionCapKind::kRepulsivePart,
                                        0.5, n_eq);
  const double m = 920.0 * 4.0 / 3.0 * kPi * r * r * r;
  const double expected = 5.0 / 7.0 * 0.1 * (n_eq + 2.0 * fc) / m;
  EXPECT_NEAR(a, expected, 0.02 * expected);
}

TEST(Clump, TorqueFreeSpinConservesAngularMomentumAndEnergy) {
  SimulationConfig c;
  c.gravity_m_s2 = Vec3::Zero();
  c.time_step_s = 1e-6;
  Simulation sim(c, InteractionTable({kIce}));
  const auto members = three_sphere_clump(300e-6);
  sim.add_clump(Vec3::Zero(), Quat(Eigen::AngleAxisd(0.3, Vec3(1, 2, 3).normalized())), Vec3::Zero(), members, 0);
  // Spin mostly about the intermediate-free direction mix: a tumbling motion.
  sim.set_angular_velocity(0, Vec3(300.0, 50.0, 120.0));
  const Vec3 l0 = sim.bodies().ang_mom[0];
  const double e0 = sim.kinetic_energy_j();
  for (int i = 0; i < 100000; ++i) sim.step();
  EXPECT_LT((sim.bodies().ang_mom[0] - l0).norm() / l0.norm(), 1e-6);
  EXPECT_LT(std::abs(sim.kinetic_energy_j() - e0) / e0, 1e-6);
  // And it really tumbles: the angular velocity direction moved.
  EXPECT_GT((sim.bodies().omega[0].normalized() - Vec3(300, 50, 120).normalized()).norm(), 1e-3);
}

TEST(Contacts, ArmsAlongTheNormalGiveWhatTheArmsThroughTheCentresGive) {
  // A scene of one-sphere bodies takes each arm as -l_i n and l_j n along the
  // normal (Simulation::compute_forces). With a two-sphere clump in the scene
  // every arm goes through the bodies' centres instead. Two spinning spheres in
  // an oblique JKR contact, one also on a wall, must move the same either way to
  // round-off: the clump, far off, touches nothing.
  const Vec3 spin0[2] = {Vec3(30.0, -50.0, 20.0), Vec3(-40.0, 10.0, 60.0)};
  auto run = [&](bool with_clump) {
    SimulationConfig c;
    c.time_step_s = 0.2 * rayleigh_time_step_s(300e-6, kIce.density_kg_m3, kIce.youngs_modulus_pa, kIce.poisson_ratio);
    InteractionTable table({kIce});
    table.set(0, 0, {0.218, 0.3, 0.1, 0.6});
    Simulation sim(c, table);
    sim.add_wall(Wall{PlaneWall{Vec3(0, 0, -300e-6), Vec3::UnitZ()}, 0});
    sim.add_sphere(Vec3::Zero(), Vec3(0.01, 0.0, -0.002), 300e-6, 0);
    sim.add_sphere(549.99e-6 * Vec3(3, 2, 4).normalized(), Vec3(-0.02, 0.01, 0.0), 250e-6, 0);  // 10 nm overlap
    sim.set_angular_velocity(0, spin0[0]);
    sim.set_angular_velocity(1, spin0[1]);
    if (with_clump) {
      sim.add_clump(Vec3(0.05, 0.05, 0.05), Quat::Identity(), Vec3::Zero(),
                    {{Vec3(-200e-6, 0, 0), 200e-6}, {Vec3(200e-6, 0, 0), 200e-6}}, 0);
    }
    for (int i = 0; i < 2000; ++i) sim.step();
    return sim;
  };
  const Simulation spheres = run(false), with_clump = run(true);
  // Both contacts (the pair's and the wall's) held at every one of the 2,000 steps, in both runs.
  ASSERT_EQ(spheres.stats().contact_steps, 4000u);
  ASSERT_EQ(with_clump.stats().contact_steps, 4000u);
  for (uint32_t b = 0; b < 2; ++b) {
    const auto& p = spheres.bodies();
    const auto& q = with_clump.bodies();
    // Measured: 1.4e-15 of a radius, 9.5e-11 of the speed, 1.5e-11 of the spin
    // (the grains have nearly stopped, so their round-off is large against it).
    EXPECT_LT((p.pos[b] - q.pos[b]).norm(), 1e-14 * 300e-6) << b;
    EXPECT_LT((p.vel[b] - q.vel[b]).norm(), 1e-9 * p.vel[b].norm()) << b;
    EXPECT_LT((p.omega[b] - q.omega[b]).norm(), 2e-10 * p.omega[b].norm()) << b;
    EXPECT_GT((p.omega[b] - spin0[b]).norm(), 10.0) << b;  // the contacts' torques braked the spins
  }
}

TEST(HardCases, NearlyElasticBouncingHasBoundedEnergyOverAMillionSteps) {
  SimulationConfig c;
  c.contact.adhesion = contact::AdhesionKind::kNone;
  c.contact.restitution = contact::RestitutionKind::kConstant;
  const double r = 300e-6;
  c.time_step_s = 0.2 * rayleigh_time_step_s(r, 920.0, 9.7e9, 0.31);
  c.energy_check_interval_steps = 100;  // the engine's own health check runs too
  InteractionTable table({kIce, kAsa});
  table.set(0, 1, {0.0, 0.1, 0.0, 0.99});
  Simulation sim(c, table);
  sim.add_wall(Wall{PlaneWall{Vec3::Zero(), Vec3::UnitZ()}, 1});
  sim.add_sphere(Vec3(0, 0, r + 2e-4), Vec3::Zero(), r, 0);
  const double e0 = sim.mechanical_energy_j();
  double e_max = -1e300;
  for (int i = 0; i < 1000000; ++i) {
    sim.step();
    if (i % 1000 == 0) e_max = std::max(e_max, sim.mechanical_energy_j());
  }
  const double e_end = sim.mechanical_energy_j();
  // Energy only leaves (damping); what is not kinetic or potential is in the spring.
  EXPECT_LE(e_max, e0 * (1.0 + 1e-6) + 1e-15);
  EXPECT_LT(e_end, e0);
  EXPECT_GT(e_end, -1e-12);  // not lost to a numerical sink either: it still bounces
}

TEST(SynchronizedVerlet, AdhesiveSphereNudgedSidewaysStopsWhereRollingFrictionSays) {
  // A sphere resting on an adhesive wall is nudged sideways. It must roll the
  // distance the rolling friction allows, then stay put: no creep, no trap.
  SimulationConfig c;
  const double r = 300e-6, w = 0.117;
  c.time_step_s = 0.2 * rayleigh_time_step_s(r, 920.0, 9.7e9, 0.31);
  c.contact.restitution = contact::RestitutionKind::kHiga;
  InteractionTable table({kIce, kAsa});
  table.set(0, 1, {w, 0.1, 0.1, 1.0});
  Simulation sim(c, table);
  sim.add_wall(Wall{PlaneWall{Vec3::Zero(), Vec3::UnitZ()}, 1});
  sim.add_sphere(Vec3(0, 0, r), Vec3::Zero(), r, 0);
  for (int i = 0; i < 60000; ++i) sim.step();
  ASSERT_LT(sim.bodies().vel[0].norm(), 1e-5);
  // Rolling cap: the repulsive JKR part at equilibrium, 4 E* a^3/(3R) with a from F = m g.
  const auto& pair = sim.interactions().pair(0, 1);
  const contact::JkrAdhesion::Params p{pair.e_eff_pa, r, w};
  const double m = sim.bodies().mass[0];
  double lo = contact::JkrAdhesion::contact_radius_m(p, 0.0).value(), hi = 10 * lo;
  for (int i = 0; i < 200; ++i) {
    const double mid = 0.5 * (lo + hi);
    (contact::JkrAdhesion::force_n(p, mid) < m * 9.81 ? lo : hi) = mid;
  }
  const double n_rep = contact::JkrAdhesion::repulsive_force_n(p, lo);
  const double decel = 5.0 / 7.0 * 0.1 * n_rep / m;
  const double v0 = 0.05;
  const double x0 = sim.bodies().pos[0].x();
  sim.set_velocity(0, Vec3(v0, 0, 0));
  sim.set_angular_velocity(0, Vec3(0, v0 / r, 0));
  const double t_stop = v0 / decel;
  while (sim.time_s() < 60000 * c.time_step_s + 3.0 * t_stop) sim.step();
  const double rolled = sim.bodies().pos[0].x() - x0;
  EXPECT_NEAR(rolled, v0 * v0 / (2.0 * decel), 0.05 * v0 * v0 / (2.0 * decel));
  const double x_rest = sim.bodies().pos[0].x();
  for (int i = 0; i < 100000; ++i) sim.step();
  EXPECT_LT(std::abs(sim.bodies().pos[0].x() - x_rest), 1e-3 * rolled) << "creeps after stopping";
}

TEST(HardCases, NonFiniteStateAndRunawayOverlapEndTheRunNamingTheParticle) {
  // Health checks (DESIGN.md): a NaN anywhere ends the run with a typed fault that
  // names the body, and so does an overlap beyond the set fraction of a radius.
  MaterialProps ice{"ice", 9.7e6, 0.31, 920.0};
  SimulationConfig config;
  config.time_step_s = 1e-6;
  InteractionTable table({ice});
  table.set(0, 0, {0.0, 0.1, 0.1, 0.5});
  auto fault_of_next_step = [](Simulation& sim) -> std::optional<NumericalFault> {
    try {
      sim.step();
    } catch (const NumericalFault& fault) {
      return fault;
    }
    return std::nullopt;
  };
  {
    Simulation sim(config, table);
    for (int k = 0; k < 5; ++k) sim.add_sphere(Vec3(0.01 * k, 0, 0), Vec3::Zero(), 1e-4, 0);
    sim.step();
    sim.set_velocity(3, Vec3(std::nan(""), 0, 0));
    const auto fault = fault_of_next_step(sim);
    ASSERT_TRUE(fault.has_value()) << "a NaN velocity ran on";
    EXPECT_EQ(fault->kind(), FaultKind::kNonFinite);
    EXPECT_EQ(fault->body(), 3u);
    EXPECT_NE(std::string(fault->what()).find("particle 3"), std::string::npos) << fault->what();
  }
  {
    Simulation sim(config, table);
    sim.add_sphere(Vec3(0, 0, 0), Vec3::Zero(), 1e-4, 0);
    sim.add_sphere(Vec3(1.8e-4, 0, 0), Vec3::Zero(), 1e-4, 0);  // 20% of a radius deep
    const auto fault = fault_of_next_step(sim);
    ASSERT_TRUE(fault.has_value()) << "a 20% overlap ran on";
    EXPECT_EQ(fault->kind(), FaultKind::kExcessiveOverlap);
    EXPECT_LE(fault->body(), 1u);
  }
}

// Two driven spheres at rest a hundredth of a radius apart: a pair the neighbor
// list leaves out, since neither moves. Set one moving towards the other: when it
// has travelled three hundredths of a radius (an eighth of the half skin that calls
// for a rebuild of moving spheres) it must press on the other with the Hertz force
// of the overlap, 4/3 E* sqrt(R*) delta^(3/2) (eq. 2.3; e = 1, so no dashpot, and a
// head-on approach, so no friction).
TEST(NeighborList, ADrivenSphereSetMovingMeetsAFixedOneWithTheHertzForce) {
  SimulationConfig c;
  c.contact.restitution = contact::RestitutionKind::kConstant;
  c.energy_check_interval_steps = 0;
  const double r = 100e-6, e_pa = 9.7e9 * 1e-3, nu = 0.31;
  c.time_step_s = 0.2 * rayleigh_time_step_s(r, 920.0, e_pa, nu);
  InteractionTable table({MaterialProps{"ice", e_pa, nu, 920.0}});
  table.set(0, 0, {0.0, 0.3, 0.1, 1.0});
  Simulation sim(c, table);
  sim.add_sphere(Vec3::Zero(), Vec3::Zero(), r, 0, 0, Motion::kKinematic);
  sim.add_sphere(Vec3(2.01 * r, 0, 0), Vec3::Zero(), r, 0, 0, Motion::kKinematic);
  for (int i = 0; i < 10; ++i) sim.step();
  ASSERT_EQ(sim.stats().active_contacts, 0u);
  const double speed = 0.01 * r / (5.0 * c.time_step_s);
  sim.set_velocity(1, Vec3(-speed, 0, 0));
  while (sim.bodies().pos[1].x() > 1.98 * r) sim.step();
  const double overlap = 2.0 * r - (sim.bodies().pos[1].x() - sim.bodies().pos[0].x());
  ASSERT_GT(overlap, 0.015 * r);
  const double e_eff = e_pa / (2.0 * (1.0 - nu * nu)), r_eff = 0.5 * r;
  const double hertz_n = 4.0 / 3.0 * e_eff * std::sqrt(r_eff) * std::pow(overlap, 1.5);
  EXPECT_EQ(sim.stats().active_contacts, 1u);
  // Round-off only: measured 2e-16 relative.
  EXPECT_NEAR(-sim.bodies().force[0].x(), hertz_n, 1e-12 * hertz_n);
}

// The neighbor-list scenes below: 100 um ice grains at E/1000, Hertz without
// adhesion (a contact is active exactly while its spheres overlap), friction 0.3,
// e = 0.5, no gravity; `skin_m` 0 lets the skin adapt; `disturbance_speed_m_s` 0
// gives grains at rest a tenth of a radius of reach.
constexpr double kWeightlessGrainRadius = 100e-6;
std::unique_ptr<Simulation> weightless_hertz_scene(double skin_m = 0.0, double disturbance_speed_m_s = 0.0) {
  SimulationConfig c;
  c.gravity_m_s2 = Vec3::Zero();
  c.energy_check_interval_steps = 0;
  c.neighbor_skin_m = skin_m;
  c.disturbance_speed_m_s = disturbance_speed_m_s;
  const double e_pa = 9.7e9 * 1e-3, nu = 0.31;
  c.time_step_s = 0.2 * rayleigh_time_step_s(kWeightlessGrainRadius, 920.0, e_pa, nu);
  InteractionTable table({MaterialProps{"ice", e_pa, nu, 920.0}});
  table.set(0, 0, {0.0, 0.3, 0.0, 0.5});
  return std::make_unique<Simulation>(c, table);
}

// Each sphere reaches only as far as its speed takes it between rebuilds
// (Simulation::rebuild_neighbors): a bed at rest lists its grains within a fifth
// of a radius, while the grains thrown at it list everything within the skin. No
// contact may be missed for that. A bed of 8 x 8 x 2 grains a quarter of a radius
// apart (farther than two resting reaches: those pairs are not listed), hit by 60
// grains at 0.03 to 0.3 m/s, half of them added during the run, each step against
// every pair's overlap counted here by brute force; no gravity, so the bed waits at
// rest until it is struck.
// The same with the resting reach at its narrowest, 1/160 of a radius (a
// disturbance speed of 1 um/s), as a full-stiffness pile's grains at rest have it.
void expect_no_contact_of_grains_thrown_at_a_bed_missed(double disturbance_speed_m_s) {
  const double r = kWeightlessGrainRadius;
  auto scene = weightless_hertz_scene(1.2 * r, disturbance_speed_m_s);  // reaches up to 0.6 r
  Simulation& sim = *scene;
  const double pitch = 2.25 * r;
  for (int x = 0; x < 8; ++x) {
    for (int y = 0; y < 8; ++y) {
      for (int z = 0; z < 2; ++z) sim.add_sphere(Vec3(x, y, z) * pitch, Vec3::Zero(), r, 0);
    }
  }
  // Thrown grains on a lattice 3 r apart, jittered by up to 0.4 r: none touch yet.
  // The lower 30 are there from the start; the upper 30 come in one at a time
  // while the others fly, as a pour adds its grains (Simulation::step lists them
  // on their own, VerletList::append), each once its place is clear.
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> jitter(-0.4 * r, 0.4 * r), unit(0.0, 1.0);
  std::vector<std::pair<Vec3, Vec3>> later;
  for (int x = 0; x < 6; ++x) {
    for (int y = 0; y < 5; ++y) {
      for (int z = 0; z < 2; ++z) {
        const double jitter_y = jitter(rng), jitter_x = jitter(rng);  // one by one: see Hopper::fill
        const Vec3 at(3.0 * r * x + jitter_x, 3.0 * r * y + jitter_y, pitch + 2.5 * r + 3.0 * r * z);
        const double speed_m_s = 0.03 * std::pow(10.0, unit(rng));  // 0.03 to 0.3 m/s
        const double heading_y = unit(rng) - 0.5, heading_x = unit(rng) - 0.5;
        const Vec3 heading = Vec3(heading_x, heading_y, -1.0).normalized();
        if (z == 0) {
          sim.add_sphere(at, speed_m_s * heading, r, 0);
        } else {
          later.emplace_back(at, speed_m_s * heading);
        }
      }
    }
  }
  auto overlapping_pairs = [&] {
    const auto& pos = sim.bodies().pos;
    uint32_t count = 0;
    for (size_t i = 0; i < pos.size(); ++i) {
      for (size_t j = i + 1; j < pos.size(); ++j) count += (pos[i] - pos[j]).squaredNorm() < 4.0 * r * r;
    }
    return count;
  };
  auto clear = [&](const Vec3& at) {
    for (const Vec3& p : sim.bodies().pos) {
      if ((p - at).squaredNorm() < 2.1 * 2.1 * r * r) return false;
    }
    return true;
  };
  uint64_t contact_steps = 0;
  size_t bed_grains_struck = 0, added_later = 0;
  for (int step = 0; step < 4000; ++step) {
    if (step % 20 == 0 && added_later < later.size() && clear(later[added_later].first)) {
      sim.add_sphere(later[added_later].first, later[added_later].second, r, 0);
      ++added_later;
    }
    sim.step();
    const uint32_t expected = overlapping_pairs();
    ASSERT_EQ(sim.stats().active_contacts, expected) << "step " << step;
    contact_steps += expected;
  }
  EXPECT_EQ(added_later, later.size());
  for (size_t b = 0; b < 128; ++b) bed_grains_struck += sim.bodies().vel[b].norm() > 1e-3;
  // The scene did what it is for: contacts, and bed grains set moving.
  EXPECT_GT(contact_steps, 1000u);
  EXPECT_GT(bed_grains_struck, 10u);
}

TEST(NeighborList, ReachesThatFollowEachSpheresSpeedMissNoContactOfGrainsThrownAtABed) {
  {
    SCOPED_TRACE("resting reach a tenth of a radius");
    expect_no_contact_of_grains_thrown_at_a_bed_missed(0.0);
  }
  {
    SCOPED_TRACE("resting reach 1/160 of a radius");
    expect_no_contact_of_grains_thrown_at_a_bed_missed(1e-6);
  }
}

// Two grains at rest are listed while their gap is under twice the resting reach:
// what a grain at the disturbance speed covers in 200 steps, within 1/160 and 1/10
// of the smallest radius (Simulation::describe_spheres_to_list).
TEST(NeighborList, TheReachOfAGrainAtRestIsWhatTheDisturbanceSpeedCoversIn200Steps) {
  const double r = kWeightlessGrainRadius;
  auto listed = [&](double gap_m, double disturbance_speed_m_s) {
    auto scene = weightless_hertz_scene(0.0, disturbance_speed_m_s);
    scene->add_sphere(Vec3::Zero(), Vec3::Zero(), r, 0);
    scene->add_sphere(Vec3(2.0 * r + gap_m, 0, 0), Vec3::Zero(), r, 0);
    scene->step();
    return scene->listed_pairs();
  };
  const double dt = weightless_hertz_scene()->config().time_step_s;
  const double fortieth_m_s = r / 40.0 / (200.0 * dt);  // a reach of r/40
  EXPECT_EQ(listed(1.9 * r / 40.0, fortieth_m_s), 1u);
  EXPECT_EQ(listed(2.1 * r / 40.0, fortieth_m_s), 0u);
  for (const double speed_m_s : {0.0, 1e3}) {  // none given, or one beyond the cap: r/10
    EXPECT_EQ(listed(0.19 * r, speed_m_s), 1u) << speed_m_s;
    EXPECT_EQ(listed(0.21 * r, speed_m_s), 0u) << speed_m_s;
  }
  EXPECT_EQ(listed(1.9 * r / 160.0, 1e-6), 1u);  // below the floor: r/160
  EXPECT_EQ(listed(2.1 * r / 160.0, 1e-6), 0u);
}

// The case the reach is for, in one line: grain A at 0.1 m/s strikes grain B at
// rest, and B, 0.25 r short of grain C, is sent on to C. At the last build B was at
// rest, so it reached a tenth of a radius and (B,C) was not listed; a skin of
// 1.2 r would let a sphere go 0.6 r before a rebuild. B must call for a rebuild
// once it has moved its own reach, and then meet C with its contact counted, as
// the brute-force overlap says, every step until C is on its way.
TEST(NeighborList, AGrainStruckFromRestCallsForARebuildOnceItHasMovedItsOwnReach) {
  const double r = kWeightlessGrainRadius;
  auto scene = weightless_hertz_scene(1.2 * r);
  Simulation& sim = *scene;
  const uint32_t a = sim.add_sphere(Vec3(-2.05 * r, 0, 0), Vec3(0.1, 0, 0), r, 0);
  const uint32_t b = sim.add_sphere(Vec3::Zero(), Vec3::Zero(), r, 0);
  const uint32_t cc = sim.add_sphere(Vec3(2.25 * r, 0, 0), Vec3::Zero(), r, 0);
  auto touching = [&](uint32_t i, uint32_t j) {
    return (sim.bodies().pos[i] - sim.bodies().pos[j]).squaredNorm() < 4.0 * r * r;
  };
  bool c_struck = false;
  for (int step = 0; step < 3000 && !c_struck; ++step) {
    sim.step();
    const uint32_t expected = touching(a, b) + touching(b, cc) + touching(a, cc);
    ASSERT_EQ(sim.stats().active_contacts, expected) << "step " << step;
    c_struck = sim.bodies().vel[cc].x() > 0.01;
  }
  EXPECT_TRUE(c_struck);
}

// A grain added next to one at rest, 0.05 r from it and coming at 0.05 m/s, meets
// it before anything calls for a rebuild: the pair comes from listing the new
// grain on its own (VerletList::append), and the contact must be counted, as the
// brute-force overlap says, from the step they touch.
TEST(NeighborList, AGrainAddedNextToOneAtRestMeetsItWithoutARebuild) {
  const double r = kWeightlessGrainRadius;
  auto scene = weightless_hertz_scene();
  Simulation& sim = *scene;
  sim.add_sphere(Vec3::Zero(), Vec3::Zero(), r, 0);
  sim.add_sphere(Vec3(10 * r, 0, 0), Vec3::Zero(), r, 0);
  for (int i = 0; i < 10; ++i) sim.step();
  const uint64_t builds_before = sim.stats().neighbor_builds;
  sim.add_sphere(Vec3(0, 2.05 * r, 0), Vec3(0, -0.05, 0), r, 0);
  int touching_steps = 0;
  for (int step = 0; step < 400 && touching_steps < 20; ++step) {
    sim.step();
    const bool touching = (sim.bodies().pos[0] - sim.bodies().pos[2]).norm() < 2.0 * r;
    ASSERT_EQ(sim.stats().active_contacts, touching ? 1u : 0u) << "step " << step;
    if (touching && touching_steps++ == 0) {
      EXPECT_EQ(sim.stats().neighbor_builds, builds_before);
    }
  }
  EXPECT_EQ(touching_steps, 20);
}
