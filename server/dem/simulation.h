#pragma once
/// The DEM engine: bodies, walls, neighbor list and the step loop. It never prints;
/// progress goes to an observer and faults end the run with a typed error.
#include <atomic>
#include <array>
#include <cstdint>
#include <stdexcept>
#include <string>
#include <vector>

#include "server/dem/clump.h"
#include "server/dem/contact/histories.h"
#include "server/dem/contact/pair_model.h"
#include "server/dem/forces/drag.h"
#include "server/dem/io/checkpoint.h"
#include "server/dem/materials.h"
#include "server/dem/neighbor/verlet_list.h"
#include "server/dem/particles.h"
#include "server/dem/walls/wall.h"

namespace snowpile::dem {

struct SimulationConfig {
  double time_step_s = 1e-7;
  Vec3 gravity_m_s2 = Vec3(0.0, 0.0, -9.81);
  bool drag_enabled = false;
  DragParams drag;
  /// The drag's factor (eqs. 2.22-2.23: the force is the factor times v_air - v)
  /// depends on the speed through Re alone, whose Schiller-Naumann power, a
  /// logarithm and an exponential a body, was a quarter of a full-stiffness pour's
  /// time on one thread. A falling grain's Re moves by 10^-5 of itself a step or
  /// less (its velocity relaxes over v_t/g, 0.2-0.3 s, against steps of 10^-7 to
  /// 10^-6 s), so each body's factor is computed every this many steps and held;
  /// the force's direction and the speed it multiplies follow every step
  /// (docs/performance.md, forty-seventh round). 1: the factor every step, the
  /// same bits as before it was held.
  uint32_t drag_refresh_steps = 1;
  contact::ContactOptions contact;
  /// Velocity-dependent forces (damping, drag) see the full-step velocity
  /// estimate v(n+1/2) + dt/2 a(n) instead of the half-step velocity, so they are
  /// consistent with the full-step positions (Vyas et al. 2025,
  /// doi:10.1016/j.cpc.2025.109524).
  bool synchronized_verlet = true;
  /// Health: a run fails when an overlap exceeds this fraction of the smaller radius.
  double max_overlap_ratio = 0.05;
  /// Health: a run fails when mechanical energy exceeds what went in by this
  /// fraction of the energy scale of the run.
  double energy_growth_tolerance = 0.1;
  uint32_t energy_check_interval_steps = 1000;
  /// Verlet skin; 0 starts at 0.4 of the smallest radius and adapts it to how
  /// often the list is rebuilt (Simulation::adapt_skin).
  double neighbor_skin_m = 0.0;
  /// Threads of a step's passes; 0 leaves OpenMP's default. A small step takes
  /// one of them (parallel_work_min).
  int threads = 0;
  /// Below this many bodies and listed pairs together a step runs on one thread,
  /// its force pass included: a second thread's fork, barriers and the cache
  /// lines it takes from the first cost more than it saves. Two threads began to
  /// pay at about 1,100 in one of this machine's spells and 2,000-2,300 in its
  /// slower one, in the `quick` pour and the small pile (docs/performance.md,
  /// thirty-seventh round); snowpile's own team, whose regions cost a fifth to a
  /// sixteenth of libgomp's, left it there (thirty-eighth). 0: the run's threads at
  /// any size (tests of the team on small scenes).
  size_t parallel_work_min = 2048;
  /// Every this many neighbor-list builds (and at the first), the bodies are
  /// renumbered by neighbor-search cell, row by row, so that neighbours sit
  /// near each other in memory: a poured pile's grains arrive in random places,
  /// and a 10^5 bed in random order runs 2.6x slower than sorted
  /// (docs/performance.md).
  /// Body indices change then; ids do not. The forces on a body add up in
  /// another order, so results differ in the last bits. 0: never.
  uint32_t reorder_interval_builds = 0;
  /// Where every body is one sphere, the drift, the kicks and the force
  /// reduction run over the 3-vectors as flat arrays of doubles, which
  /// vectorise, with the same bits (docs/performance.md, sixteenth round).
  /// false: the per-body code everywhere, which tests compare them with.
  bool lane_passes = true;
  /// The speed a grain at rest may be set moving at by the scene's impacts
  /// (repose: a quarter of the free fall from the hopper). A sphere at rest at a
  /// neighbor-list build is listed for the distance such a grain covers in the
  /// list's reach horizon, within 1/160 and 1/10 of the smallest radius
  /// (docs/performance.md, twenty-first round). 0: 1/10 of the smallest radius.
  double disturbance_speed_m_s = 0.0;
};

enum class FaultKind { kNonFinite, kExcessiveOverlap, kEnergyGrowth };

/// A numerical fault: names what happened, at which step, to which particle.
class NumericalFault : public std::runtime_error {
 public:
  NumericalFault(FaultKind kind, uint64_t step, uint32_t body, const std::string& what)
      : std::runtime_error(what), kind_(kind), step_(step), body_(body) {}
  FaultKind kind() const { return kind_; }
  uint64_t step() const { return step_; }
  uint32_t body() const { return body_; }

