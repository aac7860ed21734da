#include "server/dem/scenes/impact.h"

#include <cmath>

#include "server/dem/scenes/step_loop.h"

namespace snowpile::dem {

namespace {

// Velocity of the lowest point of a body (the contact point with a target below).
Vec3 contact_point_velocity(const Bodies& b, uint32_t i, double lever_m) {
  return b.vel[i] + b.omega[i].cross(Vec3(0.0, 0.0, -lever_m));
}

}  // namespace

ImpactOutcome run_impact(const ImpactScene& scene, const RunControl& control) {
  InteractionTable table({scene.particle, scene.wall});
  table.set(0, scene.target_is_sphere ? 0 : 1, scene.pair);
  Simulation sim(scene.sim, std::move(table));

  // The target sits below the particle, whose lowest point starts a hair above
  // it: the normal points along +z, the tangential speed along +x.
  const double gap_m = 1e-3 * scene.radius_m;
  uint32_t target = UINT32_MAX;
  double lowest_offset_m = scene.radius_m;  // centre of mass to lowest point
  uint32_t body;
  if (scene.clump) {
    // The clump lies with its long axis along x, so all members land together.
    const auto members = three_sphere_clump(scene.radius_m);
    lowest_offset_m = members[0].radius_m;
    body = sim.add_clump(Vec3(0, 0, lowest_offset_m + gap_m), Quat::Identity(),
                         Vec3(scene.tangential_speed_m_s, 0, -scene.normal_speed_m_s), members, 0);
  } else {
    body = sim.add_sphere(Vec3(0, 0, scene.radius_m + gap_m),
                          Vec3(scene.tangential_speed_m_s, 0, -scene.normal_speed_m_s), scene.radius_m, 0);
  }
  sim.set_angular_velocity(body, Vec3(0, scene.angular_speed_rad_s, 0));
  if (scene.target_is_sphere) {
    target = sim.add_sphere(Vec3(0, 0, -scene.target_radius_m), Vec3::Zero(), scene.target_radius_m, 0);
  } else {
    sim.add_wall(Wall{PlaneWall{Vec3::Zero(), Vec3::UnitZ()}, 1});
  }

  auto relative_velocity = [&]() {
    Vec3 v = contact_point_velocity(sim.bodies(), body, lowest_offset_m);
    if (target != UINT32_MAX) v -= sim.bodies().vel[target] + sim.bodies().omega[target].cross(Vec3(0, 0, scene.target_radius_m));
    return v;
  };
  const Vec3 v_in = relative_velocity();
  const Vec3 momentum_in = sim.bodies().mass[body] * sim.bodies().vel[body];
  const double energy_in = sim.kinetic_energy_j();

  ImpactOutcome out;
  StepLoop loop(sim, control, scene.max_time_s);
  bool touched = false;
  double touch_time = 0.0;
  while (sim.time_s() < scene.max_time_s) {
    sim.step();
    const bool in_contact = sim.stats().active_contacts > 0;
    if (in_contact && !touched) {
      touched = true;
      touch_time = sim.time_s();
    }
    if (touched && !in_contact) {
      out.contact_duration_s = sim.time_s() - touch_time;
      break;
    }
    loop.after_step(sim.time_s() / scene.max_time_s);
  }
  out.stuck = !touched || sim.stats().active_contacts > 0;
  if (out.stuck && touched) out.contact_duration_s = sim.time_s() - touch_time;

  const Vec3 v_out = relative_velocity();
  out.normal_restitution = -v_out.z() / v_in.z();
  out.tangential_restitution = std::abs(v_in.x()) > 0.0 ? v_out.x() / v_in.x() : 0.0;
  out.rebound_angular_speed_rad_s = sim.bodies().omega[body].norm();
  out.max_overlap_m = sim.stats().max_overlap_m;
  const Vec3 impulse = sim.bodies().mass[body] * sim.bodies().vel[body] - momentum_in;
  out.normal_impulse_n_s = impulse.z();
  out.tangential_impulse_n_s = -impulse.x();
  out.energy_lost_j = energy_in - sim.kinetic_energy_j();
  out.stats = sim.stats();
  out.wall_time_s = loop.wall_time_s();
  out.time_breakdown = loop.time_breakdown();
  return out;
}

}  // namespace snowpile::dem
