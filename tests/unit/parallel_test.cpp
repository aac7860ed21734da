// The thread team of the DEM core (server/dem/parallel.h): on one thread the
// work runs on the caller with no team, on more each index or thread index is
// visited exactly once, on the thread its range names; a barrier holds every
// thread of a region until all have come; a team blocks or polls as
// OMP_WAIT_POLICY says, and each calling thread has a team of its own.
#include <gtest/gtest.h>

#include <stdlib.h>

#include <algorithm>
#include <atomic>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "server/dem/parallel.h"

using namespace snowpile::dem;

namespace {

// Thread t of each of `regions` regions of `threads` writes its round into its
// slot, passes the barrier, and reads every slot: each must hold this round.
// Returns the number of stale slots seen (0 when the barrier holds).
int stale_reads_across_barriers(int threads, int regions) {
  std::vector<std::atomic<int>> slot(threads);
  std::atomic<int> stale{0};
  for (int round = 1; round <= regions; ++round) {
    parallel_team(threads, [&](int t) {
      slot[t].store(round, std::memory_order_relaxed);
      team_barrier();
      for (int other = 0; other < threads; ++other) {
        if (slot[other].load(std::memory_order_relaxed) != round) stale.fetch_add(1);
      }
      team_barrier();  // nobody writes the next round before all have read this one
    });
  }
  return stale.load();
}

// stale_reads_across_barriers from two calling threads at once, as the daemon's
// job workers pour side by side: each caller's count.
std::pair<int, int> stale_reads_from_two_callers(int threads, int regions) {
  int stale_a = -1, stale_b = -1;
  std::thread a([&] { stale_a = stale_reads_across_barriers(threads, regions); });
  std::thread b([&] { stale_b = stale_reads_across_barriers(threads, regions); });
  a.join();
  b.join();
  return {stale_a, stale_b};
}

// Runs `run` with OMP_WAIT_POLICY set to `policy` (unset when null), then puts
// the variable back as it was. A team reads the policy when it is made, so `run`
// must open its regions from threads of its own.
template <class Run>
void with_wait_policy(const char* policy, const Run& run) {
  const char* before = getenv("OMP_WAIT_POLICY");
  const std::string kept = before ? before : "";
  if (policy) {
    setenv("OMP_WAIT_POLICY", policy, 1);
  } else {
    unsetenv("OMP_WAIT_POLICY");
  }
  run();
  if (before) {
    setenv("OMP_WAIT_POLICY", kept.c_str(), 1);
  } else {
    unsetenv("OMP_WAIT_POLICY");
  }
}

}  // namespace

TEST(Parallel, OneThreadRunsOnTheCallerWithoutATeam) {
  const auto caller = std::this_thread::get_id();
  std::vector<int> seen(100, 0);
  bool in_team = false, elsewhere = false;
  const size_t one_thread[] = {0, 40, 100};
  parallel_ranges(one_thread, 1, [&](size_t i) {
    ++seen[i];
    in_team = in_team || ThreadTeam::region_team() != nullptr;
    elsewhere = elsewhere || std::this_thread::get_id() != caller;
  });
  EXPECT_EQ(seen, std::vector<int>(100, 1));
  std::vector<int> team_threads;
  parallel_team(1, [&](int tid) {
    team_threads.push_back(tid);
    in_team = in_team || ThreadTeam::region_team() != nullptr;
    team_barrier();  // returns at once: there is no team to wait for
  });
  EXPECT_EQ(team_threads, std::vector<int>{0});
  EXPECT_FALSE(in_team);
  EXPECT_FALSE(elsewhere);
}

// Two threads, bounds as VerletList::split_rows makes them: thread 0 takes the
// front [0, 300) and the back [800, 1001), thread 1 the middle [300, 800) in its
// two parts. Each index is visited once, by the thread its range names: thread
// 0 is the caller, thread 1 another.
TEST(Parallel, TwoThreadsVisitEachIndexOnceOnTheThreadItsRangeNamesAndEachThreadOnce) {
  const auto caller = std::this_thread::get_id();
  std::vector<int> seen(1001, 0), on_caller(1001, -1);
  const size_t two_threads[] = {0, 300, 650, 800, 1001};
  parallel_ranges(two_threads, 2, [&](size_t i) {  // each index written by one thread
    ++seen[i];
    on_caller[i] = std::this_thread::get_id() == caller ? 1 : 0;
  });
  EXPECT_EQ(seen, std::vector<int>(1001, 1));
  for (size_t i = 0; i < seen.size(); ++i) {
    EXPECT_EQ(on_caller[i], i >= 300 && i < 800 ? 0 : 1) << "index " << i;
  }
  EXPECT_EQ(thread_range(two_threads, 2, 0, 1).begin, 800u);
  EXPECT_EQ(thread_range(two_threads, 2, 1, 0).end, 650u);
  std::vector<int> calls(2, 0), in_team(2, 0);
  const ThreadTeam* const team = &ThreadTeam::of_this_thread();
  parallel_team(2, [&](int tid) {
    ++calls[tid];
    in_team[tid] = ThreadTeam::region_team() == team;
  });
  EXPECT_EQ(calls, (std::vector<int>{1, 1}));
  EXPECT_EQ(in_team, (std::vector<int>{1, 1}));
}

