// Small angle-of-repose scenes: behaviour that must hold whatever the
// calibration, on scenes small enough for CI.
#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>
#include <string>

#include "server/dem/scenes/repose.h"
#include "server/dem/simulation.h"
#include "server/dem/timestep.h"
#include "server/jobs/field_path.h"
#include "server/jobs/run.h"
#include "server/jobs/spec.h"

using namespace snowpile;

namespace {
// A 6 mm platform under a 6 mm hopper, 200 um spheres, E/1000 with eq. 3.4.
constexpr const char* kSmallScene = R"({
  "seed": 7,
  "repose": {
    "fall_height_m": 0.015,
    "platform_diameter_m": 0.006,
    "hopper_side_m": 0.006,
    "particle_types": [ { "radius_m": 200e-6, "creation_rate_per_s": 6000 } ],
    "numerics": { "youngs_modulus_scale": 0.001, "max_overlap_ratio": 0.1, "threads": 1 },
    "stop": { "max_time_s": 0.5, "mass_window_s": 0.05, "settle_time_s": 0.05 }
  }
})";

v1::JobResult run_small(const std::vector<std::pair<std::string, std::string>>& sets) {
  auto spec = jobs::parse_spec_json(kSmallScene);
  for (const auto& [path, value] : sets) {
    const auto err = jobs::set_field(spec, path, value);
    EXPECT_EQ(err, "");
  }
  return jobs::run_job(jobs::canonicalize(spec));
}
}  // namespace

TEST(Repose, GrainPlatformHoldsASphereInAHollowAtItsGeometricHeight) {
  // The grain-covered platform (repose.platform_grain_radius_m): a hexagonal layer
  // with tops at z = 0, pitch 2r(1 + 1e-3). A sphere of the same radius dropped over
  // the centre of three neighbours comes to rest touching all three, its centre
  // sqrt(4 r^2 - pitch^2 / 3) above theirs (plane geometry), less the Hertz
  // sinkage under its weight (~1.6e-8 m); it is held up by fixed grains, and they
  // do not move.
  constexpr double r = 200e-6;
  const auto centres = dem::platform_grain_centres(0.003, r);
  ASSERT_GT(centres.size(), 150u);
  const double pitch = 2.0 * r * 1.001;
  for (const auto& c : centres) {
    EXPECT_EQ(c.z(), -r);
    EXPECT_LE(std::hypot(c.x(), c.y()), 0.003);
  }
  dem::MaterialProps ice{"ice", 9.7e6, 0.31, 920.0};
  dem::SimulationConfig config;
  config.time_step_s = 0.2 * dem::rayleigh_time_step_s(r, 920.0, ice.youngs_modulus_pa, 0.31);
  config.contact.adhesion = dem::contact::AdhesionKind::kNone;
  config.contact.rolling = dem::contact::RollingKind::kEpsd;  // the peer comparison's rolling
  dem::InteractionTable table({ice});
  table.set(0, 0, {0.0, 0.3, 0.1, 0.5});
  dem::Simulation sim(config, table);
  for (const auto& c : centres) sim.add_sphere(c, dem::Vec3::Zero(), r, 0, 1, dem::Motion::kKinematic);
  // Over the centroid of the grains at (0, 0), (pitch, 0) and (pitch/2, row).
  const dem::Vec3 hollow(0.5 * pitch, pitch / (2.0 * std::sqrt(3.0)), 0.0);
  const uint32_t ball = sim.add_sphere(hollow + dem::Vec3(0, 0, 2.0 * r), dem::Vec3::Zero(), r, 0);
  for (int i = 0; i < 40000; ++i) sim.step();
  // Touching height, then the Hertz sinkage: each of the three contacts carries
  // F = m g / (3 cos θ), overlaps δ = (3F / (4 E* sqrt(R*)))^(2/3) (eq. 2.3), and
  // the centre drops δ / cos θ.
  const double touching_h = std::sqrt(4.0 * r * r - pitch * pitch / 3.0);
  const double cos_theta = touching_h / (2.0 * r);
  const double mass = 920.0 * 4.0 / 3.0 * M_PI * r * r * r;
  const double e_eff = 9.7e6 / (2.0 * (1.0 - 0.31 * 0.31));
  const double contact_force = mass * 9.81 / (3.0 * cos_theta);
  const double overlap = std::pow(3.0 * contact_force / (4.0 * e_eff * std::sqrt(0.5 * r)), 2.0 / 3.0);
  const double expected_z = -r + touching_h - overlap / cos_theta;
  EXPECT_NEAR(sim.bodies().pos[ball].z(), expected_z, 2e-9);
  EXPECT_NEAR(sim.bodies().pos[ball].x(), hollow.x(), 1e-7);
  EXPECT_LT(sim.bodies().vel[ball].norm(), 1e-4);
  EXPECT_EQ(sim.stats().active_contacts, 3u);
  EXPECT_TRUE(sim.supported_by({})[ball]);
  for (size_t k = 0; k < centres.size(); ++k) EXPECT_EQ(sim.bodies().pos[k], centres[k]) << k;
  // Frozen on fixed grains: neither moves, and the run stays finite.
  sim.freeze(ball);
  for (int i = 0; i < 100; ++i) sim.step();
  EXPECT_TRUE(sim.bodies().pos[ball].allFinite());
}

