#pragma once
/// Jobs, sweeps, results, progress and per-job log lines in one SQLite file, with a
/// versioned schema (DESIGN.md, "The service"). Specs and results are stored as
/// their protobuf JSON; the columns sweeps filter and plot on are copied out.
/// Safe to share between threads: one connection, one writer at a time.
#include <cstdint>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "server/store/database.h"

namespace snowpile::store {

enum class JobState { kQueued, kRunning, kSucceeded, kFailed, kCancelled };

const char* to_string(JobState state);
JobState job_state_from(const std::string& text);

struct JobRecord {
  int64_t id = 0;
  std::optional<int64_t> sweep_id;
  std::string kind;
  JobState state = JobState::kQueued;
  int64_t priority = 0;
  std::string spec_json;   // canonical
  std::string spec_hash;   // of the canonical spec
  std::string core_version;
  std::string axis_values_json;  // this job's values of its sweep's axes
  double created_at = 0.0, started_at = 0.0, finished_at = 0.0;  // unix seconds
  std::string error;
};

struct ResultRecord {
  std::string result_json;
  std::optional<double> angle_of_repose_deg, pile_mass_kg, bulk_density_kg_m3;
  double wall_time_s = 0.0;
};

struct ProgressRecord {
  double simulated_time_s = 0.0, fraction = 0.0, pile_mass_kg = 0.0, steps_per_s = 0.0;
  int64_t particles = 0;
  double updated_at = 0.0;
  int64_t frozen_particles = 0;
  int64_t steps = 0;  // of the job so far, those before a resume included
  double pile_height_m = 0.0;
};

struct JobFilter {
  std::optional<JobState> state;
  std::optional<int64_t> sweep_id;
  std::string kind;  // empty: any
  int64_t limit = 100;
  int64_t after_id = 0;  // paging: ids greater than this
};

class JobStore {
 public:
  static constexpr int kSchemaVersion = 5;

  /// Opens the store and brings its schema up to kSchemaVersion.
  explicit JobStore(const std::string& path);

  int schema_version();
  int64_t insert_sweep(const std::string& base_spec_json, const std::string& axes_json);
  std::optional<std::string> sweep_axes_json(int64_t sweep_id);
  int64_t insert_job(const JobRecord& job);
  std::optional<JobRecord> job(int64_t id);
  std::vector<JobRecord> jobs(const JobFilter& filter);
  /// Sets the state; stamps started_at / finished_at as the state implies.
  void set_state(int64_t id, JobState state, const std::string& error = "");
  void save_result(int64_t id, const ResultRecord& result);
  /// The end of a run in one transaction: its result (if any), its state and its
  /// log line. A crash leaves the job either running (and run again) or finished
  /// with its result, never finished-looking without one or run twice.
  void finish(int64_t id, JobState state, const std::string& error, const std::optional<ResultRecord>& result,
              const std::string& log_level, const std::string& log_message);
  std::optional<ResultRecord> result(int64_t id);
  void save_progress(int64_t id, const ProgressRecord& progress);
  std::optional<ProgressRecord> progress(int64_t id);
  /// The samples save_progress stored for the job, oldest first, thinned to at most
  /// max_samples: every k-th from the first, and the latest always. A run logs about
  /// one a second, so a whole thesis pour holds tens of thousands.
  std::vector<ProgressRecord> progress_history(int64_t id, int64_t max_samples = kHistorySamples);
  static constexpr int64_t kHistorySamples = 1000;
  void append_log(int64_t id, const std::string& level, const std::string& message);
  std::vector<std::string> log(int64_t id);
  /// A succeeded job with this canonical spec hash and core version, if any.
  std::optional<int64_t> find_succeeded(const std::string& spec_hash, const std::string& core_version);
  /// Jobs left RUNNING by a daemon that stopped: queued again, and their logs say so.
  std::vector<int64_t> requeue_interrupted();
  /// PRAGMA integrity_check == "ok".
  bool integrity_ok();

 private:
  void migrate();
  std::recursive_mutex mutex_;  // serializes the connection (transactions included)
  Database db_;
};

}  // namespace snowpile::store
