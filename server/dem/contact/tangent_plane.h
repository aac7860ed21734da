#pragma once
/// Contact history that lives in the tangent plane (the tangential spring, the SDS
/// rolling spring) must follow it as the bodies roll around each other.
#include <cmath>

#include "server/dem/types.h"

namespace snowpile::dem::contact {

/// Turns `history` into the plane normal to `normal`, keeping its length (Luding
/// 2008, doi:10.1007/s10035-008-0099-x, eq. 17).
inline void turn_into_tangent_plane(Vec3& history, const Vec3& normal) {
  const double old_len2 = history.squaredNorm();
  history -= history.dot(normal) * normal;
  const double new_len2 = history.squaredNorm();
  if (new_len2 > 0.0 && new_len2 != old_len2) history *= std::sqrt(old_len2 / new_len2);
}

}  // namespace snowpile::dem::contact