TEST(Repose, AnInitialPileIsTheWholePileUntilPouredGrainsLand) {
  // Three grains placed on the platform (ReposeSceneConfig::initial_pile, for a
  // benchmark that steps a pile again): 1 ms later they rest on the platform,
  // held by it, and nothing poured has reached it (a 15 mm fall takes 55 ms), so
  // they are the whole pile.
  auto scene = jobs::to_repose_scene(jobs::canonicalize(jobs::parse_spec_json(kSmallScene)));
  scene.max_time_s = 1e-3;
  constexpr double r = 200e-6;
  const double z = r * (1.0 - 1e-3);  // a thousandth of a radius into the platform's top
  for (const double x : {-1e-3, 0.0, 1e-3}) scene.initial_pile.push_back({dem::Vec3(x, 0.0, z), r});
  const auto out = dem::run_repose(scene);
  EXPECT_EQ(out.pile_particle_count, 3u);
  EXPECT_GT(out.created, 0u);
  EXPECT_EQ(out.first_arrival_radius_m, r);  // the placed grains touch at the first step
  // A grain whose radius is no particle type's is refused by its radius.
  scene.initial_pile.push_back({dem::Vec3(2e-3, 0.0, z), 150e-6});
  try {
    dem::run_repose(scene);
    ADD_FAILURE() << "a grain of no type's radius was placed";
  } catch (const std::invalid_argument& e) {
    // The radius as given and the radii the types have, each readable.
    EXPECT_NE(std::string(e.what()).find("radius 0.00015 m matches no sphere type's radius (0.0002 m)"),
              std::string::npos)
        << e.what();
  }
}

TEST(Repose, GrainsThatMissThePlatformGoBeforeTheFloor) {
  // A 1 mm platform under the 6 mm hopper, 5 mm below it: most grains miss.
  // Those below the platform top, falling, farther out than its edge plus a
  // grain diameter can never land, and go at the next removal pass; the floor
  // (7 mm below the top) is first reached only after sqrt(2 g^-1 12 mm) = 49 ms,
  // so by 45 ms the floor rule alone has removed nothing.
  const auto r = run_small({{"repose.platform_diameter_m", "0.001"},
                            {"repose.fall_height_m", "0.005"},
                            {"repose.drag", "false"},
                            {"repose.stop.max_time_s", "0.045"}});
  // A grain falls from rest to the top in sqrt(2 g^-1 5 mm) = 32 ms, so only the
  // grains created in the first 13 ms (6000/s: 78) can be below it by 45 ms; all
  // but those over the platform (a 1 mm disc in a 6 mm square) have missed.
  const double created_early = 6000.0 * (0.045 - std::sqrt(2.0 * 0.005 / 9.81));
  EXPECT_GT(r.stats().particles_deleted(), 0.8 * created_early);  // measured 74
  EXPECT_LE(r.stats().particles_deleted(), std::ceil(created_early));  // nothing still above the top goes
}

