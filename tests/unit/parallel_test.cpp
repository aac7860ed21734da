// The OpenMP helpers of the DEM core (server/dem/parallel.h): on one thread the
// work runs on the caller with no team (a one-thread team's barriers are system
// calls), on more each index or thread index is visited exactly once.
#include <gtest/gtest.h>

#include <omp.h>

#include <vector>

#include "server/dem/parallel.h"

using namespace snowpile::dem;

TEST(Parallel, OneThreadRunsOnTheCallerWithoutATeam) {
  std::vector<int> seen(100, 0);
  bool in_region = true;
  parallel_for(seen.size(), 1, [&](size_t i) {
    ++seen[i];
    in_region = in_region && omp_in_parallel();
  });
  EXPECT_EQ(seen, std::vector<int>(100, 1));
  EXPECT_FALSE(in_region);
  std::vector<int> team_threads;
  parallel_team(1, [&](int tid) {
    team_threads.push_back(tid);
    in_region = omp_in_parallel();
  });
  EXPECT_EQ(team_threads, std::vector<int>{0});
  EXPECT_FALSE(in_region);
}

TEST(Parallel, TwoThreadsVisitEachIndexAndThreadOnce) {
  std::vector<int> seen(1001, 0);
  parallel_for(seen.size(), 2, [&](size_t i) { ++seen[i]; });  // each index written by one thread
  EXPECT_EQ(seen, std::vector<int>(1001, 1));
  std::vector<int> calls(2, 0);
  std::vector<int> in_region(2, 0);
  parallel_team(2, [&](int tid) {
    ++calls[tid];
    in_region[tid] = omp_in_parallel();
  });
  EXPECT_EQ(calls, (std::vector<int>{1, 1}));
  EXPECT_EQ(in_region, (std::vector<int>{1, 1}));
}
