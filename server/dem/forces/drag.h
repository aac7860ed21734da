#pragma once
/// Air drag on a sphere, thesis eqs. 2.22-2.25 with the Schiller-Naumann drag
/// coefficient. The Reynolds number uses the air density: eq. 2.24 prints the
/// particle density, which is a typo for the physical Reynolds number.
#include <cmath>

#include "server/dem/forces/exp_log.h"
#include "server/dem/types.h"

namespace snowpile::dem {

struct DragParams {
  double air_density_kg_m3 = 1.351;
  double air_viscosity_pa_s = 16.55e-6;
  Vec3 air_velocity_m_s = Vec3::Zero();
};

/// The drag law with the scene's air resolved once. Eq. 2.22's force
/// 0.5 rho_air C_D pi R^2 |u| u (u = v_air - v, eqs. 2.22, 2.25) is computed in
/// Stokes' form: since C_D = 24/Re (1 + 0.15 Re^0.687) below Re = 1000 (eq. 2.23),
/// it equals 6 pi mu_air R u (1 + 0.15 Re^0.687), and Re^0.687 = (Re^2)^0.3435.
/// So neither |u| nor a division is needed, only a logarithm and an exponential
/// (the root, the two divisions and pow of the first form were a fifth of the
/// `quick` preset's time: docs/performance.md, twelfth round). Those are
/// plain_log and plain_exp, and the regimes are selected, not branched to, so
/// that a loop over bodies vectorises (eighteenth round).
class Drag {
 public:
  explicit Drag(const DragParams& p)
      : air_velocity_m_s_(p.air_velocity_m_s),
        stokes_per_radius_(6.0 * kPi * p.air_viscosity_pa_s),
        reynolds_per_speed_radius_(reynolds(p, 1.0, 1.0)),
        newton_per_radius2_(0.5 * p.air_density_kg_m3 * kNewtonCoefficient * kPi) {}

  /// The force on a sphere of radius R moving at v; none at rest.
  Vec3 force(const Vec3& particle_velocity_m_s, double radius_m) const {
    const Vec3 u = air_velocity_m_s_ - particle_velocity_m_s;
    return factor_n_s_m(u.squaredNorm(), radius_m) * u;
  }

  /// The force is this factor times u = v_air - v, for |u|^2 = u2.
  [[gnu::always_inline]] double factor_n_s_m(double u2, double radius_m) const {
    const double re2 = reynolds2(u2, radius_m);
    // Only past Stokes' limit: a call body by body (Drag::force) skips the
    // power for a grain at rest.
    return factor_n_s_m(u2, radius_m, re2, past_stokes(re2) ? power(re2) : 0.0);
  }

  /// factor_n_s_m in three parts, for a loop over bodies that computes the power
  /// in a loop of its own (Simulation's reduce_lanes): Re^2 for |u|^2 = u2,
  /// Re^0.687 from it, and the factor from both. The power is a long chain of
  /// dependent operations; alone in its loop, more bodies' chains overlap.
  [[gnu::always_inline]] double reynolds2(double u2, double radius_m) const {
    const double re_per_speed = reynolds_per_speed_radius_ * radius_m;
    return re_per_speed * re_per_speed * u2;
  }
  [[gnu::always_inline]] static double power(double re2) { return plain_exp(0.5 * 0.687 * plain_log(re2)); }
  /// `re_power` = power(re2), read only past Stokes' limit.
  [[gnu::always_inline]] double factor_n_s_m(double u2, double radius_m, double re2, double re_power) const {
    const double correction = past_stokes(re2) ? 1.0 + 0.15 * re_power : 1.0;
    const double stokes = stokes_per_radius_ * radius_m * correction;
    const double newton = newton_per_radius2_ * radius_m * radius_m * std::sqrt(u2);
    return re2 >= kNewtonReynolds * kNewtonReynolds ? newton : stokes;
  }

  const Vec3& air_velocity_m_s() const { return air_velocity_m_s_; }

  static bool past_stokes(double re2) { return re2 > kStokesReynolds * kStokesReynolds; }

  /// Re = rho_air |v_air - v| 2R / mu_air.
  static double reynolds(const DragParams& p, double speed_m_s, double radius_m) {
    return p.air_density_kg_m3 * speed_m_s * 2.0 * radius_m / p.air_viscosity_pa_s;
  }
  /// C_D of eq. 2.23.
  static double coefficient(double re) {
    if (re <= kStokesReynolds) return 24.0 / re;
    if (re < kNewtonReynolds) return 24.0 / re * (1.0 + 0.15 * std::pow(re, 0.687));
    return kNewtonCoefficient;
  }

 private:
  static constexpr double kStokesReynolds = 0.5;   // Stokes' C_D = 24/Re up to here
  static constexpr double kNewtonReynolds = 1000;  // Newton's constant C_D from here
  static constexpr double kNewtonCoefficient = 0.44;
  Vec3 air_velocity_m_s_;
  double stokes_per_radius_;          // 6 pi mu_air
  double reynolds_per_speed_radius_;  // Re at 1 m/s and 1 m: 2 rho_air / mu_air
  double newton_per_radius2_;         // 0.5 rho_air 0.44 pi
};

}  // namespace snowpile::dem
