#include "server/dem/parallel.h"

#include <sched.h>
#include <strings.h>

#include <algorithm>
#include <cstdlib>
#include <exception>
#include <memory>

#if defined(__x86_64__) || defined(__i386__)
#include <immintrin.h>
#endif

namespace snowpile::dem {

namespace {

thread_local ThreadTeam* tls_region_team = nullptr;

void cpu_relax() {
#if defined(__x86_64__) || defined(__i386__)
  _mm_pause();
#endif
}

// How a waiting thread waits, as libgomp reads OMP_WAIT_POLICY: PASSIVE blocks at
// once (the tests set it: two teams on two cores must not spin against each
// other), ACTIVE polls for as long as it waits, and unset polls about 18 us (a
// pause is 18 ns here), long enough for the waits inside a step, then yields its
// core between polls for about a quarter of a millisecond, then blocks. Without
// the yields two pours of two threads each in two processes on 2 cores took 146 s
// where libgomp's took 55 s (docs/performance.md, thirty-eighth round): a polling
// thread kept the core from the thread it waited for. Where this process's teams
// hold more threads than there are cores (the daemon's job workers each pouring
// on two), the polls with a pause are 50, as libgomp throttles its own.
struct WaitPolicy {
  uint32_t pause_polls;
  uint32_t yield_polls;
};
WaitPolicy wait_policy_from_environment() {
  const char* policy = std::getenv("OMP_WAIT_POLICY");
  if (policy && strcasecmp(policy, "PASSIVE") == 0) return {0, 0};
  if (policy && strcasecmp(policy, "ACTIVE") == 0) return {UINT32_MAX, 0};
  return {1000, 200};
}
constexpr uint32_t kThrottledPausePolls = 50;

// Threads of the process's teams that are awake, that is, running or polling:
// each worker but while it blocks, and each caller while it is in a region but
// while it blocks there. Blocked threads take no core, so an idle job worker's
// team does not throttle the one that pours.
std::atomic<int> process_awake_team_threads{0};
const int process_cores = static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));

}  // namespace

ThreadTeam& ThreadTeam::of_this_thread() {
  thread_local std::unique_ptr<ThreadTeam> team(new ThreadTeam());
  return *team;
}

ThreadTeam* ThreadTeam::region_team() { return tls_region_team; }

ThreadTeam::ThreadTeam() {
  const WaitPolicy policy = wait_policy_from_environment();
  pause_polls_ = policy.pause_polls;
  yield_polls_ = policy.yield_polls;
}

ThreadTeam::~ThreadTeam() {
  if (workers_.empty()) return;
  stopping_ = true;
  release(generation_, generation_.load(std::memory_order_relaxed) + 1);
  for (auto& w : workers_) w.join();
  process_awake_team_threads.fetch_sub(static_cast<int>(workers_.size()), std::memory_order_relaxed);
}

void ThreadTeam::release(std::atomic<uint32_t>& word, uint32_t value) {
  word.store(value, std::memory_order_seq_cst);
  if (sleepers_.load(std::memory_order_seq_cst) > 0) word.notify_all();
}

void ThreadTeam::wait_while(const std::atomic<uint32_t>& word, uint32_t value) {
  // The awake count is read only once a wait outlasts the throttled polls: most
  // waits inside a step end sooner, and then its cache line stays the callers'.
  uint32_t poll = 0;
  for (const uint32_t first_polls = std::min(pause_polls_, kThrottledPausePolls); poll < first_polls; ++poll) {
    if (word.load(std::memory_order_acquire) != value) return;
    cpu_relax();
  }
  if (process_awake_team_threads.load(std::memory_order_relaxed) <= process_cores) {
    for (; poll < pause_polls_; ++poll) {
      if (word.load(std::memory_order_acquire) != value) return;
      cpu_relax();
    }
  }
  for (poll = 0; poll < yield_polls_; ++poll) {
    if (word.load(std::memory_order_acquire) != value) return;
    sched_yield();
  }
  // Counted before the last look, so a release that comes after the look sees a
  // sleeper and wakes it (both sides seq_cst: one of them sees the other).
  sleepers_.fetch_add(1, std::memory_order_seq_cst);
  process_awake_team_threads.fetch_sub(1, std::memory_order_relaxed);
  while (word.load(std::memory_order_seq_cst) == value) word.wait(value, std::memory_order_seq_cst);
  process_awake_team_threads.fetch_add(1, std::memory_order_relaxed);
  sleepers_.fetch_sub(1, std::memory_order_relaxed);
}

void ThreadTeam::run_erased(int threads, Body body, const void* context) noexcept {
  if (tls_region_team != nullptr) std::terminate();  // no nested regions
  while (static_cast<int>(workers_.size()) < threads - 1) {
    process_awake_team_threads.fetch_add(1, std::memory_order_relaxed);
    // A thread joining a team that has run regions waits for the next one, not
    // for the first (ThreadSanitizer found it running a past region's body).
    const int t = static_cast<int>(workers_.size()) + 1;
    const uint32_t last_region = generation_.load(std::memory_order_relaxed);
    workers_.emplace_back([this, t, last_region] { work(t, last_region); });
  }
  // Written before the release and left alone until every worker has checked in
  // again, so no worker reads them while they change.
  threads_ = threads;
  body_ = body;
  context_ = context;
  done_.store(0, std::memory_order_relaxed);
  process_awake_team_threads.fetch_add(1, std::memory_order_relaxed);
  release(generation_, generation_.load(std::memory_order_relaxed) + 1);
  tls_region_team = this;
  body(context, 0);
  tls_region_team = nullptr;
  const auto workers = static_cast<uint32_t>(workers_.size());
  for (uint32_t seen; (seen = done_.load(std::memory_order_acquire)) != workers;) wait_while(done_, seen);
  process_awake_team_threads.fetch_sub(1, std::memory_order_relaxed);
}

void ThreadTeam::work(int t, uint32_t last_region) noexcept {
  tls_region_team = this;
  uint32_t seen = last_region;
  for (;;) {
    wait_while(generation_, seen);
    seen = generation_.load(std::memory_order_acquire);
    if (stopping_) return;
    // Every worker checks in, those a smaller region leaves out too: none can
    // fall a region behind.
    if (t < threads_) body_(context_, t);
    done_.fetch_add(1, std::memory_order_seq_cst);
    if (sleepers_.load(std::memory_order_seq_cst) > 0) done_.notify_all();
  }
}

void ThreadTeam::barrier() {
  const uint32_t round = barrier_round_.load(std::memory_order_acquire);
  if (arrived_.fetch_add(1, std::memory_order_acq_rel) + 1 == static_cast<uint32_t>(threads_)) {
    arrived_.store(0, std::memory_order_relaxed);
    release(barrier_round_, round + 1);
    return;
  }
  wait_while(barrier_round_, round);
}

void team_barrier() {
  if (ThreadTeam* team = ThreadTeam::region_team()) team->barrier();
}

}  // namespace snowpile::dem
