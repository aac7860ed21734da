// The Verlet list's renumbering (VerletList::remap) with plain numbers: a removal
// keeps the pairs' order; a permutation that makes a pair's second sphere its
// first turns the pair's history to that sphere (the springs change sign).
#include <gtest/gtest.h>

#include <stdexcept>

#include "server/dem/neighbor/verlet_list.h"

using namespace snowpile::dem;

namespace {

Spheres touching_row(int count, double r) {
  Spheres s;
  for (int k = 0; k < count; ++k) {
    s.pos.emplace_back(2.0 * r * k * 0.99, 0.0, 0.0);
    s.offset.push_back(Vec3::Zero());
    s.radius.push_back(r);
    s.body.push_back(static_cast<uint32_t>(k));
    s.material.push_back(0);
  }
  return s;
}

// A rolling moment to go with loaded(x), kept apart from the state (ContactHistories).
Vec3 loaded_moment(double x) { return Vec3(-x, 0.5 * x, 7 * x); }

contact::ContactState loaded(double x) {
  contact::ContactState st;
  st.tangential_spring_m = Vec3(x, 2 * x, 3 * x);
  st.damping_beta = 0.25;
  st.jkr_a0_m = 1e-5;
  st.jkr_overlap_per_unit = 3e8;
  st.jkr_root = 1.1;
  st.active = 1;
  return st;
}

}  // namespace

TEST(VerletList, RemapTurnsTheHistoryOfAPairWhoseFirstSphereBecomesItsSecond) {
  const double r = 1e-4;
  VerletList list(0.1 * r);
  list.rebuild(touching_row(3, r));  // pairs (0,1) and (1,2)
  ASSERT_EQ(list.pair_count(), 2u);
  ASSERT_EQ(list.partner(list.begin(0)), 1u);
  list.state(list.begin(0)) = loaded(1e-7);  // (0,1)
  list.rolling_moment(list.begin(0)) = loaded_moment(1e-7);
  list.state(list.begin(1)) = loaded(2e-7);  // (1,2)
  list.rolling_moment(list.begin(1)) = loaded_moment(2e-7);
  // Reverse the row: 0 -> 2, 1 -> 1, 2 -> 0. Pair (0,1) becomes (1,2) seen from
  // the old 1, pair (1,2) becomes (0,1) seen from the old 2.
  list.remap({2, 1, 0}, 3);
  ASSERT_EQ(list.pair_count(), 2u);
  ASSERT_EQ(list.begin(0) + 1, list.end(0));
  ASSERT_EQ(list.partner(list.begin(0)), 1u);
  ASSERT_EQ(list.partner(list.begin(1)), 2u);
  const auto& was_12 = list.state(list.begin(0));
  const auto& was_01 = list.state(list.begin(1));
  EXPECT_EQ(was_12.tangential_spring_m, -loaded(2e-7).tangential_spring_m);
  EXPECT_EQ(list.rolling_moment(list.begin(0)), -loaded_moment(2e-7));
  EXPECT_EQ(was_01.tangential_spring_m, -loaded(1e-7).tangential_spring_m);
  EXPECT_EQ(list.rolling_moment(list.begin(1)), -loaded_moment(1e-7));
  // What belongs to the pair, not to one side, is kept as it was.
  EXPECT_EQ(was_01.damping_beta, 0.25);
  EXPECT_EQ(was_01.jkr_a0_m, 1e-5);
  EXPECT_EQ(was_01.jkr_overlap_per_unit, 3e8);
  EXPECT_EQ(was_01.jkr_root, 1.1);
  EXPECT_EQ(was_01.active, 1);
}

TEST(VerletList, RemapAfterARemovalKeepsThePairsAsTheyWere) {
  const double r = 1e-4;
  VerletList list(0.1 * r);
  list.rebuild(touching_row(4, r));  // (0,1), (1,2), (2,3)
  list.state(list.begin(2)) = loaded(3e-7);  // (2,3)
  list.rolling_moment(list.begin(2)) = loaded_moment(3e-7);
  list.remap({0, UINT32_MAX, 1, 2}, 3);      // sphere 1 goes
  ASSERT_EQ(list.pair_count(), 1u);          // only (2,3), now (1,2)
  ASSERT_EQ(list.partner(list.begin(1)), 2u);
  EXPECT_EQ(list.state(list.begin(1)).tangential_spring_m, loaded(3e-7).tangential_spring_m);
  EXPECT_EQ(list.rolling_moment(list.begin(1)), loaded_moment(3e-7));
}

