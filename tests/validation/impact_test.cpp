// Single-contact impacts against closed-form theory. Tolerances are the ones the
// issue states; each is explained where it is used.
#include <gtest/gtest.h>

#include <cmath>
#include <utility>

#include "server/dem/contact/effective.h"
#include "server/dem/contact/hertz_normal.h"
#include "server/dem/contact/jkr_adhesion.h"
#include "server/dem/scenes/impact.h"
#include "server/dem/timestep.h"

using namespace snowpile::dem;

namespace {
const MaterialProps kIce{"ice", 9.7e9, 0.31, 920.0};
const MaterialProps kAsa{"asa", 2.0e9, 0.35, 1070.0};

ImpactScene hertz_scene(double restitution, double speed) {
  ImpactScene s;
  s.radius_m = 300e-6;
  s.particle = kIce;
  s.wall = kAsa;
  s.normal_speed_m_s = speed;
  s.pair = {0.0, 0.1, 0.0, restitution};
  s.sim.gravity_m_s2 = Vec3::Zero();
  s.sim.contact.adhesion = contact::AdhesionKind::kNone;
  s.sim.contact.restitution = contact::RestitutionKind::kConstant;
  s.sim.contact.rolling = contact::RollingKind::kNone;
  // 0.02 of Rayleigh: ~500 steps per contact, so the 1% checks measure physics.
  s.sim.time_step_s = 0.02 * rayleigh_time_step_s(s.radius_m, kIce.density_kg_m3, kIce.youngs_modulus_pa, kIce.poisson_ratio);
  s.max_time_s = 1e-3;
  return s;
}

double sphere_mass(double r) { return kIce.density_kg_m3 * 4.0 / 3.0 * kPi * r * r * r; }

// Ice spheres of radius r on ASA walls: no adhesion, constant restitution, one
// thread, `step_fraction` of the Rayleigh step.
SimulationConfig wall_contact_config(double r, double step_fraction) {
  SimulationConfig config;
  config.contact.adhesion = contact::AdhesionKind::kNone;
  config.contact.restitution = contact::RestitutionKind::kConstant;
  config.threads = 1;
  config.time_step_s =
      step_fraction * rayleigh_time_step_s(r, kIce.density_kg_m3, kIce.youngs_modulus_pa, kIce.poisson_ratio);
  return config;
}
}  // namespace

TEST(HertzImpact, UndampedMatchesContactTimeOverlapAndRestitution) {
  const auto s = hertz_scene(1.0, 0.767);
  const auto o = run_impact(s);
  const double e_eff = contact::effective_youngs_modulus(kIce.youngs_modulus_pa, kIce.poisson_ratio,
                                                         kAsa.youngs_modulus_pa, kAsa.poisson_ratio);
  const double m = sphere_mass(s.radius_m);
  // Johnson 1985: t_c = 2.87 (m*^2/(R* E*^2 v))^(1/5), delta_max = (15 m* v^2/(16 E* sqrt R*))^(2/5).
  const double tc = 2.87 * std::pow(m * m / (s.radius_m * e_eff * e_eff * 0.767), 0.2);
  const double dmax = std::pow(15.0 * m * 0.767 * 0.767 / (16.0 * e_eff * std::sqrt(s.radius_m)), 0.4);
  EXPECT_NEAR(o.contact_duration_s, tc, 0.01 * tc);
  EXPECT_NEAR(o.max_overlap_m, dmax, 0.01 * dmax);
  EXPECT_NEAR(o.normal_restitution, 1.0, 1e-3);
  EXPECT_FALSE(o.stuck);
  // The run's contact-steps count the one contact once a step it lasts: t_c again.
  EXPECT_NEAR(static_cast<double>(o.stats.contact_steps) * s.sim.time_step_s, tc, 0.01 * tc);
  // And the steps the scene saw it touch, to a step at either end.
  EXPECT_NEAR(static_cast<double>(o.stats.contact_steps) * s.sim.time_step_s, o.contact_duration_s,
              2.0 * s.sim.time_step_s);
}

TEST(HertzImpact, DampedRestitutionIsTheInput) {
  for (double e : {0.3, 0.6, 0.9}) {
    for (double v : {0.1, 0.767, 3.0}) {
      const auto o = run_impact(hertz_scene(e, v));
      EXPECT_NEAR(o.normal_restitution, e, 0.01 * e) << "e=" << e << " v=" << v;
    }
  }
}

