#include "server/store/job_store.h"

#include <chrono>
#include <string>

namespace snowpile::store {

namespace {

double now_s() {
  return std::chrono::duration<double>(std::chrono::system_clock::now().time_since_epoch()).count();
}

// Schema migrations, in order; migration k takes the schema from version k to k+1.
const char* const kMigrations[] = {
    R"sql(
CREATE TABLE sweeps (
  id INTEGER PRIMARY KEY,
  created_at REAL NOT NULL,
  base_spec_json TEXT NOT NULL,
  axes_json TEXT NOT NULL
);
CREATE TABLE jobs (
  id INTEGER PRIMARY KEY,
  sweep_id INTEGER REFERENCES sweeps(id),
  kind TEXT NOT NULL,
  state TEXT NOT NULL,
  priority INTEGER NOT NULL DEFAULT 0,
  spec_json TEXT NOT NULL,
  spec_hash TEXT NOT NULL,
  core_version TEXT NOT NULL,
  axis_values_json TEXT NOT NULL DEFAULT '',
  created_at REAL NOT NULL,
  started_at REAL,
  finished_at REAL,
  error TEXT NOT NULL DEFAULT ''
);
CREATE INDEX jobs_by_state ON jobs(state, priority DESC, id);
CREATE INDEX jobs_by_sweep ON jobs(sweep_id);
CREATE INDEX jobs_by_hash ON jobs(spec_hash, core_version);
CREATE TABLE results (
  job_id INTEGER PRIMARY KEY REFERENCES jobs(id),
  result_json TEXT NOT NULL,
  angle_of_repose_deg REAL,
  pile_mass_kg REAL,
  bulk_density_kg_m3 REAL,
  wall_time_s REAL NOT NULL
);
CREATE TABLE progress (
  job_id INTEGER PRIMARY KEY REFERENCES jobs(id),
  simulated_time_s REAL, fraction REAL, particles INTEGER, pile_mass_kg REAL, steps_per_s REAL,
  updated_at REAL NOT NULL
);
CREATE TABLE job_log (
  id INTEGER PRIMARY KEY,
  job_id INTEGER NOT NULL REFERENCES jobs(id),
  at REAL NOT NULL,
  level TEXT NOT NULL,
  message TEXT NOT NULL
);
CREATE INDEX job_log_by_job ON job_log(job_id, id);
)sql",
    // v2: every progress sample, for the dashboard's pile mass against simulated time.
    R"sql(
CREATE TABLE progress_history (
  id INTEGER PRIMARY KEY,
  job_id INTEGER NOT NULL REFERENCES jobs(id),
  simulated_time_s REAL, fraction REAL, particles INTEGER, pile_mass_kg REAL, steps_per_s REAL,
  updated_at REAL NOT NULL
);
CREATE INDEX progress_history_by_job ON progress_history(job_id, id);
)sql",
    // v3: how many of the particles are frozen, so that a run shows whether freezing acts.
    R"sql(
ALTER TABLE progress ADD COLUMN frozen_particles INTEGER NOT NULL DEFAULT 0;
ALTER TABLE progress_history ADD COLUMN frozen_particles INTEGER NOT NULL DEFAULT 0;
)sql",
    // v4: the job's step count, so that a watched or listed job shows it as a local run does.
    R"sql(
ALTER TABLE progress ADD COLUMN steps INTEGER NOT NULL DEFAULT 0;
ALTER TABLE progress_history ADD COLUMN steps INTEGER NOT NULL DEFAULT 0;
)sql",
    // v5: the resting pile's height, so that a pour shows how near its hopper it stands.
    R"sql(
ALTER TABLE progress ADD COLUMN pile_height_m REAL NOT NULL DEFAULT 0;
ALTER TABLE progress_history ADD COLUMN pile_height_m REAL NOT NULL DEFAULT 0;
)sql",
};

void bind_optional(Statement& s, int index, const std::optional<double>& v) {
  if (v) s.bind(index, *v);
  else s.bind_null(index);
}

std::optional<double> column_optional(const Statement& s, int index) {
  if (s.column_is_null(index)) return std::nullopt;
  return s.column_double(index);
}

constexpr const char* kJobColumns =
    "id, sweep_id, kind, state, priority, spec_json, spec_hash, core_version, axis_values_json, created_at, "
    "started_at, finished_at, error";