 private:
  FaultKind kind_;
  uint64_t step_;
  uint32_t body_;
};

/// Counters of one run.
struct SimulationStats {
  uint64_t steps = 0;
  double simulated_time_s = 0.0;
  double max_overlap_ratio = 0.0;
  double max_overlap_m = 0.0;
  double last_max_overlap_ratio = 0.0;  // in the last force evaluation
  uint64_t particle_steps = 0;
  uint64_t contact_steps = 0;  // active contacts summed over the steps: the work a pile's contacts make
  uint64_t neighbor_builds = 0;
  uint32_t active_contacts = 0;  // in the last force evaluation
};

/// Wall time inside step(), by part, as LAMMPS's timing breakdown splits a run:
/// this process's steps only (not saved with the state: a resumed run's earlier
/// processes ran on other clocks).
struct StepTimes {
  double drift_s = 0.0;     // first half kick, drift, member spheres, reach test
  double neighbor_s = 0.0;  // grains listed on their own, list rebuilds, cell sorts
  double force_s = 0.0;     // contact laws, body forces, closing half kick, waking, energy check
  // Of force_s: the loop over the listed pairs and the walls, up to the barrier
  // where the last thread has finished it (LAMMPS's "Pair", its wait included).
  double contacts_s = 0.0;
  double total_s() const { return drift_s + neighbor_s + force_s; }
};

/// Where a run's wall time went, this process's share, as LAMMPS's timing
/// breakdown ends a run: the steps' parts, the scene's own work between steps,
/// writing files, and the rest (setup, resuming, measuring); StepLoop fills it.
struct TimeBreakdown {
  StepTimes step;
  double scene_s = 0.0;   // insertion, freezing, removal, the pile's checks, progress reports
  double output_s = 0.0;  // particle files and checkpoints
  double other_s = 0.0;   // wall_s less the sections above
  double wall_s = 0.0;    // this process's wall time
};

class Simulation {
 public:
  Simulation(SimulationConfig config, InteractionTable interactions);

  /// Adds a sphere body and returns its body index.
  uint32_t add_sphere(const Vec3& pos_m, const Vec3& vel_m_s, double radius_m, uint16_t material,
                      uint32_t type = 0, Motion motion = Motion::kDynamic);
  /// Adds a rigid clump; `members` are given in the clump's own frame (any origin),
  /// `orientation` turns that frame into the world frame, `pos_m` is where the
  /// centre of mass goes.
  uint32_t add_clump(const Vec3& pos_m, const Quat& orientation, const Vec3& vel_m_s,
                     const std::vector<MemberSphere>& members, uint16_t material, uint32_t type = 0);
  size_t add_wall(const Wall& wall);

  /// Sets a body's velocity. Energy given this way counts as input for the
  /// energy health check.
  void set_velocity(uint32_t body, const Vec3& vel_m_s);
  /// Sets a body's angular velocity (world frame) through its angular momentum;
  /// counted as input like set_velocity.
  void set_angular_velocity(uint32_t body, const Vec3& omega_rad_s);

  /// Advances one time step.
  void step();

  /// Removes every body for which `remove(body)` is true; returns how many.
  template <class Pred>
  size_t remove_bodies_if(Pred remove) {
    std::vector<uint8_t> flags(bodies_.size(), 0);
    size_t n = 0;
    for (size_t b = 0; b < bodies_.size(); ++b) {
      if (remove(static_cast<uint32_t>(b))) {
        flags[b] = 1;
        ++n;
      }
    }
    if (n > 0) remove_flagged(flags);
    return n;
  }

  /// Freezes a body (section 3.5.2): it stops being integrated and acts as a fixed
  /// neighbour until a moving body touches it.
  void freeze(uint32_t body);
  /// Wake speed: a frozen body wakes when a contact partner moves faster than this.
  void set_wake_speed(double speed_m_s) { wake_speed_m_s_ = speed_m_s; }
  /// false: a frozen body stays frozen whatever touches it (EDEM's dynamic domain,
  /// where only re-entering the domain unfreezes a particle). Not in the checkpoint:
  /// the scene sets it from its spec, as it builds the walls.
  void set_wake_on_contact(bool wake) { wake_on_contact_ = wake; }
  size_t frozen_count() const;
  /// Mean coordination number of the moving (dynamic) bodies at the last force
  /// pass: each contact counts once for each dynamic body in it, so a wall, a
  /// frozen or a driven partner adds to one side only, and only dynamic bodies are
  /// averaged over (0 when there are none). EDEM's adaptive step reads it.
  double mean_coordination() const;
  /// Pairs in the neighbor list (touching or not) since its last build or append.
  size_t listed_pairs() const { return neighbors_.pair_count(); }