// Twenty spheres in one tight cluster (every two of them a pair: row i holds 19 - i)
// and twenty far apart (none). Each thread takes an equal share of the rows, from
// the front and the back of those left, and as near an equal share of the pairs as
// whole rows allow. Two threads: rows 0-5 hold 19 + ... + 14 = 99 of the 190 (rows
// 0-4, 85), so thread 0 takes them and the last 14 rows, thread 1 rows 6-25 (91
// pairs). Three: 70 (rows 0-3) and 9 empty rows of 13, then 65 (rows 4-8) and 8
// of 13, the last thread the 14 rows left (55). One block of equal pairs a thread
// would give one of two threads all the empty rows; halving the rows, all pairs.
TEST(VerletList, SplitRowsGivesEachThreadEqualRowsAndNearlyEqualPairs) {
  const double r = 1e-4;
  Spheres s;
  for (int k = 0; k < 40; ++k) {
    const bool clustered = k < 20;
    s.pos.emplace_back(clustered ? 0.01 * r * k : 10.0 * r * k, clustered ? 0.02 * r * (k % 3) : 0.0, 0.0);
    s.offset.push_back(Vec3::Zero());
    s.radius.push_back(r);
    s.body.push_back(static_cast<uint32_t>(k));
    s.material.push_back(0);
  }
  VerletList list(0.1 * r);
  list.rebuild(s);
  ASSERT_EQ(list.pair_count(), 190u);
  std::vector<size_t> bounds;
  list.split_rows(2, bounds);
  EXPECT_EQ(bounds, (std::vector<size_t>{0, 6, 26, 26, 40}));
  list.split_rows(3, bounds);
  EXPECT_EQ(bounds, (std::vector<size_t>{0, 4, 9, 23, 23, 31, 40}));
  list.split_rows(1, bounds);
  EXPECT_EQ(bounds, (std::vector<size_t>{0, 40, 40}));
  VerletList never_built(0.1 * r);
  never_built.split_rows(2, bounds);
  EXPECT_EQ(bounds, std::vector<size_t>(5, 0));
}

// Spheres 0 and 1 fixed (driven bodies at rest), 2 free, all three touching in a
// row: only (1,2) is listed, since two fixed spheres cannot meet. Any move of a
// fixed sphere calls for a rebuild, however small; a free one may move half the skin.
TEST(VerletList, PairsOfTwoFixedSpheresAreLeftOutAndAFixedSphereThatMovesCallsForARebuild) {
  const double r = 1e-4;
  VerletList list(0.1 * r);
  Spheres s = touching_row(3, r);
  list.rebuild(s, {1, 1, 0});
  ASSERT_EQ(list.pair_count(), 1u);
  EXPECT_EQ(list.begin(0), list.end(0));
  EXPECT_EQ(list.partner(list.begin(1)), 2u);
  EXPECT_FALSE(list.needs_rebuild(s));
  s.pos[2].x() += 0.04 * r;  // a free sphere, under half the skin
  EXPECT_FALSE(list.needs_rebuild(s));
  s.pos[1].x() += 1e-6 * r;  // a fixed one, by a millionth of its radius
  EXPECT_TRUE(list.needs_rebuild(s));
  list.rebuild(touching_row(3, r));  // none fixed: every pair
  EXPECT_EQ(list.pair_count(), 2u);
}

