// The pile measurement on synthetic piles built here: cones of packed spheres
// whose angle is known by construction.
#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "server/dem/metrics/pile.h"

using namespace snowpile::dem;

namespace {
constexpr double kR = 0.2e-3;         // sphere radius
constexpr double kPlatform = 12.5e-3;  // platform radius

// Spheres on a simple cubic lattice (pitch 2R) filling a cone of base radius
// kPlatform and angle `deg`, sphere tops at or under the cone surface; `rough`
// layers of surface spheres are removed at random.
std::vector<PileSphere> cone(double deg, int rough_layers, uint64_t seed) {
  const double slope = std::tan(deg * M_PI / 180.0);
  const double pitch = 2.0 * kR;
  std::mt19937_64 rng(seed);
  std::uniform_int_distribution<int> depth(0, rough_layers);
  std::vector<PileSphere> out;
  const int n = static_cast<int>(kPlatform / pitch) + 1;
  for (int i = -n; i <= n; ++i) {
    for (int j = -n; j <= n; ++j) {
      const double x = i * pitch, y = j * pitch;
      const double r = std::hypot(x, y);
      if (r > kPlatform - kR) continue;
      const double surface = (kPlatform - r) * slope;
      const int top = static_cast<int>(std::floor((surface - pitch) / pitch + 1e-9));
      const int keep = top - (rough_layers > 0 ? depth(rng) : 0);
      for (int k = 0; k <= keep; ++k) out.push_back({Vec3(x, y, kR + k * pitch), kR});
    }
  }
  return out;
}

PileMeasureParams params(FlankMethod method = FlankMethod::kHeightBins) {
  PileMeasureParams p;
  p.method = method;
  p.platform_radius_m = kPlatform;
  return p;
}
const FlankMethod kMethods[] = {FlankMethod::kHeightBins, FlankMethod::kRadialBins};
}  // namespace

TEST(AngleOfRepose, PackedConesMeasureTheirAngle) {
  for (auto method : kMethods) {
    for (double deg : {20.0, 35.0, 50.0, 65.0}) {
      const auto a = angle_of_repose(cone(deg, 0, 1), params(method));
      EXPECT_NEAR(a.mean_deg, deg, 0.5) << deg << " method " << static_cast<int>(method);
      EXPECT_EQ(a.sector_deg.size(), 8u);
      EXPECT_EQ(a.method, method);
    }
  }
}

TEST(AngleOfRepose, RoughConesWithinOneAndAHalfDegrees) {
  for (auto method : kMethods) {
    for (double deg : {20.0, 35.0, 50.0, 65.0}) {
      const auto a = angle_of_repose(cone(deg, 2, 42 + static_cast<uint64_t>(deg)), params(method));
      EXPECT_NEAR(a.mean_deg, deg, 1.5) << deg << " method " << static_cast<int>(method);
      EXPECT_GT(a.std_deg, 0.0);
    }
  }
}

TEST(AngleOfRepose, AColumnIsNinetyDegreesByItsSide) {
  // A block of packed spheres with vertical sides (thesis table 4.2's 90 degrees at
  // Γ = 0.872): its flank is vertical; a fit of height against radius sees only its top.
  std::vector<PileSphere> column;
  const double pitch = 2 * kR, radius = 5e-3;
  for (int i = -15; i <= 15; ++i)
    for (int j = -15; j <= 15; ++j)
      if (std::hypot(i, j) * pitch <= radius)
        for (int k = 0; k < 25; ++k) column.push_back({Vec3(i * pitch, j * pitch, kR + k * pitch), kR});
  EXPECT_GT(angle_of_repose(column, params(FlankMethod::kHeightBins)).mean_deg, 85.0);
  EXPECT_LT(angle_of_repose(column, params(FlankMethod::kRadialBins)).mean_deg, 10.0);
}

TEST(AngleOfRepose, FlatLayerIsBelowThreeDegrees) {
  std::vector<PileSphere> layer;
  for (int i = -30; i <= 30; ++i)
    for (int j = -30; j <= 30; ++j)
      if (std::hypot(i, j) * 2 * kR < kPlatform - kR) layer.push_back({Vec3(i * 2 * kR, j * 2 * kR, kR), kR});
  for (auto method : kMethods) EXPECT_LT(std::abs(angle_of_repose(layer, params(method)).mean_deg), 3.0);
}

TEST(AngleOfRepose, PileHeightAndProfileFollowTheCone) {
  const auto pile = cone(35.0, 0, 1);
  const double h = pile_height_m(pile);
  EXPECT_NEAR(h, kPlatform * std::tan(35.0 * M_PI / 180.0), 2.0 * 2 * kR);
  const auto profile = surface_profile(pile, params());
  ASSERT_GT(profile.size(), 10u);
  EXPECT_GT(profile.front().second, profile.back().second);
}

TEST(BulkDensity, KnownPackingWithinOnePercent) {
  // Simple cubic packing: solid fraction pi/6 in any cube much larger than the pitch.
  std::vector<PileSphere> lattice;
  for (int i = 0; i < 40; ++i)
    for (int j = 0; j < 40; ++j)
      for (int k = 0; k < 40; ++k) lattice.push_back({Vec3(i, j, k) * 2 * kR + Vec3::Constant(kR), kR});
  // The cube spans a whole number of cells (20 pitches), as a bulk density needs.
  const auto rho = bulk_density_in_cube(lattice, 920.0, Vec3::Constant(8e-3), 8e-3);
  EXPECT_NEAR(rho.density_kg_m3, 920.0 * M_PI / 6.0, 0.01 * 920.0 * M_PI / 6.0);
}
