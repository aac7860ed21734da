// Contact laws called with plain numbers. Reference values come from the
// closed-form theory (Johnson 1985; Johnson, Kendall and Roberts 1971), the
// thesis's tables, or an independent root finder in this file.
#include <gtest/gtest.h>

#include <cmath>

#include "server/dem/contact/damping.h"
#include "server/dem/contact/effective.h"
#include "server/dem/contact/hertz_normal.h"
#include "server/dem/contact/jkr_adhesion.h"
#include "server/dem/contact/mindlin_tangential.h"
#include "server/dem/contact/pair_model.h"
#include "server/dem/contact/restitution.h"
#include "server/dem/contact/rolling.h"
#include "server/dem/contact/tangent_plane.h"
#include "server/dem/forces/drag.h"
#include "server/dem/timestep.h"

using namespace snowpile::dem;
using namespace snowpile::dem::contact;

namespace {
constexpr double kE = 9.7e9, kNu = 0.31;
const double kEeffIce = effective_youngs_modulus(kE, kNu, kE, kNu);

// Bisection on eq. 2.16 for the stable branch (a above the end-point radius).
double jkr_radius_by_bisection(const JkrAdhesion::Params& p, double overlap_m) {
  const double a_end = std::cbrt(kPi * p.work_of_adhesion_j_m2 * p.r_eff_m * p.r_eff_m / (8.0 * p.e_eff_pa));
  double lo = a_end, hi = 1.0e-2;
  for (int i = 0; i < 300; ++i) {
    const double mid = 0.5 * (lo + hi);
    (JkrAdhesion::overlap_m(p, mid) < overlap_m ? lo : hi) = mid;
  }
  return 0.5 * (lo + hi);
}
}  // namespace

TEST(Effective, WallRadiusIsParticleRadius) {
  EXPECT_DOUBLE_EQ(effective_radius(3e-4, std::numeric_limits<double>::infinity()), 3e-4);
  EXPECT_DOUBLE_EQ(effective_radius(3e-4, 3e-4), 1.5e-4);
  // Eq. 2.13 for two ice spheres: E/(2(1-nu^2)).
  EXPECT_NEAR(kEeffIce, kE / (2.0 * (1.0 - kNu * kNu)), 1e-6 * kE);
}

TEST(Hertz, StiffnessIsDerivativeOfForce) {
  const double r = 1.5e-4, d = 2e-7, h = 1e-12;
  const double numeric = (HertzNormal::force_n(kEeffIce, r, d + h) - HertzNormal::force_n(kEeffIce, r, d - h)) / (2 * h);
  EXPECT_NEAR(HertzNormal::stiffness_n_m(kEeffIce, r, d), numeric, 1e-6 * numeric);
  EXPECT_EQ(HertzNormal::force_n(kEeffIce, r, -1e-9), 0.0);
}

TEST(Damping, BetaFromRestitution) {
  EXPECT_EQ(Damping::beta(1.0), 0.0);
  // Eq. 2.6 by hand for e = 0.5: ln 0.5 = -0.693147; sqrt(0.480453 + 9.869604) = 3.217152.
  EXPECT_NEAR(Damping::beta(0.5), 0.693147 / 3.217152, 1e-6);
}

TEST(Jkr, ClosedFormRadiusMatchesRootFinder) {
  const JkrAdhesion::Params p{kEeffIce, 1.5e-4, 0.218};
  const double unit = JkrAdhesion::overlap_unit_m(p);
  for (double d : {-0.47, -0.4, -0.2271, -0.1, 0.0, 0.05, 0.5, 1.0, 3.0, 10.0, 100.0, 1e3}) {
    const auto a = JkrAdhesion::contact_radius_m(p, d * unit);
    ASSERT_TRUE(a.has_value()) << d;
    const double ref = jkr_radius_by_bisection(p, d * unit);
    EXPECT_NEAR(*a, ref, 1e-9 * ref) << "overlap " << d << " units";
  }
  EXPECT_FALSE(JkrAdhesion::contact_radius_m(p, -0.48 * unit).has_value());
}

