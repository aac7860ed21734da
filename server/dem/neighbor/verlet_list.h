#pragma once
/// Neighbor search: a linked-cell grid builds a Verlet list of sphere pairs within
/// r_i + r_j + h_i + h_j, h being each sphere's reach (half the skin unless the
/// build is told otherwise); the list is rebuilt once any sphere has moved more
/// than its reach. A pair left out was h_i + h_j or more apart, so it cannot touch
/// before one of them has. Contact history lives in the list and is carried across
/// rebuilds.
#include <cstdint>
#include <utility>
#include <vector>

#include "server/dem/contact/histories.h"
#include "server/dem/contact/pair_model.h"
#include "server/dem/io/checkpoint.h"
#include "server/dem/particles.h"

namespace snowpile::dem {

class VerletList {
 public:
  explicit VerletList(double skin_m = 0.0) : skin_m_(skin_m) {}

  void set_skin(double skin_m) { skin_m_ = skin_m; }
  double skin_m() const { return skin_m_; }

  /// True when some sphere moved more than its reach since the last build, a
  /// sphere built as fixed moved at all, or the sphere count changed.
  bool needs_rebuild(const Spheres& spheres) const;

  /// needs_rebuild's test of the moves over spheres [begin, end) alone, those of
  /// them listed at the last build or append: for the pass that has just moved
  /// them, on its own thread (Simulation::step's drift), so that the test needs
  /// no pass and no thread region of its own.
  bool moved_beyond_reach(const Spheres& spheres, size_t begin, size_t end) const;
  /// needs_rebuild with the moves of every listed sphere already tested
  /// (`some_moved`: moved_beyond_reach over ranges that cover them all).
  bool needs_rebuild_given_moves(const Spheres& spheres, bool some_moved) const {
    return some_moved || built_pos_.size() != spheres.size();
  }

  /// Rebuilds the pair list in O(N) with a cell grid; pairs inside one body are
  /// left out, and so are pairs of two spheres marked `fixed` (empty: none), which
  /// are at rest and so cannot meet while they stay so (a fixed sphere's reach is
  /// 0: any move calls for a rebuild). `reach_m` gives each sphere its own reach,
  /// in (0, skin/2] (empty: skin/2 for all), so that grains at rest in a pile need
  /// not list every grain within the skin that falling ones need. History of pairs
  /// that stay neighbors is kept. The cells are searched on `threads` threads;
  /// the list does not depend on how many.
  void rebuild(const Spheres& spheres, const std::vector<uint8_t>& fixed = {},
               const std::vector<double>& reach_m = {}, int threads = 1);

  /// Lists the spheres added since the last build or append (the last
  /// `spheres.size() - sphere_count()`, `fixed` and `reach_m` holding theirs alone)
  /// without rebuilding: each new sphere is checked against every sphere, the old
  /// ones at their built positions, so that a grain poured in costs O(N) and not a
  /// rebuild. Pairs of old spheres, and every built position, stay as they were.
  void append(const Spheres& spheres, const std::vector<uint8_t>& fixed, const std::vector<double>& reach_m);

  /// Renumbers spheres (removed ones, or a new order): `new_index[old]` is the new
  /// index or UINT32_MAX for a removed sphere. History of kept pairs is kept, seen
  /// from the pair's new first sphere.
  void remap(const std::vector<uint32_t>& new_index, size_t new_count);

  size_t sphere_count() const { return offsets_.empty() ? 0 : offsets_.size() - 1; }
  size_t pair_count() const { return partners_.size(); }
  uint32_t begin(size_t i) const { return offsets_[i]; }
  uint32_t end(size_t i) const { return offsets_[i + 1]; }
  uint32_t partner(size_t k) const { return partners_[k]; }
  contact::ContactState& state(size_t k) { return histories_.states[k]; }
  const contact::ContactState& state(size_t k) const { return histories_.states[k]; }
  Vec3& rolling_moment(size_t k) { return histories_.rolling_moments_n_m[k]; }
  const Vec3& rolling_moment(size_t k) const { return histories_.rolling_moments_n_m[k]; }
  /// The rows (begin, end), partners and holds flags as arrays, valid until the
  /// next build, append or remap, for a loop that keeps their addresses in
  /// registers. holds()[k]: whether pair k held a contact (touching, or
  /// JKR-attached apart) at the last force pass, state(k).active kept one byte a
  /// pair so that the force loop can pass over the pairs that are apart without
  /// loading their 64-byte history. Only the force loop makes a contact active,
  /// and it notes it here.
  const uint32_t* row_offsets() const { return offsets_.data(); }
  const uint32_t* partners() const { return partners_.data(); }
  const uint8_t* holds() const { return holds_.data(); }
  void note_contact(size_t k, bool holds) { holds_[k] = holds; }
  /// Splits the rows among `parts` threads so that each takes an equal share of
  /// the rows and, as near as whole rows allow, of the pairs: thread t takes the
  /// rows of thread_range(bounds, parts, t, 0) and (..., 1) (dem/parallel.h), one
  /// block from the front and one from the back of what the threads before it left. One block
  /// each could balance only one of the two: the contacts cost by pairs, the
  /// per-body passes by rows, and a thread's per-body passes should take the
  /// bodies its contacts touch (docs/performance.md, thirteenth round).
  void split_rows(int parts, std::vector<size_t>& bounds) const;
  uint64_t builds() const { return builds_; }
  /// Counts every change of the rows (a build, an append, a renumbering, a load):
  /// what was derived from them is current while this is.
  uint64_t revision() const { return revision_; }

  void save_state(StateWriter& out) const;
  void load_state(StateReader& in);

 private:
  void note_contacts_from_states();
  /// The list from found_pairs_ (each pair once, smaller index first, in any
  /// order) for n spheres, the history of pairs already listed carried over.
  void assemble_rows(size_t n);
  double skin_m_;
  std::vector<uint32_t> offsets_;   // CSR over sphere i: pairs (i, j > i)
  std::vector<uint32_t> partners_;
  contact::ContactHistories histories_;
  std::vector<uint8_t> holds_;  // histories_.states[k].active, one byte a pair
  std::vector<Vec3> built_pos_;
  std::vector<double> built_reach_;  // each sphere's reach at the last build (0: fixed)
  uint64_t builds_ = 0;
  uint64_t revision_ = 0;
  // Scratch reused between builds.
  std::vector<uint32_t> cell_start_, cell_of_, sorted_;
  struct CellSphere {
    double x, y, z, radius_m, reach_m;
  };
  std::vector<CellSphere> cell_spheres_;  // rebuild: sorted_'s spheres, in its order
  std::vector<uint32_t> new_offsets_, new_partners_;
  contact::ContactHistories new_histories_;
  std::vector<std::pair<uint32_t, uint32_t>> found_pairs_;
  std::vector<std::vector<std::pair<uint32_t, uint32_t>>> thread_found_pairs_;  // rebuild: threads after the first
  std::vector<uint8_t> swapped_;  // remap: pairs whose first index becomes the second
};

}  // namespace snowpile::dem
