// Small angle-of-repose scenes: behaviour that must hold whatever the
// calibration, on scenes small enough for CI.
#include <gtest/gtest.h>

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

TEST(Repose, CohesionlessPileLandsInThePlausibleRange) {
  // Γ = 0, mu_s = 0.5, mu_r = 0.1: monodisperse frictional spheres pile at
  // 20-35 degrees in experiments and DEM alike (e.g. Zhou et al. 2002,
  // doi:10.1016/S0032-5910(01)00402-4, find 20-30 degrees at mu_r ~ 0.05-0.1
  // for mu_s 0.4-0.6); the tiny 6 mm scene widens that to 15-40.
  const auto r = run_small({{"repose.interactions[0].work_of_adhesion_j_m2", "0"},
                            {"repose.interactions[0].sliding_friction", "0.5"},
                            {"repose.interactions[1].work_of_adhesion_j_m2", "0"},
                            {"repose.interactions[1].sliding_friction", "0.5"}});
  std::printf("cohesionless small pile: %.1f +- %.1f deg, %llu particles, height %.2f mm, stop %s\n",
              r.repose().angle_of_repose_deg(), r.repose().angle_of_repose_std_deg(),
              static_cast<unsigned long long>(r.repose().pile_particle_count()), r.repose().pile_height_m() * 1e3,
              v1::StopReason_Name(r.repose().stop_reason()).c_str());
  EXPECT_GT(r.repose().angle_of_repose_deg(), 15.0);
  EXPECT_LT(r.repose().angle_of_repose_deg(), 40.0);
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
