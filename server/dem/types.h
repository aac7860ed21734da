#pragma once
/// Basic types of the DEM core: SI units everywhere, Eigen vectors.
#include <Eigen/Core>
#include <Eigen/Geometry>
#include <cstdint>

namespace snowpile::dem {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;
using Quat = Eigen::Quaterniond;

inline constexpr double kPi = 3.14159265358979323846;

}  // namespace snowpile::dem
