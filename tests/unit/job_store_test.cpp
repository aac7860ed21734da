// The SQLite job store on a temporary database file.
#include <gtest/gtest.h>

#include <filesystem>
#include <map>
#include <optional>
#include <string>

#include "server/store/job_store.h"

using namespace snowpile::store;

namespace {
JobRecord job(const std::string& kind, const std::string& hash) {
  JobRecord j;
  j.kind = kind;
  j.spec_json = R"({"impact":{}})";
  j.spec_hash = hash;
  j.core_version = "0.1.0";
  return j;
}

class TempDb : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("snowpile_store_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string path() const { return (dir_ / "jobs.db").string(); }

  /// The database as a build of schema `version` would have left it: the later
  /// migrations undone, newest first, on a store that holds one repose job (and its
  /// progress sample, where one is given). Returns the job's id.
  int64_t as_version(int version, const std::optional<ProgressRecord>& progress = std::nullopt) {
    int64_t id = 0;
    {
      JobStore store(path());
      id = store.insert_job(job("repose", "old"));
      if (progress) store.save_progress(id, *progress);
    }
    // What each migration added, undone: v5 the pile height, v4 the step count, v3
    // the frozen count, v2 the progress history.
    const std::map<int, std::string> undo = {
        {5, "ALTER TABLE progress DROP COLUMN pile_height_m; ALTER TABLE progress_history DROP COLUMN pile_height_m;"},
        {4, "ALTER TABLE progress DROP COLUMN steps; ALTER TABLE progress_history DROP COLUMN steps;"},
        {3, "ALTER TABLE progress DROP COLUMN frozen_particles; "
            "ALTER TABLE progress_history DROP COLUMN frozen_particles;"},
        {2, "DROP TABLE progress_history;"}};
    Database db(path());
    for (int v = JobStore::kSchemaVersion; v > version; --v) db.exec(undo.at(v));
    db.exec("UPDATE schema_version SET version = " + std::to_string(version));
    return id;
  }
  std::filesystem::path dir_;
};
}  // namespace

TEST_F(TempDb, SchemaIsCreatedOnceAndDataSurvivesReopening) {
  int64_t id;
  {
    JobStore store(path());
    EXPECT_EQ(store.schema_version(), JobStore::kSchemaVersion);
    id = store.insert_job(job("impact", "h1"));
  }
  JobStore again(path());
  EXPECT_EQ(again.schema_version(), JobStore::kSchemaVersion);
  ASSERT_TRUE(again.job(id).has_value());
  EXPECT_EQ(again.job(id)->spec_hash, "h1");
  EXPECT_TRUE(again.integrity_ok());
}

TEST_F(TempDb, LifecycleStampsTimesAndKeepsResultsProgressAndLog) {
  JobStore store(path());
  const int64_t id = store.insert_job(job("repose", "h"));
  EXPECT_EQ(store.job(id)->state, JobState::kQueued);
  store.set_state(id, JobState::kRunning);
  EXPECT_GT(store.job(id)->started_at, 0.0);
  store.save_progress(id, {0.1, 0.5, 0.0, 1e5, 1234, 0.0});
  store.save_progress(id, {0.2, 0.6, 2e-5, 1e5, 1500, 0.0, /*frozen_particles=*/40, /*steps=*/2631579});
  EXPECT_EQ(store.progress(id)->particles, 1500);
  EXPECT_EQ(store.progress(id)->frozen_particles, 40);
  EXPECT_EQ(store.progress(id)->steps, 2631579);
  const auto history = store.progress_history(id);
  ASSERT_EQ(history.size(), 2u);  // the dashboard's pile mass against time, oldest first
  EXPECT_DOUBLE_EQ(history[0].simulated_time_s, 0.1);
  EXPECT_DOUBLE_EQ(history[1].pile_mass_kg, 2e-5);
  EXPECT_EQ(history[0].frozen_particles, 0);
  EXPECT_EQ(history[1].frozen_particles, 40);
  EXPECT_EQ(history[0].steps, 0);
  EXPECT_EQ(history[1].steps, 2631579);
  store.append_log(id, "info", "started");
  store.save_result(id, {R"({"repose":{}})", 37.2, 1e-4, std::nullopt, 12.5});
  store.set_state(id, JobState::kSucceeded);
  const auto j = store.job(id);
  EXPECT_EQ(j->state, JobState::kSucceeded);
  EXPECT_GE(j->finished_at, j->started_at);
  const auto r = store.result(id);
  ASSERT_TRUE(r.has_value());
  EXPECT_DOUBLE_EQ(*r->angle_of_repose_deg, 37.2);
  EXPECT_FALSE(r->bulk_density_kg_m3.has_value());
  EXPECT_EQ(store.log(id), std::vector<std::string>{"info: started"});
  EXPECT_EQ(store.find_succeeded("h", "0.1.0"), id);
  EXPECT_FALSE(store.find_succeeded("h", "0.2.0").has_value());
}

