#pragma once
/// How a running scene talks to the outside: progress to an observer, a cancel
/// token checked between steps.
#include <atomic>
#include <cstdint>
#include <stdexcept>
#include <string>

namespace snowpile::dem {

struct Progress {
  double simulated_time_s = 0.0;
  double end_time_s = 0.0;  // the scene's limit, for a progress fraction
  uint64_t steps = 0;
  uint32_t particles = 0;
  uint32_t frozen_particles = 0;  // of `particles`: frozen (section 3.5.2), left out until disturbed
  double pile_mass_kg = 0.0;
  double steps_per_s = 0.0;
  double fraction = 0.0;  // 0..1, the scene's best estimate
};

/// Where a run's wall time went, this process's share, as LAMMPS's timing
/// breakdown ends a run: the step's parts (StepTimes), the scene's own work
/// between steps, writing files, and the rest (setup, resuming, measuring).
struct TimeBreakdown {
  double drift_s = 0.0;
  double neighbor_s = 0.0;
  double force_s = 0.0;
  double contacts_s = 0.0;  // of force_s: the contact loop (StepTimes::contacts_s)
  double scene_s = 0.0;   // insertion, freezing, removal, the pile's checks, progress reports
  double output_s = 0.0;  // particle files and checkpoints
  double other_s = 0.0;   // wall_s less the sections above
  double wall_s = 0.0;    // this process's wall time
};

class ProgressObserver {
 public:
  virtual ~ProgressObserver() = default;
  virtual void on_progress(const Progress& progress) = 0;
};

struct RunControl {
  const std::atomic<bool>* cancel = nullptr;
  ProgressObserver* observer = nullptr;
  double report_interval_s = 0.5;  // wall-clock seconds between progress reports
  /// Scenes that support it (repose) save their state here every
  /// `checkpoint_interval_s` of wall time, and resume from it when it holds the
  /// state of the same `checkpoint_key` (the canonical spec). Empty path: none.
  std::string checkpoint_path;
  std::string checkpoint_key;
  double checkpoint_interval_s = 60.0;
};

/// Thrown when the cancel token was set; the scene stops between two steps.
class Cancelled : public std::runtime_error {
 public:
  Cancelled() : std::runtime_error("cancelled") {}
};

}  // namespace snowpile::dem
