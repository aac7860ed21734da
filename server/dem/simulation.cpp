#include "server/dem/simulation.h"

#include <omp.h>

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>

#include "server/dem/contact/effective.h"
#include "server/dem/integrate/rotation.h"
#include "server/dem/parallel.h"

namespace snowpile::dem {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// A sphere's three equal moments give exactly that moment.
double scalar_inertia(const Vec3& principal) {
  return principal.x() == principal.y() && principal.y() == principal.z() ? principal.x() : principal.mean();
}

// Largest energy an adhesive contact can hand back to the bodies: twice the
// pull-off force times the detachment distance bounds the JKR/DMT loop.
double adhesion_energy_bound(const InteractionTable& table, const contact::ContactOptions& options,
                             double r_max) {
  double bound = 0.0;
  for (size_t a = 0; a < table.size(); ++a) {
    for (size_t b = 0; b < table.size(); ++b) {
      const auto& p = table.pair(a, b);
      if (options.adhesion == contact::AdhesionKind::kNone || p.work_of_adhesion_j_m2 <= 0.0) continue;
      const contact::JkrAdhesion::Params jp{p.e_eff_pa, r_max, p.work_of_adhesion_j_m2};
      const double reach = options.adhesion == contact::AdhesionKind::kJkr
                               ? std::abs(contact::JkrAdhesion::kEndPointOverlap) + 1.0
                               : 1.0;
      bound = std::max(bound, 2.0 * contact::pulloff_force_n(options, p, r_max) * reach *
                                  contact::JkrAdhesion::overlap_unit_m(jp));
    }
  }
  return bound;
}

// Rebuild intervals (steps) that widen or narrow the adaptive Verlet skin.
constexpr uint64_t kFrequentRebuildSteps = 40;
constexpr uint64_t kRareRebuildSteps = 400;

// A sphere's reach in the neighbor list: how far it goes in this many steps at its
// speed at a build, and at least a floor: what a grain set moving at the scene's
// disturbance speed covers in as many steps, between these many of the smallest
// radius (the upper one is half the narrowest skin).
constexpr double kReachSteps = 200;
constexpr double kReachFloorMinRadii = 1.0 / 160.0;
constexpr double kReachFloorMaxRadii = 0.1;

// Up to this many spheres added since the last build are listed against every
// sphere (VerletList::append, O(N) each) instead of by a rebuild.
constexpr size_t kSpheresListedOnTheirOwn = 32;

// The body arrays a kick reads and writes, their addresses in locals: Eigen
// stores through types that may alias anything, so the vectors' own pointers
// were reloaded after every store (perf annotate, docs/performance.md, seventh
// profile round). Valid until bodies are added, removed or reordered.
struct KickArrays {
  explicit KickArrays(Bodies& b)
      : pos(b.pos.data()),
        vel(b.vel.data()),
        omega(b.omega.data()),
        ang_mom(b.ang_mom.data()),
        force(b.force.data()),
        torque(b.torque.data()),
        inv_mass(b.inv_mass.data()),
        inv_inertia(b.inv_inertia.data()),
        motion(b.motion.data()),
        sphere_count(b.sphere_count.data()) {}
  Vec3* pos;
  Vec3* vel;
  Vec3* omega;
  Vec3* ang_mom;
  const Vec3* force;
  const Vec3* torque;
  const double* inv_mass;
  const double* inv_inertia;
  const Motion* motion;
  const uint32_t* sphere_count;
};


// Half a kick of velocity Verlet: v + dt/2 F/m, L + dt/2 T, and the spin of that
// L. The second kick keeps it; synchronized Verlet's dashpots see it as the
// estimate of the full-step velocities (SimulationConfig).
struct HalfKick {
  Vec3 vel, ang_mom, omega;
};
HalfKick half_kick(const KickArrays& a, const Bodies& bodies, size_t b, double dt) {
  HalfKick k;
  k.vel = a.vel[b] + (0.5 * dt * a.inv_mass[b]) * a.force[b];
  k.ang_mom = a.ang_mom[b] + 0.5 * dt * a.torque[b];
  if (a.sphere_count[b] > 1) {
    k.omega = angular_velocity(bodies.orientation[b], k.ang_mom, bodies.inertia[b]);
  } else {
    k.omega = a.inv_inertia[b] * k.ang_mom;
  }
  return k;
}

// The closing half kick of body b, where it is integrated.
void kick_body(const KickArrays& kick, const Bodies& bodies, size_t b, double dt) {
  if (kick.motion[b] != Motion::kDynamic) return;
  const HalfKick k = half_kick(kick, bodies, b, dt);
  kick.vel[b] = k.vel;
  kick.ang_mom[b] = k.ang_mom;
  kick.omega[b] = k.omega;
}

// The velocities synchronized Verlet's dashpots see, from the half-step ones
// after the drift: v(n+1/2) + dt/2 a(n) and the spin of L(n+1/2) + dt/2 T(n);
// the bodies' own where they are not integrated.
void estimate_velocities(const KickArrays& a, const Bodies& bodies, size_t b, double dt, Vec3& vel_est,
                         Vec3& omega_est) {
  if (a.motion[b] != Motion::kDynamic) {
    vel_est = a.vel[b];
    omega_est = a.omega[b];
    return;
  }
  const HalfKick k = half_kick(a, bodies, b, dt);
  vel_est = k.vel;
  omega_est = k.omega;
}

// What placing a body's member spheres reads and writes, addresses in locals as
// in KickArrays.
struct MemberSphereArrays {
  MemberSphereArrays(const Bodies& b, Spheres& s)
      : body_pos(b.pos.data()),
        orientation(b.orientation.data()),
        first_sphere(b.first_sphere.data()),
        sphere_count(b.sphere_count.data()),
        offset(s.offset.data()),
        sphere_pos(s.pos.data()) {}
  const Vec3* body_pos;
  const Quat* orientation;
  const uint32_t* first_sphere;
  const uint32_t* sphere_count;
  const Vec3* offset;
  Vec3* sphere_pos;
};

void place_member_spheres(const MemberSphereArrays& a, size_t b) {
  const uint32_t s0 = a.first_sphere[b];
  if (a.sphere_count[b] == 1) {
    a.sphere_pos[s0] = a.body_pos[b];
    return;
  }
  for (uint32_t s = s0; s < s0 + a.sphere_count[b]; ++s) {
    a.sphere_pos[s] = a.body_pos[b] + a.orientation[b] * a.offset[s];
  }
}

// The first half kick and the drift of body b, its member spheres' new
// positions, and with `estimate` the velocities synchronized Verlet's dashpots
// see.
void drift_body(const KickArrays& drift, const MemberSphereArrays& members, Bodies& bodies, size_t b, double dt,
                bool estimate, Vec3* vel_est, Vec3* omega_est) {
  switch (drift.motion[b]) {
    case Motion::kFrozen:
      break;
    case Motion::kKinematic:
      drift.pos[b] += dt * drift.vel[b];
      break;
    case Motion::kDynamic:
      drift.vel[b] += (0.5 * dt * drift.inv_mass[b]) * drift.force[b];
      drift.ang_mom[b] += 0.5 * dt * drift.torque[b];
      drift.pos[b] += dt * drift.vel[b];
      if (drift.sphere_count[b] > 1) {
        rotate_free_body(bodies.orientation[b], drift.ang_mom[b], bodies.inertia[b], dt);
        drift.omega[b] = angular_velocity(bodies.orientation[b], drift.ang_mom[b], bodies.inertia[b]);
      } else {
        drift.omega[b] = drift.inv_inertia[b] * drift.ang_mom[b];
      }
      break;
  }
  place_member_spheres(members, b);
  if (estimate) estimate_velocities(drift, bodies, b, dt, vel_est[b], omega_est[b]);
}

// The drift and the kick of a scene of single spheres, lane by lane: the
// 3-vectors as flat arrays of doubles, so that each loop vectorises (four lanes
// to an AVX2 register) where the per-body code handled one 3-vector a body in a
// 2-lane and a scalar operation. Each lane does the per-body code's IEEE
// operations in its order, and selects where that code branched on the motion,
// so the bits are the same. Addresses in locals as in KickArrays.
struct LaneArrays {
  LaneArrays(Bodies& b, Spheres& s, const std::vector<double>& lane_inv_mass,
             const std::vector<double>& lane_inv_inertia)
      : pos(b.pos.data()->data()),
        vel(b.vel.data()->data()),
        omega(b.omega.data()->data()),
        ang_mom(b.ang_mom.data()->data()),
        force(b.force.data()->data()),
        torque(b.torque.data()->data()),
        inv_mass(lane_inv_mass.data()),
        inv_inertia(lane_inv_inertia.data()),
        sphere_pos(s.pos.data()->data()) {}
  double* pos;
  double* vel;
  double* omega;
  double* ang_mom;
  const double* force;
  const double* torque;
  const double* inv_mass;  // 1/m dynamic, 0 kinematic, -1 frozen (Simulation::lane_inv_mass_)
  const double* inv_inertia;
  double* sphere_pos;
};

// The first half kick and the drift of bodies [begin, end), lane by lane, the
// spheres' positions, and with kEstimate the velocities synchronized Verlet's
// dashpots see (half_kick and estimate_velocities).
template <bool kEstimate>
void drift_lanes(const LaneArrays a, size_t begin, size_t end, double dt, double* vel_est, double* omega_est) {
  const double half_dt = 0.5 * dt;
  // Every lane loads all it may read and stores all it may write, so that the
  // selects are blends: a load or store under a condition became a masked move
  // and a branch. `a` is a copy of the caller's: its addresses stay in registers.
#pragma omp simd
  for (size_t k = 3 * begin; k < 3 * end; ++k) {
    const double im = a.inv_mass[k], ii = a.inv_inertia[k], f = a.force[k], t = a.torque[k];
    const double v0 = a.vel[k], l0 = a.ang_mom[k], w0 = a.omega[k], p0 = a.pos[k];
    const bool dynamic = im > 0.0;
    const double v = dynamic ? v0 + (half_dt * im) * f : v0;
    const double l = dynamic ? l0 + half_dt * t : l0;
    const double w = dynamic ? ii * l : w0;
    const double p = im >= 0.0 ? p0 + dt * v : p0;
    a.vel[k] = v;
    a.ang_mom[k] = l;
    a.omega[k] = w;
    a.pos[k] = p;
    a.sphere_pos[k] = p;
    if constexpr (kEstimate) {
      vel_est[k] = dynamic ? v + (half_dt * im) * f : v;
      omega_est[k] = dynamic ? ii * (l + half_dt * t) : w;
    }
  }
}

// The closing half kick of bodies [begin, end), lane by lane (half_kick).
void kick_lanes(const LaneArrays a, size_t begin, size_t end, double dt) {
  const double half_dt = 0.5 * dt;
#pragma omp simd
  for (size_t k = 3 * begin; k < 3 * end; ++k) {
    const double im = a.inv_mass[k], ii = a.inv_inertia[k], f = a.force[k], t = a.torque[k];
    const double v0 = a.vel[k], l0 = a.ang_mom[k], w0 = a.omega[k];
    const bool dynamic = im > 0.0;
    const double l = dynamic ? l0 + half_dt * t : l0;
    a.vel[k] = dynamic ? v0 + (half_dt * im) * f : v0;
    a.ang_mom[k] = l;
    a.omega[k] = dynamic ? ii * l : w0;
  }
}

// The force pass's reduction: a body's force and torque are the team's buffers
// summed in thread order (each cleared as it is read), plus gravity and drag.
// Every address is held in this local object, for the reason of KickArrays:
// read through the vectors, the buffers' addresses and ranges were reloaded
// after every store, twelve instructions a body on one thread (cachegrind,
// docs/performance.md, eleventh profile round). A team of kThreads > 0 has its
// buffers copied in, where they stay in registers; 0 reads them from the team's
// records. The sums keep their order, so the bits.
template <class Pass, int kThreads>
struct ForceReduction {
  Pass fixed[kThreads > 0 ? kThreads : 1];
  const Pass* team;
  int team_size;
  const double* mass;
  const Vec3* vel_seen;
  const double* volume_radius;
  const Vec3* pos;
  Vec3* force;
  Vec3* torque;
  Vec3 gravity;
  bool drag_enabled;
  Drag drag;
  // The drag's factor, held between refreshes (SimulationConfig::drag_refresh_steps)
  // as reduce_lanes holds it.
  double* drag_factor_n_s_m;
  bool refresh_drag;