// Each sphere its own reach h: a pair is listed within r_i + r_j + h_i + h_j, and
// a sphere may move its own reach before the list must be rebuilt. Spheres 0, 1
// and 2 in a row, 0.3 r and 0.4 r apart, reaching 0.05 r, 0.3 r and 0.05 r: (0,1)
// is listed (0.3 < 0.35), (1,2) is not (0.4 > 0.35). A reach past half the skin
// is cut to it, since the cells are a skin wide.
TEST(VerletList, EachSphereListsThePairsWithinBothReachesAndMayMoveItsOwn) {
  const double r = 1e-4;
  VerletList list(1.0 * r);
  Spheres s = touching_row(3, r);
  s.pos[1].x() = 2.3 * r;
  s.pos[2].x() = 4.7 * r;
  list.rebuild(s, {}, {0.05 * r, 0.3 * r, 0.05 * r});
  ASSERT_EQ(list.pair_count(), 1u);
  EXPECT_EQ(list.partner(list.begin(0)), 1u);
  Spheres moved = s;
  moved.pos[1].x() += 0.29 * r;
  moved.pos[0].x() -= 0.04 * r;
  EXPECT_FALSE(list.needs_rebuild(moved));
  moved.pos[2].x() += 0.06 * r;  // past its own reach
  EXPECT_TRUE(list.needs_rebuild(moved));
  list.rebuild(s, {}, {0.05 * r, 5.0 * r, 0.05 * r});  // cut to 0.5 r: (1,2) too
  EXPECT_EQ(list.pair_count(), 2u);
  moved = s;
  moved.pos[1].x() += 0.51 * r;
  EXPECT_TRUE(list.needs_rebuild(moved));
  EXPECT_THROW(list.rebuild(s, {}, {0.1 * r}), std::invalid_argument);
}

// Spheres added after a build are listed on their own: a new sphere 4 (reach
// 0.3 r), 0.3 r from touching sphere 2 (reach 0.05 r), becomes 2's partner after
// its old one, 3; sphere 3, 0.5 r from touching 4, does not. The old pairs keep
// their history and the old spheres their built positions: sphere 0, moved
// 0.04 r before the append, calls for a rebuild 0.02 r later.
TEST(VerletList, SpheresAddedAfterABuildAreListedWithoutARebuild) {
  const double r = 1e-4;
  VerletList list(1.0 * r);
  Spheres s = touching_row(4, r);
  list.rebuild(s, {}, {0.05 * r, 0.05 * r, 0.05 * r, 0.05 * r});
  ASSERT_EQ(list.pair_count(), 3u);
  list.state(list.begin(2)) = loaded(1e-7);  // (2,3)
  s.pos[0].x() += 0.04 * r;
  s.pos.emplace_back(s.pos[2] + Vec3(0, 2.3 * r, 0));
  s.offset.push_back(Vec3::Zero());
  s.radius.push_back(r);
  s.body.push_back(4);
  s.material.push_back(0);
  EXPECT_TRUE(list.needs_rebuild(s));  // a sphere unknown to the list
  list.append(s, {0}, {0.3 * r});
  ASSERT_EQ(list.sphere_count(), 5u);
  ASSERT_EQ(list.pair_count(), 4u);
  ASSERT_EQ(list.end(2) - list.begin(2), 2u);
  EXPECT_EQ(list.partner(list.begin(2)), 3u);
  EXPECT_EQ(list.partner(list.begin(2) + 1), 4u);
  EXPECT_EQ(list.state(list.begin(2)).tangential_spring_m, loaded(1e-7).tangential_spring_m);
  EXPECT_FALSE(list.state(list.begin(2) + 1).active);
  EXPECT_FALSE(list.needs_rebuild(s));
  s.pos[0].x() += 0.02 * r;  // 0.06 r from where it was built
  EXPECT_TRUE(list.needs_rebuild(s));
  EXPECT_THROW(list.append(s, {0, 0}, {0.1 * r, 0.1 * r}), std::invalid_argument);
}