JobRecord read_job(const Statement& s) {
  JobRecord j;
  j.id = s.column_int(0);
  if (!s.column_is_null(1)) j.sweep_id = s.column_int(1);
  j.kind = s.column_text(2);
  j.state = job_state_from(s.column_text(3));
  j.priority = s.column_int(4);
  j.spec_json = s.column_text(5);
  j.spec_hash = s.column_text(6);
  j.core_version = s.column_text(7);
  j.axis_values_json = s.column_text(8);
  j.created_at = s.column_double(9);
  j.started_at = s.column_double(10);
  j.finished_at = s.column_double(11);
  j.error = s.column_text(12);
  return j;
}

// The columns of `progress` and `progress_history` in the order read_progress
// reads them and save_progress binds them (from ?2).
const std::string kProgressColumns =
    "simulated_time_s, fraction, particles, pile_mass_kg, steps_per_s, updated_at, frozen_particles, steps, "
    "pile_height_m";

ProgressRecord read_progress(const Statement& s) {
  ProgressRecord p;
  p.simulated_time_s = s.column_double(0);
  p.fraction = s.column_double(1);
  p.particles = s.column_int(2);
  p.pile_mass_kg = s.column_double(3);
  p.steps_per_s = s.column_double(4);
  p.updated_at = s.column_double(5);
  p.frozen_particles = s.column_int(6);
  p.steps = s.column_int(7);
  p.pile_height_m = s.column_double(8);
  return p;
}

}  // namespace

const char* to_string(JobState state) {
  switch (state) {
    case JobState::kQueued: return "QUEUED";
    case JobState::kRunning: return "RUNNING";
    case JobState::kSucceeded: return "SUCCEEDED";
    case JobState::kFailed: return "FAILED";
    case JobState::kCancelled: return "CANCELLED";
  }
  return "QUEUED";
}

JobState job_state_from(const std::string& text) {
  if (text == "RUNNING") return JobState::kRunning;
  if (text == "SUCCEEDED") return JobState::kSucceeded;
  if (text == "FAILED") return JobState::kFailed;
  if (text == "CANCELLED") return JobState::kCancelled;
  if (text == "QUEUED") return JobState::kQueued;
  throw StoreError("unknown job state '" + text + "' in the store");
}

JobStore::JobStore(const std::string& path) : db_(path) { migrate(); }

int JobStore::schema_version() {
  std::lock_guard lock(mutex_);
  auto s = db_.prepare("SELECT version FROM schema_version");
  return s.step() ? static_cast<int>(s.column_int(0)) : 0;
}

void JobStore::migrate() {
  db_.transaction([&] {
    db_.exec("CREATE TABLE IF NOT EXISTS schema_version (version INTEGER NOT NULL)");
    int version = schema_version();
    if (version == 0) db_.exec("INSERT INTO schema_version(version) VALUES (0)");
    if (version > kSchemaVersion) {
      throw StoreError("the database has schema version " + std::to_string(version) + ", newer than this build's " +
                       std::to_string(kSchemaVersion) + ": use a newer snowpiled");
    }
    for (; version < kSchemaVersion; ++version) db_.exec(kMigrations[version]);
    db_.prepare("UPDATE schema_version SET version = ?1").bind(1, static_cast<int64_t>(kSchemaVersion)).run();
  });
}

int64_t JobStore::insert_sweep(const std::string& base_spec_json, const std::string& axes_json) {
  std::lock_guard lock(mutex_);
  db_.prepare("INSERT INTO sweeps(created_at, base_spec_json, axes_json) VALUES (?1, ?2, ?3)")
      .bind(1, now_s())
      .bind(2, base_spec_json)
      .bind(3, axes_json)
      .run();
  return db_.last_insert_id();
}

std::optional<std::string> JobStore::sweep_axes_json(int64_t sweep_id) {
  std::lock_guard lock(mutex_);
  auto s = db_.prepare("SELECT axes_json FROM sweeps WHERE id = ?1");
  s.bind(1, sweep_id);
  if (!s.step()) return std::nullopt;
  return s.column_text(0);
}