  ForceReduction(const Pass* team_passes, int threads, Bodies& bodies, const Vec3* vel_seen_m_s,
                 const SimulationConfig& config, bool refresh_drag_now)
      : team(team_passes),
        team_size(threads),
        mass(bodies.mass.data()),
        vel_seen(vel_seen_m_s),
        volume_radius(bodies.volume_radius.data()),
        pos(bodies.pos.data()),
        force(bodies.force.data()),
        torque(bodies.torque.data()),
        gravity(config.gravity_m_s2),
        drag_enabled(config.drag_enabled),
        drag(config.drag),
        drag_factor_n_s_m(bodies.drag_factor_n_s_m.data()),
        refresh_drag(refresh_drag_now) {
    for (int k = 0; k < kThreads; ++k) fixed[k] = team_passes[k];
  }

  // Sets the body's force and torque; returns the sum of them and its position,
  // whose components are finite exactly when all theirs are.
  Vec3 operator()(size_t b) const {
    Vec3 f = Vec3::Zero(), t = Vec3::Zero();
    const int threads = kThreads > 0 ? kThreads : team_size;
    for (int k = 0; k < threads; ++k) {
      const Pass& pass = kThreads > 0 ? fixed[k] : team[k];
      if (b < pass.touched_lo || b > pass.touched_hi) continue;
      f += pass.force[b];
      t += pass.torque[b];
      pass.force[b].setZero();
      pass.torque[b].setZero();
    }
    f += mass[b] * gravity;
    if (drag_enabled) {
      // Drag::force, its factor held between refreshes.
      const Vec3 u = drag.air_velocity_m_s() - vel_seen[b];
      if (refresh_drag) drag_factor_n_s_m[b] = drag.factor_n_s_m(u.squaredNorm(), volume_radius[b]);
      f += drag_factor_n_s_m[b] * u;
    }
    force[b] = f;
    torque[b] = t;
    return f + t + pos[b];
  }
};

// ForceReduction lane by lane, for bodies [begin, end) of a scene of single
// spheres: each body's force and torque are the team's buffers summed in thread
// order (each cleared as it is read) plus the weight, then drag body by body,
// the sums in ForceReduction's order. A buffer is +0 outside the range its
// thread touched and never -0 inside it (sums from +0 cannot give -0), so the
// first thread's buffer is added over the whole range: 0 + +0 is what
// ForceReduction's skip left, and 0 + a touched lane is that lane. The same
// bits, and no pass that only clears (gcc made those memset calls). Returns the
// sum of the forces, torques and positions, finite exactly when they all are.
// The drag's factor is each body's held one, computed again where refresh_drag says.
template <class Pass>
double reduce_lanes(const Pass* team, int threads, Bodies& bodies, const Vec3* vel_seen, const double* lane_weight,
                    const SimulationConfig& config, bool refresh_drag, size_t begin, size_t end) {
  double* const force = bodies.force.data()->data();
  double* const torque = bodies.torque.data()->data();
  const double* const pos = bodies.pos.data()->data();
  const size_t lane_begin = 3 * begin, lane_end = 3 * end;
  if (threads == 1 && !config.drag_enabled) {
    // One thread and no drag: nothing comes between the buffer, the weight and
    // the health sum, so one pass does what the three below do, with the same
    // operations on each lane (the health sum's order does not matter: it is
    // only tested for being finite).
    double* const force_buffer = team[0].force->data();
    double* const torque_buffer = team[0].torque->data();
    double health = 0.0;
#pragma omp simd reduction(+ : health)
    for (size_t k = lane_begin; k < lane_end; ++k) {
      const double f = (0.0 + force_buffer[k]) + lane_weight[k];
      const double t = 0.0 + torque_buffer[k];
      force[k] = f;
      torque[k] = t;
      force_buffer[k] = 0.0;
      torque_buffer[k] = 0.0;
      health += f + t + pos[k];
    }
    return health;
  }
  {
    double* const force_buffer = team[0].force->data();
    double* const torque_buffer = team[0].torque->data();
#pragma omp simd
    for (size_t k = lane_begin; k < lane_end; ++k) {
      force[k] = 0.0 + force_buffer[k];
      torque[k] = 0.0 + torque_buffer[k];
      force_buffer[k] = 0.0;
      torque_buffer[k] = 0.0;
    }
  }
  for (int p = 1; p < threads; ++p) {
    const Pass& pass = team[p];
    const size_t lo = std::max<size_t>(begin, pass.touched_lo);
    const size_t hi = std::min<size_t>(end, static_cast<size_t>(pass.touched_hi) + 1);
    double* const force_buffer = pass.force->data();
    double* const torque_buffer = pass.torque->data();
#pragma omp simd
    for (size_t k = 3 * lo; k < 3 * hi; ++k) {
      force[k] += force_buffer[k];
      torque[k] += torque_buffer[k];
      force_buffer[k] = 0.0;
      torque_buffer[k] = 0.0;
    }
  }
#pragma omp simd
  for (size_t k = lane_begin; k < lane_end; ++k) force[k] += lane_weight[k];
  if (config.drag_enabled) {
    // Drag::force body by body, its 3-vectors as flat doubles so that the loops
    // vectorise over bodies: the same operations in the same order. Each body's
    // factor is held between refreshes (SimulationConfig::drag_refresh_steps).
    const Drag drag(config.drag);
    const Vec3 air = drag.air_velocity_m_s();
    const double* const vel = vel_seen->data();
    const double* const radius = bodies.volume_radius.data();
    double* const held_factor = bodies.drag_factor_n_s_m.data();
    // A refresh computes the factors: the power, a chain of about forty dependent
    // operations, has a loop of its own over a chunk's Re^2: inside the loop that
    // also gathers the velocities, fewer bodies' chains overlapped (the drag 22%
    // cheaper on falling grains, `quick` 4% faster on one thread:
    // docs/performance.md, thirty-ninth round).
    if (refresh_drag) {
      constexpr size_t kChunk = 256;
      alignas(32) double re2[kChunk], re_power[kChunk] = {};
      for (size_t first = begin; first < end; first += kChunk) {
        const size_t count = std::min(kChunk, end - first);
        double largest_re2 = 0.0;
#pragma omp simd reduction(max : largest_re2)
        for (size_t i = 0; i < count; ++i) {
          const size_t b = first + i;
          const double ux = air.x() - vel[3 * b], uy = air.y() - vel[3 * b + 1], uz = air.z() - vel[3 * b + 2];
          re2[i] = drag.reynolds2((ux * ux + uy * uy) + uz * uz, radius[b]);
          largest_re2 = std::max(largest_re2, re2[i]);
        }
        // The factor reads the power only past Stokes' limit: a chunk all within it
        // (grains at rest in a pile, side by side in the rows' order) needs none, and
        // its lanes select the last values (zeros at first) away. The thesis run's
        // last pile steps 4.5% faster on two threads (docs/performance.md, fortieth
        // round); a pour's falling grains pay one maximum a chunk.
        if (Drag::past_stokes(largest_re2)) {
#pragma omp simd
          for (size_t i = 0; i < count; ++i) re_power[i] = Drag::power(re2[i]);
        }
#pragma omp simd
        for (size_t i = 0; i < count; ++i) {
          const size_t b = first + i;
          const double ux = air.x() - vel[3 * b], uy = air.y() - vel[3 * b + 1], uz = air.z() - vel[3 * b + 2];
          held_factor[b] = drag.factor_n_s_m((ux * ux + uy * uy) + uz * uz, radius[b], re2[i], re_power[i]);
        }
      }
    }
    // Every step: the held factor times this step's relative velocity.
#pragma omp simd
    for (size_t b = begin; b < end; ++b) {
      const double ux = air.x() - vel[3 * b], uy = air.y() - vel[3 * b + 1], uz = air.z() - vel[3 * b + 2];
      force[3 * b] += held_factor[b] * ux;
      force[3 * b + 1] += held_factor[b] * uy;
      force[3 * b + 2] += held_factor[b] * uz;
    }
  }
  double health = 0.0;
#pragma omp simd reduction(+ : health)
  for (size_t k = lane_begin; k < lane_end; ++k) health += force[k] + torque[k] + pos[k];
  return health;
}

// A lane's inverse mass (Simulation::lane_inv_mass_): 1/m of a dynamic body, 0 of
// a kinematic one, -1 of a frozen one.
double lane_inverse_mass(Motion motion, double inv_mass_per_kg) {
  return motion == Motion::kDynamic ? inv_mass_per_kg : motion == Motion::kKinematic ? 0.0 : -1.0;
}

// A body's inverse mass as its contacts see it (SphereContactFacts): 1/m of a
// dynamic body, 0 of a frozen or driven one (infinite mass).
double contact_inverse_mass(Motion motion, double inv_mass_per_kg) {
  return motion == Motion::kDynamic ? inv_mass_per_kg : 0.0;
}

}  // namespace

