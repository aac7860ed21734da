// Checkpoint and resume of a pour: a run stopped halfway and resumed from its
// checkpoint ends exactly where the uninterrupted run ends (same seed, same
// threads), and a checkpoint of another spec or a damaged file is not resumed.
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "server/dem/io/checkpoint.h"
#include "server/jobs/presets.h"
#include "server/jobs/run.h"
#include "server/jobs/spec.h"

using namespace snowpile;

namespace {

v1::JobSpec quick_pour(double max_time_s, uint32_t threads = 1) {
  auto spec = jobs::parse_spec_json(jobs::presets().at("quick"));
  spec.mutable_repose()->mutable_stop()->set_max_time_s(max_time_s);
  spec.mutable_repose()->mutable_numerics()->set_threads(threads);
  return jobs::canonicalize(spec);
}

// Cancels the run once it has passed a simulated time.
class StopAt : public dem::ProgressObserver {
 public:
  StopAt(double time_s, std::atomic<bool>& cancel) : time_s_(time_s), cancel_(cancel) {}
  void on_progress(const dem::Progress& p) override {
    if (p.simulated_time_s >= time_s_) cancel_ = true;
  }

 private:
  double time_s_;
  std::atomic<bool>& cancel_;
};

// Keeps the first progress report and how long after `start` it came.
class FirstReport : public dem::ProgressObserver {
 public:
  explicit FirstReport(std::chrono::steady_clock::time_point start) : start_(start) {}
  void on_progress(const dem::Progress& p) override {
    if (seen) return;
    seen = true;
    report = p;
    since_start_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  }
  bool seen = false;
  dem::Progress report;
  double since_start_s = 0.0;

 private:
  std::chrono::steady_clock::time_point start_;
};

struct TempDir {
  std::filesystem::path path =
      std::filesystem::temp_directory_path() / ("snowpile-ckpt-" + std::to_string(::getpid()));
  TempDir() { std::filesystem::create_directories(path); }
  ~TempDir() { std::filesystem::remove_all(path); }
};

// Stops `spec` (a pour of 0.2-0.3 s) at `cancel_at_s` with a checkpoint, resumes it,
// and expects the uninterrupted run's result to the bit.
// The uninterrupted run's result goes to `reference_out` where one is given.
void expect_resumed_run_matches_uninterrupted(const v1::JobSpec& spec, v1::JobResult* reference_out = nullptr,
                                              double cancel_at_s = 0.1) {
  const auto reference = jobs::run_job(spec);
  if (reference_out) *reference_out = reference;
  ASSERT_GT(reference.repose().pile_particle_count(), 20u) << "the test needs a pile";

  TempDir dir;
  std::atomic<bool> cancel{false};
  StopAt stop(cancel_at_s, cancel);
  dem::RunControl control;
  control.cancel = &cancel;
  control.observer = &stop;
  control.report_interval_s = 0.0;
  control.checkpoint_path = (dir.path / "checkpoint.bin").string();
  control.checkpoint_key = jobs::to_json(spec);
  control.checkpoint_interval_s = 0.0;  // every 256 steps
  EXPECT_THROW(jobs::run_job(spec, control), dem::Cancelled);
  ASSERT_TRUE(std::filesystem::exists(control.checkpoint_path));

  dem::RunControl resume;
  resume.checkpoint_path = control.checkpoint_path;
  resume.checkpoint_key = control.checkpoint_key;
  resume.checkpoint_interval_s = 1e9;
  resume.report_interval_s = 0.0;
  FirstReport first(std::chrono::steady_clock::now());
  resume.observer = &first;
  const auto resumed = jobs::run_job(spec, resume);
  // The resumed run's rate counts its own steps only. Counting the checkpoint's
  // too (half the pour's, against 256 at the first report), total steps over the
  // rate came out at most this call's wall time; counted right, they take many
  // times longer at that rate than the resumed run has taken.
  ASSERT_TRUE(first.seen);
  ASSERT_GT(first.report.steps_per_s, 0.0);
  EXPECT_GT(static_cast<double>(first.report.steps) / first.report.steps_per_s, 2.0 * first.since_start_s)
      << first.report.steps << " steps at " << first.report.steps_per_s << " steps/s, " << first.since_start_s
      << " s after the resumed run was called";
  EXPECT_GE(resumed.stats().resumed_from_s(), 0.9 * cancel_at_s);
  EXPECT_LT(resumed.stats().resumed_from_s(), 2.0 * cancel_at_s);
  EXPECT_EQ(reference.stats().resumed_from_s(), -1.0);
  // Bit for bit: the same steps, the same grains, the same metrics.
  EXPECT_EQ(resumed.stats().steps(), reference.stats().steps());
  EXPECT_EQ(resumed.stats().particles_created(), reference.stats().particles_created());
  EXPECT_EQ(resumed.stats().particles_deleted(), reference.stats().particles_deleted());
  EXPECT_EQ(resumed.repose().pile_particle_count(), reference.repose().pile_particle_count());
  EXPECT_EQ(resumed.repose().pile_mass_kg(), reference.repose().pile_mass_kg());
  EXPECT_EQ(resumed.repose().angle_of_repose_deg(), reference.repose().angle_of_repose_deg());
  EXPECT_EQ(resumed.repose().bulk_density_kg_m3(), reference.repose().bulk_density_kg_m3());
}

}  // namespace