// The tests run with OMP_WAIT_POLICY=PASSIVE (tests/CMakeLists.txt): the team's
// threads block between regions and at barriers, and each release wakes them.
TEST(Parallel, ABarrierHoldsEveryThreadUntilAllHaveComeWhenTheyBlock) {
  EXPECT_EQ(stale_reads_across_barriers(2, 2000), 0);
  EXPECT_EQ(stale_reads_across_barriers(3, 500), 0);
}

// A team made under ACTIVE polls instead (on its own calling thread: the
// policy is read when a thread's team is made).
TEST(Parallel, ABarrierHoldsEveryThreadUntilAllHaveComeWhenTheyPoll) {
  int stale = -1;
  with_wait_policy("ACTIVE", [&] { std::thread([&] { stale = stale_reads_across_barriers(2, 20000); }).join(); });
  EXPECT_EQ(stale, 0);
}

// Unset, a waiting thread polls, then yields its core, then blocks; with more
// team threads awake than cores (two callers of three threads each) it polls
// less. Every path must still hold the barrier.
TEST(Parallel, ABarrierHoldsEveryThreadUntilAllHaveComeWhenTheyPollYieldAndBlock) {
  std::pair<int, int> stale{-1, -1};
  with_wait_policy(nullptr, [&] { stale = stale_reads_from_two_callers(3, 2000); });
  EXPECT_EQ(stale.first, 0);
  EXPECT_EQ(stale.second, 0);
}

// A team of three threads then a region of two: the third sits it out, and a
// later region of three has it back.
TEST(Parallel, ASmallerRegionLeavesTheTeamsOtherThreadsOut) {
  std::vector<std::atomic<int>> calls(3);
  auto count = [&](int threads) {
    for (auto& c : calls) c.store(0);
    parallel_team(threads, [&](int t) { calls[t].fetch_add(1); });
    std::vector<int> out;
    for (auto& c : calls) out.push_back(c.load());
    return out;
  };
  EXPECT_EQ(count(3), (std::vector<int>{1, 1, 1}));
  EXPECT_EQ(count(2), (std::vector<int>{1, 1, 0}));
  EXPECT_EQ(count(3), (std::vector<int>{1, 1, 1}));
}

// A team that has run regions and then grows (a job worker's two-thread pour,
// then a three-thread one): its new thread joins at the next region and runs
// each body once. The fault this guards against needs the new thread to start
// within a few instructions of its team's next region: ordinary runs pass with
// it, and Parallel.UnderThreadSanitizer, which runs this file, is what fails.
TEST(Parallel, AThreadJoiningATeamThatHasRunRegionsRunsOnlyTheNextOnes) {
  int wrong = 0;
  for (int caller = 0; caller < 200; ++caller) {
    std::thread([&] {
      std::vector<std::atomic<int>> calls(3);
      for (int k = 0; k < 10; ++k) parallel_team(2, [&](int t) { calls[t].fetch_add(1); });
      parallel_team(3, [&](int t) { calls[t].fetch_add(1); });
      if (calls[0].load() != 11 || calls[1].load() != 11 || calls[2].load() != 1) ++wrong;
    }).join();
  }
  EXPECT_EQ(wrong, 0);
}

// Two callers at once, as the daemon's job workers run two pours: each has its
// own team, and neither's barriers wait for the other's threads.
TEST(Parallel, EachCallingThreadHasATeamOfItsOwn) {
  const auto [stale_a, stale_b] = stale_reads_from_two_callers(2, 1000);
  EXPECT_EQ(stale_a, 0);
  EXPECT_EQ(stale_b, 0);
}