Simulation::Simulation(SimulationConfig config, InteractionTable interactions)
    : config_(std::move(config)), interactions_(std::move(interactions)), neighbors_(config_.neighbor_skin_m) {}

uint32_t Simulation::push_body(const Vec3& pos_m, const Vec3& vel_m_s, const Quat& orientation, const Vec3& inertia,
                               double mass_kg, double volume_radius_m, Motion motion,
                               const std::vector<MemberSphere>& members_body_frame, uint16_t material, uint32_t type) {
  const uint32_t b = static_cast<uint32_t>(bodies_.size());
  bodies_.pos.push_back(pos_m);
  bodies_.vel.push_back(vel_m_s);
  bodies_.force.push_back(Vec3::Zero());
  bodies_.torque.push_back(Vec3::Zero());
  bodies_.omega.push_back(Vec3::Zero());
  bodies_.ang_mom.push_back(Vec3::Zero());
  bodies_.orientation.push_back(orientation);
  bodies_.inertia.push_back(inertia);
  bodies_.mass.push_back(mass_kg);
  bodies_.inv_mass.push_back(1.0 / mass_kg);
  bodies_.inv_inertia.push_back(1.0 / scalar_inertia(inertia));
  bodies_.volume_radius.push_back(volume_radius_m);
  const Drag drag(config_.drag);
  bodies_.drag_factor_n_s_m.push_back(
      drag.factor_n_s_m((drag.air_velocity_m_s() - vel_m_s).squaredNorm(), volume_radius_m));
  bodies_.motion.push_back(motion);
  bodies_.first_sphere.push_back(static_cast<uint32_t>(spheres_.size()));
  bodies_.sphere_count.push_back(static_cast<uint32_t>(members_body_frame.size()));
  bodies_.type.push_back(type);
  bodies_.id.push_back(next_body_id_++);
  body_factors_stale_ = true;
  for (const auto& m : members_body_frame) {
    spheres_.offset.push_back(m.center_m);
    spheres_.pos.push_back(pos_m + orientation * m.center_m);
    spheres_.radius.push_back(m.radius_m);
    spheres_.body.push_back(b);
    spheres_.material.push_back(material);
    may_touch_wall_.insert(may_touch_wall_.end(), walls_.size(), 1);
  }
  // A body added during the run brings its energy in (the energy health check).
  if (forces_ready_ && motion == Motion::kDynamic) energy_reference_j_ += body_energy_j(b);
  return b;
}

uint32_t Simulation::add_sphere(const Vec3& pos_m, const Vec3& vel_m_s, double radius_m, uint16_t material,
                                uint32_t type, Motion motion) {
  const auto& mat = interactions_.materials().at(material);
  const double mass = mat.density_kg_m3 * 4.0 / 3.0 * kPi * radius_m * radius_m * radius_m;
  return push_body(pos_m, vel_m_s, Quat::Identity(), Vec3::Constant(0.4 * mass * radius_m * radius_m), mass, radius_m,
                   motion, {{Vec3::Zero(), radius_m}}, material, type);
}

uint32_t Simulation::add_clump(const Vec3& pos_m, const Quat& orientation, const Vec3& vel_m_s,
                               const std::vector<MemberSphere>& members, uint16_t material, uint32_t type) {
  const auto& mat = interactions_.materials().at(material);
  const MassProperties props = union_mass_properties(members);
  // Principal axes of the inertia tensor become the body frame.
  Eigen::SelfAdjointEigenSolver<Mat3> eig(props.inertia_per_density * mat.density_kg_m3);
  Mat3 axes = eig.eigenvectors();
  if (axes.determinant() < 0.0) axes.col(2) *= -1.0;
  const Quat body_to_clump(axes);
  std::vector<MemberSphere> body_frame;
  for (const auto& m : members) {
    body_frame.push_back({body_to_clump.conjugate() * (m.center_m - props.center_of_mass_m), m.radius_m});
  }
  return push_body(pos_m, vel_m_s, (orientation * body_to_clump).normalized(), eig.eigenvalues(),
                   props.volume_m3 * mat.density_kg_m3, std::cbrt(props.volume_m3 * 3.0 / (4.0 * kPi)),
                   Motion::kDynamic, body_frame, material, type);
}

size_t Simulation::add_wall(const Wall& wall) {
  // The wall contacts' histories are laid out sphere by sphere (i * walls + w):
  // each sphere gains an empty one for the new wall and keeps its own for the others.
  const size_t ns = spheres_.size(), nw = walls_.size();
  ensure_wall_histories();
  contact::ContactHistories histories;
  for (size_t i = 0; i < ns; ++i) {
    for (size_t w = 0; w < nw; ++w) histories.push_back(wall_histories_, i * nw + w);
    histories.push_back_empty();
  }
  wall_histories_.swap(histories);
  walls_.push_back(wall);
  may_touch_wall_.assign(ns * walls_.size(), 1);
  return walls_.size() - 1;
}

void Simulation::set_velocity(uint32_t b, const Vec3& vel) {
  const double before = 0.5 * bodies_.mass[b] * bodies_.vel[b].squaredNorm();
  bodies_.vel[b] = vel;
  if (forces_ready_ && bodies_.motion[b] == Motion::kDynamic) {
    energy_reference_j_ += 0.5 * bodies_.mass[b] * vel.squaredNorm() - before;
  }
}

void Simulation::set_angular_velocity(uint32_t b, const Vec3& omega) {
  const double before = 0.5 * bodies_.omega[b].dot(bodies_.ang_mom[b]);
  const Quat& q = bodies_.orientation[b];
  const Vec3 w_body = q.conjugate() * omega;
  bodies_.ang_mom[b] = q * Vec3(w_body.cwiseProduct(bodies_.inertia[b]));
  bodies_.omega[b] = omega;
  if (forces_ready_ && bodies_.motion[b] == Motion::kDynamic) {
    energy_reference_j_ += 0.5 * omega.dot(bodies_.ang_mom[b]) - before;
  }
}

int Simulation::thread_count() const { return config_.threads > 0 ? config_.threads : omp_get_max_threads(); }

int Simulation::step_threads() const {
  return bodies_.size() + neighbors_.pair_count() >= config_.parallel_work_min ? thread_count() : 1;
}

const size_t* Simulation::body_ranges(int threads) {
  // A thread's drift, reduction and kick take the bodies its contacts read and
  // write: those of its spheres in the force loop (a body's spheres are
  // consecutive). With the bodies halved instead, the second thread's contacts
  // read positions and wrote forces that the first thread's passes had just
  // written: on the thesis scene the second thread spent twice as long around its
  // contacts as the first (docs/performance.md, thirteenth round). Bodies added
  // since the split go to the first thread's back range; with no split for this
  // many threads, each thread takes an equal front range and an empty back one.
  const size_t nb = bodies_.size();
  const size_t count = 2 * static_cast<size_t>(threads) + 1;
  auto& bounds = body_bounds_;
  bounds.resize(count);
  const auto& first_sphere = bodies_.first_sphere;
  const bool split = thread_row_bounds_.size() == count;
  for (size_t k = 0; k < count; ++k) {
    bounds[k] = split ? static_cast<size_t>(std::lower_bound(first_sphere.begin(), first_sphere.end(),
                                                             thread_row_bounds_[k]) -
                                            first_sphere.begin())
                      : std::min(k, static_cast<size_t>(threads)) * nb / threads;
  }
  bounds[0] = 0;
  for (size_t k = 1; k < count; ++k) bounds[k] = std::clamp(bounds[k], bounds[k - 1], nb);
  bounds[count - 1] = nb;
  return bounds.data();
}