TEST(Jkr, RadiusInvertsTheOverlapToRoundOff) {
  // Eq. 2.16 back from the closed-form radius, from the end point to 1e5 units.
  const JkrAdhesion::Params p{kEeffIce, 1.5e-4, 0.218};
  const double unit = JkrAdhesion::overlap_unit_m(p);
  for (double d = -0.4724; d < 1e5; d = d < 0.01 ? d + 0.05 : d * 1.7) {
    const auto a = JkrAdhesion::contact_radius_m(p, d * unit);
    ASSERT_TRUE(a.has_value()) << d;
    EXPECT_NEAR(JkrAdhesion::overlap_m(p, *a) / unit, d, 1e-11 * std::max(1.0, std::abs(d))) << d;
  }
  for (double x : {1e-12, 0.001, 0.5, 1.0, 7.0, 1e6, -3.0}) {
    EXPECT_NEAR(rough_cbrt(x), std::cbrt(x), 1e-5 * std::abs(std::cbrt(x))) << x;
    EXPECT_NEAR(fast_cbrt(x), std::cbrt(x), 4e-16 * std::abs(std::cbrt(x))) << x;
  }
}

TEST(Jkr, WarmStartedRootEqualsTheClosedForm) {
  // The contact loop starts Halley from the last step's root; from a nearby
  // overlap (a step), a far one (an impact) or no guess it must land on the
  // closed-form root, and below the end point it must find none.
  for (double d = -0.47; d < 1e4; d = d < 0.01 ? d + 0.01 : d * 1.3) {
    const double x = *JkrAdhesion::dimensionless_root(d);
    for (double guess_overlap : {d * (1 + 1e-9), d + 1e-3, d * 1.1 + 0.05, 2.0 * d + 1.0, 0.0}) {
      const auto guess = JkrAdhesion::dimensionless_root(guess_overlap);
      // A Newton step from the guess comes first: it must change where Halley
      // starts, not where it ends.
      const auto warm = JkrAdhesion::dimensionless_root(d, guess ? *guess : 0.0);
      ASSERT_TRUE(warm.has_value()) << d;
      EXPECT_NEAR(*warm, x, 1e-14 * x) << "overlap " << d << " guessed from " << guess_overlap;
      EXPECT_NEAR(*warm * *warm * *warm * *warm - *warm, d, 1e-12 * std::max(1.0, std::abs(d))) << d;
    }
  }
  EXPECT_FALSE(JkrAdhesion::dimensionless_root(-0.48, 0.8).has_value());
  // 1 / f'(X) = 1 / (4 X^3 - 1): at X = 1, 1/3.
  EXPECT_DOUBLE_EQ(JkrAdhesion::inverse_slope(1.0), 1.0 / 3.0);
  // Eq. 2.15 in units of pi Γ R*: zero overlap (X = 1) gives 8/3 - 4 = -4/3, i.e. -8/9 F_c.
  EXPECT_NEAR(JkrAdhesion::dimensionless_force(1.0).net, -4.0 / 3.0, 1e-15);
}

TEST(Jkr, WarmStartedContactGivesTheColdForce) {
  // A contact carried over many steps (warm start, cached a0) feels the force a
  // fresh contact at the same overlap feels.
  const PairParams pair{kEeffIce, 0.5 * kEeffIce, 0.218, 0.3, 0.1, 0.5};
  const ContactOptions options;
  ContactInput in{};
  in.normal = Vec3(0, 0, 1);
  in.r_eff_m = 1.5e-4;
  in.m_eff_kg = 1e-8;
  in.lever_i_m = in.lever_j_m = 3e-4;
  in.v_rel = in.slip_rel = in.omega_rel = Vec3::Zero();
  in.rolling_inertia_kg_m2 = 1e-15;
  in.rolling_compliance = 1e5;
  in.dt_s = 1e-8;
  const double unit = JkrAdhesion::overlap_unit_m({kEeffIce, in.r_eff_m, 0.218});
  ContactState carried;
  Vec3 carried_moment = Vec3::Zero();
  for (double d = 2.0; d > -0.47; d -= 0.013) {
    in.overlap_m = d * unit;
    ContactState fresh;
    fresh.active = 1;
    Vec3 fresh_moment = Vec3::Zero();
    const double warm_force = evaluate_contact(options, pair, in, carried, carried_moment).normal_force_n;
    const double cold_force = evaluate_contact(options, pair, in, fresh, fresh_moment).normal_force_n;
    EXPECT_NEAR(warm_force, cold_force, 1e-12 * JkrAdhesion::pulloff_force_n({kEeffIce, in.r_eff_m, 0.218}))
        << d;
  }
}

