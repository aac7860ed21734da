// The spec boundary: defaults, ranges, field paths and their errors.
#include <gtest/gtest.h>

#include <cmath>

#include "server/jobs/field_path.h"
#include "server/jobs/presets.h"
#include "server/jobs/spec.h"

using namespace snowpile;
using snowpile::jobs::SpecError;

namespace {
std::string refusal_field(const std::string& json, const std::vector<std::pair<std::string, std::string>>& sets = {}) {
  try {
    auto spec = jobs::parse_spec_json(json);
    for (const auto& [path, value] : sets) {
      const auto err = jobs::set_field(spec, path, value);
      if (!err.empty()) throw SpecError(path, err);
    }
    jobs::canonicalize(spec);
  } catch (const SpecError& e) {
    return e.field() + " | " + e.what();
  }
  return "";
}
}  // namespace

TEST(Spec, EmptyImpactGetsThesisDefaults) {
  const auto spec = jobs::canonicalize(jobs::parse_spec_json(R"({"impact": {}})"));
  EXPECT_DOUBLE_EQ(spec.impact().radius_m(), 300e-6);
  EXPECT_DOUBLE_EQ(spec.impact().work_of_adhesion_j_m2(), 0.117);  // ice-ASA
  EXPECT_DOUBLE_EQ(spec.impact().particle_material().youngs_modulus_pa(), 9.7e9);
  EXPECT_DOUBLE_EQ(spec.impact().wall_material().youngs_modulus_pa(), 2.0e9);
  EXPECT_EQ(spec.impact().contact().restitution(), v1::RESTITUTION_HIGA);
  EXPECT_DOUBLE_EQ(spec.impact().numerics().time_step_fraction(), 0.2);
}

TEST(Spec, AgainstASphereTheIceIceAdhesionApplies) {
  const auto spec = jobs::canonicalize(jobs::parse_spec_json(R"({"impact": {"target": "TARGET_SPHERE"}})"));
  EXPECT_DOUBLE_EQ(spec.impact().work_of_adhesion_j_m2(), 0.218);
}

TEST(Spec, UnknownFieldIsNamed) {
  const auto r = refusal_field(R"({"impact": {"nosuch": 1}})");
  EXPECT_NE(r.find("nosuch"), std::string::npos) << r;
}

TEST(Spec, OutOfRangeNamesFieldValueAndRange) {
  const auto r = refusal_field(R"({"impact": {"radius_m": -0.001}})");
  EXPECT_EQ(r.substr(0, r.find(" |")), "impact.radius_m");
  EXPECT_NE(r.find("-0.001"), std::string::npos) << r;
  EXPECT_NE(r.find("(1e-06, 0.05] m"), std::string::npos) << r;
  EXPECT_EQ(refusal_field(R"({"impact": {"particle_material": {"poisson_ratio": 0.5}}})").substr(0, 41),
            "impact.particle_material.poisson_ratio | ");
  EXPECT_EQ(refusal_field(R"({"pulloff": {"work_of_adhesion_j_m2": -1}})").substr(0, 30), "pulloff.work_of_adhesion_j_m2 ");
  EXPECT_EQ(refusal_field(R"({"impact": {"work_of_adhesion_j_m2": "NaN"}})").substr(0, 29), "impact.work_of_adhesion_j_m2 ");
}

TEST(Spec, SdsRollingNeedsItsSpring) {
  // ROLLING_SDS has no default spring: without one the spec is refused, naming
  // the field and the range; any other rolling law leaves the SDS fields unused.
  const auto r = refusal_field(R"({"impact": {"contact": {"rolling": "ROLLING_SDS"}}})");
  EXPECT_EQ(r.substr(0, r.find(" |")), "impact.contact.sds_rolling_stiffness_n_m");
  EXPECT_NE(r.find("(0, 1e+09] N/m (needed by rolling = ROLLING_SDS)"), std::string::npos) << r;
  EXPECT_EQ(refusal_field(R"({"impact": {"contact": {"rolling": "ROLLING_SDS", "sds_rolling_stiffness_n_m": 1.31,
                                                     "sds_rolling_damping_n_s_m": 8.5e-5}}})"), "");
  EXPECT_EQ(refusal_field(R"({"impact": {"contact": {"sds_rolling_damping_n_s_m": -1}}})").substr(0, 41),
            "impact.contact.sds_rolling_damping_n_s_m ");
  EXPECT_EQ(refusal_field(R"({"impact": {}})"), "");
}

