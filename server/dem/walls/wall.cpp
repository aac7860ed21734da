#include "server/dem/walls/wall.h"

#include <algorithm>
#include <cmath>

namespace snowpile::dem {

namespace {

WallProximity from_closest_point(const Vec3& center, const Vec3& closest, const Vec3& fallback_normal) {
  const Vec3 d = center - closest;
  const double dist = d.norm();
  if (dist <= 0.0) return {0.0, fallback_normal};
  return {dist, d / dist};
}

}  // namespace

WallProximity wall_proximity(const Wall& wall, const Vec3& c) {
  if (const auto* p = std::get_if<PlaneWall>(&wall.shape)) {
    return {(c - p->point).dot(p->normal), p->normal};
  }
  if (const auto* d = std::get_if<DiscWall>(&wall.shape)) {
    const double h = (c - d->center).dot(d->normal);
    Vec3 radial = c - d->center - h * d->normal;
    const double r2 = radial.squaredNorm();
    const Vec3 face_normal = h >= 0.0 ? d->normal : Vec3(-d->normal);
    // Over the face the closest point is the centre's foot: |h| along the face's
    // normal, exactly, without the roots and the division of the rim's case.
    if (r2 <= d->radius_m * d->radius_m) return {std::abs(h), face_normal};
    radial *= d->radius_m / std::sqrt(r2);
    return from_closest_point(c, d->center + radial, face_normal);
  }
  const auto& cyl = std::get<CylinderWall>(wall.shape);
  const double s = (c - cyl.base).dot(cyl.axis);
  Vec3 radial = c - cyl.base - s * cyl.axis;
  const double r = radial.norm();
  const Vec3 dir = r > 0.0 ? Vec3(radial / r) : cyl.axis.unitOrthogonal();
  const Vec3 closest = cyl.base + std::clamp(s, cyl.axial_min_m, cyl.axial_max_m) * cyl.axis + cyl.radius_m * dir;
  return from_closest_point(c, closest, r >= cyl.radius_m ? dir : Vec3(-dir));
}

}  // namespace snowpile::dem
