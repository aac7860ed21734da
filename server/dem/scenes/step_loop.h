#pragma once
/// Shared bookkeeping of a scene's step loop: cancel checks between steps and
/// progress reports at a wall-clock interval.
#include <chrono>

#include "server/dem/run_control.h"
#include "server/dem/simulation.h"

namespace snowpile::dem {

class StepLoop {
 public:
  StepLoop(const Simulation& sim, const RunControl& control, double end_time_s)
      : sim_(sim),
        control_(control),
        end_time_s_(end_time_s),
        start_(Clock::now()),
        last_(start_),
        rate_start_(start_),
        rate_start_steps_(sim.stats().steps) {}

  /// Call once the scene has loaded a checkpoint: the steps it holds were not run
  /// by this process, so the reported rate counts from here (with them, a resumed
  /// run reported total steps over this process's time, several times its speed,
  /// and the client's ETA shrank to match).
  void resumed() {
    rate_start_ = Clock::now();
    rate_start_steps_ = sim_.stats().steps;
  }

  /// Call after every step. Throws Cancelled when the token is set.
  void after_step(double fraction, double pile_mass_kg = 0.0) {
    if ((++count_ & 255u) != 0) return;
    if (control_.cancel && control_.cancel->load(std::memory_order_relaxed)) throw Cancelled();
    if (!control_.observer) return;
    const auto now = Clock::now();
    if (std::chrono::duration<double>(now - last_).count() < control_.report_interval_s) return;
    last_ = now;
    report(fraction, pile_mass_kg);
  }

  void report(double fraction, double pile_mass_kg = 0.0) {
    if (!control_.observer) return;
    const double rate_elapsed_s = std::chrono::duration<double>(Clock::now() - rate_start_).count();
    Progress p;
    p.simulated_time_s = sim_.time_s();
    p.end_time_s = end_time_s_;
    p.steps = sim_.stats().steps;
    p.particles = static_cast<uint32_t>(sim_.bodies().size());
    p.frozen_particles = static_cast<uint32_t>(sim_.frozen_count());
    p.pile_mass_kg = pile_mass_kg;
    p.steps_per_s = rate_elapsed_s > 0.0 ? static_cast<double>(p.steps - rate_start_steps_) / rate_elapsed_s : 0.0;
    p.fraction = fraction;
    control_.observer->on_progress(p);
  }

  double wall_time_s() const { return std::chrono::duration<double>(Clock::now() - start_).count(); }

 private:
  using Clock = std::chrono::steady_clock;
  const Simulation& sim_;
  const RunControl& control_;
  double end_time_s_;
  Clock::time_point start_, last_;
  Clock::time_point rate_start_;  // steps_per_s counts the steps since then
  uint64_t rate_start_steps_;
  unsigned count_ = 0;
};

}  // namespace snowpile::dem
