#pragma once
/// JKR adhesive normal contact, thesis eqs. 2.14-2.16 (Johnson, Kendall and
/// Roberts 1971, doi:10.1098/rspa.1971.0141). Γ is the work of adhesion.
///
/// Everything is solved in the natural JKR units: contact radius in units of
/// a0 = (2 pi Γ R*^2 / E*)^(1/3) (the radius at zero overlap), overlap in units
/// of a0^2/R* and force in units of pi Γ R*. Then eq. 2.16 reads
/// Δ = A^2 - sqrt(A) and eq. 2.15 reads F = 8/3 A^3 - 4 A^(3/2).
#include <cmath>
#include <cstdint>
#include <cstring>
#include <optional>

namespace snowpile::dem::contact {

/// A cube root to about 1e-5 relative: Kahan's bit-level estimate and two Newton
/// steps. Only to start a Newton polish: glibc's cbrt was a quarter of the
/// instructions of a JKR bed (callgrind, docs/performance.md).
inline double rough_cbrt(double x) {
  const double ax = std::abs(x);
  if (!(ax > 1e-300) || !std::isfinite(ax)) return std::cbrt(x);
  uint64_t bits;
  std::memcpy(&bits, &ax, sizeof bits);
  bits = bits / 3 + 0x2A9F7893782DA1CEull;
  double y;
  std::memcpy(&y, &bits, sizeof y);
  y = (2.0 * y + ax / (y * y)) * (1.0 / 3.0);
  y = (2.0 * y + ax / (y * y)) * (1.0 / 3.0);
  return std::copysign(y, x);
}

/// A cube root to round-off: rough_cbrt and two more Newton steps (1e-5 -> 1e-20).
inline double fast_cbrt(double x) {
  const double ax = std::abs(x);
  if (!(ax > 1e-300) || !std::isfinite(ax)) return std::cbrt(x);
  double y = std::abs(rough_cbrt(ax));
  y = (2.0 * y + ax / (y * y)) * (1.0 / 3.0);
  y -= (y * y * y - ax) / (3.0 * y * y);
  return std::copysign(y, x);
}

enum class JkrDetachRule { kEndPoint, kMaxTension };

struct JkrAdhesion {
  struct Params {
    double e_eff_pa;
    double r_eff_m;
    double work_of_adhesion_j_m2;
  };

  /// a0: contact radius at zero overlap.
  static double zero_overlap_radius_m(const Params& p) {
    return fast_cbrt(2.0 * 3.14159265358979323846 * p.work_of_adhesion_j_m2 * p.r_eff_m * p.r_eff_m /
                     p.e_eff_pa);
  }
  static double overlap_unit_m(const Params& p) { return overlap_unit_m(p, zero_overlap_radius_m(p)); }
  /// The same with a0 = zero_overlap_radius_m(p) already known (one cube root a contact).
  static double overlap_unit_m(const Params& p, double a0_m) { return a0_m * a0_m / p.r_eff_m; }
  static double force_unit_n(const Params& p) {
    return 3.14159265358979323846 * p.work_of_adhesion_j_m2 * p.r_eff_m;
  }
  /// |F_c| = 1.5 pi Γ R* (eq. 2.14): the largest tension the contact holds.
  static double pulloff_force_n(const Params& p) { return 1.5 * force_unit_n(p); }

  /// Dimensionless overlaps of the special points of fig. 2.4.
  static constexpr double kMaxTensionOverlap = -0.2271400741040175;  // (9/16)^(2/3) - (9/16)^(1/6)
  static constexpr double kEndPointOverlap = -0.4724703937105774;    // -(3/4) 2^(-2/3)

  static double detachment_overlap_m(const Params& p, JkrDetachRule rule) {
    return detachment_overlap_m(p, rule, zero_overlap_radius_m(p));
  }
  static double detachment_overlap_m(const Params& p, JkrDetachRule rule, double a0_m) {
    return detachment_overlap(rule) * overlap_unit_m(p, a0_m);
  }
  /// The same in units of a0^2/R*.
  static constexpr double detachment_overlap(JkrDetachRule rule) {
    return rule == JkrDetachRule::kEndPoint ? kEndPointOverlap : kMaxTensionOverlap;
  }

