#include "server/dem/clump.h"

#include <algorithm>
#include <cmath>
#include <utility>

namespace snowpile::dem {

MassProperties union_mass_properties(const std::vector<MemberSphere>& members, int resolution) {
  Vec3 lo = Vec3::Constant(1e300), hi = Vec3::Constant(-1e300);
  for (const auto& m : members) {
    lo = lo.cwiseMin(m.center_m - Vec3::Constant(m.radius_m));
    hi = hi.cwiseMax(m.center_m + Vec3::Constant(m.radius_m));
  }
  const double hx = (hi.x() - lo.x()) / resolution, hy = (hi.y() - lo.y()) / resolution;
  // Moments about the origin: M0 = ∫1, M1 = ∫r, M2 = ∫ r r^T.
  double m0 = 0.0;
  Vec3 m1 = Vec3::Zero();
  Mat3 m2 = Mat3::Zero();
  std::vector<std::pair<double, double>> intervals;
  for (int ix = 0; ix < resolution; ++ix) {
    const double x = lo.x() + (ix + 0.5) * hx;
    for (int iy = 0; iy < resolution; ++iy) {
      const double y = lo.y() + (iy + 0.5) * hy;
      intervals.clear();
      for (const auto& m : members) {
        const double rho2 = (x - m.center_m.x()) * (x - m.center_m.x()) + (y - m.center_m.y()) * (y - m.center_m.y());
        const double h2 = m.radius_m * m.radius_m - rho2;
        if (h2 <= 0.0) continue;
        const double h = std::sqrt(h2);
        intervals.emplace_back(m.center_m.z() - h, m.center_m.z() + h);
      }
      if (intervals.empty()) continue;
      std::sort(intervals.begin(), intervals.end());
      // Merge overlapping intervals, integrate 1, z, z^2 exactly over each piece.
      double a = intervals[0].first, b = intervals[0].second;
      auto flush = [&](double z0, double z1) {
        const double l0 = z1 - z0;
        const double l1 = 0.5 * (z1 * z1 - z0 * z0);
        const double l2 = (z1 * z1 * z1 - z0 * z0 * z0) / 3.0;
        const double area = hx * hy;
        m0 += area * l0;
        m1 += area * Vec3(x * l0, y * l0, l1);
        m2(0, 0) += area * x * x * l0;
        m2(1, 1) += area * y * y * l0;
        m2(2, 2) += area * l2;
        m2(0, 1) += area * x * y * l0;
        m2(0, 2) += area * x * l1;
        m2(1, 2) += area * y * l1;
      };
      for (size_t k = 1; k < intervals.size(); ++k) {
        if (intervals[k].first <= b) {
          b = std::max(b, intervals[k].second);
        } else {
          flush(a, b);
          a = intervals[k].first;
          b = intervals[k].second;
        }
      }
      flush(a, b);
    }
  }
  m2(1, 0) = m2(0, 1);
  m2(2, 0) = m2(0, 2);
  m2(2, 1) = m2(1, 2);
  MassProperties out;
  out.volume_m3 = m0;
  out.center_of_mass_m = m1 / m0;
  // Second moment about the centre of mass, then I = tr(S) 1 - S.
  const Mat3 s = m2 - m0 * out.center_of_mass_m * out.center_of_mass_m.transpose();
  out.inertia_per_density = s.trace() * Mat3::Identity() - s;
  return out;
}

std::vector<MemberSphere> three_sphere_clump(double volume_radius_m, double spacing_ratio) {
  std::vector<MemberSphere> unit = {{Vec3(-spacing_ratio, 0, 0), 1.0}, {Vec3(0, 0, 0), 1.0},
                                    {Vec3(spacing_ratio, 0, 0), 1.0}};
  const double unit_volume = union_mass_properties(unit, 300).volume_m3;
  const double scale = volume_radius_m * std::cbrt(4.0 / 3.0 * kPi / unit_volume);
  for (auto& m : unit) {
    m.center_m *= scale;
    m.radius_m *= scale;
  }
  return unit;
}

}  // namespace snowpile::dem
