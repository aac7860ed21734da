#pragma once
/// The pair model: composes the contact laws chosen for a scene into the force and
/// torques of one contact. Pure function of the contact geometry and its history;
/// no I/O, no allocation, callable from a test with plain numbers.
#include <cstdint>

#include "server/dem/contact/jkr_adhesion.h"
#include "server/dem/types.h"

namespace snowpile::dem::contact {

enum class AdhesionKind : uint8_t { kNone, kJkr, kDmt };
enum class FrictionCapKind : uint8_t { kRepulsivePart, kNetForce, kShiftedPulloff };
/// What the Coulomb limit caps once a contact slides (MindlinTangential).
enum class TangentialSlipKind : uint8_t { kSpring, kTotalForce };
enum class RollingKind : uint8_t { kNone, kCdt, kCdtAdhesive, kEpsd, kSds };
enum class RestitutionKind : uint8_t { kConstant, kHiga };

/// Which laws are on: one per scene.
struct ContactOptions {
  AdhesionKind adhesion = AdhesionKind::kJkr;
  JkrDetachRule jkr_detach = JkrDetachRule::kEndPoint;
  FrictionCapKind friction_cap = FrictionCapKind::kRepulsivePart;
  TangentialSlipKind tangential_slip = TangentialSlipKind::kSpring;
  RollingKind rolling = RollingKind::kCdt;
  RestitutionKind restitution = RestitutionKind::kHiga;
  double epsd_damping_ratio = 0.3;
  double sds_rolling_stiffness_n_m = 0.0;  // kSds: k_roll on the rolling displacement R* theta
  double sds_rolling_damping_n_s_m = 0.0;  // kSds: gamma_roll
};

/// Parameters of one pair of materials, resolved before the run (thesis table 4.1).
struct PairParams {
  double e_eff_pa = 0.0;   // eq. 2.13
  double g_eff_pa = 0.0;   // Mindlin G*
  double work_of_adhesion_j_m2 = 0.0;
  double sliding_friction = 0.0;
  double rolling_friction = 0.0;
  double restitution = 1.0;  // used with RestitutionKind::kConstant
};

/// Per-contact history that survives neighbor-list rebuilds, but for the rolling
/// springs' moment, which ContactHistories (contact/histories.h) keeps apart: 64
/// bytes, a cache line's worth, where with the moment it was 88. A scene whose
/// rolling law keeps no moment (CDT, every preset's) then streams a quarter less
/// history a contact, and the 10^5 bed steps 3.5% faster (docs/performance.md,
/// thirty-second round).
struct ContactState {
  Vec3 tangential_spring_m = Vec3::Zero();
  double damping_beta = 0.0;  // fixed at first touch from the restitution law
  double jkr_a0_m = 0.0;      // JKR zero-overlap radius of this pair, kept from first touch (0: not yet)
  double jkr_overlap_per_unit = 0.0;  // R*/a0^2: overlap in JKR units per metre, kept with a0
  double jkr_root = 0.0;      // sqrt of the dimensionless JKR radius last step: Halley's start (0: none)
  uint8_t active = 0;         // touching, or attached (JKR) in negative overlap
};
static_assert(sizeof(ContactState) <= 64, "a cache line's worth a contact");

/// Whether the rolling law keeps a moment in the contact's history (the springs
/// of EPSD and SDS); CDT's torque depends on the present motion alone.
constexpr bool keeps_rolling_moment(RollingKind rolling) {
  return rolling == RollingKind::kEpsd || rolling == RollingKind::kSds;
}

/// Geometry and kinematics of one contact, world frame.
struct ContactInput {
  Vec3 normal;           // unit, from j towards i
  double overlap_m;      // r_i + r_j - distance; negative when apart
  double r_eff_m;
  double m_eff_kg;
  double lever_i_m;      // distance from i's centre to the contact point
  double lever_j_m;      // 0 for a wall
  Vec3 v_rel;            // velocity of i's contact point minus j's: what dashpots see
  Vec3 slip_rel;         // the same over the last step, (x(n+1) - x(n))/dt: what springs integrate
  Vec3 omega_rel;        // w_i - w_j over the last step: rolling springs and directions
  double rolling_inertia_kg_m2;     // Ai et al. I_r (read by EPSD only)
  double rolling_compliance;        // l_i/(I_i + m_i l_i^2) + l_j/(I_j + m_j l_j^2), 1/(kg m) (CDT limiter)
  double dt_s;
};

struct ContactOutput {
  Vec3 force_on_i = Vec3::Zero();   // j feels the opposite
  Vec3 rolling_torque_i = Vec3::Zero();
  Vec3 rolling_torque_j = Vec3::Zero();
  double normal_force_n = 0.0;      // signed, positive repulsive, damping included
  double contact_radius_m = 0.0;
  bool in_contact = false;
};

/// Evaluates one contact and advances its history: `state`, and the rolling
/// springs' moment where the rolling law keeps one (keeps_rolling_moment; it is
/// neither read nor written otherwise). Flattened: gcc kept the
/// tangent-plane turn, the slider and the springs out of line, about a third of
/// the contact law's time in calls (docs/performance.md, sixth profile round).
[[gnu::flatten]] ContactOutput evaluate_contact(const ContactOptions& options, const PairParams& pair,
                                                const ContactInput& in, ContactState& state,
                                                Vec3& rolling_moment_n_m);

/// The restitution a new contact gets (constant, or Higa eqs. 3.1-3.3 from R* and
/// the normal impact speed).
double contact_restitution(const ContactOptions& options, const PairParams& pair, double r_eff_m,
                           double impact_speed_m_s);

/// Pull-off force magnitude of the adhesion law in use (0 without adhesion).
double pulloff_force_n(const ContactOptions& options, const PairParams& pair, double r_eff_m);

}  // namespace snowpile::dem::contact
