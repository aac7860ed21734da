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
  const size_t one_thread[] = {0, 40, 100};
  parallel_ranges(one_thread, 1, [&](size_t i) {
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

// Two threads, bounds as VerletList::split_rows makes them: thread 0 takes the
// front [0, 300) and the back [800, 1001), thread 1 the middle [300, 800) in its
// two parts. Each index is visited once, by the thread its range names.
TEST(Parallel, TwoThreadsVisitEachIndexOnceOnTheThreadItsRangeNamesAndEachThreadOnce) {
  std::vector<int> seen(1001, 0), thread_of(1001, -1);
  const size_t two_threads[] = {0, 300, 650, 800, 1001};
  parallel_ranges(two_threads, 2, [&](size_t i) {  // each index written by one thread
    ++seen[i];
    thread_of[i] = omp_get_thread_num();
  });
  EXPECT_EQ(seen, std::vector<int>(1001, 1));
  for (size_t i = 0; i < seen.size(); ++i) {
    EXPECT_EQ(thread_of[i], i >= 300 && i < 800 ? 1 : 0) << "index " << i;
  }
  EXPECT_EQ(thread_range(two_threads, 2, 0, 1).begin, 800u);
  EXPECT_EQ(thread_range(two_threads, 2, 1, 0).end, 650u);
  std::vector<int> calls(2, 0);
  std::vector<int> levels(2, 0);
  parallel_team(2, [&](int tid) {
    ++calls[tid];
    levels[tid] = omp_get_level();
  });
  EXPECT_EQ(calls, (std::vector<int>{1, 1}));
  EXPECT_EQ(levels, (std::vector<int>{1, 1}));
}
