// Wall geometry with plain numbers: the distance from a sphere's centre to each
// wall shape and the normal from the surface to the centre.
#include <gtest/gtest.h>

#include <cmath>

#include "server/dem/walls/wall.h"

using namespace snowpile::dem;

namespace {
constexpr double kMm = 1e-3;

void expect_proximity(const Wall& wall, const Vec3& centre, double distance_m, const Vec3& normal) {
  const WallProximity p = wall_proximity(wall, centre);
  EXPECT_NEAR(p.distance_m, distance_m, 1e-15) << centre.transpose();
  EXPECT_LT((p.normal - normal).norm(), 1e-12) << centre.transpose() << " normal " << p.normal.transpose();
}
}  // namespace

TEST(WallProximity, DiscFaceRimAndUnderside) {
  // A 5 mm disc at height 1 mm, facing up.
  const Wall disc{DiscWall{Vec3(0, 0, kMm), Vec3::UnitZ(), 5 * kMm}, 0};
  // Over the face: straight down to it, on either side, to the edge itself.
  expect_proximity(disc, Vec3(2 * kMm, -1 * kMm, 1.3 * kMm), 0.3 * kMm, Vec3::UnitZ());
  expect_proximity(disc, Vec3(0, 0, 0.6 * kMm), 0.4 * kMm, -Vec3::UnitZ());
  expect_proximity(disc, Vec3(5 * kMm, 0, 1.2 * kMm), 0.2 * kMm, Vec3::UnitZ());
  // Beyond the rim: to the nearest point of the rim circle, 3-4-5 away.
  expect_proximity(disc, Vec3(0, 5 * kMm + 0.3 * kMm, 1.4 * kMm), 0.5 * kMm, Vec3(0, 0.6, 0.8));
  expect_proximity(disc, Vec3(-5 * kMm - 0.4 * kMm, 0, 0.7 * kMm), 0.5 * kMm, Vec3(-0.8, 0, -0.6));
  // In the face's plane beyond the rim: sideways.
  expect_proximity(disc, Vec3(6 * kMm, 0, kMm), kMm, Vec3::UnitX());
}

TEST(WallProximity, PlaneAndCylinderSide) {
  const Wall plane{PlaneWall{Vec3(0, 0, -kMm), Vec3::UnitZ()}, 0};
  expect_proximity(plane, Vec3(3 * kMm, 4 * kMm, 0.5 * kMm), 1.5 * kMm, Vec3::UnitZ());
  // A 5 mm cylinder's side from 2 mm below its base point to it.
  const Wall side{CylinderWall{Vec3::Zero(), Vec3::UnitZ(), 5 * kMm, -2 * kMm, 0.0}, 0};
  expect_proximity(side, Vec3(0, 5.5 * kMm, -kMm), 0.5 * kMm, Vec3::UnitY());  // outside
  expect_proximity(side, Vec3(4 * kMm, 0, -kMm), kMm, -Vec3::UnitX());        // inside
  // Above its top edge: to the edge circle, 3-4-5 away.
  expect_proximity(side, Vec3(5.3 * kMm, 0, 0.4 * kMm), 0.5 * kMm, Vec3(0.6, 0, 0.8));
}
