#pragma once
/// Springs that live in the tangent plane (the tangential spring, the SDS rolling
/// spring): they follow the plane as the bodies roll around each other, and
/// slide on Luding's slider.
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

/// Luding's slider (ibid., eqs. 18-20): the spring's `elastic` part less the
/// `dashpot` part, capped at `cap`; when capped (`slid`), the elastic part that,
/// with the same dashpot, gives the capped total, for the caller to reset its
/// spring to.
struct SliderOutput {
  Vec3 total;
  bool slid = false;
  Vec3 elastic = Vec3::Zero();
};
inline SliderOutput luding_slider(const Vec3& elastic, const Vec3& dashpot, double cap) {
  SliderOutput out{elastic - dashpot};
  const double len2 = out.total.squaredNorm();
  if (len2 > cap * cap) {
    out.total *= cap / std::sqrt(len2);
    out.slid = true;
    out.elastic = out.total + dashpot;
  }
  return out;
}

}  // namespace snowpile::dem::contact