TEST(HertzImpact, SphereOnSphereRestitution) {
  auto s = hertz_scene(0.6, 0.767);
  s.target_is_sphere = true;
  s.target_radius_m = 225e-6;  // unequal sizes: m* and R* both matter
  const auto o = run_impact(s);
  EXPECT_NEAR(o.normal_restitution, 0.6, 0.006);
}

// The step's own error on one contact, which a pile's angle cannot see
// (docs/performance.md, "Past EDEM's 0.4 of Rayleigh"): two 225 um ice grains, one
// free at rest, at quick's largest speed, each step fraction taken at five nearby
// values, since where the contact starts within a step (its phase) moves the error.
// Measured: within 0.9% around the presets' 0.2 and 2.1% around EDEM's 0.4 (both
// signs); around the whole Rayleigh step 1.5-8% low.
TEST(HertzImpact, SphereOnSphereRestitutionAtThePresetAndEdemSteps) {
  const double radius_m = 225e-6;
  const double rayleigh_s = rayleigh_time_step_s(radius_m, kIce.density_kg_m3, kIce.youngs_modulus_pa, kIce.poisson_ratio);
  for (const auto& [fraction, tolerance] : {std::pair{0.2, 0.01}, std::pair{0.4, 0.025}}) {
    for (double nudge : {0.9, 0.95, 1.0, 1.05, 1.1}) {
      auto s = hertz_scene(0.6, 0.626);
      s.radius_m = radius_m;
      s.target_is_sphere = true;
      s.target_radius_m = radius_m;
      s.sim.time_step_s = fraction * nudge * rayleigh_s;
      const auto o = run_impact(s);
      EXPECT_NEAR(o.normal_restitution, 0.6, tolerance * 0.6) << "step " << fraction * nudge << " of Rayleigh";
    }
  }
}

TEST(ObliqueImpact, SlidingImpulseIsMuTimesNormalImpulse) {
  // Gross sliding through the whole contact: v_t = v_n, mu = 0.1 (slip persists
  // while v_t > 3.5 mu (1+e) v_n). Undamped, so the normal force never turns
  // tensile and each cap rule reads the same force: the impulses are in ratio mu.
  for (auto cap : {contact::FrictionCapKind::kRepulsivePart, contact::FrictionCapKind::kNetForce,
                   contact::FrictionCapKind::kShiftedPulloff}) {
    auto s = hertz_scene(1.0, 0.5);
    s.tangential_speed_m_s = 0.5;
    s.sim.contact.friction_cap = cap;
    const auto o = run_impact(s);
    EXPECT_NEAR(o.tangential_impulse_n_s / o.normal_impulse_n_s, 0.1, 0.001) << static_cast<int>(cap);
    EXPECT_GT(o.tangential_restitution, 0.0);  // still sliding forward at the end
  }
}

namespace {
ImpactScene jkr_scene(double speed, double modulus_scale = 1.0) {
  auto s = hertz_scene(1.0, speed);
  s.sim.contact.adhesion = contact::AdhesionKind::kJkr;
  s.particle.youngs_modulus_pa *= modulus_scale;
  s.wall.youngs_modulus_pa *= modulus_scale;
  s.pair.work_of_adhesion_j_m2 = 0.117 * std::pow(modulus_scale, 0.4);  // eq. 3.4
  s.sim.time_step_s = 0.02 * rayleigh_time_step_s(s.radius_m, kIce.density_kg_m3, s.particle.youngs_modulus_pa,
                                                  kIce.poisson_ratio);
  s.max_time_s = 5e-3;
  return s;
}

// Energy an undamped JKR contact keeps: the area of the loop of fig. 2.4 between
// the zero-overlap point C and the end point F, in closed form. In JKR units the
// integral of F dδ is [16/15 A^5 - 8/3 A^(7/2) + A^2] from A_F = 16^(-1/3) to 1,
// times pi Γ a0^2 (Thornton and Ning 1998 give the same 7.09 (Γ^5 R^4/E^2)^(1/3)).
double jkr_loop_energy(double e_eff, double r, double w) {
  auto g = [](double a) { return 16.0 / 15.0 * std::pow(a, 5) - 8.0 / 3.0 * std::pow(a, 3.5) + a * a; };
  const double a0 = std::cbrt(2.0 * kPi * w * r * r / e_eff);
  return -(g(1.0) - g(std::cbrt(1.0 / 16.0))) * kPi * w * a0 * a0;
}
}  // namespace

