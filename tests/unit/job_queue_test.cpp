// The job queue with real worker threads and a real SQLite file.
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <thread>

#include <google/protobuf/util/json_util.h>

#include "snowpile/v1/result.pb.h"

#include "server/jobs/queue.h"
#include "server/jobs/spec.h"

using namespace snowpile;
using namespace std::chrono_literals;

namespace {
class QueueTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = std::filesystem::temp_directory_path() /
           ("snowpile_queue_" + std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    std::filesystem::remove_all(dir_);
    std::filesystem::create_directories(dir_);
  }
  void TearDown() override { std::filesystem::remove_all(dir_); }
  std::string db() const { return (dir_ / "jobs.db").string(); }
  std::filesystem::path dir_;
};

v1::JobSpec impact(double speed) {
  auto spec = jobs::parse_spec_json(R"({"impact": {}})");
  spec.mutable_impact()->set_normal_speed_m_s(speed);
  return spec;
}

// A pile long enough to be cancelled while it runs.
v1::JobSpec long_pile() {
  return jobs::parse_spec_json(R"({"repose": {"platform_diameter_m": 0.006, "hopper_side_m": 0.006,
      "particle_types": [{"radius_m": 200e-6, "creation_rate_per_s": 6000}],
      "numerics": {"youngs_modulus_scale": 0.001, "max_overlap_ratio": 0.1, "threads": 1},
      "stop": {"max_time_s": 5.0}}})");
}

bool wait_for(store::JobStore& s, int64_t id, store::JobState state, std::chrono::milliseconds limit) {
  const auto end = std::chrono::steady_clock::now() + limit;
  while (std::chrono::steady_clock::now() < end) {
    if (s.job(id)->state == state) return true;
    std::this_thread::sleep_for(5ms);
  }
  return false;
}
}  // namespace

TEST_F(QueueTest, JobsRunOnWorkersAndResultsAreStored) {
  store::JobStore store(db());
  jobs::JobQueue queue(store, {2, 1.0, ""});
  std::vector<int64_t> ids;
  for (int i = 0; i < 6; ++i) ids.push_back(queue.submit(impact(0.2 + 0.1 * i)).job_id);
  for (int64_t id : ids) {
    ASSERT_TRUE(wait_for(store, id, store::JobState::kSucceeded, 20s)) << id;
    ASSERT_TRUE(store.result(id).has_value());
    EXPECT_NE(store.result(id)->result_json.find("normal_restitution"), std::string::npos);
  }
  // The same canonical spec is answered from the store; a rerun makes a new job.
  const auto again = queue.submit(impact(0.2));
  EXPECT_TRUE(again.from_store);
  EXPECT_EQ(again.job_id, ids[0]);
  EXPECT_FALSE(queue.submit(impact(0.2), 0, true).from_store);
}

TEST_F(QueueTest, BadSpecIsRefusedAndNothingIsStored) {
  store::JobStore store(db());
  jobs::JobQueue queue(store, {1, 1.0, ""});
  auto bad = impact(0.5);
  bad.mutable_impact()->set_radius_m(-1.0);
  EXPECT_THROW(queue.submit(bad), jobs::SpecError);
  EXPECT_TRUE(store.jobs({}).empty());
}

TEST_F(QueueTest, CancelStopsARunningJobWithinOneSecondAndTheWorkerMovesOn) {
  store::JobStore store(db());
  jobs::JobQueue queue(store, {1, 0.2, ""});
  const int64_t pile = queue.submit(long_pile()).job_id;
  const int64_t next = queue.submit(impact(0.5)).job_id;
  ASSERT_TRUE(wait_for(store, pile, store::JobState::kRunning, 10s));
  std::this_thread::sleep_for(300ms);
  const auto asked = std::chrono::steady_clock::now();
  ASSERT_TRUE(queue.cancel(pile));
  ASSERT_TRUE(wait_for(store, pile, store::JobState::kCancelled, 1s));
  EXPECT_LT(std::chrono::steady_clock::now() - asked, 1s);
  EXPECT_TRUE(wait_for(store, next, store::JobState::kSucceeded, 20s));
  EXPECT_TRUE(store.progress(pile).has_value());  // it reported progress while it ran
}

// Progress is stored at most once a minute here, so only the job's first report
// gets in on time: the last one, at its end, is kept back and must be stored when
// the job ends, or a finished pile reads as a fraction of the way there.
TEST_F(QueueTest, AJobThatEndedStoresItsLastProgressThoughTheIntervalHeldItBack) {
  store::JobStore store(db());
  jobs::JobQueue queue(store, {1, 60.0, ""});
  auto pile = long_pile();
  pile.mutable_repose()->mutable_stop()->set_max_time_s(0.4);  // about 2 s of wall time: several reports
  const int64_t id = queue.submit(pile).job_id;
  ASSERT_TRUE(wait_for(store, id, store::JobState::kSucceeded, 60s));
  v1::JobResult result;
  ASSERT_TRUE(google::protobuf::util::JsonStringToMessage(store.result(id)->result_json, &result).ok());
  const auto progress = store.progress(id);
  ASSERT_TRUE(progress.has_value());
  EXPECT_EQ(progress->fraction, 1.0);
  EXPECT_EQ(progress->simulated_time_s, result.stats().simulated_time_s());
  EXPECT_EQ(progress->steps, static_cast<int64_t>(result.stats().steps()));
  EXPECT_EQ(store.progress_history(id).size(), 2u) << "the first report and the last";
}

TEST_F(QueueTest, ShutdownRequeuesRunningJobsAndARestartFinishesQueuedOnes) {
  int64_t pile, queued;
  {
    store::JobStore store(db());
    jobs::JobQueue queue(store, {1, 0.2, ""});
    pile = queue.submit(long_pile()).job_id;
    queued = queue.submit(impact(0.4)).job_id;
    ASSERT_TRUE(wait_for(store, pile, store::JobState::kRunning, 10s));
    queue.shutdown();
    EXPECT_EQ(store.job(pile)->state, store::JobState::kQueued);
    EXPECT_EQ(store.job(queued)->state, store::JobState::kQueued);
  }
  store::JobStore store(db());
  jobs::JobQueue queue(store, {1, 0.2, ""});
  EXPECT_TRUE(wait_for(store, pile, store::JobState::kRunning, 10s));
  queue.cancel(pile);
  EXPECT_TRUE(wait_for(store, queued, store::JobState::kSucceeded, 20s));
  EXPECT_TRUE(store.integrity_ok());
}
