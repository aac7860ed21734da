#pragma once
/// Hertz normal contact, thesis eqs. 2.3 and 2.5 (Hertz 1882; Johnson, Contact
/// Mechanics, 1985, doi:10.1017/CBO9781139171731).
#include <cmath>

namespace snowpile::dem::contact {

struct HertzNormal {
  /// F_n = 4/3 E* sqrt(R*) delta^(3/2) (eq. 2.3); zero when apart.
  static double force_n(double e_eff_pa, double r_eff_m, double overlap_m) {
    if (overlap_m <= 0.0) return 0.0;
    return force_at_radius_n(e_eff_pa, std::sqrt(r_eff_m * overlap_m), overlap_m);
  }
  /// k_n = dF/ddelta = 2 E* sqrt(R* delta) (eq. 2.5) = 2 E* a with a = sqrt(R* delta).
  static double stiffness_n_m(double e_eff_pa, double r_eff_m, double overlap_m) {
    if (overlap_m <= 0.0) return 0.0;
    return stiffness_at_radius_n_m(e_eff_pa, std::sqrt(r_eff_m * overlap_m));
  }
  /// The same two with the contact radius a = sqrt(R* delta) already known (one
  /// square root a contact instead of three).
  static double force_at_radius_n(double e_eff_pa, double contact_radius_m, double overlap_m) {
    return 4.0 / 3.0 * e_eff_pa * contact_radius_m * overlap_m;
  }
  static double stiffness_at_radius_n_m(double e_eff_pa, double contact_radius_m) {
    return 2.0 * e_eff_pa * contact_radius_m;
  }
  /// Duration of an undamped Hertz impact at speed v: 2.87 (m*^2/(R* E*^2 v))^(1/5)
  /// (Johnson 1985, eq. 11.24).
  static double contact_time_s(double m_eff_kg, double r_eff_m, double e_eff_pa, double speed_m_s) {
    return 2.868 * std::pow(m_eff_kg * m_eff_kg / (r_eff_m * e_eff_pa * e_eff_pa * speed_m_s), 0.2);
  }
  /// Largest overlap of an undamped Hertz impact: (15 m* v^2 / (16 E* sqrt(R*)))^(2/5).
  static double max_overlap_m(double m_eff_kg, double r_eff_m, double e_eff_pa, double speed_m_s) {
    return std::pow(15.0 * m_eff_kg * speed_m_s * speed_m_s / (16.0 * e_eff_pa * std::sqrt(r_eff_m)), 0.4);
  }
};

}  // namespace snowpile::dem::contact
