#include "server/jobs/run.h"

#include <sstream>

#include "server/dem/contact/effective.h"
#include "server/dem/contact/restitution.h"
#include "server/dem/materials.h"
#include "server/jobs/spec.h"

namespace snowpile::jobs {

v1::InteractionReport interaction_report(const std::string& a, const std::string& b,
                                         const dem::contact::ContactOptions& options,
                                         const dem::contact::PairParams& pair, double r_eff_m, double z0_m) {
  using dem::contact::AdhesionKind;
  v1::InteractionReport r;
  r.set_material_a(a);
  r.set_material_b(b);
  r.set_effective_youngs_modulus_pa(pair.e_eff_pa);
  r.set_effective_radius_m(r_eff_m);
  r.set_work_of_adhesion_j_m2(pair.work_of_adhesion_j_m2);
  r.set_pulloff_force_n(dem::contact::pulloff_force_n(options, pair, r_eff_m));
  r.set_restitution(options.restitution == dem::contact::RestitutionKind::kConstant
                        ? pair.restitution
                        : dem::contact::HigaRestitution::quasi_elastic(r_eff_m));
  const double tabor =
      pair.work_of_adhesion_j_m2 > 0.0 ? dem::contact::tabor_number(r_eff_m, pair.work_of_adhesion_j_m2, pair.e_eff_pa, z0_m) : 0.0;
  r.set_tabor_number(tabor);
  switch (options.adhesion) {
    case AdhesionKind::kNone: r.set_adhesion_model("none"); break;
    case AdhesionKind::kJkr: r.set_adhesion_model("jkr"); break;
    case AdhesionKind::kDmt: r.set_adhesion_model("dmt"); break;
  }
  std::ostringstream w;
  if (options.adhesion == AdhesionKind::kJkr && pair.work_of_adhesion_j_m2 > 0.0 && tabor < 5.0) {
    w << a << "-" << b << ": Tabor number " << tabor << " is below 5, outside the JKR regime (eq. 2.11)";
  } else if (options.adhesion == AdhesionKind::kDmt && tabor > 0.1) {
    w << a << "-" << b << ": Tabor number " << tabor << " is above 0.1, outside the DMT regime (eq. 2.11)";
  }
  r.set_warning(w.str());
  return r;
}

namespace {

void fill_stats(v1::RunStats& out, const dem::SimulationStats& s, double wall_time_s, const TimeStepPlan& plan,
                double modulus_scale, uint32_t threads, const dem::TimeBreakdown& times) {
  out.set_simulated_time_s(s.simulated_time_s);
  out.set_steps(s.steps);
  out.set_resumed_from_s(-1.0);
  out.set_wall_time_s(wall_time_s);
  out.set_particle_steps_per_s(wall_time_s > 0.0 ? static_cast<double>(s.particle_steps) / wall_time_s : 0.0);
  out.set_contact_steps(s.contact_steps);
  out.set_contact_steps_per_s(wall_time_s > 0.0 ? static_cast<double>(s.contact_steps) / wall_time_s : 0.0);
  out.set_max_overlap_ratio(s.max_overlap_ratio);
  out.set_time_step_s(plan.time_step_s);
  out.set_rayleigh_time_step_s(plan.rayleigh_time_step_s);
  out.set_hertz_contact_time_s(plan.hertz_contact_time_s);
  out.set_youngs_modulus_scale(modulus_scale);
  out.set_threads(threads);
  out.set_core_version(SNOWPILE_CORE_VERSION);
  auto* t = out.mutable_time_breakdown();
  t->set_force_s(times.step.force_s);
  t->set_contacts_s(times.step.contacts_s);
  t->set_neighbor_s(times.step.neighbor_s);
  t->set_drift_s(times.step.drift_s);
  t->set_scene_s(times.scene_s);
  t->set_output_s(times.output_s);
  t->set_other_s(times.other_s);
  t->set_wall_s(times.wall_s);
}

void add_report(v1::JobResult& result, const std::string& a, const std::string& b,
                const dem::contact::ContactOptions& options, const dem::MaterialProps& ma, const dem::MaterialProps& mb,
                const dem::PairInput& in, double r_eff, double z0) {
  dem::InteractionTable table({ma, mb});
  table.set(0, 1, in);
  auto* r = result.mutable_stats()->add_interactions();
  *r = interaction_report(a, b, options, table.pair(0, 1), r_eff, z0);
  if (!r->warning().empty()) result.add_warnings(r->warning());
}

}  // namespace

v1::JobResult run_job(const v1::JobSpec& spec, const dem::RunControl& control, const std::string& output_dir) {
  v1::JobResult result;
  if (spec.has_repose()) {
    TimeStepPlan plan;
    const auto scene = to_repose_scene(spec, &plan, output_dir);
    const auto& t = spec.repose();
    const auto o = dem::run_repose(scene, control);
    auto* r = result.mutable_repose();
    r->set_angle_of_repose_deg(o.angle.mean_deg);
    r->set_angle_of_repose_std_deg(o.angle.std_deg);
    for (double a : o.angle.sector_deg) r->add_sector_angles_deg(a);
    r->set_pile_mass_kg(o.pile_mass_kg);
    r->set_pile_particle_count(o.pile_particle_count);
    r->set_pile_height_m(o.pile_height_m);
    r->set_bulk_density_kg_m3(o.density.density_kg_m3);
    for (int k = 0; k < 3; ++k) r->add_density_cube_center_m(o.density.cube_center_m[k]);
    r->set_density_cube_side_m(o.density.cube_side_m);
    for (const auto& [radius, height] : o.profile) {
      auto* p = r->add_profile();
      p->set_radius_m(radius);
      p->set_height_m(height);
    }
    r->set_fit_intercept_m(o.angle.fit_intercept_m);
    r->set_fit_slope(o.angle.fit_slope);
    r->set_fit_inner_radius_m(o.angle.inner_radius_m);
    r->set_fit_outer_radius_m(o.angle.outer_radius_m);
    switch (o.stop) {
      case dem::ReposeStop::kStoppedGrowing: r->set_stop_reason(v1::STOP_PILE_STOPPED_GROWING); break;
      case dem::ReposeStop::kMaxTime: r->set_stop_reason(v1::STOP_MAX_TIME); break;
      case dem::ReposeStop::kReachedHopper: r->set_stop_reason(v1::STOP_PILE_REACHED_HOPPER); break;
    }
    r->set_pour_time_s(o.pour_time_s);
    r->set_particles_file(o.particles_file);
    r->set_flank_method(o.angle.method == dem::FlankMethod::kRadialBins ? "radial_bins" : "height_bins");
    fill_stats(*result.mutable_stats(), o.stats, o.wall_time_s, plan, t.numerics().youngs_modulus_scale(),
               t.numerics().threads(), o.time_breakdown);
    result.mutable_stats()->set_particles_created(o.created);
    result.mutable_stats()->set_particles_deleted(o.deleted);
    result.mutable_stats()->set_particles_frozen(o.frozen_at_end);
    result.mutable_stats()->set_resumed_from_s(o.resumed_from_s);
    result.mutable_stats()->set_checkpoints_written(o.checkpoints_written);
    result.mutable_stats()->set_large_steps(o.large_steps);
    double r_min = 1e300;
    for (const auto& type : scene.types) r_min = std::min(r_min, type.radius_m);
    add_report(result, t.particle_material().name(), t.particle_material().name(), scene.sim.contact, scene.particle,
               scene.particle, scene.particle_particle, 0.5 * r_min, t.contact().tabor_separation_m());
    add_report(result, t.particle_material().name(), t.wall_material().name(), scene.sim.contact, scene.particle,
               scene.wall, scene.particle_wall, r_min, t.contact().tabor_separation_m());
    if (o.stop == dem::ReposeStop::kMaxTime) {
      result.add_warnings("the pile was still growing at repose.stop.max_time_s; its angle may not be final");
    }
    if (o.reached_hopper) {
      std::ostringstream w;
      w << "the pile reached the hopper: its top at " << o.pile_height_m << " m is within a grain of repose.fall_height_m = "
        << t.fall_height_m() << " m, so its angle is a column's side, not a slope of repose";
      result.add_warnings(w.str());
    }
  } else if (spec.has_impact()) {
    TimeStepPlan plan;
    const auto scene = to_impact_scene(spec, &plan);
    const auto& t = spec.impact();
    const auto o = dem::run_impact(scene, control);
    auto* r = result.mutable_impact();
    r->set_normal_restitution(o.normal_restitution);
    r->set_tangential_restitution(o.tangential_restitution);
    r->set_rebound_angular_speed_rad_s(o.rebound_angular_speed_rad_s);
    r->set_contact_duration_s(o.contact_duration_s);
    r->set_max_overlap_m(o.max_overlap_m);
    r->set_stuck(o.stuck);
    r->set_normal_impulse_n_s(o.normal_impulse_n_s);
    r->set_tangential_impulse_n_s(o.tangential_impulse_n_s);
    r->set_energy_lost_j(o.energy_lost_j);
    fill_stats(*result.mutable_stats(), o.stats, o.wall_time_s, plan, t.numerics().youngs_modulus_scale(),
               t.numerics().threads(), o.time_breakdown);
    const double r_eff = scene.target_is_sphere ? dem::contact::effective_radius(scene.radius_m, scene.target_radius_m)
                                                : scene.radius_m;
    add_report(result, t.particle_material().name(),
               scene.target_is_sphere ? t.particle_material().name() : t.wall_material().name(), scene.sim.contact,
               scene.particle, scene.target_is_sphere ? scene.particle : scene.wall, scene.pair, r_eff,
               t.contact().tabor_separation_m());
  } else if (spec.has_pulloff()) {
    TimeStepPlan plan;
    const auto scene = to_pulloff_scene(spec, &plan);
    const auto& t = spec.pulloff();
    const auto o = dem::run_pulloff(scene, control);
    auto* r = result.mutable_pulloff();
    r->set_max_tensile_force_n(o.max_tensile_force_n);
    r->set_detachment_overlap_m(o.detachment_overlap_m);
    r->set_force_at_first_touch_n(o.force_at_first_touch_n);
    r->set_theory_pulloff_force_n(o.theory_pulloff_force_n);
    r->set_theory_detachment_overlap_m(o.theory_detachment_overlap_m);
    for (const auto& [overlap, force] : o.curve) {
      auto* p = r->add_curve();
      p->set_overlap_m(overlap);
      p->set_force_n(force);
    }
    fill_stats(*result.mutable_stats(), o.stats, o.wall_time_s, plan, t.numerics().youngs_modulus_scale(),
               t.numerics().threads(), o.time_breakdown);
    const double r_eff = scene.target_is_sphere ? 0.5 * scene.radius_m : scene.radius_m;
    add_report(result, t.particle_material().name(),
               scene.target_is_sphere ? t.particle_material().name() : t.wall_material().name(), scene.sim.contact,
               scene.particle, scene.target_is_sphere ? scene.particle : scene.wall, scene.pair, r_eff,
               t.contact().tabor_separation_m());
  } else {
    throw SpecError("kind", "job spec names no job kind");
  }
  return result;
}

}  // namespace snowpile::jobs