TEST(Repose, CohesionlessPileLandsInThePlausibleRange) {
  // No cohesion between grains (Γ = 0), mu_s = 0.5, mu_r = 0.1; the grains keep
  // the thesis's adhesion to the ASA platform, which anchors the first layer as a
  // rough base would (without it they roll off the 6 mm platform: 3 degrees, 72
  // grains on 6 mm). Frictional spheres with strong rolling friction pile at
  // roughly 25-40 degrees; this small pile scatters more, hence 15-45.
  // A 10 mm platform: on 6 mm a cohesionless pile is a few grains high and its
  // angle scatters by +-15 degrees between thread counts.
  const auto r = run_small({{"repose.interactions[0].work_of_adhesion_j_m2", "0"},
                            {"repose.interactions[0].sliding_friction", "0.5"},
                            {"repose.interactions[1].sliding_friction", "0.5"},
                            {"repose.platform_diameter_m", "0.01"},
                            {"repose.hopper_side_m", "0.01"},
                            {"repose.particle_types[0].creation_rate_per_s", "16700"}});
  std::printf("cohesionless small pile: %.1f +- %.1f deg, %llu particles, height %.2f mm, stop %s\n",
              r.repose().angle_of_repose_deg(), r.repose().angle_of_repose_std_deg(),
              static_cast<unsigned long long>(r.repose().pile_particle_count()), r.repose().pile_height_m() * 1e3,
              v1::StopReason_Name(r.repose().stop_reason()).c_str());
  EXPECT_GT(r.repose().angle_of_repose_deg(), 15.0);
  EXPECT_LT(r.repose().angle_of_repose_deg(), 45.0);
  EXPECT_GT(r.repose().pile_particle_count(), 100u);
}

TEST(Repose, SameSpecAndSeedGiveIdenticalMetrics) {
  const std::vector<std::pair<std::string, std::string>> sets = {{"repose.stop.max_time_s", "0.15"}};
  const auto a = run_small(sets);
  const auto b = run_small(sets);
  EXPECT_EQ(a.repose().angle_of_repose_deg(), b.repose().angle_of_repose_deg());
  EXPECT_EQ(a.repose().pile_mass_kg(), b.repose().pile_mass_kg());
  EXPECT_EQ(a.repose().pile_particle_count(), b.repose().pile_particle_count());
  EXPECT_EQ(a.stats().particles_created(), b.stats().particles_created());
  EXPECT_EQ(a.stats().steps(), b.stats().steps());
}

TEST(Repose, AngleGrowsWithWorkOfAdhesion) {
  // Thesis table 4.2 and fig. 4.6: more adhesion, steeper pile. Particle-wall Γ
  // follows particle-particle Γ in the thesis's ratio 0.117/0.218.
  double last = -1.0;
  for (double w : {0.0, 0.218, 0.872}) {
    const auto r = run_small({{"repose.interactions[0].work_of_adhesion_j_m2", std::to_string(w)},
                              {"repose.interactions[1].work_of_adhesion_j_m2", std::to_string(w * 0.117 / 0.218)}});
    std::printf("small pile, Γ = %.3f J/m^2: %.1f +- %.1f deg, %llu particles, height %.2f mm\n", w,
                r.repose().angle_of_repose_deg(), r.repose().angle_of_repose_std_deg(),
                static_cast<unsigned long long>(r.repose().pile_particle_count()), r.repose().pile_height_m() * 1e3);
    EXPECT_GT(r.repose().angle_of_repose_deg(), last) << "Γ = " << w;
    last = r.repose().angle_of_repose_deg();
  }
}