int64_t JobStore::insert_job(const JobRecord& job) {
  std::lock_guard lock(mutex_);
  auto s = db_.prepare(
      "INSERT INTO jobs(sweep_id, kind, state, priority, spec_json, spec_hash, core_version, axis_values_json, "
      "created_at) VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9)");
  if (job.sweep_id) s.bind(1, *job.sweep_id);
  else s.bind_null(1);
  s.bind(2, job.kind)
      .bind(3, std::string(to_string(job.state)))
      .bind(4, job.priority)
      .bind(5, job.spec_json)
      .bind(6, job.spec_hash)
      .bind(7, job.core_version)
      .bind(8, job.axis_values_json)
      .bind(9, now_s())
      .run();
  return db_.last_insert_id();
}

std::optional<JobRecord> JobStore::job(int64_t id) {
  std::lock_guard lock(mutex_);
  auto s = db_.prepare(std::string("SELECT ") + kJobColumns + " FROM jobs WHERE id = ?1");
  s.bind(1, id);
  if (!s.step()) return std::nullopt;
  return read_job(s);
}

std::vector<JobRecord> JobStore::jobs(const JobFilter& f) {
  std::lock_guard lock(mutex_);
  auto s = db_.prepare(std::string("SELECT ") + kJobColumns +
                       " FROM jobs WHERE id > ?1 AND (?2 IS NULL OR state = ?2) AND (?3 IS NULL OR sweep_id = ?3)"
                       " AND (?4 = '' OR kind = ?4) ORDER BY id LIMIT ?5");
  s.bind(1, f.after_id);
  if (f.state) s.bind(2, std::string(to_string(*f.state)));
  else s.bind_null(2);
  if (f.sweep_id) s.bind(3, *f.sweep_id);
  else s.bind_null(3);
  s.bind(4, f.kind).bind(5, f.limit);
  std::vector<JobRecord> out;
  while (s.step()) out.push_back(read_job(s));
  return out;
}

void JobStore::set_state(int64_t id, JobState state, const std::string& error) {
  std::lock_guard lock(mutex_);
  const char* stamp = state == JobState::kRunning ? ", started_at = ?3"
                      : state == JobState::kQueued ? ""
                                                   : ", finished_at = ?3";
  auto s = db_.prepare(std::string("UPDATE jobs SET state = ?1, error = ?2") + stamp + " WHERE id = ?4");
  s.bind(1, std::string(to_string(state))).bind(2, error).bind(4, id);
  if (stamp[0]) s.bind(3, now_s());
  s.run();
}

void JobStore::save_result(int64_t id, const ResultRecord& r) {
  std::lock_guard lock(mutex_);
  auto s = db_.prepare(
      "INSERT OR REPLACE INTO results(job_id, result_json, angle_of_repose_deg, pile_mass_kg, bulk_density_kg_m3, "
      "wall_time_s) VALUES (?1, ?2, ?3, ?4, ?5, ?6)");
  s.bind(1, id).bind(2, r.result_json);
  bind_optional(s, 3, r.angle_of_repose_deg);
  bind_optional(s, 4, r.pile_mass_kg);
  bind_optional(s, 5, r.bulk_density_kg_m3);
  s.bind(6, r.wall_time_s).run();
}

void JobStore::finish(int64_t id, JobState state, const std::string& error, const std::optional<ResultRecord>& result,
                      const std::string& log_level, const std::string& log_message) {
  std::lock_guard lock(mutex_);
  db_.transaction([&] {
    if (result) save_result(id, *result);
    set_state(id, state, error);
    append_log(id, log_level, log_message);
  });
}

std::optional<ResultRecord> JobStore::result(int64_t id) {
  std::lock_guard lock(mutex_);
  auto s = db_.prepare(
      "SELECT result_json, angle_of_repose_deg, pile_mass_kg, bulk_density_kg_m3, wall_time_s FROM results "
      "WHERE job_id = ?1");
  s.bind(1, id);
  if (!s.step()) return std::nullopt;
  return ResultRecord{s.column_text(0), column_optional(s, 1), column_optional(s, 2), column_optional(s, 3),
                      s.column_double(4)};
}

