// Mass properties of overlapping spheres against an independent axisymmetric
// integral: for spheres on one axis the union's cross-section at height z is a
// disc of radius max_k sqrt(R_k^2 - (z - z_k)^2).
#include <gtest/gtest.h>

#include <cmath>

#include "server/dem/clump.h"

using namespace snowpile::dem;

namespace {
struct AxisymmetricMoments {
  double volume, z_center, i_axial, i_transverse;  // per unit density, about the centre of mass
};

AxisymmetricMoments collinear_union(const std::vector<std::pair<double, double>>& z_and_r) {
  double z_lo = 1e300, z_hi = -1e300;
  for (auto [z, r] : z_and_r) {
    z_lo = std::min(z_lo, z - r);
    z_hi = std::max(z_hi, z + r);
  }
  const int n = 400000;
  const double h = (z_hi - z_lo) / n;
  double v = 0, m1 = 0, m2 = 0, ia = 0;
  for (int i = 0; i < n; ++i) {
    const double z = z_lo + (i + 0.5) * h;
    double rho2 = 0;
    for (auto [zc, r] : z_and_r) rho2 = std::max(rho2, r * r - (z - zc) * (z - zc));
    const double area = kPi * rho2;
    v += area * h;
    m1 += area * z * h;
    m2 += area * z * z * h;
    ia += 0.5 * kPi * rho2 * rho2 * h;  // disc: ∫(x^2+y^2) dA = pi rho^4 / 2
  }
  const double zc = m1 / v;
  const double s_zz = m2 - v * zc * zc;
  // I_transverse = ∫(x^2 + (z-zc)^2) = ia/2 + s_zz.
  return {v, zc, ia, 0.5 * ia + s_zz};
}
}  // namespace

TEST(Clump, SingleSphereIsExact) {
  const auto p = union_mass_properties({{Vec3(1e-3, 2e-3, 3e-3), 1e-3}}, 400);
  const double v = 4.0 / 3.0 * kPi * 1e-9;
  EXPECT_NEAR(p.volume_m3, v, 1e-4 * v);
  EXPECT_NEAR((p.center_of_mass_m - Vec3(1e-3, 2e-3, 3e-3)).norm(), 0.0, 1e-9);
  EXPECT_NEAR(p.inertia_per_density(0, 0), 0.4 * v * 1e-6, 1e-3 * 0.4 * v * 1e-6);
}

TEST(Clump, OverlappingPairAndTripleMatchAxisymmetricIntegral) {
  for (const auto& members : std::vector<std::vector<std::pair<double, double>>>{
           {{0.0, 1.0}, {1.2, 1.0}},               // two equal spheres, heavy overlap
           {{0.0, 1.0}, {1.0, 0.7}},               // unequal
           {{-1.0, 1.0}, {0.0, 1.0}, {1.0, 1.0}},  // the 3-sphere clump, spacing 1 radius
       }) {
    std::vector<MemberSphere> spheres;
    // Put the axis along x (the quadrature columns run along z) to test off-axis moments.
    for (auto [z, r] : members) spheres.push_back({Vec3(z, 0.3, -0.2), r});
    const auto p = union_mass_properties(spheres, 500);
    const auto ref = collinear_union(members);
    EXPECT_NEAR(p.volume_m3, ref.volume, 1e-4 * ref.volume);
    EXPECT_NEAR(p.center_of_mass_m.x(), ref.z_center, 1e-4);
    EXPECT_NEAR(p.center_of_mass_m.y(), 0.3, 1e-6);
    EXPECT_NEAR(p.inertia_per_density(0, 0), ref.i_axial, 2e-4 * ref.i_axial);
    EXPECT_NEAR(p.inertia_per_density(1, 1), ref.i_transverse, 2e-4 * ref.i_transverse);
    EXPECT_NEAR(p.inertia_per_density(2, 2), ref.i_transverse, 2e-4 * ref.i_transverse);
    EXPECT_NEAR(p.inertia_per_density(0, 1), 0.0, 1e-5 * ref.i_axial);
  }
}

TEST(Clump, ThreeSphereClumpHasTheSphereVolume) {
  const auto members = three_sphere_clump(300e-6);
  const auto p = union_mass_properties(members);
  const double v = 4.0 / 3.0 * kPi * std::pow(300e-6, 3);
  EXPECT_NEAR(p.volume_m3, v, 2e-4 * v);
}
