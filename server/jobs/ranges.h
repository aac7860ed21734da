#pragma once
/// The allowed range of every numeric field, in one table: the spec's validation
/// (spec.cpp) and the CLI's own options (`snowpile measure`) check against the
/// same numbers and word their errors the same way.
#include <string>

namespace snowpile::jobs {

struct Range {
  double lo, hi;
  bool lo_open, hi_open;
  const char* unit;
};

/// Throws SpecError(name, "NAME = VALUE is out of range: allowed [lo, hi] unit")
/// unless `value` is finite and inside `r`; `name` is a field path or an option.
void check_range(const std::string& name, double value, const Range& r);

// Every range in one table, by field name.
inline constexpr Range kRadius{1e-6, 0.05, true, false, "m"};
inline constexpr Range kSpeed{0.0, 100.0, true, false, "m/s"};
inline constexpr Range kSignedSpeed{-100.0, 100.0, false, false, "m/s"};
inline constexpr Range kAngularSpeed{-1e5, 1e5, false, false, "rad/s"};
inline constexpr Range kAdhesion{0.0, 10.0, false, false, "J/m^2"};
inline constexpr Range kRestitution{0.0, 1.0, true, false, ""};
inline constexpr Range kFriction{0.0, 10.0, false, false, ""};
inline constexpr Range kYoungs{1e3, 1e13, false, false, "Pa"};
inline constexpr Range kPoisson{0.0, 0.5, true, true, ""};
inline constexpr Range kDensity{1.0, 1e5, false, false, "kg/m^3"};
inline constexpr Range kStepFraction{0.0, 1.0, true, false, "of the Rayleigh step"};
inline constexpr Range kStepsPerContact{1.0, 1e4, false, false, "steps"};
inline constexpr Range kModulusScale{1e-6, 1.0, false, false, ""};
inline constexpr Range kOverlapRatio{0.0, 0.5, true, false, "of a radius"};
inline constexpr Range kThreads{0.0, 256.0, false, false, ""};
inline constexpr Range kGravity{0.0, 1000.0, false, false, "m/s^2"};
inline constexpr Range kMaxTime{0.0, 100.0, true, false, "s"};
inline constexpr Range kDampingRatio{0.0, 10.0, false, false, ""};
inline constexpr Range kSeparation{1e-12, 1e-6, true, false, "m"};
inline constexpr Range kPreload{0.0, 1e3, true, false, "N"};
inline constexpr Range kPullSpeed{0.0, 10.0, true, false, "m/s"};
inline constexpr Range kCurvePoints{2.0, 1e5, false, false, ""};
inline constexpr Range kFallHeight{0.0, 1.0, true, false, "m"};
inline constexpr Range kPlatformDiameter{1e-4, 0.5, true, false, "m"};
inline constexpr Range kRate{0.0, 1e7, false, false, "1/s"};
inline constexpr Range kCheckInterval{0.0, 10.0, true, false, "s"};
inline constexpr Range kChecks{1.0, 1000.0, false, false, ""};
inline constexpr Range kFraction{0.0, 1.0, true, false, ""};
inline constexpr Range kWindow{0.0, 100.0, true, false, "s"};
inline constexpr Range kSettle{0.0, 100.0, false, false, "s"};
inline constexpr Range kSectors{1.0, 360.0, false, false, ""};
inline constexpr Range kBinWidth{0.0, 0.1, false, false, "m"};
inline constexpr Range kCube{0.0, 0.5, true, false, "m"};
inline constexpr Range kRestingSpeed{0.0, 100.0, true, false, "m/s"};
inline constexpr Range kFrameInterval{0.0, 100.0, false, false, "s"};
inline constexpr Range kPlatformGrainRadius{0.0, 0.05, false, false, "m"};
inline constexpr Range kDomainHalfWidth{0.0, 0.5, false, false, "m"};
inline constexpr Range kDomainFloor{-0.5, 1.0, false, false, "m"};
inline constexpr Range kReposeMaxTime{0.0, 100.0, true, false, "s"};
inline constexpr Range kStartFraction{0.0, 1.0, false, true, ""};  // where a window starts: below its end

}  // namespace snowpile::jobs