TEST_F(TempDb, ALongRunsHistoryIsThinnedEvenlyKeepingTheFirstAndLatestSample) {
  JobStore store(path());
  const int64_t id = store.insert_job(job("repose", "h"));
  const auto sample = [](int i) { return ProgressRecord{1e-3 * i, 0.0, 0.0, 0.0, i, 0.0}; };
  for (int i = 0; i < 10; ++i) store.save_progress(id, sample(i));
  EXPECT_EQ(store.progress_history(id, 10).size(), 10u);  // no more than asked: all of them
  const auto nine = store.progress_history(id, 9);        // k = ceil(10 / 8) = 2: 0, 2, 4, 6, 8 and the latest
  ASSERT_EQ(nine.size(), 6u);
  for (size_t j = 0; j < 5; ++j) EXPECT_EQ(nine[j].particles, static_cast<int64_t>(2 * j));
  EXPECT_EQ(nine.back().particles, 9);
  for (int i = 10; i < 251; ++i) store.save_progress(id, sample(i));
  const auto history = store.progress_history(id, 100);  // 251 stored, k = ceil(251 / 99) = 3
  ASSERT_EQ(history.size(), 85u);                        // 0, 3, ..., 249 and 250
  EXPECT_EQ(history.front().particles, 0);
  EXPECT_EQ(history[1].particles, 3);
  EXPECT_EQ(history[83].particles, 249);
  EXPECT_EQ(history.back().particles, 250);
  EXPECT_DOUBLE_EQ(history.back().simulated_time_s, 0.25);
  EXPECT_EQ(store.progress_history(id).size(), 251u);  // under the default 1,000: all
  EXPECT_THROW(store.progress_history(id, 1), snowpile::store::StoreError);
}

TEST_F(TempDb, AVersionOneDatabaseIsMigratedKeepingItsJobs) {
  const int64_t id = as_version(1);  // no progress history yet, no frozen count, no steps, no height
  JobStore store(path());
  EXPECT_EQ(store.schema_version(), JobStore::kSchemaVersion);
  EXPECT_EQ(store.job(id)->spec_hash, "old");
  EXPECT_TRUE(store.progress_history(id).empty());
  EXPECT_TRUE(store.integrity_ok());
}

TEST_F(TempDb, AVersionTwoDatabaseKeepsItsProgressWithNoneFrozen) {
  // Its progress rows without a frozen count, steps or height.
  const int64_t id = as_version(2, ProgressRecord{0.3, 0.2, 1e-4, 500, 9000, 0.0});
  JobStore store(path());
  EXPECT_EQ(store.schema_version(), JobStore::kSchemaVersion);
  ASSERT_TRUE(store.progress(id).has_value());
  EXPECT_EQ(store.progress(id)->particles, 9000);
  EXPECT_EQ(store.progress(id)->frozen_particles, 0);
  ASSERT_EQ(store.progress_history(id).size(), 1u);
  EXPECT_EQ(store.progress_history(id)[0].frozen_particles, 0);
  store.save_progress(id, {0.4, 0.3, 2e-4, 500, 9500, 0.0, /*frozen_particles=*/12});
  EXPECT_EQ(store.progress(id)->frozen_particles, 12);
  EXPECT_TRUE(store.integrity_ok());
}

TEST_F(TempDb, AVersionThreeDatabaseKeepsItsProgressAndCountsStepsFromItsNextSample) {
  // The whole thesis run's database: no step count.
  const int64_t id = as_version(3, ProgressRecord{0.5, 0.33, 3.7e-3, 350, 28500, 0.0, /*frozen_particles=*/170});
  JobStore store(path());
  EXPECT_EQ(store.schema_version(), JobStore::kSchemaVersion);
  ASSERT_TRUE(store.progress(id).has_value());
  EXPECT_EQ(store.progress(id)->frozen_particles, 170);
  EXPECT_EQ(store.progress(id)->steps, 0);
  ASSERT_EQ(store.progress_history(id).size(), 1u);
  EXPECT_DOUBLE_EQ(store.progress_history(id)[0].pile_mass_kg, 3.7e-3);
  store.save_progress(id, {0.51, 0.34, 3.7e-3, 350, 28600, 0.0, /*frozen_particles=*/171, /*steps=*/6710526});
  EXPECT_EQ(store.progress(id)->steps, 6710526);
  EXPECT_EQ(store.progress_history(id).back().steps, 6710526);
  EXPECT_TRUE(store.integrity_ok());
}

