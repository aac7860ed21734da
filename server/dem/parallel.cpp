#include "server/dem/parallel.h"

#include <cstdlib>
#include <strings.h>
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

// How long a waiting thread spins before it blocks, as libgomp reads
// OMP_WAIT_POLICY: PASSIVE blocks at once (the tests set it: two teams on two
// cores must not spin against each other), ACTIVE spins for as long as it waits,
// and unset spins about a millisecond (libgomp: GOMP_SPINCOUNT, 300,000 polls).
uint32_t spin_limit_from_environment() {
  const char* policy = std::getenv("OMP_WAIT_POLICY");
  if (policy && strcasecmp(policy, "PASSIVE") == 0) return 0;
  if (policy && strcasecmp(policy, "ACTIVE") == 0) return UINT32_MAX;
  return 30000;
}

}  // namespace

ThreadTeam& ThreadTeam::of_this_thread() {
  thread_local std::unique_ptr<ThreadTeam> team(new ThreadTeam());
  return *team;
}

ThreadTeam* ThreadTeam::region_team() { return tls_region_team; }

ThreadTeam::ThreadTeam() : spin_limit_(spin_limit_from_environment()) {}

ThreadTeam::~ThreadTeam() {
  if (workers_.empty()) return;
  stopping_ = true;
  release(generation_, generation_.load(std::memory_order_relaxed) + 1);
  for (auto& w : workers_) w.join();
}

void ThreadTeam::release(std::atomic<uint32_t>& word, uint32_t value) {
  word.store(value, std::memory_order_seq_cst);
  if (sleepers_.load(std::memory_order_seq_cst) > 0) word.notify_all();
}

void ThreadTeam::wait_while(const std::atomic<uint32_t>& word, uint32_t value) {
  for (uint32_t spin = 0; spin < spin_limit_; ++spin) {
    if (word.load(std::memory_order_acquire) != value) return;
    cpu_relax();
  }
  // Counted before the last look, so a release that comes after the look sees a
  // sleeper and wakes it (both sides seq_cst: one of them sees the other).
  sleepers_.fetch_add(1, std::memory_order_seq_cst);
  while (word.load(std::memory_order_seq_cst) == value) word.wait(value, std::memory_order_seq_cst);
  sleepers_.fetch_sub(1, std::memory_order_relaxed);
}

void ThreadTeam::run_erased(int threads, Body body, const void* context) noexcept {
  if (tls_region_team != nullptr) std::terminate();  // no nested regions
  while (static_cast<int>(workers_.size()) < threads - 1) {
    const int t = static_cast<int>(workers_.size()) + 1;
    workers_.emplace_back([this, t] { work(t); });
  }
  // Written before the release and left alone until every worker has checked in
  // again, so no worker reads them while they change.
  threads_ = threads;
  body_ = body;
  context_ = context;
  done_.store(0, std::memory_order_relaxed);
  release(generation_, generation_.load(std::memory_order_relaxed) + 1);
  tls_region_team = this;
  body(context, 0);
  tls_region_team = nullptr;
  const auto workers = static_cast<uint32_t>(workers_.size());
  for (uint32_t seen; (seen = done_.load(std::memory_order_acquire)) != workers;) wait_while(done_, seen);
}

void ThreadTeam::work(int t) noexcept {
  tls_region_team = this;
  uint32_t seen = 0;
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