TEST(Jkr, SpecialPointsOfTheForceCurve) {
  const JkrAdhesion::Params p{kEeffIce, 1.5e-4, 0.218};
  const double fc = 1.5 * kPi * 0.218 * 1.5e-4;  // eq. 2.14
  EXPECT_NEAR(JkrAdhesion::pulloff_force_n(p), fc, 1e-12 * fc);
  // Point C of fig. 2.4: -8/9 F_c at zero overlap.
  EXPECT_NEAR(JkrAdhesion::force_n(p, *JkrAdhesion::contact_radius_m(p, 0.0)), -8.0 / 9.0 * fc, 1e-9 * fc);
  // Point E: the largest tension, -F_c.
  const double d_e = JkrAdhesion::detachment_overlap_m(p, JkrDetachRule::kMaxTension);
  EXPECT_NEAR(JkrAdhesion::force_n(p, *JkrAdhesion::contact_radius_m(p, d_e)), -fc, 1e-6 * fc);
  // Point F: -5/9 F_c at the end point, delta_c = -(3/4)(pi^2 Γ^2 R / E^2)^(1/3).
  const double d_f = JkrAdhesion::detachment_overlap_m(p, JkrDetachRule::kEndPoint);
  const double d_f_theory = -0.75 * std::cbrt(kPi * kPi * 0.218 * 0.218 * 1.5e-4 / (kEeffIce * kEeffIce));
  EXPECT_NEAR(d_f, d_f_theory, 1e-9 * std::abs(d_f_theory));
  EXPECT_NEAR(JkrAdhesion::force_n(p, *JkrAdhesion::contact_radius_m(p, d_f * (1 - 1e-12))), -5.0 / 9.0 * fc,
              2e-3 * fc);
}

TEST(Jkr, TaborNumberOfIceIsInTheJkrRegime) {
  // The thesis (section 2.4.1) says every interaction has lambda > 5.
  EXPECT_GT(tabor_number(1.125e-4, 0.218, kEeffIce, 0.4e-9), 5.0);
  const double lambda = tabor_number(1.0, 1.0, 1.0, 1.0);
  EXPECT_DOUBLE_EQ(lambda, 1.0);
}

TEST(Higa, ThesisValuesOfSection4) {
  // Section 4.2: e = 0.6 particle-wall and 0.548 particle-particle for 300 um.
  EXPECT_NEAR(HigaRestitution::quasi_elastic(300e-6), 0.600, 2e-3);
  EXPECT_NEAR(HigaRestitution::quasi_elastic(150e-6), 0.548, 2e-3);
  // Eq. 3.3 against Higa's measured critical speeds (table 3.5), within the fit's scatter.
  EXPECT_NEAR(HigaRestitution::critical_speed_m_s(0.0014), 1.24, 0.05 * 1.24);
  EXPECT_NEAR(HigaRestitution::critical_speed_m_s(0.004), 0.702, 0.05 * 0.702);
  // Eq. 3.1: restitution falls above the critical speed.
  const double vc = HigaRestitution::critical_speed_m_s(300e-6);
  EXPECT_EQ(HigaRestitution::at_speed(300e-6, 0.5 * vc), HigaRestitution::quasi_elastic(300e-6));
  EXPECT_NEAR(HigaRestitution::at_speed(300e-6, 10.0 * vc), HigaRestitution::quasi_elastic(300e-6) * 0.1, 1e-12);
}