TEST(JkrImpact, SticksBelowAndBouncesAboveTheCriticalSpeed) {
  const double e_eff = contact::effective_youngs_modulus(kIce.youngs_modulus_pa, kIce.poisson_ratio,
                                                         kAsa.youngs_modulus_pa, kAsa.poisson_ratio);
  const double loss = jkr_loop_energy(e_eff, 300e-6, 0.117);
  const double m = sphere_mass(300e-6);
  const double v_crit = std::sqrt(2.0 * loss / m);
  EXPECT_TRUE(run_impact(jkr_scene(0.9 * v_crit)).stuck);
  const auto above = run_impact(jkr_scene(1.1 * v_crit));
  EXPECT_FALSE(above.stuck);
  for (double factor : {1.1, 2.0, 5.0}) {
    const auto o = run_impact(jkr_scene(factor * v_crit));
    ASSERT_FALSE(o.stuck);
    EXPECT_NEAR(o.energy_lost_j, loss, 0.02 * loss) << factor << " x v_crit";
  }
}

TEST(JkrImpact, ReducedStiffnessWithEq34KeepsTheRebound) {
  // Eq. 3.4 keeps the JKR loop energy, ∝ Γ^(5/3) E^(-2/3), unchanged, so an
  // undamped impact rebounds alike at E and at E/1000.
  const double e_eff = contact::effective_youngs_modulus(kIce.youngs_modulus_pa, kIce.poisson_ratio,
                                                         kAsa.youngs_modulus_pa, kAsa.poisson_ratio);
  const double v_crit = std::sqrt(2.0 * jkr_loop_energy(e_eff, 300e-6, 0.117) / sphere_mass(300e-6));
  const auto full = run_impact(jkr_scene(2.0 * v_crit, 1.0));
  const auto reduced = run_impact(jkr_scene(2.0 * v_crit, 1e-3));
  std::printf("JKR rebound at 2 v_crit: e = %.5f (E), %.5f (E/1000 with eq. 3.4), theory %.5f; contact %.3g s vs %.3g s\n",
              full.normal_restitution, reduced.normal_restitution, std::sqrt(0.75), full.contact_duration_s,
              reduced.contact_duration_s);
  // Measured 0.0006 and 0.0004 apart; the first step's landing past zero overlap
  // is the only discretisation left.
  EXPECT_NEAR(full.normal_restitution, std::sqrt(0.75), 0.003);
  EXPECT_NEAR(reduced.normal_restitution, full.normal_restitution, 0.003);
}

TEST(HardCases, StrongAdhesionAtHighSpeedStaysHealthy) {
  auto s = jkr_scene(2.0);
  s.pair.work_of_adhesion_j_m2 = 0.872;  // table 4.2's largest
  s.target_is_sphere = true;
  s.pair.restitution = 0.548;
  s.sim.contact.restitution = contact::RestitutionKind::kConstant;
  s.sim.time_step_s = 0.2 * rayleigh_time_step_s(s.radius_m, kIce.density_kg_m3, kIce.youngs_modulus_pa, kIce.poisson_ratio);
  const auto o = run_impact(s);
  EXPECT_LT(o.stats.max_overlap_ratio, 0.05);
  EXPECT_GT(o.normal_restitution, 0.0);
  EXPECT_LT(o.normal_restitution, 0.548);  // adhesion takes energy on top of damping
}

