// The JKR pull-off loop of fig. 2.4 against Johnson-Kendall-Roberts theory.
#include <gtest/gtest.h>

#include <cmath>

#include "server/dem/contact/effective.h"
#include "server/dem/scenes/pulloff.h"
#include "server/dem/timestep.h"

using namespace snowpile::dem;

namespace {
PulloffScene scene(contact::JkrDetachRule rule, bool sphere_target) {
  PulloffScene s;
  s.radius_m = 300e-6;
  s.particle = {"ice", 9.7e9, 0.31, 920.0};
  s.wall = {"asa", 2.0e9, 0.35, 1070.0};
  s.target_is_sphere = sphere_target;
  s.pair = {sphere_target ? 0.218 : 0.117, 0.0, 0.0, 1.0};
  s.sim.contact.jkr_detach = rule;
  s.sim.contact.restitution = contact::RestitutionKind::kConstant;
  s.pull_speed_m_s = 1e-5;
  s.sim.time_step_s = 0.2 * rayleigh_time_step_s(s.radius_m, 920.0, 9.7e9, 0.31);
  return s;
}
}  // namespace

TEST(JkrPulloff, ForceAndDetachmentMatchTheory) {
  for (bool sphere : {true, false}) {
    for (auto rule : {contact::JkrDetachRule::kEndPoint, contact::JkrDetachRule::kMaxTension}) {
      const auto s = scene(rule, sphere);
      const auto o = run_pulloff(s);
      const double r_eff = sphere ? 150e-6 : 300e-6;
      const double w = s.pair.work_of_adhesion_j_m2;
      const double e_eff = sphere ? contact::effective_youngs_modulus(9.7e9, 0.31, 9.7e9, 0.31)
                                  : contact::effective_youngs_modulus(9.7e9, 0.31, 2e9, 0.35);
      const double fc = 1.5 * kPi * w * r_eff;  // eq. 2.14
      EXPECT_NEAR(o.max_tensile_force_n, fc, 0.01 * fc);
      // First touch: -8/9 F_c (fig. 2.4, point C); the first step lands a hair past zero overlap.
      EXPECT_NEAR(o.force_at_first_touch_n, -8.0 / 9.0 * fc, 0.01 * fc);
      // Detachment overlaps from JKR theory in closed form: end point (F)
      // -(3/4)(pi^2 W^2 R/E^2)^(1/3); maximum tension (E) at a^3 = 9 pi W R^2/(8 E).
      double d_theory;
      if (rule == contact::JkrDetachRule::kEndPoint) {
        d_theory = -0.75 * std::cbrt(kPi * kPi * w * w * r_eff / (e_eff * e_eff));
      } else {
        const double a = std::cbrt(9.0 * kPi * w * r_eff * r_eff / (8.0 * e_eff));
        d_theory = a * a / r_eff - std::sqrt(2.0 * kPi * w * a / e_eff);
      }
      EXPECT_NEAR(o.detachment_overlap_m, d_theory, 0.02 * std::abs(d_theory))
          << (sphere ? "sphere" : "wall") << (rule == contact::JkrDetachRule::kEndPoint ? " end point" : " max tension");
    }
  }
}
