#pragma once
/// Time-step limits: the Rayleigh step (thesis eqs. 2.26-2.27) and the Hertz
/// contact time at the largest expected speed.
#include <cmath>

#include "server/dem/types.h"

namespace snowpile::dem {

/// T_R = pi R sqrt(rho/G) / (0.1631 nu + 0.8766) (eq. 2.26), G = E/(2(1+nu)) (eq. 2.27).
inline double rayleigh_time_step_s(double radius_m, double density_kg_m3, double youngs_modulus_pa,
                                   double poisson_ratio) {
  const double g = youngs_modulus_pa / (2.0 * (1.0 + poisson_ratio));
  return kPi * radius_m * std::sqrt(density_kg_m3 / g) / (0.1631 * poisson_ratio + 0.8766);
}

}  // namespace snowpile::dem
