#pragma once
/// OpenMP regions that cost nothing on one thread. libgomp gives a one-thread
/// region (num_threads(1), or an if clause that is false) a team of its own, and
/// every barrier of that team ends in a futex system call, waking nobody. A step
/// passed nine such barriers in six regions: on the one-thread small pile that was
/// 20% of the run in libgomp and the kernel (docs/performance.md, sixth profile
/// round). So on one thread these run the work as plain calls. Worksharing and
/// barriers inside `team_body` are orphaned constructs: outside a region they run
/// on the calling thread alone and their barriers return at once.
#include <omp.h>

#include <cstddef>

namespace snowpile::dem {

/// One of the two index ranges a thread takes from bounds of 2 threads + 1
/// entries (VerletList::split_rows): [bounds[t], bounds[t + 1]) from the front,
/// [bounds[2 threads - 1 - t], bounds[2 threads - t]) from the back.
struct IndexRange {
  size_t begin;
  size_t end;
};
inline IndexRange thread_range(const size_t* bounds, int threads, int t, int part) {
  return part == 0 ? IndexRange{bounds[t], bounds[t + 1]}
                   : IndexRange{bounds[2 * threads - 1 - t], bounds[2 * threads - t]};
}

/// block(begin, end) for each of thread t's two ranges, on thread t of
/// `threads` (on one thread a single call for all of them): a per-body pass
/// that takes on each thread the bodies that thread's contacts touch, so that
/// each thread reads what it wrote.
/// Flattened: with two call sites gcc kept the pass out of line, a call per
/// index that reloaded every array's address. Each thread calls a copy of
/// `block` of its own: the caller's closure lives where a store through the
/// arrays it captures might reach, so gcc reloaded the captured addresses and
/// the time step after every store; a local copy whose address never escapes
/// it may keep in registers (3% of the small pile, docs/performance.md, ninth
/// profile round).
template <class Block>
[[gnu::flatten]] void parallel_blocks(const size_t* bounds, int threads, const Block& block) {
  if (threads <= 1) {
    const Block local = block;
    local(bounds[0], bounds[2]);
    return;
  }
#pragma omp parallel num_threads(threads)
  {
    const Block local = block;
    const int t = omp_get_thread_num();
    for (int part = 0; part < 2; ++part) {
      const IndexRange r = thread_range(bounds, threads, t, part);
      local(r.begin, r.end);
    }
  }
}

/// body(i) for every i of the ranges, as parallel_blocks (which copies `body`
/// with the closure that holds it).
template <class Body>
[[gnu::flatten]] void parallel_ranges(const size_t* bounds, int threads, const Body& body) {
  parallel_blocks(bounds, threads, [body](size_t begin, size_t end) {
    for (size_t i = begin; i < end; ++i) body(i);
  });
}

/// team_body(thread_index) on each of `threads` threads of one region.
template <class TeamBody>
void parallel_team(int threads, const TeamBody& team_body) {
  if (threads <= 1) {
    team_body(0);
    return;
  }
#pragma omp parallel num_threads(threads)
  team_body(omp_get_thread_num());
}

}  // namespace snowpile::dem
