#pragma once
/// Visco-elastic damping tied to a restitution coefficient, thesis eqs. 2.4, 2.6
/// and 2.10 (Tsuji et al. 1992, doi:10.1016/0032-5910(92)88030-L, in EDEM's form).
/// With the Hertz stiffness k_n = 2 E* sqrt(R* delta) the realised normal
/// restitution of an impact equals e at every speed.
#include <cmath>

namespace snowpile::dem::contact {

struct Damping {
  /// beta = -ln e / sqrt(ln^2 e + pi^2) (eq. 2.6), written with ln e < 0 as a
  /// positive number; beta = 0 for e = 1.
  static double beta(double restitution) {
    if (restitution >= 1.0) return 0.0;
    const double ln_e = std::log(restitution);
    return -ln_e / std::sqrt(ln_e * ln_e + 3.14159265358979323846 * 3.14159265358979323846);
  }
  /// Damping coefficient c = 2 sqrt(5/6) beta sqrt(k m*) (eqs. 2.4, 2.10) from
  /// sqrt(k m*) (a JKR contact's from its a0: pair_model.cpp); the force is
  /// -c v_rel, opposing the relative velocity.
  static double coefficient_from_root_n_s_m(double beta, double root_stiffness_mass) {
    return 2.0 * std::sqrt(5.0 / 6.0) * beta * root_stiffness_mass;
  }
};

}  // namespace snowpile::dem::contact