  /// X = sqrt(A), A the dimensionless contact radius for dimensionless overlap Δ
  /// on the stable branch of eq. 2.16, in closed form (Ferrari's quartic
  /// X^4 - X - Δ = 0, resolvent cubic y^3 + Δ y - 1/8 = 0 by Cardano). Empty below
  /// the end point, where no stable contact exists.
  static std::optional<double> dimensionless_root(double overlap) {
    const double disc = 1.0 / 256.0 + overlap * overlap * overlap / 27.0;
    if (disc < 0.0) return std::nullopt;
    const double root = std::sqrt(disc);
    double y = rough_cbrt(1.0 / 16.0 + root) + rough_cbrt(1.0 / 16.0 - root);
    // Newton on the cubic makes it exact: it restores the rough roots' digits
    // and those Cardano loses to cancellation at large overlaps.
    for (int i = 0; i < 3; ++i) {
      const double f = y * y * y + overlap * y - 0.125;
      const double df = 3.0 * y * y + overlap;
      if (df > 0.0) y -= f / df;
    }
    const double s = std::sqrt(2.0 * y);
    const double under = 2.0 / s - s * s;
    return 0.5 * (s + std::sqrt(under > 0.0 ? under : 0.0));
  }

  /// The same root by Halley's method on f(X) = X^4 - X - Δ from `guess`, the root
  /// of the last step: a contact settles in one or two divisions instead of
  /// Cardano's cube and square roots (docs/performance.md). The last root solved
  /// f = 0 at the last overlap, so a Newton step from it comes first: its
  /// reciprocal slope depends on the guess alone, not on this step's overlap, so
  /// its division need not wait for the overlap, and the step leaves the start
  /// about (f'' / 2f') h^2 from the root instead of h (f is convex: at or above the
  /// root). Halley's step, h = 2 f f' / (2 f'^2 - f f''), leaves an error of about
  /// C h^3 with C = f''^2 / (4 f'^2) - f''' / (6 f'), so the loop stops once that is
  /// below round-off instead of taking one more step to see it: one division on
  /// most contacts of a pour (docs/performance.md, twenty-eighth round). Below
  /// X = 0.75 (near the end point X = 4^(-1/3), where the slope 4X^3 - 1 vanishes;
  /// above it the slope is at least 0.69, so the Newton step stays short), without
  /// a guess, or unsettled after six steps, the closed form answers.
  static std::optional<double> dimensionless_root(double overlap, double guess) {
    constexpr double kIterationFloor = 0.75;
    constexpr double kRoundOff = 1e-16;
    if (guess > kIterationFloor) {
      const double g2 = guess * guess;
      guess -= (g2 * g2 - guess - overlap) * inverse_slope(guess);
    }
    if (guess > kIterationFloor && overlap > kEndPointOverlap) {
      double x = guess;
      for (int i = 0; i < 6; ++i) {
        const double x2 = x * x;
        const double x3 = x2 * x;
        const double f = x2 * x2 - x - overlap;
        const double slope = 4.0 * x3 - 1.0;  // f'
        const double curvature = 12.0 * x2;   // f''
        const double denominator = 2.0 * slope * slope - f * curvature;
        // Far above the root Halley's denominator shrinks or turns; Newton's
        // step, on a convex f, still comes down towards the root (and is too long
        // there for the settled test below, which is Halley's, to pass).
        const double h = denominator > slope * slope ? 2.0 * f * slope / denominator : f / slope;
        // C h^3 below kRoundOff X: with f''' = 24 X, 12 f'^2 C = 48 X (5 X^3 + 1) > 0,
        // so the test needs no division.
        const bool settled = std::abs(h * h * h) * 4.0 * (5.0 * x3 + 1.0) <= kRoundOff * slope * slope;
        x -= h;
        if (settled) {
          if (x > kIterationFloor) return x;
          break;
        }
      }
    }
    return dimensionless_root(overlap);
  }