TEST(Spec, PlatformGrainsAreZeroOrFitThePlatform) {
  EXPECT_EQ(refusal_field(R"({"repose": {"platform_grain_radius_m": 2e-4}})"), "");
  EXPECT_EQ(refusal_field(R"({"repose": {"platform_grain_radius_m": 0}})"), "");
  for (const char* bad : {"-1e-4", "1e-7", "0.007", "0.06"}) {
    const auto r = refusal_field(std::string(R"({"repose": {"platform_grain_radius_m": )") + bad + "}}");
    EXPECT_EQ(r.substr(0, r.find(" |")), "repose.platform_grain_radius_m") << bad << ": " << r;
  }
}

TEST(Spec, ADomainBoxIsInRangeAndNeedsFreezing) {
  EXPECT_EQ(refusal_field(R"({"repose": {"freezing": {"domain_half_width_m": 0.004, "domain_floor_m": 0.002}}})"), "");
  const auto off = refusal_field(R"({"repose": {"freezing": {"enabled": false, "domain_half_width_m": 0.004}}})");
  EXPECT_EQ(off.substr(0, off.find(" |")), "repose.freezing.domain_half_width_m") << off;
  EXPECT_NE(off.find("repose.freezing.enabled is false"), std::string::npos) << off;
  const auto wide = refusal_field(R"({"repose": {"freezing": {"domain_half_width_m": 0.6}}})");
  EXPECT_EQ(wide.substr(0, wide.find(" |")), "repose.freezing.domain_half_width_m") << wide;
  EXPECT_NE(wide.find("[0, 0.5] m"), std::string::npos) << wide;
  const auto low = refusal_field(R"({"repose": {"freezing": {"domain_floor_m": -2}}})");
  EXPECT_EQ(low.substr(0, low.find(" |")), "repose.freezing.domain_floor_m") << low;
  const auto no_box = refusal_field(R"({"repose": {"freezing": {"domain_floor_m": 0.001}}})");
  EXPECT_EQ(no_box.substr(0, no_box.find(" |")), "repose.freezing.domain_floor_m") << no_box;
  EXPECT_NE(no_box.find("set repose.freezing.domain_half_width_m too"), std::string::npos) << no_box;
}

TEST(Spec, UnstableStepIsRefusedBeforeItRuns) {
  // Issue 2: 100% of the Rayleigh step for 225 um spheres at the 30 mm fall speed
  // leaves fewer than 10 steps per Hertz contact.
  const auto r = refusal_field(
      R"({"impact": {"radius_m": 225e-6, "target": "TARGET_SPHERE", "normal_speed_m_s": 0.767,
                     "numerics": {"time_step_fraction": 1.0}}})");
  EXPECT_EQ(r.substr(0, r.find(" |")), "impact.numerics.time_step_fraction") << r;
  EXPECT_NE(r.find("steps in a Hertz contact"), std::string::npos) << r;
  EXPECT_EQ(refusal_field(R"({"impact": {"radius_m": 225e-6, "target": "TARGET_SPHERE",
                                         "normal_speed_m_s": 0.767}})"),
            "");
}

