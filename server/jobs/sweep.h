#pragma once
/// Sweep expansion: a base spec plus axes (field path, values) into the specs of
/// its jobs, as a grid or zipped, with repeats on successive seeds.
#include <string>
#include <vector>

#include "server/jobs/spec.h"
#include "snowpile/v1/spec.pb.h"

namespace snowpile::jobs {

struct Axis {
  std::string path;
  std::vector<std::string> values;
};

struct SweepPoint {
  v1::JobSpec spec;                 // canonical
  std::vector<std::string> values;  // one per axis
  uint64_t seed;
};

/// Throws SpecError naming the axis path (missing field, bad value, unequal zip
/// lengths, too many jobs) or the field a point puts out of range. Every point is
/// validated before any is returned.
std::vector<SweepPoint> expand_sweep(const v1::JobSpec& base, const std::vector<Axis>& axes, bool zip,
                                     unsigned repeats, size_t max_jobs = kMaxSweepJobs);

}  // namespace snowpile::jobs
