#pragma once
/// Springs that live in the tangent plane (the tangential spring, the SDS rolling
/// spring): they follow the plane as the bodies roll around each other, and
/// slide on Luding's slider.
#include <cmath>

#include "server/dem/types.h"

namespace snowpile::dem::contact {

/// Turns `history` into the plane normal to `normal`, keeping its length (Luding
/// 2008, doi:10.1007/s10035-008-0099-x, eq. 17). Dropping the part along the unit
/// normal leaves the length squared times 1 - t, t = (h.n)^2 / |h|^2 (the squared
/// sine of the spring's tilt out of the plane), so the length comes back by
/// (1 - t)^(-1/2). A normal turns little in a step, so t is mostly far below
/// kSeriesSin2Tilt, and there 1 + t/2 + 3t^2/8 is that factor to round-off (the next
/// term, 5t^3/16, is below 4e-19): no division or square root waits on the normal,
/// since 1/|h|^2 needs the stored spring alone. With them this turn was a contact's
/// longest chain: the series takes 6% off a contact-step (docs/performance.md,
/// thirtieth round).
inline void turn_into_tangent_plane(Vec3& history, const Vec3& normal) {
  constexpr double kSeriesSin2Tilt = 1e-6;
  const double old_len2 = history.squaredNorm();
  if (!(old_len2 > 0.0)) return;  // no spring to turn
  const double along = history.dot(normal);
  history -= along * normal;
  const double sin2_tilt = along * along * (1.0 / old_len2);
  if (sin2_tilt <= kSeriesSin2Tilt) {
    history *= 1.0 + sin2_tilt * (0.5 + 0.375 * sin2_tilt);
    return;
  }
  const double new_len2 = history.squaredNorm();
  if (new_len2 > 0.0) history *= std::sqrt(old_len2 / new_len2);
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
