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
  double pile_height_m = 0.0;  // the resting pile's top above the platform, at the scene's last look
  double steps_per_s = 0.0;
  double fraction = 0.0;  // 0..1, the scene's best estimate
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