TEST(Spec, AdaptiveStepIsCheckedLikeTheStepAndRescaleScalesRolling) {
  // The larger step must leave min_steps_per_contact steps too, and not be below the base step.
  EXPECT_EQ(refusal_field(jobs::presets().at("quick"), {{"repose.numerics.adaptive_time_step_fraction", "0.4"}})
                .substr(0, 45),
            "repose.numerics.adaptive_time_step_fraction |");
  EXPECT_EQ(refusal_field(jobs::presets().at("quick"), {{"repose.numerics.adaptive_time_step_fraction", "0.1"}})
                .substr(0, 45),
            "repose.numerics.adaptive_time_step_fraction |");
  EXPECT_EQ(refusal_field(jobs::presets().at("quick"), {{"repose.numerics.adaptive_time_step_fraction", "0.4"},
                                                         {"repose.numerics.min_steps_per_contact", "5"}}),
            "");
  auto spec = jobs::parse_spec_json(jobs::presets().at("quick"));
  jobs::TimeStepPlan plan;
  ASSERT_EQ(jobs::set_field(spec, "repose.numerics.adaptive_time_step_fraction", "0.4"), "");
  ASSERT_EQ(jobs::set_field(spec, "repose.numerics.min_steps_per_contact", "5"), "");
  const auto plain = jobs::to_repose_scene(jobs::canonicalize(spec), &plan, "");
  EXPECT_NEAR(plan.large_time_step_s / plan.time_step_s, 2.0, 1e-12);  // 0.4 / 0.2 of Rayleigh
  EXPECT_DOUBLE_EQ(plain.large_time_step_s, plan.large_time_step_s);
  // Eq. 3.4 with s = 1e-3: mu_r / s^(2/5) = 0.1 * 15.85.
  ASSERT_EQ(jobs::set_field(spec, "repose.numerics.rescale_rolling_friction", "true"), "");
  const auto rescaled = jobs::to_repose_scene(jobs::canonicalize(spec), nullptr, "");
  EXPECT_NEAR(rescaled.particle_particle.rolling_friction / plain.particle_particle.rolling_friction,
              std::pow(1e-3, -0.4), 1e-9);
  EXPECT_DOUBLE_EQ(rescaled.particle_particle.sliding_friction, plain.particle_particle.sliding_friction);
  ASSERT_EQ(jobs::set_field(spec, "repose.numerics.rescale_sliding_friction", "true"), "");
  const auto both = jobs::to_repose_scene(jobs::canonicalize(spec), nullptr, "");
  EXPECT_NEAR(both.particle_wall.sliding_friction / plain.particle_wall.sliding_friction, std::pow(1e-3, -0.4), 1e-9);
}

TEST(Spec, ReorderIntervalDefaultsToTwentyBuildsAndReachesTheRepose) {
  auto spec = jobs::parse_spec_json(jobs::presets().at("quick"));
  EXPECT_EQ(jobs::to_repose_scene(jobs::canonicalize(spec), nullptr, "").sim.reorder_interval_builds, 20u);
  ASSERT_EQ(jobs::set_field(spec, "repose.numerics.reorder_interval_builds", "0"), "");
  EXPECT_EQ(jobs::to_repose_scene(jobs::canonicalize(spec), nullptr, "").sim.reorder_interval_builds, 0u);
  const auto r = refusal_field(jobs::presets().at("quick"), {{"repose.numerics.reorder_interval_builds", "2000000"}});
  EXPECT_EQ(r.substr(0, r.find(" |")), "repose.numerics.reorder_interval_builds") << r;
  EXPECT_NE(r.find("allowed [0, 1e+06]"), std::string::npos) << r;
}

TEST(Spec, DragRefreshDefaultsToSixteenStepsReachesTheReposeAndRefusesZero) {
  auto spec = jobs::parse_spec_json(jobs::presets().at("quick"));
  EXPECT_EQ(jobs::to_repose_scene(jobs::canonicalize(spec), nullptr, "").sim.drag_refresh_steps, 16u);
  ASSERT_EQ(jobs::set_field(spec, "repose.numerics.drag_refresh_steps", "1"), "");
  EXPECT_EQ(jobs::to_repose_scene(jobs::canonicalize(spec), nullptr, "").sim.drag_refresh_steps, 1u);
  const auto r = refusal_field(jobs::presets().at("quick"), {{"repose.numerics.drag_refresh_steps", "0"}});
  EXPECT_EQ(r.substr(0, r.find(" |")), "repose.numerics.drag_refresh_steps") << r;
  EXPECT_NE(r.find("allowed [1, 1000] steps"), std::string::npos) << r;
}

TEST(FieldPath, SetsNumbersEnumsAndNestedFields) {
  v1::JobSpec spec;
  EXPECT_EQ(jobs::set_field(spec, "impact.normal_speed_m_s", "1.5"), "");
  EXPECT_DOUBLE_EQ(spec.impact().normal_speed_m_s(), 1.5);
  EXPECT_EQ(jobs::set_field(spec, "impact.contact.rolling", "ROLLING_EPSD"), "");
  EXPECT_EQ(spec.impact().contact().rolling(), v1::ROLLING_EPSD);
  std::string value, error;
  ASSERT_TRUE(jobs::get_field(spec, "impact.contact.rolling", value, error));
  EXPECT_EQ(value, "ROLLING_EPSD");
}

