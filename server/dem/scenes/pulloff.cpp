#include "server/dem/scenes/pulloff.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "server/dem/contact/effective.h"
#include "server/dem/scenes/step_loop.h"

namespace snowpile::dem {

PulloffOutcome run_pulloff(const PulloffScene& scene, const RunControl& control) {
  InteractionTable table({scene.particle, scene.wall});
  table.set(0, scene.target_is_sphere ? 0 : 1, scene.pair);
  SimulationConfig config = scene.sim;
  config.gravity_m_s2 = Vec3::Zero();
  config.drag_enabled = false;
  Simulation sim(config, std::move(table));

  const double r = scene.radius_m;
  const double r_eff = scene.target_is_sphere ? contact::effective_radius(r, r) : r;
  const auto& pair = sim.interactions().pair(0, scene.target_is_sphere ? 0 : 1);
  const double f_pull = contact::pulloff_force_n(config.contact, pair, r_eff);
  const double preload = scene.preload_n > 0.0 ? scene.preload_n : std::max(f_pull, 1e-12);

  // Loading overlap from Hertz at the preload plus the adhesive pull, to place the
  // start and bound the run.
  const double loaded_m =
      std::cbrt(std::pow(3.0 * (preload + 2.0 * f_pull) / (4.0 * pair.e_eff_pa * std::sqrt(r_eff)), 2.0));
  const double gap_m = 0.05 * loaded_m;
  // The driven sphere is kinematic: it moves at the set speed whatever the force.
  const uint32_t mover = sim.add_sphere(Vec3(0, 0, r + gap_m), Vec3(0, 0, -scene.pull_speed_m_s), r, 0, 0,
                                        Motion::kKinematic);
  if (scene.target_is_sphere) {
    sim.add_sphere(Vec3(0, 0, -r), Vec3::Zero(), r, 0, 0, Motion::kKinematic);  // held still
  } else {
    sim.add_wall(Wall{PlaneWall{Vec3::Zero(), Vec3::UnitZ()}, 1});
  }
  auto overlap = [&]() { return r - sim.bodies().pos[mover].z(); };

  PulloffOutcome out;
  out.theory_pulloff_force_n = f_pull;
  if (config.contact.adhesion == contact::AdhesionKind::kJkr && pair.work_of_adhesion_j_m2 > 0.0) {
    out.theory_detachment_overlap_m = contact::JkrAdhesion::detachment_overlap_m(
        {pair.e_eff_pa, r_eff, pair.work_of_adhesion_j_m2}, config.contact.jkr_detach);
  }
  const double travel_m = 2.0 * (gap_m + loaded_m) + 2.0 * std::abs(out.theory_detachment_overlap_m);
  const double end_time = 2.0 * travel_m / scene.pull_speed_m_s;
  const uint64_t total_steps = static_cast<uint64_t>(end_time / config.time_step_s);
  const uint64_t every = std::max<uint64_t>(1, total_steps / std::max<uint32_t>(scene.curve_points, 2));

  StepLoop loop(sim, control, end_time);
  bool touched = false, unloading = false;
  double last_active_overlap = 0.0;
  while (sim.time_s() < end_time) {
    sim.step();
    const bool active = sim.stats().active_contacts > 0;
    const double force = sim.bodies().force[mover].z();  // on the mover, +z repulsive
    const double d = overlap();
    if (active && !touched) {
      touched = true;
      out.force_at_first_touch_n = force;
    }
    if (active) {
      last_active_overlap = d;
      out.max_tensile_force_n = std::max(out.max_tensile_force_n, -force);
      if (sim.stats().steps % every == 0) out.curve.emplace_back(d, force);
    }
    if (!unloading && force >= preload) {
      unloading = true;
      sim.mutable_bodies().vel[mover] = Vec3(0, 0, scene.pull_speed_m_s);
    }
    if (unloading && touched && !active) break;
    loop.after_step(unloading ? 0.5 + 0.5 * std::min(1.0, (loaded_m - d) / (loaded_m + std::abs(out.theory_detachment_overlap_m) + 1e-30))
                              : 0.5 * std::min(1.0, sim.time_s() / (end_time / 2.0)));
  }
  if (!touched || !unloading || sim.stats().active_contacts > 0) {
    throw std::runtime_error("pull-off test did not complete a load-unload cycle within its time limit");
  }
  out.detachment_overlap_m = last_active_overlap;
  out.stats = sim.stats();
  out.wall_time_s = loop.wall_time_s();
  out.time_breakdown = loop.time_breakdown();
  return out;
}

}  // namespace snowpile::dem
