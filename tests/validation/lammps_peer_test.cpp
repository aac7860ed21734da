// One contact against a peer code: a 200 um ice sphere hits an equal free one at
// rest, E/1000 with eq. 3.4, with the laws of the pile comparison set to
// LAMMPS's (docs/performance.md); a slow one sticks while spinning, and the
// rolling law brakes the spin. The reference numbers are LAMMPS's (Debian's
// 29 Sep 2021 build, `pair_style granular` with jkr, tsuji 0.481, mindlin,
// rolling sds), from `tests/bench/lammps/impact.sh`, which runs both codes;
// they are not ours.
#include <gtest/gtest.h>

#include <string>

#include "server/dem/scenes/impact.h"
#include "server/jobs/spec.h"

using namespace snowpile;

namespace {

struct LammpsImpact {
  double normal_speed_m_s;
  double tangential_speed_m_s;
  // LAMMPS: contact-point restitutions and the mover's spin after the impact.
  double normal_restitution;
  double tangential_restitution;
  double spin_rad_s;
  // Set for the spinning cases: the mover's spin about y at the start and the
  // steps both codes run; otherwise the impact runs until the grains part.
  double start_spin_rad_s = 0.0;
  int steps = 0;
};

constexpr double kStepS = 2.1365516740061667e-06;  // impact.in's step, and snowpile's plan at these speeds

struct Matched {
  std::string slip = "SLIP_TOTAL_FORCE";
  std::string integrator = "INTEGRATOR_VELOCITY_VERLET";
  std::string rolling = R"("ROLLING_SDS", "sds_rolling_stiffness_n_m": 1.31, "sds_rolling_damping_n_s_m": 8.5e-5)";
};

dem::ImpactOutcome run_matched(const LammpsImpact& c, const Matched& m = {}) {
  const double until_s = c.steps > 0 ? (c.steps - 0.5) * kStepS : 0.002;
  const std::string json = R"({"impact": {"target": "TARGET_SPHERE", "radius_m": 200e-6, "restitution": 0.6,
    "sliding_friction": 0.1, "rolling_friction": 0.1, "max_time_s": )" + std::to_string(until_s) + R"(,
    "normal_speed_m_s": )" + std::to_string(c.normal_speed_m_s) + R"(, "tangential_speed_m_s": )" +
                           std::to_string(c.tangential_speed_m_s) + R"(, "angular_speed_rad_s": )" +
                           std::to_string(c.start_spin_rad_s) + R"(,
    "numerics": {"youngs_modulus_scale": 0.001},
    "contact": {"jkr_detachment": "JKR_DETACH_MAX_TENSION", "friction_cap": "FRICTION_CAP_SHIFTED_PULLOFF",
                "restitution": "RESTITUTION_CONSTANT", "rolling": )" + m.rolling + R"(,
                "tangential_slip": ")" + m.slip + R"(", "integrator": ")" + m.integrator + R"("}}})";
  const auto spec = jobs::canonicalize(jobs::parse_spec_json(json));
  const auto scene = jobs::to_impact_scene(spec);
  EXPECT_DOUBLE_EQ(scene.sim.time_step_s, kStepS);
  return dem::run_impact(scene);
}

// tests/bench/lammps/impact.sh: head-on from the sticking edge to the pile's
// landing speed, glancing impacts that stick, roll and slide, and a 300 rad/s
// spin braked while the grains stick (after 50, 200 and 900 steps).
const LammpsImpact kLammps[] = {
    {0.03, 0.0, 0.0867, 0.0, 0.0},
    {0.1, 0.0, 0.4703, 0.0, 0.0},
    {0.54, 0.0, 0.5759, 0.0, 0.0},
    {0.05, 0.05, 0.3720, 0.1699, 74.39},
    {0.1, 0.02, 0.4700, 0.1032, 32.21},
    {0.3, 0.05, 0.5644, 0.1163, 80.04},
    {0.54, 0.05, 0.5757, 0.1454, 78.10},
    {0.3, 0.3, 0.5432, 0.4607, 296.96},
    {0.02, 0.0, -0.1253, 0.4280, 212.99, 300.0, 50},
    {0.02, 0.0, -0.0005, 0.0000, 83.03, 300.0, 200},
    {0.02, 0.0, -0.0672, 0.0009, 43.14, 300.0, 900},
};

}  // namespace

TEST(LammpsPeer, TwoGrainImpactsMatchLammps) {
  // Measured: e_n within 2e-4 (LAMMPS prints four digits), e_t within 7e-4,
  // spin within 0.05 rad/s. The tolerances are two to three times that; each
  // setting left at snowpile's default misses by far more (next test).
  for (const auto& ref : kLammps) {
    const auto o = run_matched(ref);
    const std::string at = "vn " + std::to_string(ref.normal_speed_m_s) + " vt " +
                           std::to_string(ref.tangential_speed_m_s) + " steps " + std::to_string(ref.steps);
    EXPECT_NEAR(o.normal_restitution, ref.normal_restitution, 5e-4) << at;
    EXPECT_NEAR(o.tangential_restitution, ref.tangential_restitution, 2e-3) << at;
    EXPECT_NEAR(o.rebound_angular_speed_rad_s, ref.spin_rad_s, 0.1) << at;
  }
}

TEST(LammpsPeer, EachMatchedChoiceIsNeeded) {
  // snowpile's defaults differ from LAMMPS in three ways, and each shows: with
  // the synchronized integrator the dashpot sees full-step velocities (e_n
  // 0.5801 against 0.5759 at 0.54 m/s); with the Coulomb limit on the spring
  // alone a sticking glancing impact keeps more tangential spring (e_t 0.18
  // against 0.116 at 0.3, 0.05 m/s); and EPSD's rolling spring, which grows with
  // the contact radius, brakes a spin far faster than LAMMPS's constant one
  // (27 against 83 rad/s after 200 steps).
  Matched synchronized;
  synchronized.integrator = "INTEGRATOR_SYNCHRONIZED_VERLET";
  EXPECT_GT(run_matched(kLammps[2], synchronized).normal_restitution - kLammps[2].normal_restitution, 3e-3);
  Matched spring_limit;
  spring_limit.slip = "SLIP_SPRING";
  EXPECT_GT(run_matched(kLammps[5], spring_limit).tangential_restitution - kLammps[5].tangential_restitution, 0.03);
  Matched epsd;
  epsd.rolling = R"("ROLLING_EPSD")";
  EXPECT_LT(run_matched(kLammps[9], epsd).rebound_angular_speed_rad_s, 0.5 * kLammps[9].spin_rad_s);
}