TEST(Mindlin, SticksBelowAndSlidesAtTheCoulombLimit) {
  Vec3 spring = Vec3::Zero();
  const Vec3 n = Vec3::UnitZ();
  const Vec3 vt(1e-3, 0, 0);
  const double k = 1e4, dt = 1e-6;
  Vec3 f = MindlinTangential::force(spring, n, vt, vt, dt, k, 0.0, 1.0);
  EXPECT_NEAR(f.x(), -k * 1e-9, 1e-15);
  spring = Vec3(1e-3, 0, 0);
  f = MindlinTangential::force(spring, n, vt, vt, dt, k, 0.0, 1.0);
  EXPECT_NEAR(f.norm(), 1.0, 1e-12);
  EXPECT_NEAR(spring.x(), 1.0 / k, 1e-15);  // spring reset to the yield length
  // The spring is turned into a new tangent plane at its old length.
  spring = Vec3(0, 0, 1e-6) + Vec3(1e-6, 0, 0);
  const double len = spring.norm();
  MindlinTangential::force(spring, n, Vec3::Zero(), Vec3::Zero(), dt, k, 0.0, 1e9);
  EXPECT_NEAR(spring.norm(), len, 1e-18);
  EXPECT_EQ(spring.z(), 0.0);
}

TEST(TangentPlane, TurnKeepsTheLengthToRoundOffAtEveryTilt) {
  // Tilts from 1e-9 rad (the series) to 1 rad (the exact rescale): the turned spring
  // lies in the plane and keeps its length, as the division and root gave it.
  const Vec3 n = Vec3(0.3, -0.4, 1.0).normalized();
  const Vec3 in_plane = n.cross(Vec3::UnitX()).normalized();
  for (double tilt_rad = 1e-9; tilt_rad < 1.5; tilt_rad *= 3.0) {
    const Vec3 spring = 2.5e-7 * (std::cos(tilt_rad) * in_plane + std::sin(tilt_rad) * n);
    Vec3 turned = spring;
    turn_into_tangent_plane(turned, n);
    Vec3 exact = spring - spring.dot(n) * n;
    exact *= std::sqrt(spring.squaredNorm() / exact.squaredNorm());
    EXPECT_NEAR(turned.norm() / spring.norm(), 1.0, 4e-16) << tilt_rad;
    EXPECT_LE((turned - exact).norm(), 4e-16 * spring.norm()) << tilt_rad;
    EXPECT_LE(std::abs(turned.dot(n)), 1e-15 * spring.norm()) << tilt_rad;
  }
  Vec3 zero = Vec3::Zero();
  turn_into_tangent_plane(zero, n);
  EXPECT_EQ(zero, Vec3::Zero());
}

