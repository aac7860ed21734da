#include "server/jobs/sweep.h"

#include "server/jobs/field_path.h"
#include "server/jobs/spec.h"

namespace snowpile::jobs {

std::vector<SweepPoint> expand_sweep(const v1::JobSpec& base, const std::vector<Axis>& axes, bool zip,
                                     unsigned repeats, size_t max_jobs) {
  if (axes.empty()) throw SpecError("axes", "a sweep needs at least one axis");
  size_t points = zip ? axes[0].values.size() : 1;
  for (const auto& a : axes) {
    if (a.values.empty()) throw SpecError(a.path, "sweep axis '" + a.path + "' has no values");
    if (zip && a.values.size() != points) {
      throw SpecError(a.path, "zipped axes need equal lengths: '" + a.path + "' has " +
                                  std::to_string(a.values.size()) + " values, '" + axes[0].path + "' has " +
                                  std::to_string(points));
    }
    if (!zip) points *= a.values.size();
  }
  repeats = std::max(1u, repeats);
  if (points * repeats > max_jobs) {
    throw LimitError("axes", "the sweep has " + std::to_string(points * repeats) + " jobs: allowed [1, " +
                                std::to_string(max_jobs) + "]");
  }
  // An axis must name a field of the job's kind: set it on the base once with its
  // first value, so a typo is refused before any value of it is tried.
  for (const auto& a : axes) {
    v1::JobSpec probe = base;
    const std::string err = set_field(probe, a.path, a.values[0]);
    if (!err.empty()) throw SpecError(a.path, err);
    if (probe.kind_case() != base.kind_case()) {
      throw SpecError(a.path, "sweep axis '" + a.path + "' is not a field of the base spec's job kind");
    }
  }
  const uint64_t seed0 = base.has_seed() ? base.seed() : 1;
  std::vector<SweepPoint> out;
  for (size_t p = 0; p < points; ++p) {
    v1::JobSpec spec = base;
    std::vector<std::string> values;
    size_t rest = p;
    for (const auto& a : axes) {
      const size_t k = zip ? p : rest % a.values.size();
      if (!zip) rest /= a.values.size();
      const std::string err = set_field(spec, a.path, a.values[k]);
      if (!err.empty()) throw SpecError(a.path, err);
      values.push_back(a.values[k]);
    }
    for (unsigned r = 0; r < repeats; ++r) {
      v1::JobSpec s = spec;
      s.set_seed(seed0 + r);
      out.push_back({canonicalize(s), values, seed0 + r});
    }
  }
  return out;
}

}  // namespace snowpile::jobs
