#include "server/dem/scenes/repose.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>
#include <stdexcept>
#include <string>

#include "server/dem/io/checkpoint.h"
#include "server/dem/io/particles_io.h"
#include "server/dem/scenes/step_loop.h"

namespace snowpile::dem {

bool pile_reached_hopper(double pile_height_m, double fall_height_m, double max_radius_m) {
  return pile_height_m >= fall_height_m - 2.0 * max_radius_m;
}

std::vector<PileSphere> resting_pile(const Simulation& sim, double platform_radius_m, double resting_speed_m_s,
                                     double* pile_mass_kg, size_t* bodies) {
  const auto& b = sim.bodies();
  const auto& s = sim.spheres();
  std::vector<PileSphere> pile;
  double mass = 0.0;
  size_t count = 0;
  // The platform's walls are the first two (top disc and side), or its grains.
  const auto supported = sim.supported_by({0, 1});
  for (size_t i = 0; i < b.size(); ++i) {
    if (!supported[i] || b.motion[i] == Motion::kKinematic) continue;
    if (b.pos[i].z() < 0.0 || std::hypot(b.pos[i].x(), b.pos[i].y()) > platform_radius_m) continue;
    if (b.vel[i].norm() > resting_speed_m_s) continue;
    mass += b.mass[i];
    ++count;
    for (uint32_t k = b.first_sphere[i]; k < b.first_sphere[i] + b.sphere_count[i]; ++k) {
      pile.push_back({s.pos[k], s.radius[k]});
    }
  }
  if (pile_mass_kg) *pile_mass_kg = mass;
  if (bodies) *bodies = count;
  return pile;
}

std::vector<Vec3> platform_grain_centres(double platform_radius_m, double grain_radius_m) {
  // Rows along x, spaced a diameter plus a thousandth (neighbours never touch, so
  // the layer costs only its grains' contacts), every other row shifted by half.
  const double pitch = 2.0 * grain_radius_m * 1.001;
  const double row = pitch * std::sqrt(3.0) / 2.0;
  const int rows = static_cast<int>(platform_radius_m / row) + 1;
  const int cols = static_cast<int>(platform_radius_m / pitch) + 1;
  std::vector<Vec3> centres;
  for (int k = -rows; k <= rows; ++k) {
    for (int j = -cols - 1; j <= cols; ++j) {
      const Vec3 c((j + ((k & 1) != 0 ? 0.5 : 0.0)) * pitch, k * row, -grain_radius_m);
      if (std::hypot(c.x(), c.y()) <= platform_radius_m) centres.push_back(c);
    }
  }
  return centres;
}

ReposeOutcome run_repose(const ReposeSceneConfig& config, const RunControl& control) {
  InteractionTable table({config.particle, config.wall});
  table.set(0, 0, config.particle_particle);
  table.set(0, 1, config.particle_wall);
  Simulation sim(config.sim, std::move(table));
  const double r_platform = 0.5 * config.platform_diameter_m;
  if (config.platform_grain_radius_m > 0.0) {
    // A layer of fixed particle-material spheres: driven bodies that never move.
    const auto platform_type = static_cast<uint32_t>(config.types.size());
    for (const Vec3& c : platform_grain_centres(r_platform, config.platform_grain_radius_m)) {
      sim.add_sphere(c, Vec3::Zero(), config.platform_grain_radius_m, 0, platform_type, Motion::kKinematic);
    }
  } else {
    // The platform: its top face and its side (an ASA cylinder, thesis fig. 3.5).
    sim.add_wall(Wall{DiscWall{Vec3::Zero(), Vec3::UnitZ(), r_platform}, 1});
    sim.add_wall(Wall{CylinderWall{Vec3::Zero(), Vec3::UnitZ(), r_platform, -config.platform_thickness_m, 0.0}, 1});
  }

  for (const PileSphere& grain : config.initial_pile) {
    const auto type = std::find_if(config.types.begin(), config.types.end(), [&](const HopperType& t) {
      return std::abs(t.radius_m - grain.radius_m) <= 1e-9 * t.radius_m;
    });
    if (type == config.types.end() || type->clump) {
      // Radii as %g: a 10 um grain reads 1e-05 m, not std::to_string's 0.000010.
      std::ostringstream msg;
      msg << "initial pile: a grain of radius " << grain.radius_m << " m matches no sphere type's radius (";
      const char* separator = "";
      for (const HopperType& t : config.types) {
        if (t.clump) continue;
        msg << separator << t.radius_m << " m";
        separator = ", ";
      }
      msg << ")";
      throw std::invalid_argument(msg.str());
    }
    sim.add_sphere(grain.pos, Vec3::Zero(), grain.radius_m, 0, static_cast<uint32_t>(type - config.types.begin()));
  }

  Freezer freezer(config.freezing, sim);

  Hopper hopper({Vec3(0, 0, config.fall_height_m), config.hopper_side_m, config.types, 0}, config.seed);
  const double half_box = 0.5 * std::max(config.hopper_side_m, config.platform_diameter_m) + 0.01;
  const double z_floor = -config.platform_thickness_m - 0.002;
  const double z_ceiling = config.fall_height_m + 0.01;
  // A grain below the platform top, falling, and farther out than the platform
  // edge plus a grain diameter has missed the platform for good: nothing is
  // below it to land on, so it goes now rather than at the floor (12% of the
  // small pile's particle-steps were such grains: docs/performance.md).
  const double missed_radius = r_platform + 2.0 * hopper.max_radius_m();
  auto gone = [&](uint32_t i) {
    const Bodies& b = sim.bodies();
    const Vec3& p = b.pos[i];
    if (b.motion[i] == Motion::kKinematic) return false;
    if (p.z() < 0.0 && b.vel[i].z() <= 0.0 && std::hypot(p.x(), p.y()) > missed_radius) return true;
    return p.z() < z_floor || p.z() > z_ceiling || std::abs(p.x()) > half_box || std::abs(p.y()) > half_box;
  };

  ReposeOutcome out;
  std::vector<std::pair<double, std::string>> frames;
  if (!config.output_dir.empty()) {
    if (const auto why = make_output_folder(config.output_dir); !why.empty()) throw std::runtime_error(why);
  }

  StepLoop loop(sim, control, config.max_time_s);
  auto write_frame = [&] {
    loop.output([&] {
      char name[64];
      std::snprintf(name, sizeof name, "frame_%05zu.vtp", frames.size());
      write_vtp(sim, (std::filesystem::path(config.output_dir) / name).string());
      frames.emplace_back(sim.time_s(), name);
    });
  };
  bool pouring = true;
  double next_insert = 0.0, next_removal = config.removal_interval_s, next_mass_check = config.mass_window_s;
  double next_frame = config.frame_interval_s > 0.0 && !config.output_dir.empty() ? 0.0 : 1e300;
  double settle_end = 1e300;
  double last_mass = 0.0, pile_mass = 0.0, pile_height = 0.0;
  int quiet_windows = 0;
  double earlier_wall_time_s = 0.0;
  out.stop = ReposeStop::kMaxTime;

  // Everything the pour depends on besides the engine, hopper and freezer: one
  // list for saving and loading.
  auto pour_state = [&](auto& archive) {
    archive(pouring, next_insert, next_removal, next_mass_check, next_frame, settle_end, last_mass, pile_mass,
            quiet_windows, out.first_arrival_time_s, out.first_arrival_speed_m_s, out.first_arrival_radius_m,
            out.deleted, out.pour_time_s, out.large_steps, frames);
  };
  auto save = [&] {
    loop.output([&] {
      StateWriter w;
      sim.save_state(w);
      hopper.save_state(w);
      freezer.save_state(w);
      pour_state(w);
      w.put(earlier_wall_time_s + loop.wall_time_s());
      write_checkpoint(control.checkpoint_path, control.checkpoint_key, w.bytes());
    });
    ++out.checkpoints_written;
  };
  if (!control.checkpoint_path.empty()) {
    std::string bytes;
    if (read_checkpoint(control.checkpoint_path, control.checkpoint_key, bytes)) {
      StateReader r(std::move(bytes));
      sim.load_state(r);
      hopper.load_state(r);
      freezer.load_state(r);
      pour_state(r);
      r.get(earlier_wall_time_s);
      if (!r.at_end()) throw CheckpointError("checkpoint is corrupt: bytes left over");
      out.resumed_from_s = sim.time_s();
      loop.resumed();
      // Only the progress shows it, and the restored pile gives it: not worth a
      // checkpoint format of its own.
      pile_height = pile_height_m(resting_pile(sim, r_platform, config.resting_speed_m_s));
    }
  }
  auto last_checkpoint = std::chrono::steady_clock::now();
  const double small_step_s = config.sim.time_step_s;
  const bool adaptive = config.large_time_step_s > small_step_s;
  // Ten looks a mass window for a pile at the hopper: one a window (0.1 s) could
  // find the thesis scene's 1.3·10^6 of its dearest steps late, and a look (the
  // resting pile's contact chain) costs a third of a step (callgrind, quick's pour:
  // 0.02% of the run; docs/performance.md, forty-third round). Derived from the
  // time, so a resumed run looks when the uninterrupted one would.
  const double hopper_check_interval_s = 0.1 * config.mass_window_s;
  double next_hopper_check = (std::floor(sim.time_s() / hopper_check_interval_s) + 1.0) * hopper_check_interval_s;

  while (sim.time_s() < config.max_time_s) {
    if (pouring && sim.time_s() >= next_insert) {
      hopper.fill(sim, sim.time_s());
      next_insert += config.insertion_interval_s;
    }
    sim.step();
    if (adaptive && sim.config().time_step_s > small_step_s) ++out.large_steps;
    if (adaptive && (sim.stats().steps & 63u) == 0) {
      sim.set_time_step(sim.mean_coordination() < config.adaptive_coordination ? config.large_time_step_s
                                                                                : small_step_s);
    }
    freezer.update(sim);
    const double t = sim.time_s();
    if (out.first_arrival_time_s < 0.0) {
      const auto& b = sim.bodies();
      for (size_t i = 0; i < b.size(); ++i) {
        if (b.motion[i] == Motion::kKinematic) continue;  // the platform's own grains
        if (b.pos[i].z() - b.volume_radius[i] <= 0.0 && std::hypot(b.pos[i].x(), b.pos[i].y()) < r_platform) {
          out.first_arrival_time_s = t;
          out.first_arrival_speed_m_s = b.vel[i].norm();
          out.first_arrival_radius_m = b.volume_radius[i];
          break;
        }
      }
    }
    if (t >= next_removal) {
      next_removal += config.removal_interval_s;
      out.deleted += sim.remove_bodies_if(gone);
    }
    if (t >= next_frame) {
      write_frame();
      next_frame += config.frame_interval_s;
    }
    const bool look_for_hopper = pouring && config.stop_at_hopper && t >= next_hopper_check;
    const bool mass_check = t >= next_mass_check;
    // One resting pile for both when a look falls on a mass check's step.
    if (look_for_hopper || mass_check) {
      pile_height = pile_height_m(resting_pile(sim, r_platform, config.resting_speed_m_s, &pile_mass));
    }
    if (look_for_hopper) {
      next_hopper_check += hopper_check_interval_s;
      // A column under the outlet: the rest of the pour lands on its top, with the
      // most grains present those are the run's dearest steps, and no slope of repose
      // can come of them. Measured as it stands, without the settling a slope gets;
      // its flanks may not have filled out yet (78.6 against the whole pour's 89.8
      // degrees at full stiffness: docs/performance.md, forty-third round), hence off
      // by default.
      if (pile_reached_hopper(pile_height, config.fall_height_m, hopper.max_radius_m())) {
        out.stop = ReposeStop::kReachedHopper;
        break;
      }
    }
    if (mass_check) {
      next_mass_check += config.mass_window_s;
      // Stopped growing: less than the set fraction gained over two windows in a
      // row (one quiet window happens while a small pile is still filling).
      const bool quiet = last_mass > 0.0 && pile_mass - last_mass < config.mass_change_fraction * pile_mass;
      quiet_windows = quiet ? quiet_windows + 1 : 0;
      if (pouring && quiet_windows >= 2) {
        pouring = false;
        out.pour_time_s = t;
        settle_end = t + config.settle_time_s;
      }
      last_mass = pile_mass;
    }
    if (!pouring) {
      if (t >= settle_end) {
        out.stop = ReposeStop::kStoppedGrowing;
        break;
      }
      if ((sim.stats().steps & 1023u) == 0) {
        // Settled early once the remaining bodies are all but still.
        double ke = 0.0, mass = 0.0;
        for (size_t i = 0; i < sim.bodies().size(); ++i) {
          if (sim.bodies().motion[i] != Motion::kDynamic) continue;
          ke += sim.bodies().mass[i] * sim.bodies().vel[i].squaredNorm();
          mass += sim.bodies().mass[i];
        }
        if (mass <= 0.0 || std::sqrt(ke / mass) < config.settle_speed_m_s) {
          out.stop = ReposeStop::kStoppedGrowing;
          break;
        }
      }
    }
    const double fraction = pouring ? 0.9 * t / config.max_time_s
                                    : 0.9 + 0.1 * std::min(1.0, (t - out.pour_time_s) / config.settle_time_s);
    loop.after_step(fraction, pile_mass, pile_height);
    if (!control.checkpoint_path.empty() && (sim.stats().steps & 255u) == 0 &&
        std::chrono::duration<double>(std::chrono::steady_clock::now() - last_checkpoint).count() >=
            control.checkpoint_interval_s) {
      save();
      last_checkpoint = std::chrono::steady_clock::now();
    }
  }
  if (pouring) out.pour_time_s = sim.time_s();
  sim.remove_bodies_if([&](uint32_t i) {
    const Vec3& p = sim.bodies().pos[i];
    return p.z() < z_floor || std::abs(p.x()) > half_box || std::abs(p.y()) > half_box;
  });

  // Measure.
  PileMeasureParams measure = config.measure;
  measure.platform_radius_m = r_platform;
  const auto pile = resting_pile(sim, r_platform, config.resting_speed_m_s, &out.pile_mass_kg, &out.pile_particle_count);
  out.angle = angle_of_repose(pile, measure);
  out.pile_height_m = pile_height_m(pile);
  out.reached_hopper = pile_reached_hopper(out.pile_height_m, config.fall_height_m, hopper.max_radius_m());
  out.density = bulk_density(pile, config.particle.density_kg_m3, measure);
  out.profile = surface_profile(pile, measure);
  out.stats = sim.stats();
  out.created = hopper.created();
  for (size_t t = 0; t < config.types.size(); ++t) out.created_per_type.push_back(hopper.created_of_type(t));
  out.frozen_at_end = sim.frozen_count();
  if (!config.output_dir.empty()) {
    out.particles_file = (std::filesystem::path(config.output_dir) / "final.vtp").string();
    loop.output([&] { write_vtp(sim, out.particles_file); });
    if (!frames.empty()) {
      write_frame();
      loop.output([&] { write_pvd(frames, (std::filesystem::path(config.output_dir) / "frames.pvd").string()); });
    }
  }
  out.wall_time_s = earlier_wall_time_s + loop.wall_time_s();
  out.time_breakdown = loop.time_breakdown();
  loop.report(1.0, out.pile_mass_kg, out.pile_height_m);
  return out;
}

}  // namespace snowpile::dem
