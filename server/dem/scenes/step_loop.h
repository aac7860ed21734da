#pragma once
/// Shared bookkeeping of a scene's step loop: cancel checks between steps,
/// progress reports at a wall-clock interval, and where the wall time went.
#include <algorithm>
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
        rate_start_steps_(sim.stats().steps),
        step_mark_(start_) {}

  /// Call once the scene has loaded a checkpoint: the steps it holds were not run
  /// by this process, so the reported rate counts from here (with them, a resumed
  /// run reported total steps over this process's time, several times its speed,
  /// and the client's ETA shrank to match).
  void resumed() {
    rate_start_ = Clock::now();
    rate_start_steps_ = sim_.stats().steps;
    step_mark_ = rate_start_;
  }

  /// Call after every step. Throws Cancelled when the token is set.
  void after_step(double fraction, double pile_mass_kg = 0.0, double pile_height_m = 0.0) {
    // The time between two calls is a step and the scene's work around it.
    const auto now = Clock::now();
    loop_s_ += std::chrono::duration<double>(now - step_mark_).count();
    step_mark_ = now;
    if ((++count_ & 255u) != 0) return;
    if (control_.cancel && control_.cancel->load(std::memory_order_relaxed)) throw Cancelled();
    if (!control_.observer) return;
    if (std::chrono::duration<double>(now - last_).count() < control_.report_interval_s) return;
    last_ = now;
    report(fraction, pile_mass_kg, pile_height_m);
  }

  void report(double fraction, double pile_mass_kg = 0.0, double pile_height_m = 0.0) {
    if (!control_.observer) return;
    const double rate_elapsed_s = std::chrono::duration<double>(Clock::now() - rate_start_).count();
    Progress p;
    p.simulated_time_s = sim_.time_s();
    p.end_time_s = end_time_s_;
    p.steps = sim_.stats().steps;
    p.particles = static_cast<uint32_t>(sim_.bodies().size());
    p.frozen_particles = static_cast<uint32_t>(sim_.frozen_count());
    p.pile_mass_kg = pile_mass_kg;
    p.pile_height_m = pile_height_m;
    p.steps_per_s = rate_elapsed_s > 0.0 ? static_cast<double>(p.steps - rate_start_steps_) / rate_elapsed_s : 0.0;
    p.fraction = fraction;
    control_.observer->on_progress(p);
  }

  double wall_time_s() const { return std::chrono::duration<double>(Clock::now() - start_).count(); }

  /// Runs `write` (a frame, a checkpoint, the final particles) and charges its
  /// time to output_s: the window it falls in starts that much later, so the
  /// scene is not charged with it.
  template <class Write>
  void output(Write&& write) {
    const auto begin = Clock::now();
    write();
    const auto took = Clock::now() - begin;
    output_s_ += std::chrono::duration<double>(took).count();
    step_mark_ += took;
  }

  /// This process's wall time by section. The scene's share is what the windows
  /// between after_step calls held besides the steps.
  TimeBreakdown time_breakdown() const {
    TimeBreakdown t;
    t.step = sim_.step_times();
    t.output_s = output_s_;
    t.scene_s = std::max(0.0, loop_s_ - t.step.total_s());
    t.wall_s = wall_time_s();
    t.other_s = std::max(0.0, t.wall_s - t.step.total_s() - t.scene_s - t.output_s);
    return t;
  }

 private:
  using Clock = std::chrono::steady_clock;
  const Simulation& sim_;
  const RunControl& control_;
  double end_time_s_;
  Clock::time_point start_, last_;
  Clock::time_point rate_start_;  // steps_per_s counts the steps since then
  uint64_t rate_start_steps_;
  Clock::time_point step_mark_;  // the last after_step call (or the start)
  double loop_s_ = 0.0;    // the windows between after_step calls, output left out
  double output_s_ = 0.0;
  unsigned count_ = 0;
};

}  // namespace snowpile::dem
