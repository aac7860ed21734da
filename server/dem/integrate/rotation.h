#pragma once
/// Free rotation of a rigid body over one step by the symplectic splitting of
/// Miller et al. 2002 (NO_SQUISH, doi:10.1063/1.1473654): the free-body
/// Hamiltonian is split into rotations about the three principal axes, each
/// solved exactly, composed as 3(h/2) 2(h/2) 1(h) 2(h/2) 3(h/2). The world-frame
/// angular momentum is untouched, so it is conserved to round-off; the energy
/// error stays bounded at O(h^2).
#include "server/dem/types.h"

namespace snowpile::dem {

/// Rotates `orientation` (body -> world) for `dt_s` at constant world angular
/// momentum `ang_mom` with principal moments `inertia`.
void rotate_free_body(Quat& orientation, const Vec3& ang_mom, const Vec3& inertia, double dt_s);

/// World angular velocity from world angular momentum.
Vec3 angular_velocity(const Quat& orientation, const Vec3& ang_mom, const Vec3& inertia);

}  // namespace snowpile::dem
