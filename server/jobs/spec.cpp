#include "server/jobs/spec.h"

#include <google/protobuf/util/json_util.h>

#include <cmath>
#include <limits>
#include <sstream>

#include "server/dem/contact/effective.h"
#include "server/dem/contact/hertz_normal.h"
#include "server/dem/timestep.h"
#include "server/jobs/ranges.h"

namespace snowpile::jobs {

namespace {

// Defaults of the thesis (tables 3.1-3.4 and 4.1) and of the impact/pull-off tests.
constexpr double kDefaultRadiusM = 300e-6;
constexpr double kIceIceAdhesion = 0.218;  // J/m^2, section 3.3 (Eidevag et al. 2020)
constexpr double kIceWallAdhesion = 0.117;
constexpr double kSlidingFriction = 0.1;
constexpr double kRollingFriction = 0.1;
constexpr double kFreeFall30mmSpeed = 0.767;  // sqrt(2 g 0.03 m): the thesis's 30 mm fall

std::string fmt(double v) {
  std::ostringstream s;
  s.precision(6);
  s << v;
  return s.str();
}

}  // namespace

void check_range(const std::string& path, double value, const Range& r) {
  const bool ok = std::isfinite(value) && (r.lo_open ? value > r.lo : value >= r.lo) &&
                  (r.hi_open ? value < r.hi : value <= r.hi);
  if (ok) return;
  std::string text = path + " = " + fmt(value) + " is out of range: allowed " + (r.lo_open ? "(" : "[") +
                     fmt(r.lo) + ", " + fmt(r.hi) + (r.hi_open ? ")" : "]");
  if (r.unit[0]) text += std::string(" ") + r.unit;
  throw SpecError(path, text);
}

namespace {

// Thesis table 3.1 (radii) and table 3.4 (creation rates, 50,000 /s in all).
struct ThesisType {
  double radius_m, rate_per_s;
};
constexpr ThesisType kThesisTypes[] = {
    {225e-6, 11836.0}, {300e-6, 11015.0}, {350e-6, 9952.0}, {367e-6, 9343.0}, {415e-6, 7854.0}};

v1::Material with_defaults(const v1::Material& in, const v1::Material& fallback) {
  v1::Material m = fallback;
  if (!in.name().empty()) m.set_name(in.name());
  if (in.has_youngs_modulus_pa()) m.set_youngs_modulus_pa(in.youngs_modulus_pa());
  if (in.has_poisson_ratio()) m.set_poisson_ratio(in.poisson_ratio());
  if (in.has_density_kg_m3()) m.set_density_kg_m3(in.density_kg_m3());
  return m;
}

void default_contact(v1::ContactModel& c, bool restitution_given) {
  if (c.adhesion() == v1::ADHESION_MODEL_UNSPECIFIED) c.set_adhesion(v1::ADHESION_JKR);
  if (c.jkr_detachment() == v1::JKR_DETACHMENT_UNSPECIFIED) c.set_jkr_detachment(v1::JKR_DETACH_END_POINT);
  if (c.friction_cap() == v1::FRICTION_CAP_UNSPECIFIED) c.set_friction_cap(v1::FRICTION_CAP_REPULSIVE_PART);
  if (c.tangential_slip() == v1::TANGENTIAL_SLIP_UNSPECIFIED) c.set_tangential_slip(v1::SLIP_SPRING);
  if (c.rolling() == v1::ROLLING_MODEL_UNSPECIFIED) c.set_rolling(v1::ROLLING_CDT);
  if (c.restitution() == v1::RESTITUTION_MODEL_UNSPECIFIED) {
    c.set_restitution(restitution_given ? v1::RESTITUTION_CONSTANT : v1::RESTITUTION_HIGA);
  }
  if (c.integrator() == v1::INTEGRATOR_UNSPECIFIED) c.set_integrator(v1::INTEGRATOR_SYNCHRONIZED_VERLET);
  if (!c.has_epsd_damping_ratio()) c.set_epsd_damping_ratio(0.3);
  if (!c.has_tabor_separation_m()) c.set_tabor_separation_m(0.4e-9);
  if (!c.has_sds_rolling_stiffness_n_m()) c.set_sds_rolling_stiffness_n_m(0.0);
  if (!c.has_sds_rolling_damping_n_s_m()) c.set_sds_rolling_damping_n_s_m(0.0);
}

void default_numerics(v1::Numerics& n) {
  if (!n.has_time_step_fraction()) n.set_time_step_fraction(0.2);  // section 2.4.3
  if (!n.has_min_steps_per_contact()) n.set_min_steps_per_contact(10.0);
  if (!n.has_youngs_modulus_scale()) n.set_youngs_modulus_scale(1.0);
  if (!n.has_max_overlap_ratio()) n.set_max_overlap_ratio(0.05);
  if (!n.has_threads()) n.set_threads(1);
  if (!n.has_rescale_rolling_friction()) n.set_rescale_rolling_friction(false);
  if (!n.has_rescale_sliding_friction()) n.set_rescale_sliding_friction(false);
  if (!n.has_adaptive_time_step_fraction()) n.set_adaptive_time_step_fraction(0.0);
  if (!n.has_adaptive_coordination()) n.set_adaptive_coordination(4.0);
  if (!n.has_reorder_interval_builds()) n.set_reorder_interval_builds(20);
  if (!n.has_drag_refresh_steps()) n.set_drag_refresh_steps(16);
}

void check_material(const std::string& path, const v1::Material& m) {
  check_range(path + ".youngs_modulus_pa", m.youngs_modulus_pa(), kYoungs);
  check_range(path + ".poisson_ratio", m.poisson_ratio(), kPoisson);
  check_range(path + ".density_kg_m3", m.density_kg_m3(), kDensity);
}

void check_contact(const std::string& path, const v1::ContactModel& c) {
  check_range(path + ".epsd_damping_ratio", c.epsd_damping_ratio(), kDampingRatio);
  check_range(path + ".tabor_separation_m", c.tabor_separation_m(), kSeparation);
  // The SDS spring must exist when SDS rolls; otherwise 0 (unused) is fine.
  const bool sds = c.rolling() == v1::ROLLING_SDS;
  check_range(path + ".sds_rolling_stiffness_n_m", c.sds_rolling_stiffness_n_m(),
        {0.0, 1e9, sds, false, sds ? "N/m (needed by rolling = ROLLING_SDS)" : "N/m"});
  check_range(path + ".sds_rolling_damping_n_s_m", c.sds_rolling_damping_n_s_m(), {0.0, 1e3, false, false, "N s/m"});
}

void check_numerics(const std::string& path, const v1::Numerics& n) {
  check_range(path + ".time_step_fraction", n.time_step_fraction(), kStepFraction);
  check_range(path + ".min_steps_per_contact", n.min_steps_per_contact(), kStepsPerContact);
  check_range(path + ".youngs_modulus_scale", n.youngs_modulus_scale(), kModulusScale);
  check_range(path + ".max_overlap_ratio", n.max_overlap_ratio(), kOverlapRatio);
  check_range(path + ".threads", n.threads(), kThreads);
  check_range(path + ".adaptive_time_step_fraction", n.adaptive_time_step_fraction(), {0.0, 1.0, false, false, "of the Rayleigh step"});
  check_range(path + ".adaptive_coordination", n.adaptive_coordination(), {0.0, 12.0, true, false, "contacts per particle"});
  check_range(path + ".reorder_interval_builds", n.reorder_interval_builds(), {0.0, 1e6, false, false, "neighbor-list builds (0: never)"});
  check_range(path + ".drag_refresh_steps", n.drag_refresh_steps(), {1.0, 1000.0, false, false, "steps (1: every step)"});
  if (n.adaptive_time_step_fraction() > 0.0 && n.adaptive_time_step_fraction() < n.time_step_fraction()) {
    throw SpecError(path + ".adaptive_time_step_fraction",
                    path + ".adaptive_time_step_fraction = " + fmt(n.adaptive_time_step_fraction()) +
                        " is below time_step_fraction = " + fmt(n.time_step_fraction()) + ": allowed 0 (off) or [" +
                        fmt(n.time_step_fraction()) + ", 1]");
  }
}

dem::MaterialProps to_material(const v1::Material& m, double modulus_scale) {
  return {m.name(), m.youngs_modulus_pa() * modulus_scale, m.poisson_ratio(), m.density_kg_m3()};
}

dem::contact::ContactOptions to_options(const v1::ContactModel& c) {
  using namespace dem::contact;
  ContactOptions o;
  switch (c.adhesion()) {
    case v1::ADHESION_NONE: o.adhesion = AdhesionKind::kNone; break;
    case v1::ADHESION_DMT: o.adhesion = AdhesionKind::kDmt; break;
    default: o.adhesion = AdhesionKind::kJkr; break;
  }
  o.jkr_detach = c.jkr_detachment() == v1::JKR_DETACH_MAX_TENSION ? JkrDetachRule::kMaxTension
                                                                  : JkrDetachRule::kEndPoint;
  switch (c.friction_cap()) {
    case v1::FRICTION_CAP_NET_FORCE: o.friction_cap = FrictionCapKind::kNetForce; break;
    case v1::FRICTION_CAP_SHIFTED_PULLOFF: o.friction_cap = FrictionCapKind::kShiftedPulloff; break;
    default: o.friction_cap = FrictionCapKind::kRepulsivePart; break;
  }
  o.tangential_slip =
      c.tangential_slip() == v1::SLIP_TOTAL_FORCE ? TangentialSlipKind::kTotalForce : TangentialSlipKind::kSpring;
  switch (c.rolling()) {
    case v1::ROLLING_NONE: o.rolling = RollingKind::kNone; break;
    case v1::ROLLING_CDT_ADHESIVE: o.rolling = RollingKind::kCdtAdhesive; break;
    case v1::ROLLING_EPSD: o.rolling = RollingKind::kEpsd; break;
    case v1::ROLLING_SDS: o.rolling = RollingKind::kSds; break;
    default: o.rolling = RollingKind::kCdt; break;
  }
  o.restitution = c.restitution() == v1::RESTITUTION_CONSTANT ? RestitutionKind::kConstant : RestitutionKind::kHiga;
  o.epsd_damping_ratio = c.epsd_damping_ratio();
  o.sds_rolling_stiffness_n_m = c.sds_rolling_stiffness_n_m();
  o.sds_rolling_damping_n_s_m = c.sds_rolling_damping_n_s_m();
  return o;
}

// Reduced stiffness (section 3.5.1): Γ* = Γ s^(2/5) (eq. 3.4).
double scaled_adhesion(double work_of_adhesion, double modulus_scale) {
  return work_of_adhesion * std::pow(modulus_scale, 0.4);
}

// The step: a fraction of the Rayleigh step of the smallest sphere (eq. 2.26),
// refused when it leaves fewer than `min_steps_per_contact` steps in the
// shortest Hertz contact expected.
struct ContactCase {
  double m_eff_kg, r_eff_m, e_eff_pa;
};

TimeStepPlan plan_time_step(const std::string& numerics_path, const v1::Numerics& n, double r_min_m,
                            const dem::MaterialProps& particle, double speed_m_s,
                            const std::vector<ContactCase>& cases) {
  TimeStepPlan plan;
  plan.rayleigh_time_step_s =
      dem::rayleigh_time_step_s(r_min_m, particle.density_kg_m3, particle.youngs_modulus_pa, particle.poisson_ratio);
  plan.time_step_s = n.time_step_fraction() * plan.rayleigh_time_step_s;
  plan.largest_expected_speed_m_s = speed_m_s;
  plan.hertz_contact_time_s = std::numeric_limits<double>::infinity();
  for (const auto& c : cases) {
    plan.hertz_contact_time_s = std::min(
        plan.hertz_contact_time_s, dem::contact::HertzNormal::contact_time_s(c.m_eff_kg, c.r_eff_m, c.e_eff_pa,
                                                                             std::max(speed_m_s, 1e-6)));
  }
  plan.large_time_step_s = std::max(plan.time_step_s, n.adaptive_time_step_fraction() * plan.rayleigh_time_step_s);
  const std::pair<const char*, double> used[] = {{".time_step_fraction", n.time_step_fraction()},
                                                 {".adaptive_time_step_fraction", n.adaptive_time_step_fraction()}};
  for (const auto& [field, fraction] : used) {
    const double steps = plan.hertz_contact_time_s / (fraction * plan.rayleigh_time_step_s);
    if (fraction <= 0.0 || steps >= n.min_steps_per_contact()) continue;
    const double fraction_max = plan.hertz_contact_time_s / n.min_steps_per_contact() / plan.rayleigh_time_step_s;
    throw SpecError(numerics_path + field,
                    numerics_path + field + " = " + fmt(fraction) + " gives a step of " +
                        fmt(fraction * plan.rayleigh_time_step_s) + " s, only " + fmt(steps) +
                        " steps in a Hertz contact of " + fmt(plan.hertz_contact_time_s) +
                        " s at the largest expected speed " + fmt(speed_m_s) + " m/s (at least " +
                        fmt(n.min_steps_per_contact()) + " needed): allowed (0, " + fmt(fraction_max) + "]");
  }
  return plan;
}

double sphere_mass(double r_m, double density) { return density * 4.0 / 3.0 * dem::kPi * r_m * r_m * r_m; }

dem::SimulationConfig base_sim_config(const v1::ContactModel& contact, const v1::Numerics& n, double dt) {
  dem::SimulationConfig sim;
  sim.time_step_s = dt;
  sim.contact = to_options(contact);
  sim.synchronized_verlet = contact.integrator() != v1::INTEGRATOR_VELOCITY_VERLET;
  sim.max_overlap_ratio = n.max_overlap_ratio();
  sim.threads = static_cast<int>(n.threads());
  sim.drag_refresh_steps = n.drag_refresh_steps();
  return sim;
}

}  // namespace

v1::Material ice_material() {
  v1::Material m;
  m.set_name("ice");
  m.set_youngs_modulus_pa(9.7e9);  // table 3.2
  m.set_poisson_ratio(0.31);
  m.set_density_kg_m3(920.0);
  return m;
}

v1::Material asa_material() {
  v1::Material m;
  m.set_name("asa");
  m.set_youngs_modulus_pa(2.0e9);  // table 3.3
  m.set_poisson_ratio(0.35);
  m.set_density_kg_m3(1070.0);  // not in table 3.3; a wall's mass never enters
  return m;
}

namespace {
void repose_defaults(v1::ReposeScene& t);
}  // namespace

v1::JobSpec parse_spec_json(const std::string& json) {
  v1::JobSpec spec;
  google::protobuf::util::JsonParseOptions options;
  options.ignore_unknown_fields = false;
  const auto status = google::protobuf::util::JsonStringToMessage(json, &spec, options);
  if (!status.ok()) {
    const std::string msg(status.message());
    // protobuf says "<field>: Cannot find field." for an unknown field.
    const auto colon = msg.find(':');
    throw SpecError(colon == std::string::npos ? "" : msg.substr(0, colon), "invalid job spec: " + msg);
  }
  return spec;
}

void apply_defaults(v1::JobSpec& spec) {
  if (!spec.has_seed()) spec.set_seed(1);
  if (spec.kind_case() == v1::JobSpec::KIND_NOT_SET) {
    throw SpecError("kind", "job spec names no job kind: set one of impact, pulloff, repose");
  }
  if (spec.has_repose()) repose_defaults(*spec.mutable_repose());
  if (spec.has_impact()) {
    auto& t = *spec.mutable_impact();
    if (!t.has_radius_m()) t.set_radius_m(kDefaultRadiusM);
    if (t.shape() == v1::PARTICLE_SHAPE_UNSPECIFIED) t.set_shape(v1::SHAPE_SPHERE);
    if (t.target() == v1::IMPACT_TARGET_UNSPECIFIED) t.set_target(v1::TARGET_WALL);
    if (!t.has_target_radius_m()) t.set_target_radius_m(t.radius_m());
    if (!t.has_normal_speed_m_s()) t.set_normal_speed_m_s(kFreeFall30mmSpeed);
    if (!t.has_tangential_speed_m_s()) t.set_tangential_speed_m_s(0.0);
    if (!t.has_angular_speed_rad_s()) t.set_angular_speed_rad_s(0.0);
    if (!t.has_work_of_adhesion_j_m2()) {
      t.set_work_of_adhesion_j_m2(t.target() == v1::TARGET_SPHERE ? kIceIceAdhesion : kIceWallAdhesion);
    }
    if (!t.has_sliding_friction()) t.set_sliding_friction(kSlidingFriction);
    if (!t.has_rolling_friction()) t.set_rolling_friction(kRollingFriction);
    *t.mutable_particle_material() = with_defaults(t.particle_material(), ice_material());
    *t.mutable_wall_material() = with_defaults(t.wall_material(), asa_material());
    default_contact(*t.mutable_contact(), t.has_restitution());
    if (t.contact().restitution() == v1::RESTITUTION_CONSTANT && !t.has_restitution()) t.set_restitution(1.0);
    default_numerics(*t.mutable_numerics());
    if (!t.has_gravity_m_s2()) t.set_gravity_m_s2(0.0);
  }
  if (spec.has_pulloff()) {
    auto& t = *spec.mutable_pulloff();
    if (!t.has_radius_m()) t.set_radius_m(kDefaultRadiusM);
    if (t.target() == v1::IMPACT_TARGET_UNSPECIFIED) t.set_target(v1::TARGET_SPHERE);
    if (!t.has_pull_speed_m_s()) t.set_pull_speed_m_s(1e-4);
    if (!t.has_work_of_adhesion_j_m2()) {
      t.set_work_of_adhesion_j_m2(t.target() == v1::TARGET_SPHERE ? kIceIceAdhesion : kIceWallAdhesion);
    }
    // No damping unless asked: the loop is then the elastic JKR curve of fig. 2.4.
    if (!t.has_restitution()) t.set_restitution(1.0);
    *t.mutable_particle_material() = with_defaults(t.particle_material(), ice_material());
    *t.mutable_wall_material() = with_defaults(t.wall_material(), asa_material());
    default_contact(*t.mutable_contact(), true);
    default_numerics(*t.mutable_numerics());
    if (!t.has_curve_points()) t.set_curve_points(400);
    // The preload defaults to the pull-off force, which needs E*, Γ and R*.
    if (!t.has_preload_n()) {
      const double s = t.numerics().youngs_modulus_scale();
      const double r_eff = t.target() == v1::TARGET_SPHERE ? 0.5 * t.radius_m() : t.radius_m();
      const double adhesion = scaled_adhesion(t.work_of_adhesion_j_m2(), s);
      const double factor = t.contact().adhesion() == v1::ADHESION_DMT ? 2.0 : 1.5;
      const double f_c = factor * dem::kPi * adhesion * r_eff;
      t.set_preload_n(f_c > 0.0 ? f_c : 1e-4);
    }
  }
}

namespace {

v1::Interaction* find_interaction(v1::ReposeScene& scene, const std::string& a, const std::string& b) {
  for (auto& i : *scene.mutable_interactions()) {
    if ((i.material_a() == a && i.material_b() == b) || (i.material_a() == b && i.material_b() == a)) return &i;
  }
  return nullptr;
}

void default_interaction(v1::Interaction& i, double adhesion) {
  if (!i.has_work_of_adhesion_j_m2()) i.set_work_of_adhesion_j_m2(adhesion);
  if (!i.has_sliding_friction()) i.set_sliding_friction(kSlidingFriction);
  if (!i.has_rolling_friction()) i.set_rolling_friction(kRollingFriction);
}

void repose_defaults(v1::ReposeScene& t) {
  if (!t.has_fall_height_m()) t.set_fall_height_m(0.03);  // section 3.3.1
  if (!t.has_platform_diameter_m()) t.set_platform_diameter_m(0.025);
  if (!t.has_platform_thickness_m()) t.set_platform_thickness_m(0.005);
  if (!t.has_hopper_side_m()) t.set_hopper_side_m(0.025);
  if (t.particle_types_size() == 0) {
    for (const auto& type : kThesisTypes) {
      auto* p = t.add_particle_types();
      p->set_radius_m(type.radius_m);
      p->set_creation_rate_per_s(type.rate_per_s);
    }
  }
  for (auto& p : *t.mutable_particle_types()) {
    if (!p.has_radius_m()) p.set_radius_m(kDefaultRadiusM);
    if (!p.has_creation_rate_per_s()) p.set_creation_rate_per_s(10000.0);
    if (p.shape() == v1::PARTICLE_SHAPE_UNSPECIFIED) p.set_shape(v1::SHAPE_SPHERE);
  }
  *t.mutable_particle_material() = with_defaults(t.particle_material(), ice_material());
  *t.mutable_wall_material() = with_defaults(t.wall_material(), asa_material());
  const std::string ice = t.particle_material().name(), wall = t.wall_material().name();
  // An entry that names no materials is, by position, particle-particle (0) or
  // particle-wall (1): `--set repose.interactions[0].work_of_adhesion_j_m2=0.3`.
  for (int i = 0; i < std::min(2, t.interactions_size()); ++i) {
    auto& in = *t.mutable_interactions(i);
    if (in.material_a().empty() && in.material_b().empty()) {
      in.set_material_a(ice);
      in.set_material_b(i == 0 ? ice : wall);
    }
  }
  v1::Interaction* pp = find_interaction(t, ice, ice);
  if (!pp) {
    pp = t.add_interactions();
    pp->set_material_a(ice);
    pp->set_material_b(ice);
  }
  default_interaction(*pp, kIceIceAdhesion);
  v1::Interaction* pw = find_interaction(t, ice, wall);
  if (!pw) {
    pw = t.add_interactions();
    pw->set_material_a(ice);
    pw->set_material_b(wall);
  }
  default_interaction(*pw, kIceWallAdhesion);
  bool constant = false;
  for (const auto& i : t.interactions()) constant = constant || i.has_restitution();
  default_contact(*t.mutable_contact(), constant);
  if (t.contact().restitution() == v1::RESTITUTION_CONSTANT) {
    for (auto& i : *t.mutable_interactions()) {
      if (!i.has_restitution()) i.set_restitution(1.0);
    }
  }
  default_numerics(*t.mutable_numerics());
  if (!t.has_drag()) t.set_drag(true);
  auto& f = *t.mutable_freezing();
  if (!f.has_enabled()) f.set_enabled(true);  // the thesis ran with EDEM's dynamic domain
  if (!f.has_check_interval_s()) f.set_check_interval_s(0.01);
  if (!f.has_checks()) f.set_checks(3);
  if (!f.has_displacement_fraction()) f.set_displacement_fraction(0.01);
  if (!f.has_domain_half_width_m()) f.set_domain_half_width_m(0.0);
  if (!f.has_domain_floor_m()) f.set_domain_floor_m(0.0);
  auto& stop = *t.mutable_stop();
  if (!stop.has_max_time_s()) stop.set_max_time_s(1.5);
  if (!stop.has_mass_window_s()) stop.set_mass_window_s(0.1);
  if (!stop.has_mass_change_fraction()) stop.set_mass_change_fraction(0.02);
  if (!stop.has_settle_time_s()) stop.set_settle_time_s(0.1);
  if (!stop.has_settle_speed_m_s()) stop.set_settle_speed_m_s(1e-3);
  if (!stop.has_stop_at_hopper()) stop.set_stop_at_hopper(false);  // a shortcut: it can move a column's angle
  auto& m = *t.mutable_measurement();
  if (!m.has_sectors()) m.set_sectors(8);
  if (!m.has_inner_fraction()) m.set_inner_fraction(0.2);
  if (!m.has_outer_fraction()) m.set_outer_fraction(0.9);
  if (!m.has_bin_width_m()) m.set_bin_width_m(0.0);
  if (!m.has_density_cube_m()) m.set_density_cube_m(0.005);
  if (!m.has_resting_speed_m_s()) m.set_resting_speed_m_s(0.05);
  if (m.method() == v1::FLANK_METHOD_UNSPECIFIED) m.set_method(v1::FLANK_HEIGHT_BINS);
  if (!m.has_low_fraction()) m.set_low_fraction(0.2);
  if (!m.has_high_fraction()) m.set_high_fraction(0.8);
  if (!t.has_frame_interval_s()) t.set_frame_interval_s(0.0);
  if (!t.has_platform_grain_radius_m()) t.set_platform_grain_radius_m(0.0);
}

void validate_repose(const v1::ReposeScene& t) {
  const std::string p = "repose";
  check_range(p + ".fall_height_m", t.fall_height_m(), kFallHeight);
  check_range(p + ".platform_diameter_m", t.platform_diameter_m(), kPlatformDiameter);
  check_range(p + ".platform_thickness_m", t.platform_thickness_m(), kPlatformDiameter);
  check_range(p + ".hopper_side_m", t.hopper_side_m(), kPlatformDiameter);
  double r_max = 0.0, rate = 0.0;
  for (int i = 0; i < t.particle_types_size(); ++i) {
    const std::string q = p + ".particle_types[" + std::to_string(i) + "]";
    check_range(q + ".radius_m", t.particle_types(i).radius_m(), kRadius);
    check_range(q + ".creation_rate_per_s", t.particle_types(i).creation_rate_per_s(), kRate);
    r_max = std::max(r_max, t.particle_types(i).radius_m());
    rate += t.particle_types(i).creation_rate_per_s();
  }
  if (rate <= 0.0) throw SpecError(p + ".particle_types", "repose.particle_types: the total creation rate is 0");
  if (2.0 * r_max >= t.hopper_side_m()) {
    throw SpecError(p + ".hopper_side_m", "repose.hopper_side_m = " + fmt(t.hopper_side_m()) +
                                              " m is too small for particles of radius " + fmt(r_max) +
                                              " m: allowed (" + fmt(2.0 * r_max) + ", 0.5] m");
  }
  if (t.platform_diameter_m() <= 2.0 * r_max) {
    throw SpecError(p + ".platform_diameter_m", "repose.platform_diameter_m = " + fmt(t.platform_diameter_m()) +
                                                    " m is not larger than the largest particle (diameter " +
                                                    fmt(2.0 * r_max) + " m)");
  }
  if (t.fall_height_m() <= 2.0 * r_max) {
    throw SpecError(p + ".fall_height_m", "repose.fall_height_m = " + fmt(t.fall_height_m()) +
                                              " m: allowed (" + fmt(2.0 * r_max) + ", 1] m (above the largest particle)");
  }
  check_material(p + ".particle_material", t.particle_material());
  check_material(p + ".wall_material", t.wall_material());
  for (int i = 0; i < t.interactions_size(); ++i) {
    const auto& in = t.interactions(i);
    const std::string q = p + ".interactions[" + std::to_string(i) + "]";
    const auto known = [&](const std::string& name) {
      return name == t.particle_material().name() || name == t.wall_material().name();
    };
    if (!known(in.material_a())) throw SpecError(q + ".material_a", q + ".material_a = '" + in.material_a() + "' names no material of the scene");
    if (!known(in.material_b())) throw SpecError(q + ".material_b", q + ".material_b = '" + in.material_b() + "' names no material of the scene");
    check_range(q + ".work_of_adhesion_j_m2", in.work_of_adhesion_j_m2(), kAdhesion);
    check_range(q + ".sliding_friction", in.sliding_friction(), kFriction);
    check_range(q + ".rolling_friction", in.rolling_friction(), kFriction);
    if (in.has_restitution()) check_range(q + ".restitution", in.restitution(), kRestitution);
  }
  check_contact(p + ".contact", t.contact());
  check_numerics(p + ".numerics", t.numerics());
  check_range(p + ".freezing.check_interval_s", t.freezing().check_interval_s(), kCheckInterval);
  check_range(p + ".freezing.checks", t.freezing().checks(), kChecks);
  check_range(p + ".freezing.displacement_fraction", t.freezing().displacement_fraction(), kFraction);
  check_range(p + ".freezing.domain_half_width_m", t.freezing().domain_half_width_m(), kDomainHalfWidth);
  check_range(p + ".freezing.domain_floor_m", t.freezing().domain_floor_m(), kDomainFloor);
  if (t.freezing().domain_half_width_m() > 0.0 && !t.freezing().enabled()) {
    throw SpecError(p + ".freezing.domain_half_width_m",
                    "repose.freezing.domain_half_width_m = " + fmt(t.freezing().domain_half_width_m()) +
                        " m sets a dynamic domain, but repose.freezing.enabled is false: enable freezing or set 0");
  }
  if (t.freezing().domain_floor_m() != 0.0 && t.freezing().domain_half_width_m() == 0.0) {
    throw SpecError(p + ".freezing.domain_floor_m", "repose.freezing.domain_floor_m = " + fmt(t.freezing().domain_floor_m()) +
                                                        " m is the floor of no box: set repose.freezing.domain_half_width_m too");
  }
  check_range(p + ".stop.max_time_s", t.stop().max_time_s(), kReposeMaxTime);
  check_range(p + ".stop.mass_window_s", t.stop().mass_window_s(), kWindow);
  check_range(p + ".stop.mass_change_fraction", t.stop().mass_change_fraction(), kFraction);
  check_range(p + ".stop.settle_time_s", t.stop().settle_time_s(), kSettle);
  check_range(p + ".stop.settle_speed_m_s", t.stop().settle_speed_m_s(), kRestingSpeed);
  check_range(p + ".measurement.sectors", t.measurement().sectors(), kSectors);
  check_range(p + ".measurement.inner_fraction", t.measurement().inner_fraction(), kStartFraction);
  check_range(p + ".measurement.outer_fraction", t.measurement().outer_fraction(), kFraction);
  if (t.measurement().inner_fraction() >= t.measurement().outer_fraction()) {
    throw SpecError(p + ".measurement.inner_fraction", "repose.measurement.inner_fraction must be below outer_fraction");
  }
  check_range(p + ".measurement.low_fraction", t.measurement().low_fraction(), kStartFraction);
  check_range(p + ".measurement.high_fraction", t.measurement().high_fraction(), kFraction);
  if (t.measurement().low_fraction() >= t.measurement().high_fraction()) {
    throw SpecError(p + ".measurement.low_fraction", "repose.measurement.low_fraction must be below high_fraction");
  }
  check_range(p + ".measurement.bin_width_m", t.measurement().bin_width_m(), kBinWidth);
  check_range(p + ".measurement.density_cube_m", t.measurement().density_cube_m(), kCube);
  check_range(p + ".measurement.resting_speed_m_s", t.measurement().resting_speed_m_s(), kRestingSpeed);
  check_range(p + ".frame_interval_s", t.frame_interval_s(), kFrameInterval);
  check_range(p + ".platform_grain_radius_m", t.platform_grain_radius_m(), kPlatformGrainRadius);
  if (t.platform_grain_radius_m() > 0.0 &&
      (t.platform_grain_radius_m() < 1e-6 || 4.0 * t.platform_grain_radius_m() > t.platform_diameter_m())) {
    throw SpecError(p + ".platform_grain_radius_m",
                    "repose.platform_grain_radius_m = " + fmt(t.platform_grain_radius_m()) + " m: allowed 0 or [1e-06, " +
                        fmt(0.25 * t.platform_diameter_m()) + "] m (a quarter of the platform diameter)");
  }
}

}  // namespace

// The step count a run may take: its max time over the step.
void check_steps(const std::string& kind, const std::string& max_time_path, double max_time_s,
                 const TimeStepPlan& plan) {
  const double steps = max_time_s / plan.time_step_s;
  if (steps > kMaxSteps) {
    throw LimitError(max_time_path, max_time_path + " = " + fmt(max_time_s) + " needs " + fmt(steps) +
                                        " steps of " + fmt(plan.time_step_s) + " s: allowed [1, " + fmt(kMaxSteps) +
                                        "] steps; shorten the run or raise " + kind +
                                        ".numerics.time_step_fraction or youngs_modulus_scale");
  }
}

void validate(const v1::JobSpec& spec) {
  if (spec.has_repose()) {
    validate_repose(spec.repose());
    TimeStepPlan plan;
    to_repose_scene(spec, &plan);  // the time-step check
    const auto& t = spec.repose();
    double rate = 0.0;
    for (const auto& type : t.particle_types()) rate += type.creation_rate_per_s();
    const double created = rate * t.stop().max_time_s();
    if (created > kMaxParticlesCreated) {
      throw LimitError("repose.stop.max_time_s", "repose.stop.max_time_s = " + fmt(t.stop().max_time_s()) + " at " +
                                                     fmt(rate) + " particles/s creates up to " + fmt(created) +
                                                     " particles: allowed [0, " + fmt(kMaxParticlesCreated) + "]");
    }
    check_steps("repose", "repose.stop.max_time_s", t.stop().max_time_s(), plan);
    if (t.frame_interval_s() > 0.0 && t.stop().max_time_s() / t.frame_interval_s() > kMaxFrames) {
      throw LimitError("repose.frame_interval_s", "repose.frame_interval_s = " + fmt(t.frame_interval_s()) +
                                                      " writes up to " + fmt(t.stop().max_time_s() / t.frame_interval_s()) +
                                                      " frames: allowed [0, " + fmt(kMaxFrames) + "]");
    }
    return;
  }
  if (spec.has_impact()) {
    const auto& t = spec.impact();
    const std::string p = "impact";
    check_range(p + ".radius_m", t.radius_m(), kRadius);
    check_range(p + ".target_radius_m", t.target_radius_m(), kRadius);
    check_range(p + ".normal_speed_m_s", t.normal_speed_m_s(), kSpeed);
    check_range(p + ".tangential_speed_m_s", t.tangential_speed_m_s(), kSignedSpeed);
    check_range(p + ".angular_speed_rad_s", t.angular_speed_rad_s(), kAngularSpeed);
    check_range(p + ".work_of_adhesion_j_m2", t.work_of_adhesion_j_m2(), kAdhesion);
    if (t.has_restitution()) check_range(p + ".restitution", t.restitution(), kRestitution);
    check_range(p + ".sliding_friction", t.sliding_friction(), kFriction);
    check_range(p + ".rolling_friction", t.rolling_friction(), kFriction);
    check_material(p + ".particle_material", t.particle_material());
    check_material(p + ".wall_material", t.wall_material());
    check_contact(p + ".contact", t.contact());
    check_numerics(p + ".numerics", t.numerics());
    check_range(p + ".gravity_m_s2", t.gravity_m_s2(), kGravity);
    if (t.has_max_time_s()) check_range(p + ".max_time_s", t.max_time_s(), kMaxTime);
    if (t.shape() == v1::SHAPE_CLUMP3 && t.target() == v1::TARGET_SPHERE) {
      throw SpecError(p + ".shape", "impact.shape = SHAPE_CLUMP3 is supported against TARGET_WALL only");
    }
    TimeStepPlan plan;
    const auto scene = to_impact_scene(spec, &plan);  // the time-step check
    check_steps("impact", "impact.max_time_s", scene.max_time_s, plan);
  } else if (spec.has_pulloff()) {
    const auto& t = spec.pulloff();
    const std::string p = "pulloff";
    check_range(p + ".radius_m", t.radius_m(), kRadius);
    check_range(p + ".preload_n", t.preload_n(), kPreload);
    check_range(p + ".pull_speed_m_s", t.pull_speed_m_s(), kPullSpeed);
    check_range(p + ".work_of_adhesion_j_m2", t.work_of_adhesion_j_m2(), kAdhesion);
    check_range(p + ".restitution", t.restitution(), kRestitution);
    check_material(p + ".particle_material", t.particle_material());
    check_material(p + ".wall_material", t.wall_material());
    check_contact(p + ".contact", t.contact());
    check_numerics(p + ".numerics", t.numerics());
    check_range(p + ".curve_points", t.curve_points(), kCurvePoints);
    if (t.contact().adhesion() == v1::ADHESION_NONE || t.work_of_adhesion_j_m2() <= 0.0) {
      throw SpecError(p + ".work_of_adhesion_j_m2",
                      "a pull-off test needs adhesion: pulloff.work_of_adhesion_j_m2 must be > 0 and "
                      "pulloff.contact.adhesion JKR or DMT");
    }
    to_pulloff_scene(spec);
  } else {
    throw SpecError("kind", "job spec names no job kind: set one of impact, pulloff, repose");
  }
}

v1::JobSpec canonicalize(const v1::JobSpec& spec) {
  v1::JobSpec out = spec;
  apply_defaults(out);
  validate(out);
  return out;
}

std::string to_json(const google::protobuf::Message& message, bool pretty) {
  std::string out;
  google::protobuf::util::JsonPrintOptions options;
  options.preserve_proto_field_names = true;
  options.add_whitespace = pretty;
  (void)google::protobuf::util::MessageToJsonString(message, &out, options);
  return out;
}

dem::ImpactScene to_impact_scene(const v1::JobSpec& spec, TimeStepPlan* plan_out) {
  const auto& t = spec.impact();
  const double s = t.numerics().youngs_modulus_scale();
  dem::ImpactScene scene;
  scene.radius_m = t.radius_m();
  scene.clump = t.shape() == v1::SHAPE_CLUMP3;
  scene.target_is_sphere = t.target() == v1::TARGET_SPHERE;
  scene.target_radius_m = t.target_radius_m();
  scene.normal_speed_m_s = t.normal_speed_m_s();
  scene.tangential_speed_m_s = t.tangential_speed_m_s();
  scene.angular_speed_rad_s = t.angular_speed_rad_s();
  scene.particle = to_material(t.particle_material(), s);
  scene.wall = to_material(t.wall_material(), s);
  scene.pair.work_of_adhesion_j_m2 = scaled_adhesion(t.work_of_adhesion_j_m2(), s);
  scene.pair.sliding_friction = t.sliding_friction();
  scene.pair.rolling_friction = t.rolling_friction();
  scene.pair.restitution = t.has_restitution() ? t.restitution() : 1.0;

  const auto& target = scene.target_is_sphere ? scene.particle : scene.wall;
  const double e_eff = dem::contact::effective_youngs_modulus(
      scene.particle.youngs_modulus_pa, scene.particle.poisson_ratio, target.youngs_modulus_pa, target.poisson_ratio);
  const double r_member = scene.clump ? dem::three_sphere_clump(scene.radius_m)[0].radius_m : scene.radius_m;
  const double m = sphere_mass(scene.radius_m, scene.particle.density_kg_m3);
  const double m_eff = scene.target_is_sphere
                           ? dem::contact::effective_mass(m, sphere_mass(t.target_radius_m(), scene.particle.density_kg_m3))
                           : m;
  const double r_eff = scene.target_is_sphere ? dem::contact::effective_radius(r_member, t.target_radius_m()) : r_member;
  const double speed = std::hypot(t.normal_speed_m_s(), t.tangential_speed_m_s());
  const double r_min = scene.target_is_sphere ? std::min(r_member, t.target_radius_m()) : r_member;
  const TimeStepPlan plan =
      plan_time_step("impact.numerics", t.numerics(), r_min, scene.particle, speed, {{m_eff, r_eff, e_eff}});
  if (plan_out) *plan_out = plan;
  scene.sim = base_sim_config(t.contact(), t.numerics(), plan.time_step_s);
  scene.sim.gravity_m_s2 = dem::Vec3(0, 0, -t.gravity_m_s2());
  scene.max_time_s = t.has_max_time_s() ? t.max_time_s() : 20.0 * plan.hertz_contact_time_s + 1e-3 * scene.radius_m / t.normal_speed_m_s();
  return scene;
}

dem::PulloffScene to_pulloff_scene(const v1::JobSpec& spec, TimeStepPlan* plan_out) {
  const auto& t = spec.pulloff();
  const double s = t.numerics().youngs_modulus_scale();
  dem::PulloffScene scene;
  scene.radius_m = t.radius_m();
  scene.target_is_sphere = t.target() == v1::TARGET_SPHERE;
  scene.preload_n = t.preload_n();
  scene.pull_speed_m_s = t.pull_speed_m_s();
  scene.particle = to_material(t.particle_material(), s);
  scene.wall = to_material(t.wall_material(), s);
  scene.pair.work_of_adhesion_j_m2 = scaled_adhesion(t.work_of_adhesion_j_m2(), s);
  scene.pair.sliding_friction = 0.0;
  scene.pair.rolling_friction = 0.0;
  scene.pair.restitution = t.restitution();
  scene.curve_points = t.curve_points();
  const auto& target = scene.target_is_sphere ? scene.particle : scene.wall;
  const double e_eff = dem::contact::effective_youngs_modulus(
      scene.particle.youngs_modulus_pa, scene.particle.poisson_ratio, target.youngs_modulus_pa, target.poisson_ratio);
  const double m = sphere_mass(scene.radius_m, scene.particle.density_kg_m3);
  const double r_eff = scene.target_is_sphere ? 0.5 * scene.radius_m : scene.radius_m;
  const TimeStepPlan plan = plan_time_step("pulloff.numerics", t.numerics(), scene.radius_m, scene.particle,
                                           t.pull_speed_m_s(), {{m, r_eff, e_eff}});
  if (plan_out) *plan_out = plan;
  scene.sim = base_sim_config(t.contact(), t.numerics(), plan.time_step_s);
  return scene;
}

dem::ReposeSceneConfig to_repose_scene(const v1::JobSpec& spec, TimeStepPlan* plan_out, const std::string& output_dir) {
  const auto& t = spec.repose();
  const double s = t.numerics().youngs_modulus_scale();
  dem::ReposeSceneConfig c;
  c.fall_height_m = t.fall_height_m();
  c.platform_diameter_m = t.platform_diameter_m();
  c.platform_thickness_m = t.platform_thickness_m();
  c.hopper_side_m = t.hopper_side_m();
  double r_min = 1e300;
  for (const auto& p : t.particle_types()) {
    const bool clump = p.shape() == v1::SHAPE_CLUMP3;
    c.types.push_back({p.radius_m(), p.creation_rate_per_s(), clump});
    r_min = std::min(r_min, clump ? dem::three_sphere_clump(p.radius_m())[0].radius_m : p.radius_m());
  }
  c.particle = to_material(t.particle_material(), s);
  c.wall = to_material(t.wall_material(), s);
  const std::string ice = t.particle_material().name(), wall = t.wall_material().name();
  const double rolling_rescale = t.numerics().rescale_rolling_friction() ? std::pow(s, -0.4) : 1.0;
  const double sliding_rescale = t.numerics().rescale_sliding_friction() ? std::pow(s, -0.4) : 1.0;
  for (const auto& in : t.interactions()) {
    const dem::PairInput pair{scaled_adhesion(in.work_of_adhesion_j_m2(), s), in.sliding_friction() * sliding_rescale,
                              in.rolling_friction() * rolling_rescale, in.has_restitution() ? in.restitution() : 1.0};
    const bool is_pp = in.material_a() == ice && in.material_b() == ice;
    (is_pp ? c.particle_particle : c.particle_wall) = pair;
  }
  // Largest expected speed: free fall from the hopper without drag.
  const double speed = std::sqrt(2.0 * 9.81 * t.fall_height_m());
  const double m_min = sphere_mass(r_min, c.particle.density_kg_m3);
  const double e_pp = dem::contact::effective_youngs_modulus(c.particle.youngs_modulus_pa, c.particle.poisson_ratio,
                                                             c.particle.youngs_modulus_pa, c.particle.poisson_ratio);
  const double e_pw = dem::contact::effective_youngs_modulus(c.particle.youngs_modulus_pa, c.particle.poisson_ratio,
                                                             c.wall.youngs_modulus_pa, c.wall.poisson_ratio);
  const TimeStepPlan plan = plan_time_step("repose.numerics", t.numerics(), r_min, c.particle, speed,
                                           {{0.5 * m_min, 0.5 * r_min, e_pp}, {m_min, r_min, e_pw}});
  if (plan_out) *plan_out = plan;
  c.sim = base_sim_config(t.contact(), t.numerics(), plan.time_step_s);
  c.sim.reorder_interval_builds = t.numerics().reorder_interval_builds();
  c.sim.drag_enabled = t.drag();
  // A grain in the pile struck by a falling one: a quarter of the fall speed, which
  // puts the full-stiffness thesis pile's reach floor at 1/77 of a radius, between
  // the 1/40 and 1/160 timed there (docs/performance.md), and leaves E/1000's at 1/10.
  c.sim.disturbance_speed_m_s = 0.25 * speed;
  c.large_time_step_s = plan.large_time_step_s;
  c.adaptive_coordination = t.numerics().adaptive_coordination();
  c.freezing.enabled = t.freezing().enabled();
  c.freezing.check_interval_s = t.freezing().check_interval_s();
  c.freezing.checks = t.freezing().checks();
  c.freezing.displacement_m = t.freezing().displacement_fraction() * r_min;
  c.freezing.domain_half_width_m = t.freezing().domain_half_width_m();
  c.freezing.domain_floor_m = t.freezing().domain_floor_m();
  c.max_time_s = t.stop().max_time_s();
  c.mass_window_s = t.stop().mass_window_s();
  c.mass_change_fraction = t.stop().mass_change_fraction();
  c.settle_time_s = t.stop().settle_time_s();
  c.settle_speed_m_s = t.stop().settle_speed_m_s();
  c.stop_at_hopper = t.stop().stop_at_hopper();
  c.measure.method = t.measurement().method() == v1::FLANK_RADIAL_BINS ? dem::FlankMethod::kRadialBins
                                                                       : dem::FlankMethod::kHeightBins;
  c.measure.low_fraction = t.measurement().low_fraction();
  c.measure.high_fraction = t.measurement().high_fraction();
  c.measure.sectors = t.measurement().sectors();
  c.measure.inner_fraction = t.measurement().inner_fraction();
  c.measure.outer_fraction = t.measurement().outer_fraction();
  c.measure.bin_width_m = t.measurement().bin_width_m();
  c.measure.density_cube_m = t.measurement().density_cube_m();
  c.measure.platform_radius_m = 0.5 * t.platform_diameter_m();
  c.resting_speed_m_s = t.measurement().resting_speed_m_s();
  c.seed = spec.seed();
  c.frame_interval_s = t.frame_interval_s();
  c.platform_grain_radius_m = t.platform_grain_radius_m();
  c.output_dir = output_dir;
  return c;
}

}  // namespace snowpile::jobs
