#include "server/dem/neighbor/verlet_list.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include "server/dem/parallel.h"

namespace snowpile::dem {

namespace {

// The one rule for listing a pair: spheres of two bodies, not both fixed (reach
// 0), closer than r_i + r_j + h_i + h_j. In two parts, so that the cell search
// can test the distance, which most candidates fail, before it looks up the
// bodies. The squared distance sums as Eigen's squaredNorm does, (x^2 + y^2) + z^2.
__attribute__((always_inline)) inline bool close_enough(double dx, double dy, double dz, double radius_i,
                                                        double radius_j, double reach_i, double reach_j) {
  const double cut = radius_i + radius_j + reach_i + reach_j;
  return dx * dx + dy * dy + dz * dz < cut * cut;
}
__attribute__((always_inline)) inline bool may_pair(uint32_t body_i, uint32_t body_j, double reach_i,
                                                    double reach_j) {
  return body_i != body_j && !(reach_i == 0.0 && reach_j == 0.0);
}
__attribute__((always_inline)) inline bool within_reach(const Spheres& spheres, const std::vector<double>& reach,
                                                        uint32_t i, uint32_t j, const Vec3& pos_i,
                                                        const Vec3& pos_j) {
  const Vec3 d = pos_j - pos_i;
  return may_pair(spheres.body[i], spheres.body[j], reach[i], reach[j]) &&
         close_enough(d.x(), d.y(), d.z(), spheres.radius[i], spheres.radius[j], reach[i], reach[j]);
}

// Whether some sphere of [begin, end) moved more than its reach from where it
// was built. A fixed sphere's reach is 0: its pairs with the other fixed ones
// are not listed, so any move of it counts. Over the positions as flat doubles
// and without an early exit, so that the loop vectorises (docs/performance.md,
// sixteenth round); the squared distance sums as Eigen's squaredNorm does,
// (x^2 + y^2) + z^2, so the same spheres count as moved.
bool any_moved_too_far(const double* pos, const double* built, const double* reach, size_t begin, size_t end) {
  int moved = 0;
#pragma omp simd reduction(| : moved)
  for (size_t i = begin; i < end; ++i) {
    const double dx = pos[3 * i] - built[3 * i];
    const double dy = pos[3 * i + 1] - built[3 * i + 1];
    const double dz = pos[3 * i + 2] - built[3 * i + 2];
    moved |= dx * dx + dy * dy + dz * dz > reach[i] * reach[i];
  }
  return moved != 0;
}

}  // namespace

bool VerletList::needs_rebuild(const Spheres& spheres) const {
  return needs_rebuild_given_moves(spheres, moved_beyond_reach(spheres, 0, spheres.size()));
}

bool VerletList::moved_beyond_reach(const Spheres& spheres, size_t begin, size_t end) const {
  end = std::min(end, built_pos_.size());
  if (begin >= end) return false;
  return any_moved_too_far(spheres.pos.data()->data(), built_pos_.data()->data(), built_reach_.data(), begin, end);
}

void VerletList::rebuild(const Spheres& spheres, const std::vector<uint8_t>& fixed,
                         const std::vector<double>& reach_m, int threads) {
  const size_t n = spheres.size();
  auto check_length = [n](size_t length, const char* what) {
    if (length != 0 && length != n) {
      throw std::invalid_argument("VerletList::rebuild: " + std::to_string(length) + " " + what + " for " +
                                  std::to_string(n) + " spheres");
    }
  };
  check_length(fixed.size(), "fixed flags");
  check_length(reach_m.size(), "reaches");
  ++builds_;
  new_offsets_.assign(n + 1, 0);
  new_partners_.clear();
  new_histories_.clear();
  built_pos_ = spheres.pos;
  // The reaches at this build, 0 for a fixed sphere. A reach above skin/2 would
  // outrun the cells.
  built_reach_.resize(n);
  for (size_t i = 0; i < n; ++i) {
    const double h = reach_m.empty() ? 0.5 * skin_m_ : std::min(reach_m[i], 0.5 * skin_m_);
    built_reach_[i] = !fixed.empty() && fixed[i] ? 0.0 : h;
  }
  if (n == 0) {
    offsets_.swap(new_offsets_);
    partners_.clear();
    histories_.clear();
    holds_.clear();
    return;
  }
  double r_max = 0.0;
  Vec3 lo = Vec3::Constant(1e300), hi = Vec3::Constant(-1e300);
  for (size_t i = 0; i < n; ++i) {
    r_max = std::max(r_max, spheres.radius[i]);
    lo = lo.cwiseMin(spheres.pos[i]);
    hi = hi.cwiseMax(spheres.pos[i]);
  }
  // Cells at least one cutoff wide; a sparse cloud gets coarser cells so the grid
  // stays O(N) in memory.
  double cell = 2.0 * r_max + skin_m_;
  const Vec3 extent = (hi - lo).cwiseMax(Vec3::Constant(cell));
  while ((extent / cell).prod() > 8.0 * static_cast<double>(n) + 64.0) cell *= 1.26;
  const int nx = static_cast<int>(extent.x() / cell) + 1;
  const int ny = static_cast<int>(extent.y() / cell) + 1;
  const int nz = static_cast<int>(extent.z() / cell) + 1;
  const size_t cells = static_cast<size_t>(nx) * ny * nz;
  auto cell_coord = [&](const Vec3& p, int& cx, int& cy, int& cz) {
    cx = std::min(nx - 1, static_cast<int>((p.x() - lo.x()) / cell));
    cy = std::min(ny - 1, static_cast<int>((p.y() - lo.y()) / cell));
    cz = std::min(nz - 1, static_cast<int>((p.z() - lo.z()) / cell));
  };
  // Counting sort of spheres by cell.
  cell_start_.assign(cells + 1, 0);
  cell_of_.resize(n);
  for (size_t i = 0; i < n; ++i) {
    int cx, cy, cz;
    cell_coord(spheres.pos[i], cx, cy, cz);
    cell_of_[i] = static_cast<uint32_t>((static_cast<size_t>(cz) * ny + cy) * nx + cx);
    ++cell_start_[cell_of_[i] + 1];
  }
  for (size_t c = 0; c < cells; ++c) cell_start_[c + 1] += cell_start_[c];
  sorted_.resize(n);
  {
    std::vector<uint32_t> fill(cell_start_.begin(), cell_start_.end() - 1);
    for (size_t i = 0; i < n; ++i) sorted_[fill[cell_of_[i]]++] = static_cast<uint32_t>(i);
  }
  // What the search reads, copied in cell order: each cell's spheres then lie
  // side by side, and a candidate is five consecutive doubles instead of loads
  // through sorted_ from four arrays (docs/performance.md, seventeenth round).
  cell_spheres_.resize(n);
  for (size_t k = 0; k < n; ++k) {
    const uint32_t i = sorted_[k];
    cell_spheres_[k] = {spheres.pos[i].x(), spheres.pos[i].y(), spheres.pos[i].z(), spheres.radius[i],
                        built_reach_[i]};
  }
  // Each unordered pair once: a sphere's later neighbours in its own cell and all
  // spheres of the 13 cells ahead of it (half of the 26 around); the full scan
  // looked at every pair twice and dropped one (docs/performance.md). Cells run
  // x fastest, so the 13 are five runs of consecutive spheres: the next cell in
  // x, and x - 1 to x + 1 in the rows (y + 1, z), (y - 1, z + 1), (y, z + 1) and
  // (y + 1, z + 1).
  static constexpr int kAheadRows[4][2] = {{1, 0}, {-1, 1}, {0, 1}, {1, 1}};
  // Rows of cells go to the threads as they come free: a pour's pairs crowd into
  // the rows of its pile. Each thread keeps its pairs apart and assemble_rows
  // orders them, so the list is the same on any number of threads. On one thread,
  // the rebuilds took 8.5% of the thesis scene's time at E/1000 on two threads,
  // two thirds of it in this function (docs/performance.md, thirteenth round).
  thread_found_pairs_.resize(threads > 1 ? threads - 1 : 0);
  constexpr int kRowsATake = 4;
  std::atomic<int> next_row{0};
  parallel_team(threads, [&](int tid) {
    auto& found = tid == 0 ? found_pairs_ : thread_found_pairs_[tid - 1];
    found.clear();
    const CellSphere* const cs = cell_spheres_.data();
    auto search = [&](uint32_t si, uint32_t first, uint32_t last) __attribute__((always_inline)) {
      const CellSphere a = cs[si];
      for (uint32_t sj = first; sj < last; ++sj) {
        const CellSphere& b = cs[sj];
        if (!close_enough(b.x - a.x, b.y - a.y, b.z - a.z, a.radius_m, b.radius_m, a.reach_m, b.reach_m)) continue;
        const uint32_t i = sorted_[si], j = sorted_[sj];
        if (!may_pair(spheres.body[i], spheres.body[j], a.reach_m, b.reach_m)) continue;
        found.emplace_back(std::min(i, j), std::max(i, j));
      }
    };
    // Cell (cx, cy, cz)'s spheres against their later neighbours in it and the
    // five runs ahead, [first, last) each.
    auto search_cell = [&](int cx, int cy, int cz) __attribute__((always_inline)) {
      const size_t c = (static_cast<size_t>(cz) * ny + cy) * nx + cx;
      const uint32_t own_end = cell_start_[c + 1];
      if (cell_start_[c] == own_end) return;
      uint32_t runs[5][2];
      int run_count = 0;
      if (cx + 1 < nx) {
        runs[run_count][0] = cell_start_[c + 1];
        runs[run_count++][1] = cell_start_[c + 2];
      }
      const int x_lo = std::max(cx - 1, 0), x_hi = std::min(cx + 1, nx - 1);
      for (const auto& o : kAheadRows) {
        const int y = cy + o[0], z = cz + o[1];
        if (y < 0 || y >= ny || z >= nz) continue;
        const size_t row_start = (static_cast<size_t>(z) * ny + y) * nx;
        runs[run_count][0] = cell_start_[row_start + x_lo];
        runs[run_count++][1] = cell_start_[row_start + x_hi + 1];
      }
      for (uint32_t si = cell_start_[c]; si < own_end; ++si) {
        search(si, si + 1, own_end);
        for (int run = 0; run < run_count; ++run) search(si, runs[run][0], runs[run][1]);
      }
    };
    // kRowsATake rows (y, z) of cells a take, from a counter all threads share.
    for (int first = next_row.fetch_add(kRowsATake, std::memory_order_relaxed); first < nz * ny;
         first = next_row.fetch_add(kRowsATake, std::memory_order_relaxed)) {
      for (int row = first; row < std::min(first + kRowsATake, nz * ny); ++row) {
        const int cz = row / ny, cy = row % ny;
        for (int cx = 0; cx < nx; ++cx) search_cell(cx, cy, cz);
      }
    }
  });
  for (const auto& found : thread_found_pairs_) found_pairs_.insert(found_pairs_.end(), found.begin(), found.end());
  assemble_rows(n);
}

void VerletList::assemble_rows(size_t n) {
  new_offsets_.assign(n + 1, 0);
  // Rows by the smaller index, partners ascending, whatever order the pairs were
  // found in: the same list as before, so forces add up in the same order.
  for (const auto& pr : found_pairs_) ++new_offsets_[pr.first + 1];
  for (size_t i = 0; i < n; ++i) new_offsets_[i + 1] += new_offsets_[i];
  new_partners_.resize(found_pairs_.size());
  {
    std::vector<uint32_t> fill(new_offsets_.begin(), new_offsets_.end() - 1);
    for (const auto& pr : found_pairs_) new_partners_[fill[pr.first]++] = pr.second;
  }
  new_histories_.resize(new_partners_.size());
  for (size_t i = 0; i < n; ++i) {
    std::sort(new_partners_.begin() + new_offsets_[i], new_partners_.begin() + new_offsets_[i + 1]);
    // Merge with the old sorted partner list of i to carry history over.
    uint32_t k_old = (i + 1 < offsets_.size()) ? offsets_[i] : 0;
    const uint32_t k_old_end = (i + 1 < offsets_.size()) ? offsets_[i + 1] : 0;
    for (uint32_t k = new_offsets_[i]; k < new_offsets_[i + 1]; ++k) {
      const uint32_t j = new_partners_[k];
      while (k_old < k_old_end && partners_[k_old] < j) ++k_old;
      if (k_old < k_old_end && partners_[k_old] == j) {
        new_histories_.set(k, histories_, k_old);
      } else {
        new_histories_.set_empty(k);
      }
    }
  }
  offsets_.swap(new_offsets_);
  partners_.swap(new_partners_);
  histories_.swap(new_histories_);
  note_contacts_from_states();
}

void VerletList::append(const Spheres& spheres, const std::vector<uint8_t>& fixed,
                        const std::vector<double>& reach_m) {
  const size_t old_n = sphere_count(), n = spheres.size();
  if (n < old_n || fixed.size() != n - old_n || reach_m.size() != n - old_n) {
    throw std::invalid_argument("VerletList::append: " + std::to_string(n) + " spheres after " +
                                std::to_string(old_n) + ", with " + std::to_string(fixed.size()) + " fixed flags and " +
                                std::to_string(reach_m.size()) + " reaches for the new ones");
  }
  built_pos_.resize(n);
  built_reach_.resize(n);
  for (size_t j = old_n; j < n; ++j) {
    built_pos_[j] = spheres.pos[j];
    built_reach_[j] = fixed[j - old_n] ? 0.0 : std::min(reach_m[j - old_n], 0.5 * skin_m_);
  }
  // The old pairs as they are, then each new sphere against every sphere.
  found_pairs_.clear();
  for (size_t i = 0; i < old_n; ++i) {
    for (uint32_t k = offsets_[i]; k < offsets_[i + 1]; ++k) {
      found_pairs_.emplace_back(static_cast<uint32_t>(i), partners_[k]);
    }
  }
  for (uint32_t j = static_cast<uint32_t>(old_n); j < n; ++j) {
    for (uint32_t i = 0; i < j; ++i) {
      if (within_reach(spheres, built_reach_, i, j, built_pos_[i], built_pos_[j])) found_pairs_.emplace_back(i, j);
    }
  }
  assemble_rows(n);
}

void VerletList::split_rows(int parts, std::vector<size_t>& bounds) const {
  const size_t rows = sphere_count();
  bounds.assign(2 * parts + 1, rows);
  bounds[0] = 0;
  if (rows == 0) return;  // never built: no offsets to read
  // The rows not yet given are [head, tail). Thread t takes its share of them,
  // x from the front and the rest from the back, x the count whose pairs come
  // nearest its share of the pairs left. Pairs are not monotone in x (the back
  // block shrinks as the front one grows), so every x is tried: one pass over
  // the rows, rerun only when the list changes (Simulation::compute_forces).
  size_t head = 0, tail = rows;
  for (int t = 0; t + 1 < parts; ++t) {
    const size_t left = static_cast<size_t>(parts - t);
    const size_t row_share = (tail - head) / left;
    const double pair_share = static_cast<double>(offsets_[tail] - offsets_[head]) / static_cast<double>(left);
    size_t best_front = 0;
    double best_error = std::numeric_limits<double>::infinity();
    for (size_t front = 0; front <= row_share; ++front) {
      const size_t back = row_share - front;
      const double pairs = static_cast<double>(offsets_[head + front] - offsets_[head]) +
                           static_cast<double>(offsets_[tail] - offsets_[tail - back]);
      const double error = std::abs(pairs - pair_share);
      if (error < best_error) {
        best_error = error;
        best_front = front;
      }
    }
    head += best_front;
    tail -= row_share - best_front;
    bounds[t + 1] = head;
    bounds[2 * parts - 1 - t] = tail;
  }
  bounds[parts] = tail;
}

void VerletList::note_contacts_from_states() {
  ++revision_;  // every change of the rows ends here
  holds_.resize(histories_.size());
  for (size_t k = 0; k < histories_.size(); ++k) holds_[k] = histories_.states[k].active;
}

void VerletList::remap(const std::vector<uint32_t>& new_index, size_t new_count) {
  // Kept pairs go to the row of their smaller new index; a permutation (the
  // cell sort) can change which index is smaller, and then the history is
  // turned to the new first body, and the partners' order, so each row is
  // sorted again. Flat arrays: one pass to count, one to fill.
  const size_t rows = offsets_.empty() ? 0 : offsets_.size() - 1;
  new_offsets_.assign(new_count + 1, 0);
  auto for_each_kept = [&](auto&& visit) {
    for (size_t i = 0; i < rows; ++i) {
      const uint32_t ni = new_index[i];
      if (ni == UINT32_MAX) continue;
      for (uint32_t k = offsets_[i]; k < offsets_[i + 1]; ++k) {
        const uint32_t nj = new_index[partners_[k]];
        if (nj != UINT32_MAX) visit(std::min(ni, nj), std::max(ni, nj), k, nj < ni);
      }
    }
  };
  for_each_kept([&](uint32_t row, uint32_t, uint32_t, bool) { ++new_offsets_[row + 1]; });
  for (size_t i = 0; i < new_count; ++i) new_offsets_[i + 1] += new_offsets_[i];
  found_pairs_.resize(new_offsets_[new_count]);  // (new partner, old pair index)
  swapped_.assign(partners_.size(), 0);
  {
    std::vector<uint32_t> fill(new_offsets_.begin(), new_offsets_.end() - 1);
    for_each_kept([&](uint32_t row, uint32_t partner, uint32_t k, bool swapped) {
      found_pairs_[fill[row]++] = {partner, k};
      swapped_[k] = swapped;
    });
  }
  new_partners_.resize(found_pairs_.size());
  new_histories_.resize(found_pairs_.size());
  for (size_t i = 0; i < new_count; ++i) {
    std::sort(found_pairs_.begin() + new_offsets_[i], found_pairs_.begin() + new_offsets_[i + 1]);
    for (uint32_t k = new_offsets_[i]; k < new_offsets_[i + 1]; ++k) {
      new_partners_[k] = found_pairs_[k].first;
      const uint32_t old_k = found_pairs_[k].second;
      if (swapped_[old_k]) {
        new_histories_.set_seen_from_other_body(k, histories_, old_k);
      } else {
        new_histories_.set(k, histories_, old_k);
      }
    }
  }
  offsets_.swap(new_offsets_);
  partners_.swap(new_partners_);
  histories_.swap(new_histories_);
  note_contacts_from_states();
  std::vector<Vec3> pos(new_count, Vec3::Zero());
  std::vector<double> reach(new_count, 0.0);
  for (size_t i = 0; i < new_index.size() && i < built_pos_.size(); ++i) {
    if (new_index[i] == UINT32_MAX) continue;
    pos[new_index[i]] = built_pos_[i];
    reach[new_index[i]] = built_reach_[i];
  }
  built_pos_.swap(pos);
  built_reach_.swap(reach);
}

void VerletList::save_state(StateWriter& out) const {
  out(skin_m_, offsets_, partners_, histories_, built_pos_, built_reach_, builds_);
}

void VerletList::load_state(StateReader& in) {
  in(skin_m_, offsets_, partners_, histories_, built_pos_, built_reach_, builds_);
  if (built_reach_.size() != built_pos_.size()) {
    throw CheckpointError("checkpoint is corrupt: the neighbor list's reaches differ in length");
  }
  note_contacts_from_states();
}

}  // namespace snowpile::dem
