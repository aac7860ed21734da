// The OpenMP helpers of the DEM core (server/dem/parallel.h): on one thread the
// work runs on the caller with no team (a one-thread team's barriers are system
// calls), on more each index or thread index is visited exactly once. A team is
// seen by omp_get_level(), which counts a one-thread region; omp_in_parallel()
// does not (an inactive region), so it could not tell the two apart.
#include <gtest/gtest.h>

#include <omp.h>

#include <algorithm>
#include <vector>

#include "server/dem/parallel.h"

using namespace snowpile::dem;

TEST(Parallel, OneThreadRunsOnTheCallerWithoutATeam) {
  std::vector<int> seen(100, 0);
  int deepest_level = 0;
  parallel_for(seen.size(), 1, [&](size_t i) {
    ++seen[i];
    deepest_level = std::max(deepest_level, omp_get_level());
  });
  EXPECT_EQ(seen, std::vector<int>(100, 1));
  EXPECT_EQ(deepest_level, 0);
  std::vector<int> team_threads;
  parallel_team(1, [&](int tid) {
    team_threads.push_back(tid);
    deepest_level = std::max(deepest_level, omp_get_level());
  });
  EXPECT_EQ(team_threads, std::vector<int>{0});
  EXPECT_EQ(deepest_level, 0);
}

TEST(Parallel, TwoThreadsVisitEachIndexAndThreadOnce) {
  std::vector<int> seen(1001, 0);
  parallel_for(seen.size(), 2, [&](size_t i) { ++seen[i]; });  // each index written by one thread
  EXPECT_EQ(seen, std::vector<int>(1001, 1));
  std::vector<int> calls(2, 0);
  std::vector<int> levels(2, 0);
  parallel_team(2, [&](int tid) {
    ++calls[tid];
    levels[tid] = omp_get_level();
  });
  EXPECT_EQ(calls, (std::vector<int>{1, 1}));
  EXPECT_EQ(levels, (std::vector<int>{1, 1}));
}
