#pragma once
/// Rolling resistance. Constant directional torque (CDT), thesis eq. 2.19 and its
/// adhesion-aware form 2.20 (Ai et al. 2011, model A, doi:10.1016/j.powtec.2010.09.030),
/// the elastic-plastic spring-dashpot model (ibid., model C), and LAMMPS's
/// constant spring-dashpot-slider.
#include <algorithm>
#include <cmath>

#include "server/dem/contact/tangent_plane.h"
#include "server/dem/types.h"

namespace snowpile::dem::contact {

/// Constant directional torque: tau_i = -mu_r N R_i w_hat (eq. 2.19), with w_hat the
/// unit relative rolling velocity. Returns the moment magnitude per unit lever arm
/// M = mu_r N, limited so that one step cannot reverse the relative rolling
/// (`stop_moment_per_lever_n`, from the bodies' inertia and the step), which would
/// otherwise make a resting contact chatter.
struct RollingCdt {
  static double moment_per_lever_n(double rolling_friction, double cap_force_n, double stop_moment_per_lever_n) {
    return std::min(rolling_friction * cap_force_n, stop_moment_per_lever_n);
  }
};

/// Elastic-plastic spring-dashpot rolling (Ai et al. 2011, eqs. 13-20):
/// k_r = 2.25 k_n mu_r^2 R_r^2, spring moment limited to mu_r R_r N, a dashpot of
/// eta_r times critical that switches off once the spring is fully mobilised.
struct RollingEpsd {
  static double stiffness_n_m_rad(double normal_stiffness_n_m, double rolling_friction, double rolling_radius_m) {
    return 2.25 * normal_stiffness_n_m * rolling_friction * rolling_friction * rolling_radius_m * rolling_radius_m;
  }
  /// Advances the spring moment (history) and returns the rolling moment on body i.
  /// omega_roll: relative rolling angular velocity (tangential part of w_i - w_j).
  static Vec3 moment(Vec3& spring_moment_n_m, const Vec3& normal, const Vec3& omega_roll, double dt_s,
                     double stiffness_n_m_rad, double rolling_inertia_kg_m2, double damping_ratio,
                     double max_moment_n_m) {
    spring_moment_n_m -= spring_moment_n_m.dot(normal) * normal;
    spring_moment_n_m -= stiffness_n_m_rad * omega_roll * dt_s;
    const double len = spring_moment_n_m.norm();
    if (len >= max_moment_n_m) {
      spring_moment_n_m *= (len > 0.0 ? max_moment_n_m / len : 0.0);
      return spring_moment_n_m;
    }
    // Two bodies that cannot turn (infinite I_r) have no relative rolling to damp.
    if (!std::isfinite(rolling_inertia_kg_m2)) return spring_moment_n_m;
    const double critical = 2.0 * std::sqrt(rolling_inertia_kg_m2 * stiffness_n_m_rad);
    return spring_moment_n_m - damping_ratio * critical * omega_roll;
  }
};

/// LAMMPS's spring-dashpot-slider rolling (`rolling sds k_roll gamma_roll mu_roll`,
/// the slider as in Luding 2008, doi:10.1007/s10035-008-0099-x): a constant spring
/// and dashpot on the rolling displacement R* theta, their sum capped at
/// mu_r R* N, the spring reset to match the capped moment. As moments:
/// k_r = k_roll R*^2 and c_r = gamma_roll R*^2.
struct RollingSds {
  static Vec3 moment(Vec3& spring_moment_n_m, const Vec3& normal, const Vec3& omega_roll, double dt_s,
                     double stiffness_n_m_rad, double damping_n_m_s, double max_moment_n_m) {
    turn_into_tangent_plane(spring_moment_n_m, normal);
    spring_moment_n_m -= stiffness_n_m_rad * omega_roll * dt_s;
    const auto slid = luding_slider(spring_moment_n_m, damping_n_m_s * omega_roll, max_moment_n_m);
    if (slid.slid) spring_moment_n_m = slid.elastic;
    return slid.total;
  }
};

}  // namespace snowpile::dem::contact