TEST(Mindlin, TotalForceLimitKeepsTheSpringOnTheCappedForce) {
  // Steady sliding at v_t with a dashpot c: the force sits on the limit, against
  // the slip, in both forms; they differ in the spring they keep. The
  // spring-only limit holds the spring at cap/k (and switches the dashpot off);
  // the total-force limit (Luding 2008) keeps the spring that, with the
  // dashpot, gives the capped force: (cap - c |v_t|)/k.
  const Vec3 n = Vec3::UnitZ();
  const Vec3 vt(2e-3, 0, 0);
  const double k = 1e4, c = 100.0, cap = 1.0, dt = 1e-6;
  Vec3 spring_only = Vec3::Zero(), total = Vec3::Zero();
  Vec3 f_spring_only, f_total;
  for (int step = 0; step < 200000; ++step) {
    f_spring_only = MindlinTangential::force(spring_only, n, vt, vt, dt, k, c, cap);
    f_total = MindlinTangential::force_total_capped(total, n, vt, vt, dt, k, c, cap);
  }
  EXPECT_NEAR(f_spring_only.x(), -cap, 1e-12);
  EXPECT_NEAR(f_total.x(), -cap, 1e-12);
  EXPECT_NEAR(spring_only.x(), cap / k, 1e-15);
  EXPECT_NEAR(total.x(), (cap - c * vt.x()) / k, 1e-15);
  // Below the limit both are the same spring plus dashpot.
  Vec3 a = Vec3::Zero(), b = Vec3::Zero();
  const Vec3 fa = MindlinTangential::force(a, n, vt, vt, dt, k, c, 10.0);
  const Vec3 fb = MindlinTangential::force_total_capped(b, n, vt, vt, dt, k, c, 10.0);
  EXPECT_EQ(fa, fb);
  EXPECT_NEAR(fa.x(), -k * vt.x() * dt - c * vt.x(), 1e-15);
  // And the spring is left as it was, to the bit: recomputing it from the force,
  // -(-k s)/k, is not s for about one stiffness and length in nine (these two).
  const double k_odd = 5281.502226267128;
  Vec3 held(4.383001139166161e-07, 0, 0);
  MindlinTangential::force_total_capped(held, n, Vec3::Zero(), Vec3::Zero(), dt, k_odd, 0.0, 10.0);
  EXPECT_EQ(held.x(), 4.383001139166161e-07);
}

TEST(Rolling, CdtTorqueNeverReversesRollingInOneStep) {
  EXPECT_DOUBLE_EQ(RollingCdt::moment_per_lever_n(0.1, 2.0, 1.0), 0.2);
  EXPECT_DOUBLE_EQ(RollingCdt::moment_per_lever_n(0.1, 2.0, 0.05), 0.05);
}

TEST(Rolling, EpsdSpringYieldsAtMuRRN) {
  Vec3 spring = Vec3::Zero();
  const Vec3 n = Vec3::UnitZ();
  const Vec3 w(0, 10.0, 0);
  const double kr = RollingEpsd::stiffness_n_m_rad(1e4, 0.1, 1e-4);
  EXPECT_DOUBLE_EQ(kr, 2.25 * 1e4 * 0.01 * 1e-8);
  Vec3 m;
  for (int i = 0; i < 100000; ++i) m = RollingEpsd::moment(spring, n, w, 1e-6, kr, 1e-12, 0.3, 1e-6);
  EXPECT_NEAR(m.norm(), 1e-6, 1e-18);
  EXPECT_LT(m.y(), 0.0);
}

TEST(Rolling, SdsSliderKeepsTheSpringOnTheCappedMoment) {
  // LAMMPS's sds as moments: below the cap the spring k_r theta plus the dashpot
  // c_r w; in steady rolling the moment sits on the cap, against the rolling,
  // and the spring is the cap less the dashpot (Luding's slider).
  const Vec3 n = Vec3::UnitZ();
  const Vec3 w(0, 10.0, 0);
  const double kr = 1.31 * 1e-8, cr = 8.5e-5 * 1e-8, cap = 1e-9, dt = 1e-6;
  Vec3 spring = Vec3::Zero();
  Vec3 m = RollingSds::moment(spring, n, w, dt, kr, cr, cap);
  EXPECT_NEAR(m.y(), -kr * 10.0 * dt - cr * 10.0, 1e-24);
  for (int i = 0; i < 100000; ++i) m = RollingSds::moment(spring, n, w, dt, kr, cr, cap);
  EXPECT_NEAR(m.y(), -cap, 1e-21);
  EXPECT_NEAR(spring.y(), -cap + cr * 10.0, 1e-21);
  // A spring tilted out of the tangent plane comes back at its old size.
  spring = Vec3(3e-10, 0, 4e-10);
  RollingSds::moment(spring, n, Vec3::Zero(), dt, kr, cr, 1.0);
  EXPECT_NEAR(spring.norm(), 5e-10, 1e-24);
  EXPECT_EQ(spring.z(), 0.0);
}

