#pragma once
/// Restitution of ice from Higa, Arakawa and Maeno 1998 (doi:10.1006/icar.1998.5938)
/// as fitted in the thesis: eqs. 3.1-3.3, with R* in centimetres.
#include <algorithm>
#include <cmath>

namespace snowpile::dem::contact {

struct HigaRestitution {
  /// e_qe = 0.0744 ln(R*[cm]) + 0.8611 (eq. 3.2), kept inside (0.01, 1].
  static double quasi_elastic(double r_eff_m) {
    const double e = 0.0744 * std::log(r_eff_m * 100.0) + 0.8611;
    return std::clamp(e, 0.01, 1.0);
  }
  /// v_c = 46.232 R*[cm]^-0.506 cm/s (eq. 3.3), returned in m/s.
  static double critical_speed_m_s(double r_eff_m) {
    return 0.01 * 46.232 * std::pow(r_eff_m * 100.0, -0.506);
  }
  /// e = e_qe (v/v_c)^(-log10(v/v_c)) above v_c, e_qe below (eq. 3.1).
  static double at_speed(double r_eff_m, double impact_speed_m_s) {
    const double e_qe = quasi_elastic(r_eff_m);
    const double ratio = impact_speed_m_s / critical_speed_m_s(r_eff_m);
    if (ratio <= 1.0) return e_qe;
    return std::clamp(e_qe * std::pow(ratio, -std::log10(ratio)), 0.01, 1.0);
  }
};

}  // namespace snowpile::dem::contact