void Simulation::update_sphere_positions() {
  const MemberSphereArrays members(bodies_, spheres_);
  const int threads = step_threads();
  parallel_ranges(body_ranges(threads), threads, [=](size_t b) { place_member_spheres(members, b); });
}

void Simulation::ensure_wall_histories() {
  const size_t need = spheres_.size() * walls_.size();
  if (wall_histories_.size() < need) wall_histories_.resize(need);
}

void Simulation::describe_spheres_to_list(size_t first) {
  const size_t ns = spheres_.size();
  fixed_sphere_.resize(ns - first);
  reach_m_.resize(ns - first);
  // Each sphere's reach: the distance it covers in kReachSteps at its present
  // speed (a clump's sphere adds its spin about the centre) and under gravity, at
  // least the floor. Grains at rest in a pile then list only the grains within
  // twice the floor, while the falling ones keep the whole skin (docs/performance.md,
  // eighth profile round). A floor of a tenth of a radius suits steps of E/1000; at
  // full stiffness the steps are 30 times shorter, the list is rebuilt every
  // kReachSteps or so for the falling grains anyway, and a late thesis pile then
  // listed 49,000 pairs for 30,500 contacts (twenty-first round), so the floor
  // follows the step through the disturbance speed.
  const double horizon_s = kReachSteps * config_.time_step_s;
  const double fall_m = 0.5 * config_.gravity_m_s2.norm() * horizon_s * horizon_s;
  const double r_min = smallest_radius_m();
  const double floor_m = config_.disturbance_speed_m_s > 0.0
                             ? std::clamp(config_.disturbance_speed_m_s * horizon_s, kReachFloorMinRadii * r_min,
                                          kReachFloorMaxRadii * r_min)
                             : kReachFloorMaxRadii * r_min;
  for (size_t i = first; i < ns; ++i) {
    const uint32_t b = spheres_.body[i];
    // Spheres of driven bodies at rest never move: a pair of two of them (the
    // fixed grains of a platform, 546 of the small pile's 2,085 listed pairs a
    // step) can never meet, so it is not listed and not checked every step.
    fixed_sphere_[i - first] = bodies_.motion[b] == Motion::kKinematic && bodies_.vel[b] == Vec3::Zero();
    const double lever_m = (spheres_.pos[i] - bodies_.pos[b]).norm();
    const double speed_m_s = bodies_.vel[b].norm() + bodies_.omega[b].norm() * lever_m;
    reach_m_[i - first] = std::max(floor_m, speed_m_s * horizon_s + fall_m);
  }
}

void Simulation::rebuild_neighbors() {
  const uint32_t reorder_every = config_.reorder_interval_builds;
  if (reorder_every > 0 && neighbors_.builds() % reorder_every == 0) sort_bodies_by_cell();
  describe_spheres_to_list(0);
  neighbors_.rebuild(spheres_, fixed_sphere_, reach_m_, thread_count());
  const size_t ns = spheres_.size();
  ensure_wall_histories();
  const size_t nw = walls_.size();
  const double skin = neighbors_.skin_m();
  may_touch_wall_.resize(ns * nw);
  for (size_t i = 0; i < ns; ++i) {
    for (size_t w = 0; w < nw; ++w) {
      may_touch_wall_[i * nw + w] = wall_histories_.states[i * nw + w].active ||
                                    wall_proximity(walls_[w], spheres_.pos[i]).distance_m < spheres_.radius[i] + skin;
    }
  }
}

double Simulation::kinetic_energy_j() const {
  double e = 0.0;
  for (size_t b = 0; b < bodies_.size(); ++b) {
    if (bodies_.motion[b] != Motion::kDynamic) continue;
    e += 0.5 * bodies_.mass[b] * bodies_.vel[b].squaredNorm() + 0.5 * bodies_.omega[b].dot(bodies_.ang_mom[b]);
  }
  return e;
}

double Simulation::mechanical_energy_j() const {
  double e = kinetic_energy_j();
  for (size_t b = 0; b < bodies_.size(); ++b) {
    if (bodies_.motion[b] != Motion::kDynamic) continue;
    e -= bodies_.mass[b] * config_.gravity_m_s2.dot(bodies_.pos[b]);
  }
  return e;
}