TEST(PairModel, JkrFormsOnTouchOnly) {
  ContactOptions options;
  options.restitution = RestitutionKind::kConstant;
  PairParams pair{kEeffIce, effective_shear_modulus(kE, kNu, kE, kNu), 0.218, 0.1, 0.1, 1.0};
  ContactState state;
  Vec3 rolling_moment = Vec3::Zero();
  ContactInput in{Vec3::UnitZ(), -1e-9, 1.5e-4, 1e-7, 3e-4, 3e-4, Vec3::Zero(), Vec3::Zero(), Vec3::Zero(), 1e-15, 1e10, 1e-8};
  EXPECT_FALSE(evaluate_contact(options, pair, in, state, rolling_moment).in_contact);  // approaching, not yet touching
  in.overlap_m = 1e-10;
  auto out = evaluate_contact(options, pair, in, state, rolling_moment);
  ASSERT_TRUE(out.in_contact);
  EXPECT_LT(out.normal_force_n, 0.0);  // the snap-in pull
  in.overlap_m = -1e-9;  // now attached: stays in contact in negative overlap
  EXPECT_TRUE(evaluate_contact(options, pair, in, state, rolling_moment).in_contact);
  in.overlap_m = -1e-6;  // far past the end point
  EXPECT_FALSE(evaluate_contact(options, pair, in, state, rolling_moment).in_contact);
  EXPECT_EQ(state.active, 0);
}

TEST(PairModel, JkrDashpotsAreEquations24And210AtTheJkrRadius) {
  // The dashpots' sqrt(k m*) is taken from a0 (k grows as a = X^2 a0); it must be
  // eqs. 2.4 and 2.10 with k_n = 2 E* a and k_t = 8 G* a at the contact's radius.
  ContactOptions options;
  options.restitution = RestitutionKind::kConstant;
  const double g_eff = effective_shear_modulus(kE, kNu, kE, kNu);
  const PairParams pair{kEeffIce, g_eff, 0.218, 0.5, 0.0, 0.5};
  const double beta = Damping::beta(0.5);
  const double unit = JkrAdhesion::overlap_unit_m({kEeffIce, 1.5e-4, 0.218});
  for (double d : {-0.4, -0.1, 0.0, 0.7, 3.0, 40.0}) {
    ContactInput in{Vec3::UnitZ(), d * unit, 1.5e-4, 1e-7, 3e-4, 3e-4, Vec3::Zero(), Vec3::Zero(), Vec3::Zero(),
                    1e-15, 1e10, 1e-8};
    ContactState still;
    still.active = 1;
    still.damping_beta = beta;
    ContactState moving = still;
    Vec3 still_moment = Vec3::Zero(), moving_moment = Vec3::Zero();
    const auto at_rest = evaluate_contact(options, pair, in, still, still_moment);
    in.v_rel = Vec3(1e-4, 0.0, -1e-3);  // approaching, and sliding along x
    const auto out = evaluate_contact(options, pair, in, moving, moving_moment);
    ASSERT_TRUE(out.in_contact) << d;
    const double a = out.contact_radius_m;
    // Eqs. 2.4 and 2.10, c = 2 sqrt(5/6) beta sqrt(k m*), written out here.
    const double c_n = 2.0 * std::sqrt(5.0 / 6.0) * beta * std::sqrt(2.0 * kEeffIce * a * in.m_eff_kg);
    const double c_t = 2.0 * std::sqrt(5.0 / 6.0) * beta * std::sqrt(8.0 * g_eff * a * in.m_eff_kg);
    EXPECT_NEAR(out.normal_force_n - at_rest.normal_force_n, c_n * 1e-3, 1e-12 * c_n * 1e-3) << d;
    EXPECT_NEAR(out.force_on_i.x(), -c_t * 1e-4, 1e-12 * c_t * 1e-4) << d;
  }
}

