// The thesis preset as specified (label slow): its first 0.05 s of pouring.
#include <gtest/gtest.h>

#include <cmath>

#include "server/dem/scenes/repose.h"
#include "server/jobs/presets.h"
#include "server/jobs/spec.h"

using namespace snowpile;

namespace {
// Speed after falling h from rest under gravity and the drag of eqs. 2.22-2.25,
// integrated here with RK4 on its own (air density in the Reynolds number).
double fall_speed(double radius, double height) {
  const double rho_p = 920.0, rho_air = 1.351, mu = 16.55e-6, g = 9.81;
  const double m = rho_p * 4.0 / 3.0 * M_PI * radius * radius * radius;
  auto acc = [&](double v) {
    const double re = rho_air * v * 2.0 * radius / mu;
    double cd_v = 24.0 * mu / (rho_air * 2.0 * radius);
    if (re > 0.5 && re < 1000.0) cd_v *= 1.0 + 0.15 * std::pow(re, 0.687);
    if (re >= 1000.0) cd_v = 0.44 * v;
    return g - 0.5 * rho_air * cd_v * M_PI * radius * radius * v / m;
  };
  double v = 0.0, z = 0.0;
  const double dt = 1e-6;
  while (z < height) {
    const double k1 = acc(v), k2 = acc(v + 0.5 * dt * k1), k3 = acc(v + 0.5 * dt * k2), k4 = acc(v + dt * k3);
    z += dt * v + dt * dt / 6.0 * (k1 + k2 + k3);
    v += dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4);
  }
  return v;
}
}  // namespace

TEST(ThesisPreset, FirstFiftyMillisecondsAndFirstArrival) {
  auto spec = jobs::canonicalize(jobs::parse_spec_json(jobs::presets().at("thesis")));
  // The first particles take ~80 ms to fall 30 mm; run to just past the first touch.
  spec.mutable_repose()->mutable_stop()->set_max_time_s(0.09);
  auto scene = jobs::to_repose_scene(spec);
  scene.sim.threads = 2;
  const auto o = dem::run_repose(scene);
  std::printf("thesis preset: %.3f s simulated in %.1f s wall (%.3g simulated s per wall hour), %llu steps, dt %.3g s\n",
              o.stats.simulated_time_s, o.wall_time_s, 3600.0 * o.stats.simulated_time_s / o.wall_time_s,
              static_cast<unsigned long long>(o.stats.steps), scene.sim.time_step_s);
  // Table 3.4: per-type creation rates. The hopper fills every insertion interval,
  // so the count may lag rate x time by what one interval holds, plus one.
  const double rates[] = {11836, 11015, 9952, 9343, 7854};
  const double t = o.pour_time_s;
  for (int k = 0; k < 5; ++k) {
    const double lag = 1.0 + rates[k] * (scene.insertion_interval_s + 2.0 * scene.sim.time_step_s);
    EXPECT_NEAR(static_cast<double>(o.created_per_type[k]), rates[k] * t, lag) << "type " << k;
  }
  // First arrival speed: what drag predicts for that particle's size and fall height.
  ASSERT_GT(o.first_arrival_time_s, 0.0);
  const double expected = fall_speed(o.first_arrival_radius_m, 0.03 - o.first_arrival_radius_m);
  EXPECT_NEAR(o.first_arrival_speed_m_s, expected, 0.01 * expected);
}
