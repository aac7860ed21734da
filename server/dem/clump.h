#pragma once
/// Mass properties of rigid clumps of overlapping spheres (the 3-sphere particle
/// of thesis fig. 4.8).
#include <vector>

#include "server/dem/types.h"

namespace snowpile::dem {

struct MemberSphere {
  Vec3 center_m;
  double radius_m;
};

struct MassProperties {
  double volume_m3 = 0.0;
  Vec3 center_of_mass_m = Vec3::Zero();
  Mat3 inertia_per_density = Mat3::Zero();  // about the centre of mass, divide by nothing: x density
};

/// Volume, centre of mass and inertia tensor (per unit density) of the union of
/// the member spheres, overlaps counted once. Exact along one axis (each column
/// through the union is a set of intervals integrated in closed form), midpoint
/// quadrature over `resolution`^2 columns across it.
MassProperties union_mass_properties(const std::vector<MemberSphere>& members, int resolution = 400);

/// Three equal spheres in a row, neighbours `spacing_ratio` member radii apart,
/// scaled so the union has the volume of a sphere of `volume_radius_m`.
std::vector<MemberSphere> three_sphere_clump(double volume_radius_m, double spacing_ratio = 1.0);

}  // namespace snowpile::dem
