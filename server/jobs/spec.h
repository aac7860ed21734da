#pragma once
/// The one place where proto job specs become DEM structs: parsing, thesis
/// defaults, validation with errors that name the field, and the mapping.
#include <stdexcept>
#include <string>

#include "server/dem/scenes/impact.h"
#include "server/dem/scenes/pulloff.h"
#include "server/dem/scenes/repose.h"
#include "snowpile/v1/spec.pb.h"

namespace snowpile::jobs {

/// A refused spec: `field()` is the field path, `what()` says the value and the
/// allowed range.
class SpecError : public std::runtime_error {
 public:
  SpecError(std::string field, const std::string& message) : std::runtime_error(message), field_(std::move(field)) {}
  const std::string& field() const { return field_; }

 private:
  std::string field_;
};

/// A spec that is valid but larger than one job may be (particles, steps,
/// frames, sweep size): the service answers RESOURCE_EXHAUSTED.
class LimitError : public SpecError {
 public:
  using SpecError::SpecError;
};

/// Job-size limits: a thesis pile creates about 7.5e4 particles in 2e7 steps.
constexpr double kMaxParticlesCreated = 2e6;
constexpr double kMaxSteps = 1e9;
constexpr double kMaxFrames = 1e4;
constexpr size_t kMaxSweepJobs = 10000;

/// Parses a scene file: the protobuf JSON mapping of JobSpec. Unknown fields are
/// refused by name.
v1::JobSpec parse_spec_json(const std::string& json);

/// Fills every unset field with its thesis default (tables 3.1-3.4, 4.1).
void apply_defaults(v1::JobSpec& spec);

/// Checks every field against its range and the spec's physical consistency
/// (stable time step, sizes). Expects a spec with defaults applied.
void validate(const v1::JobSpec& spec);

/// apply_defaults + validate: the spec as it will run.
v1::JobSpec canonicalize(const v1::JobSpec& spec);

/// Canonical JSON (defaults filled, fields in proto order) of a canonical spec.
std::string to_json(const google::protobuf::Message& message, bool pretty = false);

/// Time step chosen for the spec and the limits it was checked against.
struct TimeStepPlan {
  double time_step_s = 0.0;
  double large_time_step_s = 0.0;  // the adaptive step at low coordination (= time_step_s when off)
  double rayleigh_time_step_s = 0.0;
  double hertz_contact_time_s = 0.0;  // shortest, at the largest expected speed
  double largest_expected_speed_m_s = 0.0;
};

dem::ImpactScene to_impact_scene(const v1::JobSpec& canonical, TimeStepPlan* plan = nullptr);
dem::PulloffScene to_pulloff_scene(const v1::JobSpec& canonical, TimeStepPlan* plan = nullptr);
/// `output_dir`: where frames and the final .vtp go ("" for none).
dem::ReposeSceneConfig to_repose_scene(const v1::JobSpec& canonical, TimeStepPlan* plan = nullptr,
                                       const std::string& output_dir = "");

/// Thesis materials (tables 3.2 and 3.3).
v1::Material ice_material();
v1::Material asa_material();

}  // namespace snowpile::jobs
