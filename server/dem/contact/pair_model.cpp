#include "server/dem/contact/pair_model.h"

#include <algorithm>
#include <cmath>

#include "server/dem/contact/damping.h"
#include "server/dem/contact/hertz_normal.h"
#include "server/dem/contact/mindlin_tangential.h"
#include "server/dem/contact/restitution.h"
#include "server/dem/contact/rolling.h"

namespace snowpile::dem::contact {

double contact_restitution(const ContactOptions& options, const PairParams& pair, double r_eff_m,
                           double impact_speed_m_s) {
  if (options.restitution == RestitutionKind::kConstant) return pair.restitution;
  return HigaRestitution::at_speed(r_eff_m, impact_speed_m_s);
}

double pulloff_force_n(const ContactOptions& options, const PairParams& pair, double r_eff_m) {
  switch (options.adhesion) {
    case AdhesionKind::kJkr:
      return JkrAdhesion::pulloff_force_n({pair.e_eff_pa, r_eff_m, pair.work_of_adhesion_j_m2});
    case AdhesionKind::kDmt:
      return DmtAdhesion::pulloff_force_n(r_eff_m, pair.work_of_adhesion_j_m2);
    case AdhesionKind::kNone:
      break;
  }
  return 0.0;
}

namespace {

struct NormalPart {
  double elastic_n;     // eq. 2.3 / 2.15 / DMT, positive repulsive
  double repulsive_n;   // the positive repulsive part (EDEM's friction cap)
  double stiffness_n_m; // 2 E* a
  double radius_m;      // contact radius a
  double root_normal_stiffness_mass;      // sqrt(k_n m*), N s/m: the dashpots' eq. 2.4 / 2.10
  double tangential_stiffness_n_m;        // k_t = 8 G* a (eq. 2.9)
  double root_tangential_stiffness_mass;  // sqrt(k_t m*)
};

// Returns false when the surfaces are not in contact (and clears the state's
// attached flag so that a JKR contact re-forms only on touch).
bool normal_part(const ContactOptions& options, const PairParams& pair, const ContactInput& in, ContactState& state,
                 NormalPart& out) {
  const double delta = in.overlap_m;
  if (options.adhesion == AdhesionKind::kJkr && pair.work_of_adhesion_j_m2 > 0.0) {
    if (!state.active && delta < 0.0) return false;  // forms on touch only (fig. 2.4, point B)
    const JkrAdhesion::Params p{pair.e_eff_pa, in.r_eff_m, pair.work_of_adhesion_j_m2};
    // R* of a pair never changes, so neither do a0 and the overlap unit: one cube
    // root and two divisions a contact, not a step.
    if (state.jkr_a0_m <= 0.0) {
      state.jkr_a0_m = JkrAdhesion::zero_overlap_radius_m(p);
      state.jkr_overlap_per_unit = 1.0 / JkrAdhesion::overlap_unit_m(p, state.jkr_a0_m);
    }
    const double a0 = state.jkr_a0_m;
    const double overlap = delta * state.jkr_overlap_per_unit;
    if (overlap < JkrAdhesion::detachment_overlap(options.jkr_detach)) return false;
    // Both stiffnesses grow as a = X^2 a0, so sqrt(k m*) = X sqrt(k(a0) m*): these
    // two square roots wait on a0 only, not on the root of eq. 2.16 below.
    const double root_normal_a0 = std::sqrt(HertzNormal::stiffness_at_radius_n_m(pair.e_eff_pa, a0) * in.m_eff_kg);
    const double root_tangential_a0 = std::sqrt(MindlinTangential::stiffness_n_m(pair.g_eff_pa, a0) * in.m_eff_kg);
    const auto x = JkrAdhesion::dimensionless_root(overlap, state.jkr_root);
    if (!x) return false;
    state.jkr_root = *x;
    const auto f = JkrAdhesion::dimensionless_force(*x);
    const double f_unit = JkrAdhesion::force_unit_n(p);
    out.radius_m = *x * *x * a0;
    out.repulsive_n = f.repulsive * f_unit;
    out.elastic_n = f.net * f_unit;
    out.stiffness_n_m = HertzNormal::stiffness_at_radius_n_m(pair.e_eff_pa, out.radius_m);  // k_n = 2 E* a (DESIGN.md)
    out.tangential_stiffness_n_m = MindlinTangential::stiffness_n_m(pair.g_eff_pa, out.radius_m);
    out.root_normal_stiffness_mass = *x * root_normal_a0;
    out.root_tangential_stiffness_mass = *x * root_tangential_a0;
    return true;
  }
  if (delta <= 0.0) return false;
  out.radius_m = std::sqrt(in.r_eff_m * delta);
  out.repulsive_n = HertzNormal::force_at_radius_n(pair.e_eff_pa, out.radius_m, delta);
  out.stiffness_n_m = HertzNormal::stiffness_at_radius_n_m(pair.e_eff_pa, out.radius_m);
  out.elastic_n = out.repulsive_n;
  out.tangential_stiffness_n_m = MindlinTangential::stiffness_n_m(pair.g_eff_pa, out.radius_m);
  out.root_normal_stiffness_mass = std::sqrt(out.stiffness_n_m * in.m_eff_kg);
  out.root_tangential_stiffness_mass = std::sqrt(out.tangential_stiffness_n_m * in.m_eff_kg);
  if (options.adhesion == AdhesionKind::kDmt) {
    out.elastic_n -= DmtAdhesion::pulloff_force_n(in.r_eff_m, pair.work_of_adhesion_j_m2);
  }
  return true;
}

}  // namespace

ContactOutput evaluate_contact(const ContactOptions& options, const PairParams& pair, const ContactInput& in,
                               ContactState& state, Vec3& rolling_moment_n_m) {
  ContactOutput out;
  NormalPart n{};
  if (!normal_part(options, pair, in, state, n)) {
    state = ContactState{};
    if (keeps_rolling_moment(options.rolling)) rolling_moment_n_m.setZero();
    return out;
  }
  const double v_n = in.v_rel.dot(in.normal);  // > 0: separating
  if (!state.active) {
    state.active = 1;
    state.damping_beta = Damping::beta(contact_restitution(options, pair, in.r_eff_m, std::max(-v_n, 0.0)));
  }
  out.in_contact = true;
  out.contact_radius_m = n.radius_m;

  // Normal force with the damping of eq. 2.4.
  const double c_n = Damping::coefficient_from_root_n_s_m(state.damping_beta, n.root_normal_stiffness_mass);
  const double f_n = n.elastic_n - c_n * v_n;
  out.normal_force_n = f_n;

  // The normal force that caps sliding and rolling (DESIGN.md, physics notes).
  const double f_pull = pulloff_force_n(options, pair, in.r_eff_m);
  double cap_force = 0.0;
  switch (options.friction_cap) {
    case FrictionCapKind::kRepulsivePart: cap_force = n.repulsive_n; break;
    case FrictionCapKind::kNetForce: cap_force = std::max(f_n, 0.0); break;
    case FrictionCapKind::kShiftedPulloff: cap_force = std::abs(n.elastic_n + 2.0 * f_pull); break;
  }

  // Tangential spring (eqs. 2.8-2.10) capped by Coulomb (eq. 2.18 / 2.21).
  const Vec3 v_t = in.v_rel - v_n * in.normal;
  const Vec3 slip_t = in.slip_rel - in.slip_rel.dot(in.normal) * in.normal;
  const double k_t = n.tangential_stiffness_n_m;
  const double c_t = Damping::coefficient_from_root_n_s_m(state.damping_beta, n.root_tangential_stiffness_mass);
  const double slide_n = pair.sliding_friction * cap_force;
  const Vec3 f_t =
      options.tangential_slip == TangentialSlipKind::kTotalForce
          ? MindlinTangential::force_total_capped(state.tangential_spring_m, in.normal, slip_t, v_t, in.dt_s, k_t,
                                                  c_t, slide_n)
          : MindlinTangential::force(state.tangential_spring_m, in.normal, slip_t, v_t, in.dt_s, k_t, c_t, slide_n);
  out.force_on_i = f_n * in.normal + f_t;

  if (options.rolling == RollingKind::kNone || pair.rolling_friction <= 0.0) return out;
  if (keeps_rolling_moment(options.rolling)) {
    // The rolling springs: on the tangential part of w_i - w_j, capped at mu_r R* N.
    const Vec3 omega_roll = in.omega_rel - in.omega_rel.dot(in.normal) * in.normal;
    const double max_moment = pair.rolling_friction * in.r_eff_m * cap_force;
    Vec3 m;
    if (options.rolling == RollingKind::kSds) {
      const double r2 = in.r_eff_m * in.r_eff_m;
      m = RollingSds::moment(rolling_moment_n_m, in.normal, omega_roll, in.dt_s,
                             options.sds_rolling_stiffness_n_m * r2, options.sds_rolling_damping_n_s_m * r2, max_moment);
    } else {
      const double k_r = RollingEpsd::stiffness_n_m_rad(n.stiffness_n_m, pair.rolling_friction, in.r_eff_m);
      m = RollingEpsd::moment(rolling_moment_n_m, in.normal, omega_roll, in.dt_s, k_r, in.rolling_inertia_kg_m2,
                              options.epsd_damping_ratio, max_moment);
    }
    out.rolling_torque_i = m;
    out.rolling_torque_j = -m;
    return out;
  }
  // CDT acts against the whole relative angular velocity, twist included, as
  // eq. 2.19 and EDEM do ("the angular velocity of the object at the contact
  // point"): without it nothing would ever stop a grain spinning on its contact.
  const double cdt_speed = in.omega_rel.norm();
  if (cdt_speed <= 0.0) return out;
  const double roll_cap =
      options.rolling == RollingKind::kCdtAdhesive ? std::abs(n.elastic_n + 2.0 * f_pull) : cap_force;
  // Half the moment that would stop the relative rolling in one step: the CDT
  // torque is a sign function of the rolling direction, and this keeps a resting
  // contact from flipping it every step (explicit dashpot at half its limit).
  const double stop = 0.5 * cdt_speed / (in.dt_s * in.rolling_compliance);
  const double m = RollingCdt::moment_per_lever_n(pair.rolling_friction, roll_cap, stop);
  const Vec3 dir = in.omega_rel / cdt_speed;
  out.rolling_torque_i = -m * in.lever_i_m * dir;
  out.rolling_torque_j = m * in.lever_j_m * dir;
  return out;
}

}  // namespace snowpile::dem::contact
