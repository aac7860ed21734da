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

/// body(i) for every i in [0, n), statically split over `threads` threads.
/// Flattened: with two call sites gcc kept `body` out of line, a call per index
/// that reloaded every array's address.
template <class Body>
[[gnu::flatten]] void parallel_for(size_t n, int threads, const Body& body) {
  if (threads <= 1) {
    for (size_t i = 0; i < n; ++i) body(i);
    return;
  }
#pragma omp parallel for schedule(static) num_threads(threads)
  for (size_t i = 0; i < n; ++i) body(i);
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