TEST_F(TempDb, AVersionFourDatabaseKeepsItsProgressAndGivesHeightsFromItsNextSample) {
  // No pile height.
  const int64_t id =
      as_version(4, ProgressRecord{0.5, 0.33, 3.7e-3, 350, 28500, 0.0, /*frozen_particles=*/170, /*steps=*/6578947});
  JobStore store(path());
  EXPECT_EQ(store.schema_version(), JobStore::kSchemaVersion);
  ASSERT_TRUE(store.progress(id).has_value());
  EXPECT_EQ(store.progress(id)->steps, 6578947);
  EXPECT_EQ(store.progress(id)->pile_height_m, 0.0);
  store.save_progress(id, {0.51, 0.34, 3.8e-3, 350, 28600, 0.0, /*frozen_particles=*/171, /*steps=*/6710526,
                           /*pile_height_m=*/0.0292});
  EXPECT_DOUBLE_EQ(store.progress(id)->pile_height_m, 0.0292);
  const auto history = store.progress_history(id);
  ASSERT_EQ(history.size(), 2u);
  EXPECT_EQ(history[0].pile_height_m, 0.0);
  EXPECT_DOUBLE_EQ(history[1].pile_height_m, 0.0292);
  EXPECT_TRUE(store.integrity_ok());
}

TEST_F(TempDb, ListFiltersByStateSweepKindAndPages) {
  JobStore store(path());
  const int64_t sweep = store.insert_sweep("{}", R"([{"path":"repose.fall_height_m"}])");
  for (int i = 0; i < 5; ++i) {
    auto j = job(i % 2 ? "impact" : "repose", "h" + std::to_string(i));
    if (i < 3) j.sweep_id = sweep;
    store.insert_job(j);
  }
  EXPECT_EQ(store.jobs({}).size(), 5u);
  JobFilter by_sweep;
  by_sweep.sweep_id = sweep;
  EXPECT_EQ(store.jobs(by_sweep).size(), 3u);
  JobFilter by_kind;
  by_kind.kind = "impact";
  EXPECT_EQ(store.jobs(by_kind).size(), 2u);
  JobFilter page;
  page.limit = 2;
  const auto first = store.jobs(page);
  ASSERT_EQ(first.size(), 2u);
  page.after_id = first.back().id;
  EXPECT_EQ(store.jobs(page).front().id, first.back().id + 1);
  store.set_state(first[0].id, JobState::kFailed, "boom");
  JobFilter failed;
  failed.state = JobState::kFailed;
  ASSERT_EQ(store.jobs(failed).size(), 1u);
  EXPECT_EQ(store.jobs(failed)[0].error, "boom");
}

TEST_F(TempDb, InterruptedJobsAreQueuedAgainAndSaySo) {
  JobStore store(path());
  const int64_t a = store.insert_job(job("impact", "a"));
  const int64_t b = store.insert_job(job("impact", "b"));
  store.set_state(a, JobState::kRunning);
  store.set_state(b, JobState::kSucceeded);
  EXPECT_EQ(store.requeue_interrupted(), std::vector<int64_t>{a});
  EXPECT_EQ(store.job(a)->state, JobState::kQueued);
  EXPECT_EQ(store.job(b)->state, JobState::kSucceeded);
  ASSERT_EQ(store.log(a).size(), 1u);
  EXPECT_NE(store.log(a)[0].find("queued again"), std::string::npos);
}

TEST_F(TempDb, ANewerSchemaIsRefusedAndLeftUntouched) {
  { JobStore store(path()); }
  {
    Database db(path());
    db.exec("UPDATE schema_version SET version = 99");
  }
  EXPECT_THROW(JobStore store(path()), StoreError);
  Database db(path());
  auto s = db.prepare("SELECT version FROM schema_version");
  ASSERT_TRUE(s.step());
  EXPECT_EQ(s.column_int(0), 99);
}