void Simulation::compute_forces(bool closing_kick) {
  const size_t nb = bodies_.size();
  const size_t nw = walls_.size();
  const double dt = config_.time_step_s;
  const auto& options = config_.contact;
  ensure_wall_histories();
  refresh_body_factors();

  // Velocities the velocity-dependent forces see (see SimulationConfig): estimates
  // of the full-step velocities for synchronized Verlet, which step's drift pass
  // formed, the bodies' own (the half-step ones) otherwise.
  const bool estimate = config_.synchronized_verlet && forces_ready_;
  // The drag's held factors are computed again every drag_refresh_steps steps.
  const bool refresh_drag = config_.drag_refresh_steps <= 1 || stats_.steps % config_.drag_refresh_steps == 0;
  const int threads = step_threads();
  const std::vector<Vec3>& vel_seen = estimate ? vel_est_ : bodies_.vel;
  const std::vector<Vec3>& omega_seen = estimate ? omega_est_ : bodies_.omega;

  // Flags are set only where a frozen body is touched: clear them only after a
  // pass that set some.
  if (wake_flags_set_) {
    wake_.assign(nb, 0);
  } else {
    wake_.resize(nb, 0);
  }
  // Per-thread force buffers stay zero between passes: each thread adds into
  // its own, notes the range of bodies it touched, and the reduction reads and
  // clears only those ranges. Spheres are split into blocks, two a thread, so on
  // a large bed each thread touches about its blocks (memory traffic, not
  // arithmetic, limits two threads there: docs/performance.md).
  // Buffers of threads a small step leaves out stay zero for when they return.
  if (thread_force_.size() < static_cast<size_t>(threads)) {
    thread_force_.resize(threads);
    thread_torque_.resize(threads);
  }
  thread_pass_.assign(threads, {});
  // Each thread takes an equal share of the spheres and of the listed pairs, in
  // two blocks (VerletList::split_rows). In a pour the falling grains, created
  // last, sit at the end of the index range: equal blocks of spheres gave the
  // first thread 80-100% of the contacts (docs/performance.md, sixth profile
  // round), and one block of equal pairs gave the per-body passes of one thread
  // all the falling grains (thirteenth round).
  const std::array<uint64_t, 3> row_split_of = {neighbors_.builds(), neighbors_.sphere_count(),
                                               neighbors_.pair_count()};
  if (row_split_of != row_split_of_ || thread_row_bounds_.size() != 2 * static_cast<size_t>(threads) + 1) {
    neighbors_.split_rows(threads, thread_row_bounds_);
    row_split_of_ = row_split_of;
  }
  const size_t* const row_bounds = thread_row_bounds_.data();
  const std::array<uint64_t, 2> busy_rows_of = {neighbors_.revision(), nw};
  if (busy_rows_of != busy_rows_of_) {
    busy_rows_.clear();
    for (size_t i = 0; i < neighbors_.sphere_count(); ++i) {
      bool busy = neighbors_.begin(i) != neighbors_.end(i);
      for (size_t w = 0; w < nw && !busy; ++w) busy = may_touch_wall_[i * nw + w] != 0;
      if (busy) busy_rows_.push_back(static_cast<uint32_t>(i));
    }
    busy_rows_of_ = busy_rows_of;
  }
  const size_t* const body_bounds = body_ranges(threads);

  // The contact loop's share of the force section: two clock reads a pass.
  const auto contacts_start = std::chrono::steady_clock::now();
  parallel_team(threads, [&](int tid) {
    double max_ratio = 0.0, max_overlap = 0.0;
    uint32_t active = 0, flagged = 0;
    // Sum of every force, torque and position component: finite exactly when all
    // are (a NaN or an infinity stays in the sum), checked without another pass.
    double health = 0.0;
    auto& force = thread_force_[tid];
    auto& torque = thread_torque_[tid];
    force.resize(nb, Vec3::Zero());
    torque.resize(nb, Vec3::Zero());
    uint32_t touched_lo = UINT32_MAX, touched_hi = 0;

    const bool epsd = options.rolling == contact::RollingKind::kEpsd;
    // EPSD reads the rolling inertia, CDT the rolling compliance; SDS and no
    // rolling read neither.
    const bool lever_inertia = options.rolling != contact::RollingKind::kNone &&
                               options.rolling != contact::RollingKind::kSds;
    const SphereContactFacts* const facts = sphere_facts_.data();
    const bool spheres_are_bodies = spheres_are_bodies_;

    // What the quick reject reads, addresses in locals: most listed pairs are
    // apart, and through the vectors each was loaded again after every store.
    const uint32_t* const row_offsets = neighbors_.row_offsets();
    const uint32_t* const partners = neighbors_.partners();
    const uint8_t* const holds = neighbors_.holds();
    const Vec3* const sphere_pos = spheres_.pos.data();
    const uint32_t* const busy_rows_begin = busy_rows_.data();
    const uint32_t* const busy_rows_end = busy_rows_begin + busy_rows_.size();
    for (int part = 0; part < 2; ++part) {
      const IndexRange rows = thread_range(row_bounds, threads, tid, part);
      const uint32_t* const busy_first =
          std::lower_bound(busy_rows_begin, busy_rows_end, static_cast<uint32_t>(rows.begin));
      const uint32_t* const busy_last = std::lower_bound(busy_first, busy_rows_end, static_cast<uint32_t>(rows.end));
      for (const uint32_t* busy = busy_first; busy != busy_last; ++busy) {
        const size_t i = *busy;
        const SphereContactFacts& fi = facts[i];
        const uint32_t bi = fi.body;
        const Vec3& pi = sphere_pos[i];
        const double ri = fi.radius_m;
        const uint32_t row_end = row_offsets[i + 1];
        for (uint32_t k = row_offsets[i]; k < row_end; ++k) {
          const uint32_t j = partners[k];
          const Vec3 d = pi - sphere_pos[j];
          const SphereContactFacts& fj = facts[j];
          const double rj = fj.radius_m;
          const double dist2 = d.squaredNorm();
          // Quick reject: apart and not holding an attached (JKR) contact.
          if (!holds[k] && dist2 >= (ri + rj) * (ri + rj)) continue;
          auto& state = neighbors_.state(k);
          const uint32_t bj = fj.body;
          const bool frozen_i = fi.motion == Motion::kFrozen;
          const bool frozen_j = fj.motion == Motion::kFrozen;
          // Neither moves (frozen, or frozen on a fixed platform grain): nothing to
          // compute. Two driven bodies still interact (the pull-off test measures that).
          if ((frozen_i || frozen_j) && fi.motion != Motion::kDynamic && fj.motion != Motion::kDynamic) {
            continue;
          }
          const double dist = std::sqrt(dist2);
          contact::ContactInput in;
          // 1/dist as dist/dist2: the division starts with the square root instead
          // of after it, and the springs' turn, the law's longest chain, waits on
          // the normal (2% off a contact-step, docs/performance.md, thirtieth round).
          in.normal = d * (dist * (1.0 / dist2));
          in.overlap_m = ri + rj - dist;
          in.r_eff_m = contact::effective_radius(ri, rj);
          const double im = fi.inv_mass_per_kg + fj.inv_mass_per_kg;
          // Two driven bodies: damping sees their real masses.
          in.m_eff_kg = im > 0.0 ? 1.0 / im : contact::effective_mass(fi.mass_kg, fj.mass_kg);
          in.lever_i_m = ri - 0.5 * in.overlap_m;
          in.lever_j_m = rj - 0.5 * in.overlap_m;
          // The arms from each body's centre of mass to the contact point. A body of
          // one sphere has them along the normal, -l_i n and l_j n (l_i + l_j is
          // the distance), so w_i x arm_i - w_j x arm_j = -(l_i w_i + l_j w_j) x n:
          // one cross product for both spins, one for both torques below, and no
          // load of the bodies' positions (the thesis's last pile 6% faster a
          // contact-step: docs/performance.md, fortieth round). Under classic
          // Verlet the dashpots see the same velocities as the springs.
          Vec3 arm_i, arm_j;
          if (spheres_are_bodies) {
            in.v_rel = (vel_seen[bi] - vel_seen[bj]) -
                       (in.lever_i_m * omega_seen[bi] + in.lever_j_m * omega_seen[bj]).cross(in.normal);
            in.slip_rel =
                estimate ? Vec3((bodies_.vel[bi] - bodies_.vel[bj]) -
                                (in.lever_i_m * bodies_.omega[bi] + in.lever_j_m * bodies_.omega[bj]).cross(in.normal))
                         : in.v_rel;
          } else {
            const Vec3 cp = pi - in.lever_i_m * in.normal;
            arm_i = cp - bodies_.pos[bi];
            arm_j = cp - bodies_.pos[bj];
            in.v_rel = (vel_seen[bi] + omega_seen[bi].cross(arm_i)) - (vel_seen[bj] + omega_seen[bj].cross(arm_j));
            in.slip_rel = estimate ? Vec3((bodies_.vel[bi] + bodies_.omega[bi].cross(arm_i)) -
                                          (bodies_.vel[bj] + bodies_.omega[bj].cross(arm_j)))
                                   : in.v_rel;
          }
          in.omega_rel = bodies_.omega[bi] - bodies_.omega[bj];
          // 1 / (I + m l^2) of each body about the contact point (0 when it cannot
          // turn), for the laws that read it: two divisions a contact otherwise.
          const double ri_inv = lever_inertia && fi.motion == Motion::kDynamic
                                    ? 1.0 / (fi.inertia_kg_m2 + fi.mass_kg * in.lever_i_m * in.lever_i_m)
                                    : 0.0;
          const double rj_inv = lever_inertia && fj.motion == Motion::kDynamic
                                    ? 1.0 / (fj.inertia_kg_m2 + fj.mass_kg * in.lever_j_m * in.lever_j_m)
                                    : 0.0;
          in.rolling_inertia_kg_m2 = epsd && (ri_inv + rj_inv) > 0.0 ? 1.0 / (ri_inv + rj_inv) : kInf;
          // Rolling couples spin to translation through the contact: the moment that
          // stops the relative rolling in one step acts on I + m l^2 of each body.
          in.rolling_compliance = in.lever_i_m * ri_inv + in.lever_j_m * rj_inv;
          in.dt_s = dt;
          const auto& pair = interactions_.pair(fi.material, fj.material);
          const bool was_active = state.active;
          const auto out = contact::evaluate_contact(options, pair, in, state, neighbors_.rolling_moment(k));
          neighbors_.note_contact(k, state.active);
          if (!out.in_contact) continue;
          ++active;
          if (frozen_i != frozen_j && wake_on_contact_ && (!was_active || in.v_rel.norm() > wake_speed_m_s_)) {
            // A moving body hits or rubs a frozen one: it wakes next step.
  #pragma omp atomic write
            wake_[frozen_i ? bi : bj] = 1;
            ++flagged;
          }
          // Divide only for a new largest ratio.
          const double r_min = std::min(ri, rj);
          if (in.overlap_m > max_ratio * r_min) max_ratio = in.overlap_m / r_min;
          max_overlap = std::max(max_overlap, in.overlap_m);
          touched_lo = std::min(touched_lo, std::min(bi, bj));
          touched_hi = std::max(touched_hi, std::max(bi, bj));
          force[bi] += out.force_on_i;
          force[bj] -= out.force_on_i;
          if (spheres_are_bodies) {
            const Vec3 turn = in.normal.cross(out.force_on_i);
            torque[bi] += out.rolling_torque_i - in.lever_i_m * turn;
            torque[bj] += out.rolling_torque_j - in.lever_j_m * turn;
          } else {
            torque[bi] += arm_i.cross(out.force_on_i) + out.rolling_torque_i;
            torque[bj] -= arm_j.cross(out.force_on_i) - out.rolling_torque_j;
          }
        }
        // Only the walls the sphere may touch before the next build: a grain on
        // the platform's face skips its side, a wall search of two roots and two
        // divisions a step (docs/performance.md, twelfth round). The flags first,
        // the body's motion one load further.
        const uint8_t* const may_touch = may_touch_wall_.data() + i * nw;
        for (size_t w = 0; w < nw; ++w) {
          if (!may_touch[w]) continue;
          if (fi.motion == Motion::kFrozen) break;
          const size_t h = i * nw + w;
          auto& state = wall_histories_.states[h];
          const WallProximity prox = wall_proximity(walls_[w], pi);
          if (!state.active && prox.distance_m >= ri) continue;
          contact::ContactInput in;
          in.normal = prox.normal;
          in.overlap_m = ri - prox.distance_m;
          in.r_eff_m = ri;
          in.m_eff_kg = fi.mass_kg;
          in.lever_i_m = ri - 0.5 * in.overlap_m;
          in.lever_j_m = 0.0;
          // A body of one sphere has its arm along the normal (above).
          const Vec3 arm_i = spheres_are_bodies ? Vec3(-in.lever_i_m * in.normal)
                                                : Vec3(pi - in.lever_i_m * in.normal - bodies_.pos[bi]);
          in.v_rel = vel_seen[bi] + omega_seen[bi].cross(arm_i);
          in.slip_rel = estimate ? Vec3(bodies_.vel[bi] + bodies_.omega[bi].cross(arm_i)) : in.v_rel;
          in.omega_rel = bodies_.omega[bi];
          const bool turns_i = fi.motion == Motion::kDynamic;
          in.rolling_inertia_kg_m2 = turns_i ? fi.inertia_kg_m2 + fi.mass_kg * in.lever_i_m * in.lever_i_m : kInf;
          in.rolling_compliance = turns_i ? in.lever_i_m / in.rolling_inertia_kg_m2 : 0.0;
          in.dt_s = dt;
          const auto& pair = interactions_.pair(fi.material, walls_[w].material);
          const auto out = contact::evaluate_contact(options, pair, in, state, wall_histories_.rolling_moments_n_m[h]);
          if (!out.in_contact) continue;
          ++active;
          if (in.overlap_m > max_ratio * ri) max_ratio = in.overlap_m / ri;
          max_overlap = std::max(max_overlap, in.overlap_m);
          touched_lo = std::min(touched_lo, bi);
          touched_hi = std::max(touched_hi, bi);
          force[bi] += out.force_on_i;
          torque[bi] += arm_i.cross(out.force_on_i) + out.rolling_torque_i;
        }
      }
    }
    thread_pass_[tid].touched_lo = touched_lo;
    thread_pass_[tid].touched_hi = touched_hi;
    thread_pass_[tid].force = force.data();
    thread_pass_[tid].torque = torque.data();
    team_barrier();
    if (tid == 0) {
      step_times_.contacts_s +=
          std::chrono::duration<double>(std::chrono::steady_clock::now() - contacts_start).count();
    }

    // Reduce the per-thread buffers, then add body forces; with closing_kick,
    // kick each body as soon as its force is whole (Simulation::step).
    auto reduce = [&]<int kThreads>() {
      const ForceReduction<ThreadForcePass, kThreads> body_force(thread_pass_.data(), threads, bodies_,
                                                                 vel_seen.data(), config_, refresh_drag);
      const KickArrays kick(bodies_);
      Vec3 health_sum = Vec3::Zero();
      for (int part = 0; part < 2; ++part) {
        const IndexRange bodies = thread_range(body_bounds, threads, tid, part);
        for (size_t b = bodies.begin; b < bodies.end; ++b) {
          health_sum += body_force(b);
          if (closing_kick) kick_body(kick, bodies_, b, dt);
        }
      }
      health += health_sum.sum();
      team_barrier();
    };
    if (lanes_apply_) {
      const LaneArrays lanes(bodies_, spheres_, lane_inv_mass_, lane_inv_inertia_);
      for (int part = 0; part < 2; ++part) {
        const IndexRange bodies = thread_range(body_bounds, threads, tid, part);
        health += reduce_lanes(thread_pass_.data(), threads, bodies_, vel_seen.data(), lane_weight_.data(), config_,
                               refresh_drag, bodies.begin, bodies.end);
        if (closing_kick) kick_lanes(lanes, bodies.begin, bodies.end, dt);
      }
      team_barrier();
    } else if (threads == 1) {
      reduce.template operator()<1>();
    } else if (threads == 2) {
      reduce.template operator()<2>();
    } else {
      reduce.template operator()<0>();
    }
    auto& pass = thread_pass_[tid];
    pass.max_ratio = max_ratio;
    pass.max_overlap_m = max_overlap;
    pass.health = health;
    pass.active_contacts = active;
    pass.wake_flags = flagged;
  });

  double max_ratio = 0.0, max_overlap = 0.0, health = 0.0;
  uint32_t active = 0;
  wake_flags_set_ = false;
  for (const auto& pass : thread_pass_) {
    wake_flags_set_ = wake_flags_set_ || pass.wake_flags > 0;
    max_ratio = std::max(max_ratio, pass.max_ratio);
    max_overlap = std::max(max_overlap, pass.max_overlap_m);
    health += pass.health;
    active += pass.active_contacts;
  }
  stats_.active_contacts = active;
  stats_.max_overlap_ratio = std::max(stats_.max_overlap_ratio, max_ratio);
  stats_.max_overlap_m = std::max(stats_.max_overlap_m, max_overlap);
  stats_.last_max_overlap_ratio = max_ratio;
  if (max_ratio > config_.max_overlap_ratio) {
    const uint32_t body = deepest_overlap_body();
    std::ostringstream msg;
    msg << "overlap of " << max_ratio * 100.0 << "% of a radius exceeds the limit of "
        << config_.max_overlap_ratio * 100.0 << "% at step " << stats_.steps << " on particle " << body << " (id "
        << bodies_.id[body] << ") (time step too large for the impact speed, or stiffness too low)";
    throw NumericalFault(FaultKind::kExcessiveOverlap, stats_.steps, body, msg.str());
  }
  if (!std::isfinite(health)) {
    // Name the first body with a non-finite force, torque or position.
    size_t bad = 0;
    while (bad + 1 < nb && bodies_.force[bad].allFinite() && bodies_.torque[bad].allFinite() &&
           bodies_.pos[bad].allFinite()) {
      ++bad;
    }
    std::ostringstream msg;
    msg << "non-finite force or position on particle " << bad << " at step " << stats_.steps;
    throw NumericalFault(FaultKind::kNonFinite, stats_.steps, static_cast<uint32_t>(bad), msg.str());
  }
}