TEST(Checkpoint, APourStoppedHalfwayResumesToTheUninterruptedResult) {
  expect_resumed_run_matches_uninterrupted(quick_pour(0.2));
}

TEST(Checkpoint, APourOnTwoThreadsResumesToTheUninterruptedResultAcrossTheTeamsStart) {
  // quick's steps run on one thread until its bodies and listed pairs reach
  // SimulationConfig::parallel_work_min, past 0.2 s (1,812 at 0.20 s, 2,394 at
  // 0.29 s: docs/performance.md, thirty-seventh round). The resumed run restores
  // the neighbor list, so it takes the team at the same step.
  v1::JobResult two;
  expect_resumed_run_matches_uninterrupted(quick_pour(0.3, 2), &two);
  // Had the team never taken a step, the pour would be one thread's to the bit.
  EXPECT_NE(two.repose().angle_of_repose_deg(), jobs::run_job(quick_pour(0.3, 1)).repose().angle_of_repose_deg());
}

TEST(Checkpoint, AColumnResumedStopsAtTheHopperOnTheSameStep) {
  // repose.stop.stop_at_hopper looks at the pile every tenth of a mass window, at
  // times taken from the simulated time rather than kept in the checkpoint: the
  // resumed run stops at the hopper on the uninterrupted run's step, with its pile.
  // The column of Repose.APileThatReachesTheHopperIsReportedAsAColumn, as the hopper
  // study runs it (tests/bench/column_pile.json), which stops at 0.095 s, cancelled at
  // 0.04 s.
  std::ifstream file(std::string(SNOWPILE_SOURCE_DIR) + "/tests/bench/column_pile.json");
  ASSERT_TRUE(file) << "tests/bench/column_pile.json";
  std::stringstream text;
  text << file.rdbuf();
  auto column = jobs::parse_spec_json(text.str());
  column.mutable_repose()->mutable_stop()->set_stop_at_hopper(true);
  const auto spec = jobs::canonicalize(column);
  v1::JobResult reference;
  expect_resumed_run_matches_uninterrupted(spec, &reference, 0.04);
  EXPECT_EQ(reference.repose().stop_reason(), v1::STOP_PILE_REACHED_HOPPER);
}

TEST(Checkpoint, RollingSpringsResumeAsTheyWere) {
  // The quick preset's CDT keeps no rolling moment; SDS's springs are history kept
  // apart from the rest of a contact's (ContactHistories), and must be saved and
  // loaded with it.
  auto spec = quick_pour(0.2);
  auto* contact = spec.mutable_repose()->mutable_contact();
  contact->set_rolling(v1::ROLLING_SDS);
  contact->set_sds_rolling_stiffness_n_m(1.31);
  contact->set_sds_rolling_damping_n_s_m(8.5e-5);
  expect_resumed_run_matches_uninterrupted(jobs::canonicalize(spec));
}

TEST(Checkpoint, AnotherSpecsOrADamagedCheckpointIsNotResumed) {
  TempDir dir;
  const std::string path = (dir.path / "checkpoint.bin").string();
  dem::write_checkpoint(path, "spec A", std::string(1000, 'x'));
  std::string state;
  EXPECT_TRUE(dem::read_checkpoint(path, "spec A", state));
  EXPECT_EQ(state, std::string(1000, 'x'));
  EXPECT_FALSE(dem::read_checkpoint(path, "spec B", state));
  EXPECT_FALSE(std::filesystem::exists(path + ".tmp"));
  {
    std::fstream f(path, std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(500);
    f.put('y');
  }
  EXPECT_THROW(dem::read_checkpoint(path, "spec A", state), dem::CheckpointError);
  std::filesystem::resize_file(path, 100);
  EXPECT_THROW(dem::read_checkpoint(path, "spec A", state), dem::CheckpointError);
  EXPECT_FALSE(dem::read_checkpoint((dir.path / "none.bin").string(), "spec A", state));
  {
    // A checkpoint of the first format (its contact history lacks the JKR warm
    // start) is not resumed and is not an error: the run starts over.
    std::ofstream f(path, std::ios::binary | std::ios::trunc);
    f << "SNOWCKP1" << std::string(100, '\0');
  }
  EXPECT_FALSE(dem::read_checkpoint(path, "spec A", state));
}
