#include "server/jobs/spec.h"

#include <google/protobuf/util/json_util.h>

#include <cmath>
#include <limits>
#include <sstream>

#include "server/dem/contact/effective.h"
#include "server/dem/contact/hertz_normal.h"
#include "server/dem/timestep.h"

namespace snowpile::jobs {

namespace {

// Defaults of the thesis (tables 3.1-3.4 and 4.1) and of the impact/pull-off tests.
constexpr double kDefaultRadiusM = 300e-6;
constexpr double kIceIceAdhesion = 0.218;  // J/m^2, section 3.3 (Eidevag et al. 2020)
constexpr double kIceWallAdhesion = 0.117;
constexpr double kSlidingFriction = 0.1;
constexpr double kRollingFriction = 0.1;
constexpr double kFreeFall30mmSpeed = 0.767;  // sqrt(2 g 0.03 m): the thesis's 30 mm fall

struct Range {
  double lo, hi;
  bool lo_open, hi_open;
  const char* unit;
};

std::string fmt(double v) {
  std::ostringstream s;
  s.precision(6);
  s << v;
  return s.str();
}

void check(const std::string& path, double value, const Range& r) {
  const bool ok = std::isfinite(value) && (r.lo_open ? value > r.lo : value >= r.lo) &&
                  (r.hi_open ? value < r.hi : value <= r.hi);
  if (ok) return;
  std::string text = path + " = " + fmt(value) + " is out of range: allowed " + (r.lo_open ? "(" : "[") +
                     fmt(r.lo) + ", " + fmt(r.hi) + (r.hi_open ? ")" : "]");
  if (r.unit[0]) text += std::string(" ") + r.unit;
  throw SpecError(path, text);
}

// Every range in one table, by field name.
const Range kRadius{1e-6, 0.05, true, false, "m"};
const Range kSpeed{0.0, 100.0, true, false, "m/s"};
const Range kSignedSpeed{-100.0, 100.0, false, false, "m/s"};
const Range kAngularSpeed{-1e5, 1e5, false, false, "rad/s"};
const Range kAdhesion{0.0, 10.0, false, false, "J/m^2"};
const Range kRestitution{0.0, 1.0, true, false, ""};
const Range kFriction{0.0, 10.0, false, false, ""};
const Range kYoungs{1e3, 1e13, false, false, "Pa"};
const Range kPoisson{0.0, 0.5, true, true, ""};
const Range kDensity{1.0, 1e5, false, false, "kg/m^3"};
const Range kStepFraction{0.0, 1.0, true, false, "of the Rayleigh step"};
const Range kStepsPerContact{1.0, 1e4, false, false, "steps"};
const Range kModulusScale{1e-6, 1.0, false, false, ""};
const Range kOverlapRatio{0.0, 0.5, true, false, "of a radius"};
const Range kThreads{0.0, 256.0, false, false, ""};
const Range kGravity{0.0, 1000.0, false, false, "m/s^2"};
const Range kMaxTime{0.0, 100.0, true, false, "s"};
const Range kDampingRatio{0.0, 10.0, false, false, ""};
const Range kSeparation{1e-12, 1e-6, true, false, "m"};
const Range kPreload{0.0, 1e3, true, false, "N"};
const Range kPullSpeed{0.0, 10.0, true, false, "m/s"};
const Range kCurvePoints{2.0, 1e5, false, false, ""};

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
  if (c.rolling() == v1::ROLLING_MODEL_UNSPECIFIED) c.set_rolling(v1::ROLLING_CDT);
  if (c.restitution() == v1::RESTITUTION_MODEL_UNSPECIFIED) {
    c.set_restitution(restitution_given ? v1::RESTITUTION_CONSTANT : v1::RESTITUTION_HIGA);
  }
  if (c.integrator() == v1::INTEGRATOR_UNSPECIFIED) c.set_integrator(v1::INTEGRATOR_SYNCHRONIZED_VERLET);
  if (!c.has_epsd_damping_ratio()) c.set_epsd_damping_ratio(0.3);
  if (!c.has_tabor_separation_m()) c.set_tabor_separation_m(0.4e-9);
}

void default_numerics(v1::Numerics& n) {
  if (!n.has_time_step_fraction()) n.set_time_step_fraction(0.2);  // section 2.4.3
  if (!n.has_min_steps_per_contact()) n.set_min_steps_per_contact(10.0);
  if (!n.has_youngs_modulus_scale()) n.set_youngs_modulus_scale(1.0);
  if (!n.has_max_overlap_ratio()) n.set_max_overlap_ratio(0.05);
  if (!n.has_threads()) n.set_threads(1);
}

void check_material(const std::string& path, const v1::Material& m) {
  check(path + ".youngs_modulus_pa", m.youngs_modulus_pa(), kYoungs);
  check(path + ".poisson_ratio", m.poisson_ratio(), kPoisson);
  check(path + ".density_kg_m3", m.density_kg_m3(), kDensity);
}

void check_contact(const std::string& path, const v1::ContactModel& c) {
  check(path + ".epsd_damping_ratio", c.epsd_damping_ratio(), kDampingRatio);
  check(path + ".tabor_separation_m", c.tabor_separation_m(), kSeparation);
}

void check_numerics(const std::string& path, const v1::Numerics& n) {
  check(path + ".time_step_fraction", n.time_step_fraction(), kStepFraction);
  check(path + ".min_steps_per_contact", n.min_steps_per_contact(), kStepsPerContact);
  check(path + ".youngs_modulus_scale", n.youngs_modulus_scale(), kModulusScale);
  check(path + ".max_overlap_ratio", n.max_overlap_ratio(), kOverlapRatio);
  check(path + ".threads", n.threads(), kThreads);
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
  switch (c.rolling()) {
    case v1::ROLLING_NONE: o.rolling = RollingKind::kNone; break;
    case v1::ROLLING_CDT_ADHESIVE: o.rolling = RollingKind::kCdtAdhesive; break;
    case v1::ROLLING_EPSD: o.rolling = RollingKind::kEpsd; break;
    default: o.rolling = RollingKind::kCdt; break;
  }
  o.restitution = c.restitution() == v1::RESTITUTION_CONSTANT ? RestitutionKind::kConstant : RestitutionKind::kHiga;
  o.epsd_damping_ratio = c.epsd_damping_ratio();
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
  const double steps = plan.hertz_contact_time_s / plan.time_step_s;
  if (steps < n.min_steps_per_contact()) {
    const double fraction_max = plan.hertz_contact_time_s / n.min_steps_per_contact() / plan.rayleigh_time_step_s;
    throw SpecError(numerics_path + ".time_step_fraction",
                    numerics_path + ".time_step_fraction = " + fmt(n.time_step_fraction()) + " gives a step of " +
                        fmt(plan.time_step_s) + " s, only " + fmt(steps) + " steps in a Hertz contact of " +
                        fmt(plan.hertz_contact_time_s) + " s at the largest expected speed " + fmt(speed_m_s) +
                        " m/s (at least " + fmt(n.min_steps_per_contact()) +
                        " needed): allowed (0, " + fmt(fraction_max) + "]");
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
    throw SpecError("kind", "job spec names no job kind: set one of impact, pulloff");
  }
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

void validate(const v1::JobSpec& spec) {
  if (spec.has_impact()) {
    const auto& t = spec.impact();
    const std::string p = "impact";
    check(p + ".radius_m", t.radius_m(), kRadius);
    check(p + ".target_radius_m", t.target_radius_m(), kRadius);
    check(p + ".normal_speed_m_s", t.normal_speed_m_s(), kSpeed);
    check(p + ".tangential_speed_m_s", t.tangential_speed_m_s(), kSignedSpeed);
    check(p + ".angular_speed_rad_s", t.angular_speed_rad_s(), kAngularSpeed);
    check(p + ".work_of_adhesion_j_m2", t.work_of_adhesion_j_m2(), kAdhesion);
    if (t.has_restitution()) check(p + ".restitution", t.restitution(), kRestitution);
    check(p + ".sliding_friction", t.sliding_friction(), kFriction);
    check(p + ".rolling_friction", t.rolling_friction(), kFriction);
    check_material(p + ".particle_material", t.particle_material());
    check_material(p + ".wall_material", t.wall_material());
    check_contact(p + ".contact", t.contact());
    check_numerics(p + ".numerics", t.numerics());
    check(p + ".gravity_m_s2", t.gravity_m_s2(), kGravity);
    if (t.has_max_time_s()) check(p + ".max_time_s", t.max_time_s(), kMaxTime);
    if (t.shape() == v1::SHAPE_CLUMP3 && t.target() == v1::TARGET_SPHERE) {
      throw SpecError(p + ".shape", "impact.shape = SHAPE_CLUMP3 is supported against TARGET_WALL only");
    }
    to_impact_scene(spec);  // the time-step check
  } else if (spec.has_pulloff()) {
    const auto& t = spec.pulloff();
    const std::string p = "pulloff";
    check(p + ".radius_m", t.radius_m(), kRadius);
    check(p + ".preload_n", t.preload_n(), kPreload);
    check(p + ".pull_speed_m_s", t.pull_speed_m_s(), kPullSpeed);
    check(p + ".work_of_adhesion_j_m2", t.work_of_adhesion_j_m2(), kAdhesion);
    check(p + ".restitution", t.restitution(), kRestitution);
    check_material(p + ".particle_material", t.particle_material());
    check_material(p + ".wall_material", t.wall_material());
    check_contact(p + ".contact", t.contact());
    check_numerics(p + ".numerics", t.numerics());
    check(p + ".curve_points", t.curve_points(), kCurvePoints);
    if (t.contact().adhesion() == v1::ADHESION_NONE || t.work_of_adhesion_j_m2() <= 0.0) {
      throw SpecError(p + ".work_of_adhesion_j_m2",
                      "a pull-off test needs adhesion: pulloff.work_of_adhesion_j_m2 must be > 0 and "
                      "pulloff.contact.adhesion JKR or DMT");
    }
    to_pulloff_scene(spec);
  } else {
    throw SpecError("kind", "job spec names no job kind: set one of impact, pulloff");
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

}  // namespace snowpile::jobs