double Simulation::body_energy_j(size_t b) const {
  return 0.5 * bodies_.mass[b] * bodies_.vel[b].squaredNorm() + 0.5 * bodies_.omega[b].dot(bodies_.ang_mom[b]) -
         bodies_.mass[b] * config_.gravity_m_s2.dot(bodies_.pos[b]);
}

void Simulation::freeze(uint32_t b) {
  if (bodies_.motion[b] != Motion::kDynamic) return;
  if (forces_ready_) energy_reference_j_ -= body_energy_j(b);
  bodies_.motion[b] = Motion::kFrozen;
  refresh_body_motion(b);
  bodies_.vel[b].setZero();
  bodies_.omega[b].setZero();
  bodies_.ang_mom[b].setZero();
}

void Simulation::wake_flagged() {
  if (!wake_flags_set_) return;
  const KickArrays kick(bodies_);
  for (size_t b = 0; b < wake_.size(); ++b) {
    if (!wake_[b] || bodies_.motion[b] != Motion::kFrozen) continue;
    bodies_.motion[b] = Motion::kDynamic;
    refresh_body_motion(b);
    energy_reference_j_ += body_energy_j(b);
    kick_body(kick, bodies_, b, config_.time_step_s);
  }
}

void Simulation::refresh_body_factors() {
  if (!body_factors_stale_) return;
  body_factors_stale_ = false;
  const size_t nb = bodies_.size();
  sphere_facts_.resize(spheres_.size());
  for (size_t i = 0; i < spheres_.size(); ++i) {
    const uint32_t b = spheres_.body[i];
    sphere_facts_[i] = {spheres_.radius[i],
                        contact_inverse_mass(bodies_.motion[b], bodies_.inv_mass[b]),
                        bodies_.mass[b],
                        scalar_inertia(bodies_.inertia[b]),
                        b,
                        spheres_.material[i],
                        bodies_.motion[b]};
  }
  const auto& counts = bodies_.sphere_count;
  // Not with no bodies: the lanes' addresses are those of the arrays' first elements.
  spheres_are_bodies_ = nb > 0 && spheres_.size() == nb &&
                        std::all_of(counts.begin(), counts.end(), [](uint32_t n) { return n == 1; });
  lanes_apply_ = config_.lane_passes && spheres_are_bodies_;
  if (!lanes_apply_) return;
  lane_inv_mass_.resize(3 * nb);
  lane_inv_inertia_.resize(3 * nb);
  lane_weight_.resize(3 * nb);
  for (size_t b = 0; b < nb; ++b) {
    const Vec3 weight = bodies_.mass[b] * config_.gravity_m_s2;
    const double im = lane_inverse_mass(bodies_.motion[b], bodies_.inv_mass[b]);
    for (size_t c = 0; c < 3; ++c) {
      lane_inv_mass_[3 * b + c] = im;
      lane_inv_inertia_[3 * b + c] = bodies_.inv_inertia[b];
      lane_weight_[3 * b + c] = weight[c];
    }
  }
}

void Simulation::refresh_body_motion(size_t b) {
  if (body_factors_stale_) return;  // a whole refill comes first
  const Motion m = bodies_.motion[b];
  for (uint32_t i = bodies_.first_sphere[b]; i < bodies_.first_sphere[b] + bodies_.sphere_count[b]; ++i) {
    sphere_facts_[i].motion = m;
    sphere_facts_[i].inv_mass_per_kg = contact_inverse_mass(m, bodies_.inv_mass[b]);
  }
  if (!lanes_apply_) return;
  const double im = lane_inverse_mass(m, bodies_.inv_mass[b]);
  for (size_t c = 0; c < 3; ++c) lane_inv_mass_[3 * b + c] = im;
}

