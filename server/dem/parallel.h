#pragma once
/// The team of threads that every parallel pass of a step runs on. It stays
/// between regions, its threads polling for the next one and then blocking, as
/// libgomp's do; a region costs two cache-line handoffs where libgomp's fork and
/// join took 3-4 µs a region on the 2-core machine, more than the drift that a
/// region of `quick` held (BM_TeamRegionAndBarrier, BM_OpenMpForkAndBarrier;
/// docs/performance.md, thirty-eighth round). On one thread a region is a plain call: no team, and a
/// barrier inside it returns at once, as an orphaned `omp barrier` does.
#include <atomic>
#include <cstddef>
#include <cstdint>
#include <thread>
#include <vector>

namespace snowpile::dem {

/// A calling thread's team: the caller is thread 0 of each region, and the
/// team's own threads, started when a region first asks for them, are 1, 2, ...
/// Each thread that opens regions has a team of its own (the daemon's job
/// workers each run their own pours), as each has its own OpenMP pool.
class ThreadTeam {
 public:
  static ThreadTeam& of_this_thread();
  /// The team whose region the calling thread is in, null outside any.
  static ThreadTeam* region_team();
  ~ThreadTeam();
  ThreadTeam(const ThreadTeam&) = delete;
  ThreadTeam& operator=(const ThreadTeam&) = delete;

  /// body(t) for t = 0 .. threads - 1, t = 0 on the caller; returns when all have.
  template <class Body>
  void run(int threads, const Body& body) {
    run_erased(threads, [](const void* context, int t) { (*static_cast<const Body*>(context))(t); }, &body);
  }
  /// Inside a region: waits until each of its threads has come here.
  void barrier();

 private:
  using Body = void (*)(const void* context, int t);
  ThreadTeam();
  // noexcept: an exception out of a region ends the program, as out of an
  // OpenMP region (the other threads would still be running the body).
  void run_erased(int threads, Body body, const void* context) noexcept;
  void work(int t, uint32_t last_region) noexcept;
  void release(std::atomic<uint32_t>& word, uint32_t value);
  void wait_while(const std::atomic<uint32_t>& word, uint32_t value);

  std::vector<std::thread> workers_;
  uint32_t pause_polls_ = 0;  // polls a wait makes with a pause between (WaitPolicy)
  uint32_t yield_polls_ = 0;  // then with the core yielded between
  int threads_ = 1;
  Body body_ = nullptr;
  const void* context_ = nullptr;
  bool stopping_ = false;
  // Each word its own cache line: a thread polling one must not lose it to
  // stores into another.
  alignas(64) std::atomic<uint32_t> generation_{0};  // one more for each region
  alignas(64) std::atomic<uint32_t> done_{0};        // workers through this region
  alignas(64) std::atomic<uint32_t> arrived_{0};     // threads at the barrier
  alignas(64) std::atomic<uint32_t> barrier_round_{0};
  alignas(64) std::atomic<uint32_t> sleepers_{0};    // threads blocked, not polling
};

/// ThreadTeam::barrier of the calling thread's region; returns at once outside one.
void team_barrier();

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
  ThreadTeam::of_this_thread().run(threads, [&block, bounds, threads](int t) __attribute__((flatten)) {
    const Block local = block;
    for (int part = 0; part < 2; ++part) {
      const IndexRange r = thread_range(bounds, threads, t, part);
      local(r.begin, r.end);
    }
  });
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
  ThreadTeam::of_this_thread().run(threads, team_body);
}

}  // namespace snowpile::dem