  /// 1 / f'(X) = 1 / (4 X^3 - 1), positive above the end point 4^(-1/3): the
  /// Newton step that starts dimensionless_root's iteration.
  static double inverse_slope(double x) { return 1.0 / (4.0 * x * x * x - 1.0); }

  /// Dimensionless contact radius A = X^2 (see dimensionless_root).
  static std::optional<double> dimensionless_radius(double overlap) {
    const auto x = dimensionless_root(overlap);
    if (!x) return std::nullopt;
    return *x * *x;
  }

  /// Eq. 2.15 in JKR units with X = sqrt(A): F / (pi Γ R*) = 8/3 X^6 - 4 X^3, the
  /// first term being the elastic repulsion. No square root needed.
  struct DimensionlessForce {
    double repulsive;
    double net;
  };
  static DimensionlessForce dimensionless_force(double x) {
    const double x3 = x * x * x;
    const double repulsive = 8.0 / 3.0 * x3 * x3;
    return {repulsive, repulsive - 4.0 * x3};
  }

  /// Contact radius a for overlap delta (eq. 2.16), empty past the end point.
  static std::optional<double> contact_radius_m(const Params& p, double overlap_m) {
    return contact_radius_m(p, overlap_m, zero_overlap_radius_m(p));
  }
  /// The same with a0 = zero_overlap_radius_m(p) already known.
  static std::optional<double> contact_radius_m(const Params& p, double overlap_m, double a0_m) {
    const auto a = dimensionless_radius(overlap_m / overlap_unit_m(p, a0_m));
    if (!a) return std::nullopt;
    return *a * a0_m;
  }

  /// Elastic repulsion 4 E* a^3 / (3 R*): the first term of eq. 2.15.
  static double repulsive_force_n(const Params& p, double a_m) {
    return 4.0 * p.e_eff_pa * a_m * a_m * a_m / (3.0 * p.r_eff_m);
  }
  /// F_n = 4 E* a^3 / (3 R*) - sqrt(8 pi Γ E* a^3) (eq. 2.15); positive repulsive.
  static double force_n(const Params& p, double a_m) {
    return repulsive_force_n(p, a_m) -
           std::sqrt(8.0 * 3.14159265358979323846 * p.work_of_adhesion_j_m2 * p.e_eff_pa * a_m * a_m * a_m);
  }
  /// Overlap for a given contact radius (eq. 2.16), the inverse of contact_radius_m.
  static double overlap_m(const Params& p, double a_m) {
    return a_m * a_m / p.r_eff_m -
           std::sqrt(2.0 * 3.14159265358979323846 * p.work_of_adhesion_j_m2 * a_m / p.e_eff_pa);
  }
};

/// DMT adhesion (Derjaguin, Muller and Toporov 1975, doi:10.1016/0021-9797(75)90018-1):
/// Hertz repulsion plus a constant attraction 2 pi Γ R* while in contact.
struct DmtAdhesion {
  static double pulloff_force_n(double r_eff_m, double work_of_adhesion_j_m2) {
    return 2.0 * 3.14159265358979323846 * work_of_adhesion_j_m2 * r_eff_m;
  }
};

/// Tabor number lambda = (R* Γ^2 / (E*^2 z0^3))^(1/3) (eq. 2.11, with z0 the
/// equilibrium separation of the surfaces). JKR holds above 5, DMT below 0.1.
inline double tabor_number(double r_eff_m, double work_of_adhesion_j_m2, double e_eff_pa, double z0_m) {
  return std::cbrt(r_eff_m * work_of_adhesion_j_m2 * work_of_adhesion_j_m2 /
                   (e_eff_pa * e_eff_pa * z0_m * z0_m * z0_m));
}

}  // namespace snowpile::dem::contact
