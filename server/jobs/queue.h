#pragma once
/// The job queue: canonical specs go into the store, worker threads run them with
/// the DEM core in submission order (higher priority first), progress reaches the
/// store at most once a second and every subscriber as it comes, cancel is checked
/// between steps (DESIGN.md, "The service").
#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <queue>
#include <string>
#include <thread>
#include <vector>

#include "server/dem/run_control.h"
#include "server/jobs/sweep.h"
#include "server/store/job_store.h"
#include "snowpile/v1/spec.pb.h"

namespace snowpile::jobs {

/// Hash of a canonical spec's JSON and the core version: a job's identity.
std::string spec_hash(const std::string& canonical_json, const std::string& core_version);

struct QueueOptions {
  int workers = 1;
  double progress_interval_s = 1.0;  // store writes of progress, at most this often
  std::string output_root;           // per-job particle files under output_root/<id>/ ("" for none)
  int threads_per_job = 0;           // > 0: overrides each spec's numerics.threads when it runs
  double checkpoint_interval_s = 60.0;  // wall seconds between checkpoints of a repose job (needs output_root)
};

struct SubmitOutcome {
  int64_t job_id = 0;
  bool from_store = false;  // an identical spec had already succeeded
};

/// What a subscriber hears: progress while running, then one final event.
struct JobEvent {
  int64_t job_id = 0;
  store::JobState state = store::JobState::kQueued;
  dem::Progress progress;
  bool final = false;
};

class JobQueue {
 public:
  JobQueue(store::JobStore& store, QueueOptions options);
  ~JobQueue();
  JobQueue(const JobQueue&) = delete;
  JobQueue& operator=(const JobQueue&) = delete;

  /// Validates and stores the spec (throws SpecError naming the field; nothing is
  /// stored then). An identical canonical spec that already succeeded is answered
  /// from the store unless `rerun`.
  SubmitOutcome submit(const v1::JobSpec& spec, int64_t priority = 0, bool rerun = false,
                       std::optional<int64_t> sweep_id = std::nullopt, const std::string& axis_values_json = "");

  struct SweepOutcome {
    int64_t sweep_id = 0;
    std::vector<int64_t> job_ids;
  };
  /// Expands and validates the whole sweep first (SpecError names the axis or
  /// field; nothing is stored then), then stores the sweep and all its jobs.
  /// Sweep jobs always run: a sweep is one experiment and keeps its own rows.
  SweepOutcome submit_sweep(const v1::JobSpec& base, const std::vector<Axis>& axes, bool zip, unsigned repeats,
                            int64_t priority = 0);

  /// Best effort: a queued job is cancelled at once, a running one between steps.
  /// False when the job is unknown or already finished.
  bool cancel(int64_t job_id);

  using Subscriber = std::function<void(const JobEvent&)>;
  /// Calls `subscriber` from worker threads for every event of the job; returns a
  /// token for unsubscribe. Subscribers must be quick and must not call back in.
  uint64_t subscribe(int64_t job_id, Subscriber subscriber);
  void unsubscribe(uint64_t token);

  /// Stops taking jobs, cancels running ones, joins the workers. Cancelled jobs
  /// go back to QUEUED so a restart runs them again.
  void shutdown();

  store::JobStore& store() { return store_; }
  /// Where job `id` writes its particle files; empty when the queue writes none.
  std::string output_dir(int64_t id) const;

 private:
  struct Entry {
    int64_t priority, id;
    bool operator<(const Entry& o) const { return priority != o.priority ? priority < o.priority : id > o.id; }
  };
  int64_t enqueue(const v1::JobSpec& canonical, int64_t priority, std::optional<int64_t> sweep_id,
                  const std::string& axis_values_json);
  void worker();
  void run_one(int64_t id);
  void publish(const JobEvent& event);

  store::JobStore& store_;
  QueueOptions options_;
  std::mutex mutex_;
  std::condition_variable wake_;
  std::priority_queue<Entry> pending_;
  std::map<int64_t, std::shared_ptr<std::atomic<bool>>> running_;
  std::map<uint64_t, std::pair<int64_t, Subscriber>> subscribers_;
  uint64_t next_token_ = 1;
  bool stopping_ = false;
  std::vector<std::thread> threads_;
};

}  // namespace snowpile::jobs