void JobStore::save_progress(int64_t id, const ProgressRecord& p) {
  std::lock_guard lock(mutex_);
  const double at = now_s();
  db_.transaction([&] {
    for (const char* table : {"progress", "progress_history"}) {
      const std::string verb = std::string(table) == "progress" ? "INSERT OR REPLACE" : "INSERT";
      db_.prepare(verb + " INTO " + table + "(job_id, " + kProgressColumns + ") VALUES (?1, ?2, ?3, ?4, ?5, ?6, ?7, ?8, ?9, ?10)")
          .bind(1, id)
          .bind(2, p.simulated_time_s)
          .bind(3, p.fraction)
          .bind(4, p.particles)
          .bind(5, p.pile_mass_kg)
          .bind(6, p.steps_per_s)
          .bind(7, at)
          .bind(8, p.frozen_particles)
          .bind(9, p.steps)
          .bind(10, p.pile_height_m)
          .run();
    }
  });
}

std::vector<ProgressRecord> JobStore::progress_history(int64_t id, int64_t max_samples) {
  if (max_samples < 2) throw StoreError("progress_history: max_samples must be at least 2");
  std::lock_guard lock(mutex_);
  // All N rows when N <= max. Else row n is kept when n is a multiple of
  // k = ceil(N / (max - 1)) (at most max - 1 rows) or is the latest: at most max,
  // evenly spread.
  auto s = db_.prepare("WITH h AS (SELECT " + kProgressColumns +
                       ", ROW_NUMBER() OVER (ORDER BY id) - 1 AS n, COUNT(*) OVER () AS total FROM progress_history "
                       "WHERE job_id = ?1) SELECT " + kProgressColumns +
                       " FROM h WHERE total <= ?2 OR n % ((total + ?2 - 2) / (?2 - 1)) = 0 OR n = total - 1 ORDER BY n");
  s.bind(1, id);
  s.bind(2, max_samples);
  std::vector<ProgressRecord> history;
  while (s.step()) history.push_back(read_progress(s));
  return history;
}

std::optional<ProgressRecord> JobStore::progress(int64_t id) {
  std::lock_guard lock(mutex_);
  auto s = db_.prepare("SELECT " + kProgressColumns + " FROM progress WHERE job_id = ?1");
  s.bind(1, id);
  if (!s.step()) return std::nullopt;
  return read_progress(s);
}

void JobStore::append_log(int64_t id, const std::string& level, const std::string& message) {
  std::lock_guard lock(mutex_);
  db_.prepare("INSERT INTO job_log(job_id, at, level, message) VALUES (?1, ?2, ?3, ?4)")
      .bind(1, id)
      .bind(2, now_s())
      .bind(3, level)
      .bind(4, message)
      .run();
}

std::vector<std::string> JobStore::log(int64_t id) {
  std::lock_guard lock(mutex_);
  auto s = db_.prepare("SELECT level, message FROM job_log WHERE job_id = ?1 ORDER BY id");
  s.bind(1, id);
  std::vector<std::string> out;
  while (s.step()) out.push_back(s.column_text(0) + ": " + s.column_text(1));
  return out;
}

std::optional<int64_t> JobStore::find_succeeded(const std::string& spec_hash, const std::string& core_version) {
  std::lock_guard lock(mutex_);
  auto s = db_.prepare(
      "SELECT id FROM jobs WHERE spec_hash = ?1 AND core_version = ?2 AND state = 'SUCCEEDED' ORDER BY id LIMIT 1");
  s.bind(1, spec_hash).bind(2, core_version);
  if (!s.step()) return std::nullopt;
  return s.column_int(0);
}

std::vector<int64_t> JobStore::requeue_interrupted() {
  std::lock_guard lock(mutex_);
  std::vector<int64_t> ids;
  db_.transaction([&] {
    auto s = db_.prepare("SELECT id FROM jobs WHERE state = 'RUNNING' ORDER BY id");
    while (s.step()) ids.push_back(s.column_int(0));
    for (int64_t id : ids) {
      set_state(id, JobState::kQueued);
      append_log(id, "warn", "the daemon stopped while this job ran; queued again");
    }
  });
  return ids;
}

bool JobStore::integrity_ok() {
  std::lock_guard lock(mutex_);
  auto s = db_.prepare("PRAGMA integrity_check");
  return s.step() && s.column_text(0) == "ok";
}

}  // namespace snowpile::store
