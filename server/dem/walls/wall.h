#pragma once
/// Static walls: an infinite plane, a finite disc (both faces and its rim) and the
/// side of a finite cylinder. Each answers the closest point of its surface to a
/// sphere centre.
#include <cstdint>
#include <variant>

#include "server/dem/types.h"

namespace snowpile::dem {

struct PlaneWall {
  Vec3 point;
  Vec3 normal;  // unit; spheres live on this side
};

struct DiscWall {
  Vec3 center;
  Vec3 normal;  // unit
  double radius_m;
};

struct CylinderWall {
  Vec3 base;      // a point on the axis
  Vec3 axis;      // unit
  double radius_m;
  double axial_min_m, axial_max_m;  // extent along the axis from `base`
};

using WallShape = std::variant<PlaneWall, DiscWall, CylinderWall>;

struct Wall {
  WallShape shape;
  uint16_t material = 0;
};

/// Distance from `center` to the wall surface and the unit normal pointing from
/// the surface to `center`.
struct WallProximity {
  double distance_m;
  Vec3 normal;
};

WallProximity wall_proximity(const Wall& wall, const Vec3& center);

}  // namespace snowpile::dem