// The drift's test over a range of spheres: it sees a move in its range alone,
// leaves the spheres the list does not hold yet to the count, and ranges that
// cover every sphere answer as needs_rebuild does. Sphere 1 of four moves past
// its reach; sphere 4 is poured in after the build.
TEST(VerletList, TheTestOverRangesOfSpheresAgreesWithTheTestOverAll) {
  const double r = 1e-4;
  VerletList list(1.0 * r);
  Spheres s = touching_row(4, r);
  list.rebuild(s, {}, {0.05 * r, 0.05 * r, 0.05 * r, 0.05 * r});
  s.pos[1].x() += 0.06 * r;
  EXPECT_TRUE(list.moved_beyond_reach(s, 0, 2));
  EXPECT_TRUE(list.moved_beyond_reach(s, 1, 2));
  EXPECT_FALSE(list.moved_beyond_reach(s, 2, 4));
  EXPECT_FALSE(list.moved_beyond_reach(s, 0, 1));
  EXPECT_FALSE(list.moved_beyond_reach(s, 1, 1));
  EXPECT_TRUE(list.needs_rebuild_given_moves(s, list.moved_beyond_reach(s, 0, 1) || list.moved_beyond_reach(s, 1, 4)));
  EXPECT_TRUE(list.needs_rebuild(s));
  s.pos[1].x() -= 0.06 * r;
  EXPECT_FALSE(list.needs_rebuild_given_moves(s, list.moved_beyond_reach(s, 0, 4)));
  EXPECT_FALSE(list.needs_rebuild(s));
  s.pos.emplace_back(s.pos[3] + Vec3(0, 5.0 * r, 0));
  s.offset.push_back(Vec3::Zero());
  s.radius.push_back(r);
  s.body.push_back(4);
  s.material.push_back(0);
  EXPECT_FALSE(list.moved_beyond_reach(s, 0, 5));  // sphere 4 is not listed: no move of it
  EXPECT_FALSE(list.moved_beyond_reach(s, 4, 5));
  EXPECT_TRUE(list.needs_rebuild_given_moves(s, false));  // but the count calls for a build
  EXPECT_TRUE(list.needs_rebuild(s));
  list.append(s, {0}, {0.05 * r});
  s.pos[4].x() += 0.04 * r;
  EXPECT_FALSE(list.needs_rebuild_given_moves(s, list.moved_beyond_reach(s, 0, 5)));
  EXPECT_FALSE(list.needs_rebuild(s));
  s.pos[4].x() += 0.02 * r;  // 0.06 r from where it was appended
  EXPECT_FALSE(list.moved_beyond_reach(s, 0, 4));
  EXPECT_TRUE(list.moved_beyond_reach(s, 3, 5));
  EXPECT_TRUE(list.needs_rebuild_given_moves(s, list.moved_beyond_reach(s, 0, 3) || list.moved_beyond_reach(s, 3, 5)));
  EXPECT_TRUE(list.needs_rebuild(s));
}

// The fixed flags follow their spheres through a renumbering: reversed, the old
// sphere 2 (free) becomes 0 and the fixed ones 1 and 2; after a removal the list
// still saves and loads (its flags and built positions the same length).
TEST(VerletList, FixedFlagsFollowTheirSpheresThroughARemap) {
  const double r = 1e-4;
  VerletList list(0.1 * r);
  Spheres s = touching_row(3, r);
  list.rebuild(s, {1, 1, 0});
  list.remap({2, 1, 0}, 3);
  std::swap(s.pos[0], s.pos[2]);
  s.pos[0].x() += 0.04 * r;  // the free sphere, now first
  EXPECT_FALSE(list.needs_rebuild(s));
  s.pos[2].x() += 1e-6 * r;  // a fixed one, now last
  EXPECT_TRUE(list.needs_rebuild(s));
  list.remap({0, UINT32_MAX, 1}, 2);
  StateWriter out;
  list.save_state(out);
  VerletList loaded_list;
  StateReader in(out.bytes());
  EXPECT_NO_THROW(loaded_list.load_state(in));
  EXPECT_EQ(loaded_list.pair_count(), list.pair_count());
}

