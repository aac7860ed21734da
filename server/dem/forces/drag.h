#pragma once
/// Air drag on a sphere, thesis eqs. 2.22-2.25 with the Schiller-Naumann drag
/// coefficient. The Reynolds number uses the air density: eq. 2.24 prints the
/// particle density, which is a typo for the physical Reynolds number.
#include <cmath>

#include "server/dem/types.h"

namespace snowpile::dem {

struct DragParams {
  double air_density_kg_m3 = 1.351;
  double air_viscosity_pa_s = 16.55e-6;
  Vec3 air_velocity_m_s = Vec3::Zero();
};

struct Drag {
  /// Re = rho_air |v_air - v| 2R / mu_air.
  static double reynolds(const DragParams& p, double speed_m_s, double radius_m) {
    return p.air_density_kg_m3 * speed_m_s * 2.0 * radius_m / p.air_viscosity_pa_s;
  }
  /// C_D of eq. 2.23.
  static double coefficient(double re) {
    if (re <= 0.5) return 24.0 / re;
    if (re < 1000.0) return 24.0 / re * (1.0 + 0.15 * std::pow(re, 0.687));
    return 0.44;
  }
  /// F = 0.5 rho_air C_D A |u| u with u = v_air - v and A = pi R^2 (eqs. 2.22, 2.25).
  /// At rest there is no force; for any speed > 0, Re > 0 and C_D |u| stays finite.
  static Vec3 force(const DragParams& p, const Vec3& particle_velocity_m_s, double radius_m) {
    const Vec3 u = p.air_velocity_m_s - particle_velocity_m_s;
    const double speed = u.norm();
    if (speed <= 0.0) return Vec3::Zero();
    const double cd_speed = coefficient(reynolds(p, speed, radius_m)) * speed;
    return 0.5 * p.air_density_kg_m3 * cd_speed * kPi * radius_m * radius_m * u;
  }
};

}  // namespace snowpile::dem
