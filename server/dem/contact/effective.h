#pragma once
/// Effective (pair) properties of two bodies in contact, thesis eqs. 2.7, 2.12, 2.13.
#include <limits>

namespace snowpile::dem::contact {

/// R* = R1 R2 / (R1 + R2) (eq. 2.12); a wall passes R2 = infinity and gets R* = R1.
inline double effective_radius(double r1_m, double r2_m) {
  if (r2_m == std::numeric_limits<double>::infinity()) return r1_m;
  return r1_m * r2_m / (r1_m + r2_m);
}

/// m* = m1 m2 / (m1 + m2) (eq. 2.7); an immovable partner passes infinity.
inline double effective_mass(double m1_kg, double m2_kg) {
  if (m2_kg == std::numeric_limits<double>::infinity()) return m1_kg;
  return m1_kg * m2_kg / (m1_kg + m2_kg);
}

/// 1/E* = (1 - nu1^2)/E1 + (1 - nu2^2)/E2 (eq. 2.13).
inline double effective_youngs_modulus(double e1_pa, double nu1, double e2_pa, double nu2) {
  return 1.0 / ((1.0 - nu1 * nu1) / e1_pa + (1.0 - nu2 * nu2) / e2_pa);
}

/// G = E / (2 (1 + nu)) (eq. 2.27).
inline double shear_modulus(double e_pa, double nu) { return e_pa / (2.0 * (1.0 + nu)); }

/// 1/G* = (2 - nu1)/G1 + (2 - nu2)/G2, the Mindlin effective shear modulus of eq. 2.9.
inline double effective_shear_modulus(double e1_pa, double nu1, double e2_pa, double nu2) {
  return 1.0 / ((2.0 - nu1) / shear_modulus(e1_pa, nu1) + (2.0 - nu2) / shear_modulus(e2_pa, nu2));
}

}  // namespace snowpile::dem::contact