// A pour's cloud: a dense heap at the bottom (most of the pairs, in few rows of
// cells) and grains scattered above, each with its own reach. The cells are
// searched on one, two and three threads; each thread finds its pairs apart and
// assemble_rows orders them, so the three lists are the same pair for pair, and
// a history kept on one thread is kept on the others.
TEST(VerletList, ARebuildOnMoreThreadsListsTheSamePairsInTheSameOrder) {
  const double r = 1e-4;
  Spheres s;
  std::vector<double> reach;
  uint32_t seed = 12345;
  auto uniform = [&seed]() {
    seed = seed * 1664525u + 1013904223u;
    return static_cast<double>(seed >> 8) / 16777216.0;
  };
  for (int k = 0; k < 3000; ++k) {
    const bool heap = k < 2000;
    const double side = heap ? 20.0 * r : 60.0 * r;
    s.pos.emplace_back(side * uniform(), side * uniform(), heap ? 12.0 * r * uniform() : 40.0 * r + 200.0 * r * uniform());
    s.offset.push_back(Vec3::Zero());
    s.radius.push_back(r * (0.8 + 0.4 * uniform()));
    s.body.push_back(static_cast<uint32_t>(k));
    s.material.push_back(0);
    reach.push_back(r * (0.01 + 0.04 * uniform()));
  }
  auto build = [&](int threads) {
    VerletList list(0.1 * r);
    list.rebuild(s, {}, reach, 1);
    list.state(0) = loaded(1e-7);  // a history, carried by the next build
    list.rebuild(s, {}, reach, threads);
    return list;
  };
  const VerletList one = build(1), two = build(2), three = build(3);
  ASSERT_GT(one.pair_count(), 10000u);
  for (const VerletList* other : {&two, &three}) {
    ASSERT_EQ(other->pair_count(), one.pair_count());
    ASSERT_EQ(other->sphere_count(), one.sphere_count());
    for (size_t i = 0; i <= one.sphere_count(); ++i) ASSERT_EQ(other->row_offsets()[i], one.row_offsets()[i]) << i;
    for (size_t k = 0; k < one.pair_count(); ++k) ASSERT_EQ(other->partners()[k], one.partners()[k]) << k;
    EXPECT_EQ(other->state(0).tangential_spring_m, loaded(1e-7).tangential_spring_m);
  }
}

// The cell search lists exactly the pairs a search of every pair finds under the
// rule (two bodies, not both fixed, closer than r_i + r_j + h_i + h_j): a heap
// of spheres of mixed radii and reaches, two-sphere clumps, fixed spheres and a
// few far outliers (which coarsen the cells), on one and on two threads.
TEST(VerletList, ARebuildListsThePairsASearchOfEveryPairFinds) {
  const double r = 1e-4, skin = 0.6 * r;
  Spheres s;
  std::vector<double> reach;
  std::vector<uint8_t> fixed;
  uint32_t seed = 777;
  auto uniform = [&seed]() {
    seed = seed * 1664525u + 1013904223u;
    return static_cast<double>(seed >> 8) / 16777216.0;
  };
  uint32_t body = 0;
  for (int k = 0; k < 2500; ++k) {
    const bool outlier = k % 500 == 499;
    const double side = outlier ? 400.0 * r : 24.0 * r;
    s.pos.emplace_back(side * uniform(), side * uniform(), side * uniform());
    s.offset.push_back(Vec3::Zero());
    s.radius.push_back(r * (0.5 + uniform()));
    // Every tenth sphere shares the body of the one before (a clump's pair).
    if (k % 10 != 9) ++body;
    s.body.push_back(body);
    s.material.push_back(0);
    reach.push_back(0.5 * skin * uniform());
    fixed.push_back(k % 7 == 0);
  }
  std::vector<std::pair<uint32_t, uint32_t>> expected;
  for (uint32_t i = 0; i < s.size(); ++i) {
    for (uint32_t j = i + 1; j < s.size(); ++j) {
      if (s.body[i] == s.body[j] || (fixed[i] && fixed[j])) continue;
      const double cut = s.radius[i] + s.radius[j] + (fixed[i] ? 0.0 : reach[i]) + (fixed[j] ? 0.0 : reach[j]);
      if ((s.pos[j] - s.pos[i]).squaredNorm() < cut * cut) expected.emplace_back(i, j);
    }
  }
  ASSERT_GT(expected.size(), 5000u);
  for (int threads : {1, 2}) {
    VerletList list(skin);
    list.rebuild(s, fixed, reach, threads);
    std::vector<std::pair<uint32_t, uint32_t>> listed;
    for (uint32_t i = 0; i < list.sphere_count(); ++i) {
      for (uint32_t k = list.begin(i); k < list.end(i); ++k) listed.emplace_back(i, list.partner(k));
    }
    EXPECT_EQ(listed, expected) << threads << " threads";
  }
}