TEST(Drag, StokesLimitAndCoefficient) {
  DragParams p;
  const double r = 225e-6, v = 1e-4;
  const Vec3 f = Drag(p).force(Vec3(0, 0, -v), r);
  EXPECT_NEAR(f.z(), 6.0 * kPi * p.air_viscosity_pa_s * r * v, 1e-9 * f.z());
  EXPECT_DOUBLE_EQ(Drag::coefficient(2000.0), 0.44);
  EXPECT_NEAR(Drag::coefficient(100.0), 0.24 * (1.0 + 0.15 * std::pow(100.0, 0.687)), 1e-12);
  EXPECT_EQ(Drag(p).force(Vec3::Zero(), r), Vec3::Zero());
}

TEST(Drag, StokesFormIsEquation222OverEveryRegime) {
  // The force is computed as 6 pi mu R u (1 + 0.15 Re^0.687); eq. 2.22 writes it
  // 0.5 rho C_D pi R^2 |u| u with C_D from eq. 2.23. From Re = 1e-3 to 1e5, across
  // both of C_D's switches, in a moving air, the two agree to round-off.
  DragParams p;
  p.air_velocity_m_s = Vec3(0.3, -0.1, 0.05);
  const Drag drag(p);
  const Vec3 direction = Vec3(0.2, -0.5, -1.0).normalized();
  double worst = 0.0;
  int regimes[3] = {0, 0, 0};
  for (double r : {100e-6, 225e-6, 415e-6}) {
    for (double re = 1e-3; re < 1e5; re *= 1.07) {
      const double speed = re * p.air_viscosity_pa_s / (2.0 * p.air_density_kg_m3 * r);
      const Vec3 v = p.air_velocity_m_s - speed * direction;
      const Vec3 u = p.air_velocity_m_s - v;  // as the force sees it, rounded
      const double cd = Drag::coefficient(Drag::reynolds(p, u.norm(), r));
      const Vec3 expected = 0.5 * p.air_density_kg_m3 * cd * kPi * r * r * u.norm() * u;
      worst = std::max(worst, (drag.force(v, r) - expected).norm() / expected.norm());
      ++regimes[re <= 0.5 ? 0 : re < 1000.0 ? 1 : 2];
    }
  }
  EXPECT_GT(regimes[0], 10);
  EXPECT_GT(regimes[1], 10);
  EXPECT_GT(regimes[2], 10);
  EXPECT_LT(worst, 1e-14);
}

TEST(TimeStep, RayleighStepOfTheSmallestThesisSphere) {
  // Issue 2: R = 225 um ice gives 3.80e-7 s within 0.5%.
  EXPECT_NEAR(rayleigh_time_step_s(225e-6, 920.0, 9.7e9, 0.31), 3.80e-7, 0.005 * 3.80e-7);
}

TEST(Dmt, PulloffIsTwoPiWR) {
  // DMT (Derjaguin, Muller, Toporov 1975): constant attraction 2 pi Γ R*, no hysteresis.
  ContactOptions options;
  options.adhesion = AdhesionKind::kDmt;
  options.restitution = RestitutionKind::kConstant;
  PairParams pair{kEeffIce, effective_shear_modulus(kE, kNu, kE, kNu), 0.218, 0.1, 0.1, 1.0};
  EXPECT_NEAR(pulloff_force_n(options, pair, 1.5e-4), 2.0 * kPi * 0.218 * 1.5e-4, 1e-15);
  ContactState state;
  Vec3 rolling_moment = Vec3::Zero();
  ContactInput in{Vec3::UnitZ(), 1e-12, 1.5e-4, 1e-7, 3e-4, 3e-4, Vec3::Zero(), Vec3::Zero(), Vec3::Zero(), 1e-15, 1e10, 1e-8};
  const auto out = evaluate_contact(options, pair, in, state, rolling_moment);
  EXPECT_NEAR(out.normal_force_n, -2.0 * kPi * 0.218 * 1.5e-4, 1e-9);
  in.overlap_m = -1e-12;  // DMT lets go at zero overlap
  EXPECT_FALSE(evaluate_contact(options, pair, in, state, rolling_moment).in_contact);
}