std::vector<uint8_t> Simulation::supported_by(const std::vector<size_t>& walls) const {
  const size_t nb = bodies_.size();
  // Union-find over bodies; index nb stands for the walls.
  std::vector<uint32_t> parent(nb + 1);
  for (size_t i = 0; i <= nb; ++i) parent[i] = static_cast<uint32_t>(i);
  auto find = [&](uint32_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  auto unite = [&](uint32_t a, uint32_t b) { parent[find(a)] = find(b); };
  const size_t nw = walls_.size();
  for (size_t i = 0; i < spheres_.size() && i < neighbors_.sphere_count(); ++i) {
    for (uint32_t k = neighbors_.begin(i); k < neighbors_.end(i); ++k) {
      if (neighbors_.state(k).active) unite(spheres_.body[i], spheres_.body[neighbors_.partner(k)]);
    }
    for (size_t w : walls) {
      if (w < nw && i * nw + w < wall_histories_.size() && wall_histories_.states[i * nw + w].active) {
        unite(spheres_.body[i], static_cast<uint32_t>(nb));
      }
    }
  }
  // Driven bodies (a platform of fixed grains) hold up what rests on them too.
  for (size_t b = 0; b < nb; ++b) {
    if (bodies_.motion[b] == Motion::kKinematic) unite(static_cast<uint32_t>(b), static_cast<uint32_t>(nb));
  }
  std::vector<uint8_t> out(nb, 0);
  const uint32_t root = find(static_cast<uint32_t>(nb));
  for (size_t b = 0; b < nb; ++b) out[b] = find(static_cast<uint32_t>(b)) == root;
  return out;
}

size_t Simulation::frozen_count() const {
  return static_cast<size_t>(std::count(bodies_.motion.begin(), bodies_.motion.end(), Motion::kFrozen));
}

double Simulation::mean_coordination() const {
  const auto dynamic = [&](uint32_t body) { return bodies_.motion[body] == Motion::kDynamic ? 1u : 0u; };
  const size_t nw = walls_.size();
  uint64_t contact_ends = 0;
  for (size_t i = 0; i < spheres_.size() && i < neighbors_.sphere_count(); ++i) {
    const uint32_t bi = spheres_.body[i];
    for (uint32_t k = neighbors_.begin(i); k < neighbors_.end(i); ++k) {
      if (neighbors_.state(k).active) contact_ends += dynamic(bi) + dynamic(spheres_.body[neighbors_.partner(k)]);
    }
    for (size_t w = 0; w < nw && i * nw + w < wall_histories_.size(); ++w) {
      if (wall_histories_.states[i * nw + w].active) contact_ends += dynamic(bi);
    }
  }
  const auto moving = static_cast<size_t>(std::count(bodies_.motion.begin(), bodies_.motion.end(), Motion::kDynamic));
  return moving > 0 ? static_cast<double>(contact_ends) / static_cast<double>(moving) : 0.0;
}

void Simulation::remove_flagged(const std::vector<uint8_t>& flags) {
  std::vector<uint32_t> kept;
  kept.reserve(bodies_.size());
  for (size_t b = 0; b < bodies_.size(); ++b) {
    if (!flags[b]) {
      kept.push_back(static_cast<uint32_t>(b));
    } else if (forces_ready_ && bodies_.motion[b] == Motion::kDynamic) {
      energy_reference_j_ -= body_energy_j(b);
    }
  }
  keep_bodies_in_order(kept);
}

void Simulation::sort_bodies_by_cell() {
  const size_t nb = bodies_.size();
  if (nb < 2) return;
  Vec3 lo = bodies_.pos[0], hi = bodies_.pos[0];
  double r_max = 0.0;
  for (size_t b = 0; b < nb; ++b) {
    lo = lo.cwiseMin(bodies_.pos[b]);
    hi = hi.cwiseMax(bodies_.pos[b]);
  }
  for (double r : spheres_.radius) r_max = std::max(r_max, r);
  // Cells of the neighbor search's size, so that bodies in one cell share their
  // neighbours, taken row by row: z fastest, then y, then x. As the force pass
  // walks the bodies, the partners in each neighbouring column then come in
  // steady strides, which the hardware prefetchers can follow (the likely
  // reason); a Morton (Z-order) walk keeps them nearer on average but jumps at
  // every octree boundary. The rows take 6-8% off a step of a 10^5 bed and run
  // the late thesis pile 11% faster (docs/performance.md, twenty-ninth round).
  // x goes slowest because a pile is wider than it is tall: the slab of the two
  // faster axes, which lies between a body and its partners in the next slab, is
  // then a width times a height (4% faster than z slowest on the thesis pile).
  // 2^21 cells an axis covers any box.
  const double cell = std::max({2.0 * r_max + neighbors_.skin_m(), (hi - lo).maxCoeff() / 2097151.0, 1e-300});
  std::vector<std::pair<uint64_t, uint32_t>> keyed(nb);
  for (size_t b = 0; b < nb; ++b) {
    const Vec3 c = (bodies_.pos[b] - lo) / cell;
    keyed[b] = {static_cast<uint64_t>(c.x()) << 42 | static_cast<uint64_t>(c.y()) << 21 | static_cast<uint64_t>(c.z()),
                static_cast<uint32_t>(b)};
  }
  // Ties keep their present order, so the result depends on the state alone.
  std::sort(keyed.begin(), keyed.end());
  std::vector<uint32_t> order(nb);
  for (size_t k = 0; k < nb; ++k) order[k] = keyed[k].second;
  keep_bodies_in_order(order);
}

void Simulation::keep_bodies_in_order(const std::vector<uint32_t>& order) {
  std::vector<uint32_t> new_sphere(spheres_.size(), UINT32_MAX);
  Bodies kept_bodies;
  Spheres kept_spheres;
  contact::ContactHistories kept_wall_histories;
  std::vector<uint8_t> kept_may_touch_wall;
  // The dashpots' velocities, formed in the drift pass before a rebuild may sort
  // the bodies, when there are any.
  const bool carry_estimate = vel_est_.size() == bodies_.size();
  std::vector<Vec3> kept_vel_est, kept_omega_est;
  const size_t nw = walls_.size();
  ensure_wall_histories();
  for (const uint32_t b : order) {
    const uint32_t nbi = static_cast<uint32_t>(kept_bodies.pos.size());
    kept_bodies.pos.push_back(bodies_.pos[b]);
    kept_bodies.vel.push_back(bodies_.vel[b]);
    kept_bodies.force.push_back(bodies_.force[b]);
    kept_bodies.torque.push_back(bodies_.torque[b]);
    kept_bodies.omega.push_back(bodies_.omega[b]);
    kept_bodies.ang_mom.push_back(bodies_.ang_mom[b]);
    kept_bodies.orientation.push_back(bodies_.orientation[b]);
    kept_bodies.inertia.push_back(bodies_.inertia[b]);
    kept_bodies.mass.push_back(bodies_.mass[b]);
    kept_bodies.inv_mass.push_back(bodies_.inv_mass[b]);
    kept_bodies.inv_inertia.push_back(bodies_.inv_inertia[b]);
    kept_bodies.volume_radius.push_back(bodies_.volume_radius[b]);
    kept_bodies.drag_factor_n_s_m.push_back(bodies_.drag_factor_n_s_m[b]);
    kept_bodies.motion.push_back(bodies_.motion[b]);
    kept_bodies.first_sphere.push_back(static_cast<uint32_t>(kept_spheres.pos.size()));
    kept_bodies.sphere_count.push_back(bodies_.sphere_count[b]);
    kept_bodies.type.push_back(bodies_.type[b]);
    kept_bodies.id.push_back(bodies_.id[b]);
    if (carry_estimate) {
      kept_vel_est.push_back(vel_est_[b]);
      kept_omega_est.push_back(omega_est_[b]);
    }
    for (uint32_t s = bodies_.first_sphere[b]; s < bodies_.first_sphere[b] + bodies_.sphere_count[b]; ++s) {
      new_sphere[s] = static_cast<uint32_t>(kept_spheres.pos.size());
      kept_spheres.pos.push_back(spheres_.pos[s]);
      kept_spheres.offset.push_back(spheres_.offset[s]);
      kept_spheres.radius.push_back(spheres_.radius[s]);
      kept_spheres.body.push_back(nbi);
      kept_spheres.material.push_back(spheres_.material[s]);
      for (size_t w = 0; w < nw; ++w) {
        kept_wall_histories.push_back(wall_histories_, s * nw + w);
        kept_may_touch_wall.push_back(may_touch_wall_[s * nw + w]);
      }
    }
  }
  neighbors_.remap(new_sphere, kept_spheres.pos.size());
  if (carry_estimate) {
    vel_est_ = std::move(kept_vel_est);
    omega_est_ = std::move(kept_omega_est);
  }
  bodies_ = std::move(kept_bodies);
  spheres_ = std::move(kept_spheres);
  body_factors_stale_ = true;
  wall_histories_.swap(kept_wall_histories);
  may_touch_wall_ = std::move(kept_may_touch_wall);
}

uint32_t Simulation::deepest_overlap_body() const {
  double worst = -kInf;
  uint32_t body = 0;
  for (size_t i = 0; i < spheres_.size(); ++i) {
    for (uint32_t k = neighbors_.begin(i); k < neighbors_.end(i); ++k) {
      const uint32_t j = neighbors_.partner(k);
      const double ratio = (spheres_.radius[i] + spheres_.radius[j] - (spheres_.pos[i] - spheres_.pos[j]).norm()) /
                           std::min(spheres_.radius[i], spheres_.radius[j]);
      if (ratio > worst) {
        worst = ratio;
        body = spheres_.body[i];
      }
    }
    for (const auto& w : walls_) {
      const double ratio = 1.0 - wall_proximity(w, spheres_.pos[i]).distance_m / spheres_.radius[i];
      if (ratio > worst) {
        worst = ratio;
        body = spheres_.body[i];
      }
    }
  }
  return body;
}

void Simulation::check_energy() {
  const double ke = kinetic_energy_j();
  double z_lo = kInf, z_hi = -kInf, mass = 0.0;
  for (size_t b = 0; b < bodies_.size(); ++b) {
    if (bodies_.motion[b] != Motion::kDynamic) continue;
    const double h = -config_.gravity_m_s2.normalized().dot(bodies_.pos[b]);
    z_lo = std::min(z_lo, h);
    z_hi = std::max(z_hi, h);
    mass += bodies_.mass[b];
  }
  if (mass <= 0.0) return;
  const double g = config_.gravity_m_s2.norm();
  energy_scale_j_ = std::max(energy_scale_j_, ke + mass * g * (z_hi - z_lo));
  const double e = mechanical_energy_j();
  double r_max = 0.0;
  for (double r : spheres_.radius) r_max = std::max(r_max, r);
  const double allowance = config_.energy_growth_tolerance * energy_scale_j_ +
                           stats_.active_contacts * adhesion_energy_bound(interactions_, config_.contact, r_max);
  if (e - energy_reference_j_ > allowance) {
    std::ostringstream msg;
    msg << "mechanical energy grew by " << (e - energy_reference_j_) << " J without input (allowed "
        << allowance << " J) at step " << stats_.steps << ": the integration is unstable";
    throw NumericalFault(FaultKind::kEnergyGrowth, stats_.steps, 0, msg.str());
  }
}

double Simulation::smallest_radius_m() const {
  return spheres_.radius.empty() ? kInf : *std::min_element(spheres_.radius.begin(), spheres_.radius.end());
}

void Simulation::adapt_skin() {
  // The skin trades rebuilds against pairs checked every step: a pour (most
  // grains falling, a rebuild every few dozen steps) runs 13% faster with twice
  // the default skin, a resting bed 15% slower (docs/performance.md). So the skin
  // follows the measured displacement: wider while rebuilds come often, narrower
  // while they are rare, within [0.2, 1.2] of the smallest radius. It changes only
  // here, right before a build, so the half-skin test always matches the list.
  if (config_.neighbor_skin_m > 0.0 || spheres_.size() == 0) return;
  const double r_min = smallest_radius_m();
  double skin = neighbors_.skin_m();
  if (steps_since_rebuild_ < kFrequentRebuildSteps) skin *= 1.25;
  if (steps_since_rebuild_ > kRareRebuildSteps) skin *= 0.8;
  neighbors_.set_skin(std::clamp(skin, 0.2 * r_min, 1.2 * r_min));
}

void Simulation::step() {
  // Each part's wall time goes to its section as it ends: four clock reads a
  // step, 25 ns each on kvm-clock (docs/performance.md, thirty-eighth round).
  using Clock = std::chrono::steady_clock;
  auto mark = Clock::now();
  auto charge = [&mark](double& section_s) {
    const auto now = Clock::now();
    section_s += std::chrono::duration<double>(now - mark).count();
    mark = now;
  };
  const double dt = config_.time_step_s;
  if (neighbors_.skin_m() <= 0.0) {
    const double r_min = smallest_radius_m();
    neighbors_.set_skin(config_.neighbor_skin_m > 0.0 ? config_.neighbor_skin_m
                                                      : 0.4 * (r_min < kInf ? r_min : 1e-3));
  }
  if (!forces_ready_) {
    update_sphere_positions();
    rebuild_neighbors();
    charge(step_times_.neighbor_s);
    compute_forces();
    forces_ready_ = true;
    energy_reference_j_ = mechanical_energy_j();
    charge(step_times_.force_s);
  }
  const size_t nb = bodies_.size();
  // One pass over the bodies before the forces: the first half kick and the
  // drift, the member spheres' new positions, and the velocities that
  // synchronized Verlet's dashpots see, v(n+1/2) + dt/2 a(n) (compute_forces
  // reads them). These were three passes (docs/performance.md, ninth profile
  // round).
  const bool estimate = config_.synchronized_verlet;
  if (estimate) {
    vel_est_.resize(nb);
    omega_est_.resize(nb);
  }
  Vec3* const vel_est = vel_est_.data();
  Vec3* const omega_est = omega_est_.data();
  const int drift_threads = step_threads();
  refresh_body_factors();
  // Each block also tests whether its spheres moved beyond their reach, while
  // they are at hand: the test's own thread region cost as much as the test on
  // the thesis scene's two threads (docs/performance.md, eighteenth round).
  std::atomic<bool> moved_beyond_reach{false};
  std::atomic<bool>* const moved = &moved_beyond_reach;
  const VerletList* const listed_pairs = &neighbors_;
  const Spheres* const spheres = &spheres_;
  if (lanes_apply_) {
    // One sphere a body, in the bodies' order.
    const LaneArrays lanes(bodies_, spheres_, lane_inv_mass_, lane_inv_inertia_);
    double* const vel_est_lanes = estimate ? vel_est->data() : nullptr;
    double* const omega_est_lanes = estimate ? omega_est->data() : nullptr;
    parallel_blocks(body_ranges(drift_threads), drift_threads, [=](size_t begin, size_t end) {
      if (estimate) {
        drift_lanes<true>(lanes, begin, end, dt, vel_est_lanes, omega_est_lanes);
      } else {
        drift_lanes<false>(lanes, begin, end, dt, nullptr, nullptr);
      }
      if (listed_pairs->moved_beyond_reach(*spheres, begin, end)) moved->store(true, std::memory_order_relaxed);
    });
  } else {
    const KickArrays drift(bodies_);
    const MemberSphereArrays members(bodies_, spheres_);
    const uint32_t* const first_sphere = bodies_.first_sphere.data();
    parallel_blocks(body_ranges(drift_threads), drift_threads, [=, this](size_t begin, size_t end) {
      for (size_t b = begin; b < end; ++b) drift_body(drift, members, bodies_, b, dt, estimate, vel_est, omega_est);
      if (begin == end) return;
      const size_t sphere_end = end < nb ? first_sphere[end] : spheres->size();
      if (listed_pairs->moved_beyond_reach(*spheres, first_sphere[begin], sphere_end)) {
        moved->store(true, std::memory_order_relaxed);
      }
    });
  }
  charge(step_times_.drift_s);
  ++steps_since_rebuild_;
  // A few spheres poured in since the last build are listed on their own; a
  // rebuild for each grain a pour adds was two thirds of the small pile's builds.
  const size_t listed = neighbors_.sphere_count();
  if (listed > 0 && spheres_.size() > listed && spheres_.size() - listed <= kSpheresListedOnTheirOwn) {
    describe_spheres_to_list(listed);
    neighbors_.append(spheres_, fixed_sphere_, reach_m_);
  }
  if (neighbors_.needs_rebuild_given_moves(spheres_, moved_beyond_reach.load(std::memory_order_relaxed))) {
    adapt_skin();
    rebuild_neighbors();
    steps_since_rebuild_ = 0;
  }
  charge(step_times_.neighbor_s);
  // The closing half kick runs in the force pass, body by body as each force is
  // whole: its own thread region cost as much as the kick on the thesis scene's
  // two threads (docs/performance.md, eighteenth round). The bodies woken by
  // this pass were frozen there, so they take theirs as they wake.
  compute_forces(true);
  wake_flagged();
  ++stats_.steps;
  stats_.simulated_time_s += dt;
  stats_.particle_steps += nb;
  stats_.contact_steps += stats_.active_contacts;
  stats_.neighbor_builds = neighbors_.builds();
  if (config_.energy_check_interval_steps > 0 && stats_.steps % config_.energy_check_interval_steps == 0) {
    check_energy();
  }
  charge(step_times_.force_s);
}

template <class Self, class Archive>
void Simulation::state_fields(Self& self, Archive& ar) {
  auto& b = self.bodies_;
  auto& s = self.spheres_;
  ar(b.pos, b.vel, b.force, b.torque, b.omega, b.ang_mom, b.orientation, b.inertia, b.mass, b.volume_radius, b.motion,
     b.first_sphere, b.sphere_count, b.type, b.id, b.drag_factor_n_s_m);
  ar(s.pos, s.offset, s.radius, s.body, s.material);
  ar(self.wall_histories_, self.vel_est_, self.omega_est_, self.stats_, self.forces_ready_, self.energy_reference_j_,
     self.energy_scale_j_, self.wake_speed_m_s_, self.next_body_id_, self.wake_, self.config_.time_step_s,
     self.steps_since_rebuild_);
}

void Simulation::save_state(StateWriter& out) const {
  out.put(static_cast<uint64_t>(walls_.size()));
  state_fields(*this, out);
  neighbors_.save_state(out);
}

void Simulation::load_state(StateReader& in) {
  uint64_t walls = 0;
  in.get(walls);
  if (walls != walls_.size()) {
    throw CheckpointError("checkpoint has " + std::to_string(walls) + " walls, the scene " +
                          std::to_string(walls_.size()));
  }
  state_fields(*this, in);
  neighbors_.load_state(in);
  wake_flags_set_ = true;  // the loaded flags may hold some
  body_factors_stale_ = true;
  may_touch_wall_.assign(spheres_.size() * walls_.size(), 1);
  // The inverses are derived, not stored: the same divisions give the same bits.
  bodies_.inv_mass.resize(bodies_.mass.size());
  bodies_.inv_inertia.resize(bodies_.inertia.size());
  for (size_t k = 0; k < bodies_.mass.size(); ++k) {
    bodies_.inv_mass[k] = 1.0 / bodies_.mass[k];
    bodies_.inv_inertia[k] = 1.0 / scalar_inertia(bodies_.inertia[k]);
  }
  const auto& b = bodies_;
  const auto& s = spheres_;
  auto all_of_size = [](size_t n, const auto&... arrays) { return ((arrays.size() == n) && ...); };
  if (!all_of_size(b.pos.size(), b.vel, b.force, b.torque, b.omega, b.ang_mom, b.orientation, b.inertia, b.mass,
                   b.volume_radius, b.motion, b.first_sphere, b.sphere_count, b.type, b.id, b.drag_factor_n_s_m) ||
      !all_of_size(s.pos.size(), s.offset, s.radius, s.body, s.material)) {
    throw CheckpointError("checkpoint is corrupt: body or sphere arrays differ in length");
  }
}

}  // namespace snowpile::dem
