#include "server/dem/integrate/rotation.h"

#include <cmath>

namespace snowpile::dem {

namespace {

// Exact flow of H_k = L_k^2 / (2 I_k): the body turns about its own axis k by
// L_k h / I_k.
void rotate_about_axis(Quat& q, Vec3& l_body, const Vec3& inertia, int axis, double h) {
  const double angle = l_body[axis] / inertia[axis] * h;
  const Vec3 unit = Vec3::Unit(axis);
  const Quat turn(Eigen::AngleAxisd(angle, unit));
  q = (q * turn).normalized();
  l_body = turn.conjugate() * l_body;
}

}  // namespace

void rotate_free_body(Quat& orientation, const Vec3& ang_mom, const Vec3& inertia, double dt_s) {
  Vec3 l_body = orientation.conjugate() * ang_mom;
  rotate_about_axis(orientation, l_body, inertia, 2, 0.5 * dt_s);
  rotate_about_axis(orientation, l_body, inertia, 1, 0.5 * dt_s);
  rotate_about_axis(orientation, l_body, inertia, 0, dt_s);
  rotate_about_axis(orientation, l_body, inertia, 1, 0.5 * dt_s);
  rotate_about_axis(orientation, l_body, inertia, 2, 0.5 * dt_s);
}

Vec3 angular_velocity(const Quat& orientation, const Vec3& ang_mom, const Vec3& inertia) {
  const Vec3 l_body = orientation.conjugate() * ang_mom;
  return orientation * Vec3(l_body.cwiseQuotient(inertia));
}

}  // namespace snowpile::dem
