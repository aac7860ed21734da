// A run's timing breakdown (StepLoop::time_breakdown): each stretch of wall time
// lands in one section, and the sections add up to the process's wall time.
#include <gtest/gtest.h>

#include <chrono>
#include <thread>

#include "server/dem/scenes/step_loop.h"
#include "server/dem/simulation.h"

using namespace snowpile::dem;

namespace {
const MaterialProps kIce{"ice", 9.7e9, 0.31, 920.0};

// Two grains touching on a wall: every part of a step has work to do.
Simulation touching_pair() {
  SimulationConfig c;
  c.time_step_s = 1e-7;
  Simulation sim(c, InteractionTable({kIce}));
  sim.add_wall(Wall{PlaneWall{Vec3::Zero(), Vec3::UnitZ()}, 0});
  sim.add_sphere(Vec3(0, 0, 1e-3 - 1e-8), Vec3::Zero(), 1e-3, 0);
  sim.add_sphere(Vec3(0, 0, 3e-3 - 2e-8), Vec3::Zero(), 1e-3, 0);
  return sim;
}

double sections_s(const TimeBreakdown& t) {
  return t.step.force_s + t.step.neighbor_s + t.step.drift_s + t.scene_s + t.output_s + t.other_s;
}

constexpr auto kPause = std::chrono::milliseconds(100);
constexpr double kPauseS = 0.1;
}  // namespace

TEST(StepLoop, StepsLandInTheStepsSectionsAndTheWaitsBetweenThemInTheScenes) {
  Simulation sim = touching_pair();
  RunControl control;
  StepLoop loop(sim, control, 1.0);
  for (int i = 0; i < 200; ++i) {
    sim.step();
    if (i == 100) std::this_thread::sleep_for(kPause);  // the scene's work between two steps
    loop.after_step(0.0);
  }
  const TimeBreakdown t = loop.time_breakdown();
  EXPECT_GT(t.step.force_s, 0.0);
  // The contact loop is a part of the force section, not beside it.
  EXPECT_GT(t.step.contacts_s, 0.0);
  EXPECT_LT(t.step.contacts_s, t.step.force_s);
  EXPECT_GT(t.step.neighbor_s, 0.0);  // the first step builds the list
  EXPECT_GT(t.step.drift_s, 0.0);
  EXPECT_GE(t.scene_s, kPauseS);
  EXPECT_LT(t.step.force_s + t.step.neighbor_s + t.step.drift_s, kPauseS);
  EXPECT_EQ(t.output_s, 0.0);
  EXPECT_NEAR(sections_s(t), t.wall_s, 1e-9 * t.wall_s);
}

TEST(StepLoop, OutputIsTakenOutOfTheSceneWhetherInsideTheLoopOrAfterIt) {
  Simulation sim = touching_pair();
  RunControl control;
  StepLoop loop(sim, control, 1.0);
  sim.step();
  loop.output([] { std::this_thread::sleep_for(kPause); });  // a frame between two steps
  loop.after_step(0.0);
  sim.step();
  loop.after_step(0.0);
  loop.output([] { std::this_thread::sleep_for(kPause); });  // the final particles
  const TimeBreakdown t = loop.time_breakdown();
  EXPECT_GE(t.output_s, 2.0 * kPauseS);
  EXPECT_LT(t.scene_s, kPauseS);
  EXPECT_LT(t.other_s, kPauseS);
  EXPECT_NEAR(sections_s(t), t.wall_s, 1e-9 * t.wall_s);
}

TEST(StepLoop, WorkAfterTheLastStepAndBeforeAResumeIsOther) {
  Simulation sim = touching_pair();
  RunControl control;
  StepLoop loop(sim, control, 1.0);
  std::this_thread::sleep_for(kPause);  // reading a checkpoint
  loop.resumed();
  sim.step();
  loop.after_step(0.0);
  std::this_thread::sleep_for(kPause);  // measuring the pile
  const TimeBreakdown t = loop.time_breakdown();
  EXPECT_GE(t.other_s, 2.0 * kPauseS);
  EXPECT_LT(t.scene_s, kPauseS);
  EXPECT_NEAR(sections_s(t), t.wall_s, 1e-9 * t.wall_s);
}