TEST(WallImpact, SphereFromManySkinsAwayHitsEachWallShapeWithItsRestitution) {
  // Wall contacts are only looked for on spheres that were within their radius
  // plus the skin of a wall at the last neighbor rebuild. A sphere that starts five
  // radii off (several skins) must still meet each shape and leave it at e = 0.6,
  // as one started at the wall does (HertzImpact.DampedRestitutionIsTheInput).
  // The flags are kept per wall: on the platform (face and side, as the repose
  // scene has it) the side, the second wall, is out of reach at the start.
  const double r = 300e-6, speed = 0.767, gap = 5.0 * r, platform_r = 5e-3;
  const Wall face{DiscWall{Vec3::Zero(), Vec3::UnitZ(), platform_r}, 1};
  const Wall side{CylinderWall{Vec3::Zero(), Vec3::UnitZ(), platform_r, -5e-3, 0.0}, 1};
  struct Case {
    const char* name;
    std::vector<Wall> walls;
    Vec3 start, direction;
  };
  const std::vector<Case> cases = {
      {"plane", {Wall{PlaneWall{Vec3::Zero(), Vec3::UnitZ()}, 1}}, Vec3(0, 0, r + gap), -Vec3::UnitZ()},
      {"disc", {face}, Vec3(1e-3, 0, r + gap), -Vec3::UnitZ()},
      {"cylinder side", {side}, Vec3(platform_r + r + gap, 0, -2.5e-3), -Vec3::UnitX()},
      {"platform's side", {face, side}, Vec3(platform_r + r + gap, 0, -2.5e-3), -Vec3::UnitX()},
      {"platform's face", {face, side}, Vec3(1e-3, 0, r + gap), -Vec3::UnitZ()},
  };
  for (const auto& c : cases) {
    SimulationConfig config = wall_contact_config(r, 0.05);
    config.gravity_m_s2 = Vec3::Zero();
    config.contact.rolling = contact::RollingKind::kNone;
    InteractionTable table({kIce, kAsa});
    table.set(0, 1, {0.0, 0.1, 0.0, 0.6});
    Simulation sim(config, table);
    for (const auto& wall : c.walls) sim.add_wall(wall);
    sim.add_sphere(c.start, speed * c.direction, r, 0);
    const double flight_s = 2.0 * gap / speed;
    while (sim.time_s() < flight_s) sim.step();
    const double v_normal = -sim.bodies().vel[0].dot(c.direction);
    EXPECT_GT(sim.stats().neighbor_builds, 3u) << c.name;  // the sphere outran the skin (measured: 78 builds)
    // Measured within 1.5e-5 of e for each shape; a missed contact would pass
    // through or overlap far beyond the limit.
    EXPECT_NEAR(v_normal / speed, 0.6, 1e-3) << c.name;
  }
}

TEST(WallImpact, AWallAddedDuringTheRunLeavesTheOtherWallsContactsAsTheyWere) {
  // Wall contact histories are kept per sphere and wall. Two spheres rest on a 5°
  // slope, held by their tangential springs and rolling friction; a far wall
  // added halfway must not move any history to another sphere or wall: the run
  // goes on to the bit as the run without it.
  const double r = 300e-6, slope_rad = 5.0 * kPi / 180.0;
  const Vec3 up_slope_normal(std::sin(slope_rad), 0.0, std::cos(slope_rad));
  auto run = [&](bool add_far_wall) {
    InteractionTable table({kIce, kAsa});
    table.set(0, 1, {0.0, 0.5, 0.2, 0.5});
    Simulation sim(wall_contact_config(r, 0.1), table);
    sim.add_wall(Wall{PlaneWall{Vec3::Zero(), up_slope_normal}, 1});
    sim.add_sphere(r * up_slope_normal, Vec3::Zero(), r, 0);
    sim.add_sphere(r * up_slope_normal + Vec3(0, 5 * r, 0), Vec3::Zero(), r, 0);
    for (int i = 0; i < 3000; ++i) sim.step();
    if (add_far_wall) sim.add_wall(Wall{PlaneWall{Vec3(0, 0, 0.1), -Vec3::UnitZ()}, 1});
    for (int i = 0; i < 3000; ++i) sim.step();
    return std::vector<Vec3>{sim.bodies().pos[0], sim.bodies().pos[1], sim.bodies().vel[0], sim.bodies().vel[1]};
  };
  const auto without = run(false);
  const auto with = run(true);
  for (size_t k = 0; k < without.size(); ++k) EXPECT_EQ(with[k], without[k]) << k;
  // Held: neither slid down the slope by as much as a thousandth of its radius.
  EXPECT_LT((without[0] - r * up_slope_normal).norm(), 1e-3 * r);
  EXPECT_LT((without[1] - r * up_slope_normal - Vec3(0, 5 * r, 0)).norm(), 1e-3 * r);
}