  /// Per body: 1 when a chain of active contacts links it to one of `walls`
  /// (a grain resting on the platform, or on grains that do), or to a kinematic body.
  std::vector<uint8_t> supported_by(const std::vector<size_t>& walls) const;

  /// Whether the per-body passes run lane by lane (SimulationConfig::lane_passes)
  /// for the bodies as they are now.
  bool lane_passes_apply() {
    refresh_body_factors();
    return lanes_apply_;
  }
  const Bodies& bodies() const { return bodies_; }
  Bodies& mutable_bodies() {
    body_factors_stale_ = true;  // the caller may change a motion
    return bodies_;
  }
  const Spheres& spheres() const { return spheres_; }
  const std::vector<Wall>& walls() const { return walls_; }
  const SimulationConfig& config() const { return config_; }
  const InteractionTable& interactions() const { return interactions_; }
  const SimulationStats& stats() const { return stats_; }
  const StepTimes& step_times() const { return step_times_; }
  double time_s() const { return stats_.simulated_time_s; }

  /// The whole mutable state (bodies, spheres, neighbor list with contact
  /// history, wall contacts, counters): restored into a Simulation built with the
  /// same config, interactions and walls, the run goes on bit for bit.
  void save_state(StateWriter& out) const;
  void load_state(StateReader& in);

  /// Changes the step between two steps (velocity Verlet: the half kicks of the
  /// old and the new step meet at the boundary).
  void set_time_step(double dt_s) { config_.time_step_s = dt_s; }

  /// Threads the step's passes take now: the run's threads, or one while the
  /// bodies and listed pairs number below SimulationConfig::parallel_work_min. A
  /// function of the state alone, so a run and its resumed copy take the same.
  int step_threads() const;

  double kinetic_energy_j() const;
  /// Kinetic plus gravitational potential energy.
  double mechanical_energy_j() const;

 private:
  int thread_count() const;
  /// Bounds (parallel_ranges) of each thread's bodies in a per-body pass: the
  /// bodies of its spheres in the last split of the force loop.
  const size_t* body_ranges(int threads);
  double smallest_radius_m() const;  // of the spheres; infinity with none
  void adapt_skin();
  /// Fills fixed_sphere_ and reach_m_ for the spheres from `first` on, as the
  /// neighbor list's rebuild and append read them.
  void describe_spheres_to_list(size_t first);
  void update_sphere_positions();
  /// The forces on every body; with closing_kick, each body's closing half kick
  /// too, once its force is whole.
  void compute_forces(bool closing_kick = false);
  void check_energy();
  void ensure_wall_histories();
  /// Rebuilds the neighbor list and, with it, which spheres can reach a wall
  /// before the next rebuild; first sorts the bodies by cell when
  /// reorder_interval_builds says so.
  void rebuild_neighbors();
  uint32_t deepest_overlap_body() const;
  /// The checkpointed fields, in one list for saving (const Self, StateWriter)
  /// and loading (Self, StateReader).
  template <class Self, class Archive>
  static void state_fields(Self& self, Archive& archive);
  void remove_flagged(const std::vector<uint8_t>& flags);
  /// Keeps the bodies `order` names (old indices), in that order, with their
  /// spheres, wall contacts and neighbor-list history; the others are dropped.
  void keep_bodies_in_order(const std::vector<uint32_t>& order);
  /// Orders the bodies by their neighbor-search cell, row by row (x slowest).
  void sort_bodies_by_cell();
  uint32_t push_body(const Vec3& pos_m, const Vec3& vel_m_s, const Quat& orientation, const Vec3& inertia,
                     double mass_kg, double volume_radius_m, Motion motion,
                     const std::vector<MemberSphere>& members_body_frame, uint16_t material, uint32_t type);
  /// Wakes the frozen bodies the force pass flagged and gives each the closing
  /// half kick the force pass left it (it was frozen there).
  void wake_flagged();
  double body_energy_j(size_t b) const;
  /// Fills what is derived from the bodies' masses, motions and order, the spheres'
  /// contact facts and the lane factors, when the bodies' motions, number or order
  /// changed since they were filled.
  void refresh_body_factors();
  /// Body b's contact facts and lanes after its motion changed (freezing and waking
  /// one body need no whole refill).
  void refresh_body_motion(size_t b);

