#pragma once
/// Mindlin no-slip tangential spring with Coulomb sliding, thesis eqs. 2.8-2.10,
/// 2.18 and 2.21 (Mindlin 1949; Di Renzo and Di Maio 2004,
/// doi:10.1016/j.ces.2003.09.037).
#include <cmath>

#include "server/dem/contact/tangent_plane.h"
#include "server/dem/types.h"

namespace snowpile::dem::contact {

struct MindlinTangential {
  /// k_t = 8 G* a (eq. 2.9 with a = sqrt(R* delta) for Hertz; the JKR contact
  /// radius under adhesion).
  static double stiffness_n_m(double g_eff_pa, double contact_radius_m) {
    return 8.0 * g_eff_pa * contact_radius_m;
  }

  /// Advances the tangential spring `spring_m` (contact history) by one step and
  /// returns the tangential force on body i, the Coulomb limit acting on the
  /// spring force alone: once that reaches it the contact slides, the spring sits
  /// on the limit and the dashpot is off; while it sticks, spring plus dashpot
  /// are capped without touching the spring.
  /// normal: unit normal from j to i; slip_t: tangential displacement rate of i's
  /// contact point relative to j's over the step (integrated by the spring); v_t:
  /// the tangential velocity the dashpot sees; damping_n_s_m: c_t of eq. 2.10;
  /// cap_n: mu * N, the largest tangential force before sliding (eq. 2.18 or 2.21).
  static Vec3 force(Vec3& spring_m, const Vec3& normal, const Vec3& slip_t, const Vec3& v_t, double dt_s,
                    double stiffness_n_m, double damping_n_s_m, double cap_n) {
    advance_spring(spring_m, normal, slip_t, dt_s);
    const double spring_force2 = stiffness_n_m * stiffness_n_m * spring_m.squaredNorm();
    if (spring_force2 >= cap_n * cap_n) {
      // Sliding: the spring sits on the Coulomb limit and the force is that limit;
      // the dashpot acts only while the contact sticks.
      spring_m *= (spring_force2 > 0.0 ? cap_n / std::sqrt(spring_force2) : 0.0);
      return -stiffness_n_m * spring_m;
    }
    Vec3 f = -stiffness_n_m * spring_m - damping_n_s_m * v_t;
    const double f_len2 = f.squaredNorm();
    if (f_len2 > cap_n * cap_n) f *= cap_n / std::sqrt(f_len2);
    return f;
  }

  /// The same spring with the Coulomb limit on spring plus dashpot (Luding 2008,
  /// doi:10.1007/s10035-008-0099-x; LAMMPS's granular `mindlin`): past the limit
  /// the force is capped and the spring is set back to the length that, with the
  /// dashpot, gives the capped force, so no elastic load is stored beyond it.
  static Vec3 force_total_capped(Vec3& spring_m, const Vec3& normal, const Vec3& slip_t, const Vec3& v_t,
                                 double dt_s, double stiffness_n_m, double damping_n_s_m, double cap_n) {
    advance_spring(spring_m, normal, slip_t, dt_s);
    const auto slid = luding_slider(-stiffness_n_m * spring_m, damping_n_s_m * v_t, cap_n);
    if (slid.slid && stiffness_n_m > 0.0) spring_m = -slid.elastic / stiffness_n_m;
    return slid.total;
  }

 private:
  // The stored spring in the current tangent plane at its old length, plus the step's slip.
  static void advance_spring(Vec3& spring_m, const Vec3& normal, const Vec3& slip_t, double dt_s) {
    turn_into_tangent_plane(spring_m, normal);
    spring_m += slip_t * dt_s;
  }
};

}  // namespace snowpile::dem::contact