// The whole thesis preset at full stiffness ended as a column up to its hopper (85°,
// docs/performance.md): a result that measures a column's side says so, and where
// asked (repose.stop.stop_at_hopper, off by default) the pour ends there. A 4 mm fall
// onto a 3 mm platform with four times the thesis's adhesion fills the space under the
// hopper; the thesis's adhesion under a 10 mm fall leaves a steep pile well below it.
TEST(Repose, APileThatReachesTheHopperIsReportedAsAColumn) {
  const auto reached = [](const v1::JobResult& r) {
    for (const auto& w : r.warnings()) {
      if (w.find("the pile reached the hopper") != std::string::npos) return true;
    }
    return false;
  };
  const auto tiny = [](const char* fall_height_m) {
    return std::vector<std::pair<std::string, std::string>>{{"repose.fall_height_m", fall_height_m},
                                                            {"repose.platform_diameter_m", "0.003"},
                                                            {"repose.hopper_side_m", "0.003"},
                                                            {"repose.stop.max_time_s", "0.3"}};
  };
  auto sticky = tiny("0.004");
  sticky.push_back({"repose.interactions[0].work_of_adhesion_j_m2", "0.872"});
  const auto whole_pour = run_small(sticky);
  auto sticky_stopped = sticky;
  sticky_stopped.push_back({"repose.stop.stop_at_hopper", "true"});
  const auto column = run_small(sticky_stopped);
  auto steep = tiny("0.01");
  steep.push_back({"repose.stop.stop_at_hopper", "true"});
  const auto pile = run_small(steep);
  constexpr double grain_diameter_m = 2 * 200e-6;
  std::printf("Γ = 0.872 J/m^2, 4 mm fall: %.2f mm high, %.1f deg, stopped at %.3f s in %llu steps; poured to the end: "
              "%.2f mm, %.1f deg, %llu steps; Γ = 0.218 J/m^2, 10 mm fall: %.2f mm high, %.1f deg\n",
              column.repose().pile_height_m() * 1e3, column.repose().angle_of_repose_deg(),
              column.stats().simulated_time_s(), static_cast<unsigned long long>(column.stats().steps()),
              whole_pour.repose().pile_height_m() * 1e3, whole_pour.repose().angle_of_repose_deg(),
              static_cast<unsigned long long>(whole_pour.stats().steps()), pile.repose().pile_height_m() * 1e3,
              pile.repose().angle_of_repose_deg());
  EXPECT_GE(column.repose().pile_height_m(), 0.004 - grain_diameter_m);
  EXPECT_TRUE(reached(column));
  EXPECT_EQ(column.repose().stop_reason(), v1::STOP_PILE_REACHED_HOPPER);
  EXPECT_LT(column.stats().simulated_time_s(), 0.3);
  // Stopping at the hopper names no column the whole pour would not: poured on (the
  // default), it stays one, and the pour runs to its end.
  EXPECT_TRUE(reached(whole_pour));
  EXPECT_EQ(whole_pour.repose().stop_reason(), v1::STOP_MAX_TIME);
  EXPECT_LT(pile.repose().pile_height_m(), 0.01 - grain_diameter_m);
  EXPECT_FALSE(reached(pile));
  EXPECT_NE(pile.repose().stop_reason(), v1::STOP_PILE_REACHED_HOPPER);
}

TEST(Repose, AngleFallsWithFallHeight) {
  // Fig. 4.5: particles that fall further hit harder and build a flatter pile.
  double last = 1e9;
  for (const char* h : {"0.008", "0.015", "0.03"}) {
    const auto r = run_small({{"repose.fall_height_m", h}});
    std::printf("small pile, fall %s m: %.1f +- %.1f deg, %llu particles\n", h, r.repose().angle_of_repose_deg(),
                r.repose().angle_of_repose_std_deg(), static_cast<unsigned long long>(r.repose().pile_particle_count()));
    EXPECT_LT(r.repose().angle_of_repose_deg(), last) << "fall " << h;
    last = r.repose().angle_of_repose_deg();
  }
}