// A number reads as the shortest text that parses back to it: the dashboard's
// table showed a sweep's 0.05 as 0.050000000000000003.
TEST(FieldPath, ReadsNumbersAsTheShortestTextThatParsesBack) {
  v1::JobSpec spec;
  std::string value, error;
  for (const char* text : {"0.05", "0.218", "1e-07", "0.1", "9.81"}) {
    ASSERT_EQ(jobs::set_field(spec, "impact.work_of_adhesion_j_m2", text), "");
    ASSERT_TRUE(jobs::get_field(spec, "impact.work_of_adhesion_j_m2", value, error));
    EXPECT_EQ(value, text);
  }
  spec.mutable_impact()->set_work_of_adhesion_j_m2(1.0 / 3.0);
  ASSERT_TRUE(jobs::get_field(spec, "impact.work_of_adhesion_j_m2", value, error));
  EXPECT_EQ(std::stod(value), 1.0 / 3.0) << value;
}

TEST(FieldPath, ErrorsNameThePath) {
  v1::JobSpec spec;
  EXPECT_NE(jobs::set_field(spec, "impact.nosuch", "1").find("has no field 'nosuch'"), std::string::npos);
  EXPECT_NE(jobs::set_field(spec, "impact.radius_m", "abc").find("not a number"), std::string::npos);
  EXPECT_NE(jobs::set_field(spec, "impact.contact.rolling", "SIDEWAYS").find("ROLLING_CDT"), std::string::npos);
}

// Integers are read as typed, in their field's range: through a double, a seed
// past 2^53 lost its last digit and 99999999999 threads wrapped to 1215752191.
TEST(FieldPath, IntegersKeepEveryDigitAndRefuseValuesTheirFieldCannotHold) {
  v1::JobSpec spec;
  EXPECT_EQ(jobs::set_field(spec, "seed", "9007199254740993"), "");
  EXPECT_EQ(spec.seed(), 9007199254740993ULL);
  EXPECT_EQ(jobs::set_field(spec, "seed", "18446744073709551615"), "");
  EXPECT_EQ(spec.seed(), 18446744073709551615ULL);
  EXPECT_EQ(jobs::set_field(spec, "seed", "99999999999999999999"),
            "field path 'seed': '99999999999999999999' is out of range: allowed [0, 18446744073709551615]");
  EXPECT_EQ(jobs::set_field(spec, "repose.numerics.threads", "99999999999"),
            "field path 'repose.numerics.threads': '99999999999' is out of range: allowed [0, 4294967295]");
  EXPECT_EQ(spec.repose().numerics().threads(), 0u) << "nothing set by a refused value";
  EXPECT_EQ(jobs::set_field(spec, "repose.numerics.threads", "-1"),
            "field path 'repose.numerics.threads': '-1' is not a non-negative integer");
  EXPECT_EQ(jobs::set_field(spec, "repose.numerics.threads", "1.5"),
            "field path 'repose.numerics.threads': '1.5' is not an integer");
  // A whole number with an exponent is still one, where a double holds it exactly.
  EXPECT_EQ(jobs::set_field(spec, "seed", "1e4"), "");
  EXPECT_EQ(spec.seed(), 10000u);
  EXPECT_EQ(jobs::set_field(spec, "seed", "1e17"),
            "field path 'seed': '1e17' is out of range for an exponent: write its digits");
  EXPECT_EQ(jobs::set_field(spec, "repose.numerics.threads", "1e10"),
            "field path 'repose.numerics.threads': '1e10' is out of range: allowed [0, 4294967295]");
}

TEST(Presets, EveryShippedPresetIsValid) {
  ASSERT_FALSE(jobs::presets().empty());
  for (const auto& [name, text] : jobs::presets()) {
    EXPECT_NO_THROW(jobs::canonicalize(jobs::parse_spec_json(text))) << name;
  }
}