  SimulationConfig config_;
  InteractionTable interactions_;
  Bodies bodies_;
  Spheres spheres_;
  std::vector<Wall> walls_;
  VerletList neighbors_;
  contact::ContactHistories wall_histories_;  // sphere-major, walls_.size() per sphere
  /// Per sphere and wall (i * walls + w, as wall_histories_): 0 when the wall was
  /// farther than the sphere's radius plus the skin at the last rebuild and the
  /// sphere holds no contact with it, so none can start before the next one (a
  /// wall's distance changes no faster than the sphere moves, at most half the
  /// skin). 1 when unknown (added since, or restored from a checkpoint).
  std::vector<uint8_t> may_touch_wall_;
  // Scratch of a build or an append: a driven body at rest, each sphere's reach.
  std::vector<uint8_t> fixed_sphere_;
  std::vector<double> reach_m_;
  std::vector<Vec3> vel_est_, omega_est_;
  std::vector<std::vector<Vec3>> thread_force_, thread_torque_;  // zero between force passes
  struct ThreadForcePass {  // what one thread of a force pass leaves for the others and for after it
    uint32_t touched_lo = UINT32_MAX, touched_hi = 0;  // bodies it wrote, [lo, hi]
    Vec3* force = nullptr;  // its buffers (thread_force_, thread_torque_)
    Vec3* torque = nullptr;
    double max_ratio = 0.0;
    double max_overlap_m = 0.0;
    double health = 0.0;
    uint32_t active_contacts = 0;
    uint32_t wake_flags = 0;  // frozen bodies it flagged to wake
  };
  std::vector<ThreadForcePass> thread_pass_;
  // Each thread's spheres in the force loop (VerletList::split_rows), split again
  // only when the list changed: at this build, this many spheres and pairs.
  std::vector<size_t> thread_row_bounds_;
  std::array<uint64_t, 3> row_split_of_ = {UINT64_MAX, 0, 0};
  // The list's rows with a listed pair or a wall they may touch, ascending: the
  // force loop passes over the others (two thirds of the small pile's rows, its
  // grains in flight and its platform's), found again when the list's rows or the
  // walls change (the wall flags are set at a build, for a new sphere, and for a
  // new wall): at this list revision and this many walls.
  std::vector<uint32_t> busy_rows_;
  std::array<uint64_t, 2> busy_rows_of_ = {UINT64_MAX, 0};
  std::vector<size_t> body_bounds_;  // scratch of body_ranges
  SimulationStats stats_;
  StepTimes step_times_;
  bool forces_ready_ = false;
  double energy_reference_j_ = 0.0;  // E at start plus energy put in since
  double energy_scale_j_ = 0.0;
  double wake_speed_m_s_ = 0.0;
  bool wake_on_contact_ = true;
  uint64_t next_body_id_ = 0;
  uint64_t steps_since_rebuild_ = 0;
  std::vector<uint8_t> wake_;  // frozen bodies touched by a moving one this step
  bool wake_flags_set_ = true;  // the last pass flagged some (or may have: a loaded state)
  // Where every body is one sphere, the drift, the kicks and the force
  // reduction run over the 3-vectors as flat arrays of doubles, a lane a
  // component, which vectorise (docs/performance.md, sixteenth round). Per lane
  // of body b: 1/m of a dynamic body, 0 for a kinematic one (it drifts and is
  // not kicked), -1 for a frozen one (neither); 1/I; and the weight m g.
  std::vector<double> lane_inv_mass_, lane_inv_inertia_, lane_weight_;
  // What the force loop reads of a sphere and of its body, but for their positions
  // and velocities, in one record a sphere: a partner far in memory then costs one
  // cache line for these, not seven (8-10% off a step of a 10^5 bed; copied every
  // pass instead, it cost more than it saved: docs/performance.md, thirty-first
  // round). These change only with the bodies' number, order or motions, so the
  // record is filled with the lane factors.
  struct alignas(16) SphereContactFacts {
    double radius_m;
    double inv_mass_per_kg;  // 1/m of a dynamic body, 0 otherwise: infinite mass for its contacts
    double mass_kg;
    double inertia_kg_m2;  // scalar_inertia of its body
    uint32_t body;
    uint16_t material;
    Motion motion;
  };
  std::vector<SphereContactFacts> sphere_facts_;
  bool spheres_are_bodies_ = false;  // every body is one sphere, body b's sphere b
  bool lanes_apply_ = false;         // spheres_are_bodies_ and SimulationConfig::lane_passes
  bool body_factors_stale_ = true;  // motions, number or order changed since the fill
};

}  // namespace snowpile::dem
