#include "server/jobs/queue.h"

#include <chrono>
#include <cstdio>
#include <filesystem>
#include <optional>

#include <google/protobuf/struct.pb.h>

#include <spdlog/spdlog.h>

#include "server/dem/io/checkpoint.h"
#include "server/dem/simulation.h"
#include "server/jobs/run.h"
#include "server/jobs/spec.h"

namespace snowpile::jobs {

std::string spec_hash(const std::string& canonical_json, const std::string& core_version) {
  // FNV-1a, 64 bit: an identity key, not a security boundary.
  const uint64_t h = dem::fnv1a_64(core_version, dem::fnv1a_64("|", dem::fnv1a_64(canonical_json)));
  char text[17];
  std::snprintf(text, sizeof text, "%016llx", static_cast<unsigned long long>(h));
  return text;
}

JobQueue::JobQueue(store::JobStore& store, QueueOptions options) : store_(store), options_(std::move(options)) {
  store_.requeue_interrupted();  // their logs say so; they are picked up with the queued ones below
  store::JobFilter queued;
  queued.state = store::JobState::kQueued;
  queued.limit = 1 << 30;
  for (const auto& j : store_.jobs(queued)) pending_.push({j.priority, j.id});
  for (int i = 0; i < std::max(1, options_.workers); ++i) threads_.emplace_back([this] { worker(); });
}

JobQueue::~JobQueue() { shutdown(); }

namespace {

std::string identity_hash(const v1::JobSpec& canonical) {
  v1::JobSpec identity = canonical;
  identity.clear_name();  // free text is not part of the identity
  return spec_hash(to_json(identity), SNOWPILE_CORE_VERSION);
}

std::string json_string_list(const std::vector<std::string>& values) {
  google::protobuf::ListValue list;
  for (const auto& v : values) list.add_values()->set_string_value(v);
  return to_json(list);
}

}  // namespace

int64_t JobQueue::enqueue(const v1::JobSpec& canonical, int64_t priority, std::optional<int64_t> sweep_id,
                          const std::string& axis_values_json) {
  store::JobRecord record;
  const auto* kind = canonical.GetDescriptor()->FindFieldByNumber(canonical.kind_case());
  record.kind = kind ? kind->name() : "";
  record.priority = priority;
  record.spec_json = to_json(canonical);
  record.spec_hash = identity_hash(canonical);
  record.core_version = SNOWPILE_CORE_VERSION;
  record.sweep_id = sweep_id;
  record.axis_values_json = axis_values_json;
  const int64_t id = store_.insert_job(record);
  {
    std::lock_guard lock(mutex_);
    pending_.push({priority, id});
  }
  wake_.notify_one();
  return id;
}

SubmitOutcome JobQueue::submit(const v1::JobSpec& spec, int64_t priority, bool rerun,
                               std::optional<int64_t> sweep_id, const std::string& axis_values_json) {
  const v1::JobSpec canonical = canonicalize(spec);
  if (!rerun) {
    if (auto done = store_.find_succeeded(identity_hash(canonical), SNOWPILE_CORE_VERSION)) return {*done, true};
  }
  return {enqueue(canonical, priority, sweep_id, axis_values_json), false};
}

JobQueue::SweepOutcome JobQueue::submit_sweep(const v1::JobSpec& base, const std::vector<Axis>& axes, bool zip,
                                              unsigned repeats, int64_t priority) {
  const auto points = expand_sweep(base, axes, zip, repeats);
  google::protobuf::ListValue axes_json;
  for (const auto& a : axes) {
    auto* entry = axes_json.add_values()->mutable_struct_value()->mutable_fields();
    (*entry)["path"].set_string_value(a.path);
    auto* values = (*entry)["values"].mutable_list_value();
    for (const auto& v : a.values) values->add_values()->set_string_value(v);
  }
  (*axes_json.add_values()->mutable_struct_value()->mutable_fields())["mode"].set_string_value(zip ? "zip" : "grid");
  SweepOutcome out;
  out.sweep_id = store_.insert_sweep(to_json(base), to_json(axes_json));
  for (const auto& p : points) out.job_ids.push_back(enqueue(p.spec, priority, out.sweep_id, json_string_list(p.values)));
  return out;
}

bool JobQueue::cancel(int64_t id) {
  std::lock_guard lock(mutex_);
  if (auto it = running_.find(id); it != running_.end()) {
    it->second->store(true);
    return true;
  }
  const auto job = store_.job(id);
  if (!job || job->state != store::JobState::kQueued) return false;
  store_.set_state(id, store::JobState::kCancelled, "cancelled before it started");
  JobEvent e;
  e.job_id = id;
  e.state = store::JobState::kCancelled;
  e.final = true;
  for (const auto& [token, sub] : subscribers_) {
    if (sub.first == id) sub.second(e);
  }
  return true;
}

uint64_t JobQueue::subscribe(int64_t job_id, Subscriber subscriber) {
  std::lock_guard lock(mutex_);
  subscribers_[next_token_] = {job_id, std::move(subscriber)};
  return next_token_++;
}

void JobQueue::unsubscribe(uint64_t token) {
  std::lock_guard lock(mutex_);
  subscribers_.erase(token);
}

void JobQueue::publish(const JobEvent& event) {
  std::lock_guard lock(mutex_);
  for (const auto& [token, sub] : subscribers_) {
    if (sub.first == event.job_id) sub.second(event);
  }
}

void JobQueue::shutdown() {
  {
    std::lock_guard lock(mutex_);
    if (stopping_ && threads_.empty()) return;
    stopping_ = true;
    for (auto& [id, token] : running_) token->store(true);
  }
  wake_.notify_all();
  for (auto& t : threads_) t.join();
  threads_.clear();
}

void JobQueue::worker() {
  for (;;) {
    int64_t id;
    {
      std::unique_lock lock(mutex_);
      wake_.wait(lock, [&] { return stopping_ || !pending_.empty(); });
      if (stopping_) return;
      id = pending_.top().id;
      pending_.pop();
    }
    run_one(id);
  }
}

namespace {

class StoreObserver : public dem::ProgressObserver {
 public:
  StoreObserver(store::JobStore& store, int64_t id, double interval_s, std::function<void(const dem::Progress&)> fan_out)
      : store_(store), id_(id), interval_s_(interval_s), fan_out_(std::move(fan_out)) {}
  void on_progress(const dem::Progress& p) override {
    fan_out_(p);
    const auto now = std::chrono::steady_clock::now();
    if (std::chrono::duration<double>(now - last_).count() < interval_s_) {
      unsaved_ = p;
      return;
    }
    last_ = now;
    save(p);
  }
  /// Stores the latest report if the interval held it back, so that a job that
  /// ended says where it ended (a quick pile read 42% done after it succeeded).
  void flush() {
    if (!unsaved_) return;
    const dem::Progress latest = *unsaved_;
    save(latest);
  }

 private:
  store::JobStore& store_;
  int64_t id_;
  double interval_s_;
  std::function<void(const dem::Progress&)> fan_out_;
  std::chrono::steady_clock::time_point last_{};
  std::optional<dem::Progress> unsaved_;

  void save(const dem::Progress& p) {
    unsaved_.reset();
    store_.save_progress(id_, {.simulated_time_s = p.simulated_time_s,
                               .fraction = p.fraction,
                               .pile_mass_kg = p.pile_mass_kg,
                               .steps_per_s = p.steps_per_s,
                               .particles = static_cast<int64_t>(p.particles),
                               .frozen_particles = static_cast<int64_t>(p.frozen_particles),
                               .steps = static_cast<int64_t>(p.steps),
                               .pile_height_m = p.pile_height_m});
  }
};

}  // namespace

void JobQueue::run_one(int64_t id) {
  auto token = std::make_shared<std::atomic<bool>>(false);
  {
    std::lock_guard lock(mutex_);
    const auto job = store_.job(id);
    if (!job || job->state != store::JobState::kQueued) return;  // cancelled meanwhile
    running_[id] = token;
    store_.set_state(id, store::JobState::kRunning);
  }
  store_.append_log(id, "info", "started");
  if (auto log = spdlog::get("jobs")) log->info("job {} started", id);
  JobEvent event;
  event.job_id = id;
  event.state = store::JobState::kRunning;
  StoreObserver observer(store_, id, options_.progress_interval_s, [&](const dem::Progress& p) {
    JobEvent e = event;
    e.progress = p;
    publish(e);
  });
  dem::RunControl control;
  control.cancel = token.get();
  control.observer = &observer;
  control.report_interval_s = std::min(0.5, options_.progress_interval_s);
  store::JobState final_state = store::JobState::kSucceeded;
  std::string error;
  std::optional<store::ResultRecord> saved;
  try {
    const auto record = store_.job(id);
    v1::JobSpec spec = parse_spec_json(record->spec_json);
    if (options_.threads_per_job > 0) {
      // The daemon's thread budget, not part of the job's identity.
      if (spec.has_repose()) spec.mutable_repose()->mutable_numerics()->set_threads(options_.threads_per_job);
      if (spec.has_impact()) spec.mutable_impact()->mutable_numerics()->set_threads(options_.threads_per_job);
      if (spec.has_pulloff()) spec.mutable_pulloff()->mutable_numerics()->set_threads(options_.threads_per_job);
    }
    const std::string out_dir = output_dir(id);
    if (!out_dir.empty() && spec.has_repose()) {
      std::filesystem::create_directories(out_dir);
      control.checkpoint_path = out_dir + "/checkpoint.bin";
      control.checkpoint_key = to_json(spec);  // the spec as it runs, thread budget included
      control.checkpoint_interval_s = options_.checkpoint_interval_s;
    }
    const v1::JobResult result = run_job(spec, control, out_dir);
    store::ResultRecord r;
    r.result_json = to_json(result);
    if (result.has_repose()) {
      r.angle_of_repose_deg = result.repose().angle_of_repose_deg();
      r.pile_mass_kg = result.repose().pile_mass_kg();
      r.bulk_density_kg_m3 = result.repose().bulk_density_kg_m3();
    }
    r.wall_time_s = result.stats().wall_time_s();
    if (result.stats().resumed_from_s() >= 0.0 && result.has_repose()) {
      store_.append_log(id, "info", "resumed from its checkpoint at t = " + std::to_string(result.stats().resumed_from_s()) + " s");
    }
    saved = std::move(r);
  } catch (const dem::Cancelled&) {
    final_state = store::JobState::kCancelled;
    error = "cancelled";
  } catch (const SpecError& e) {
    final_state = store::JobState::kFailed;
    error = std::string("invalid spec: ") + e.what();
  } catch (const dem::NumericalFault& e) {
    final_state = store::JobState::kFailed;
    error = std::string("numerical fault: ") + e.what();
  } catch (const std::exception& e) {
    final_state = store::JobState::kFailed;
    error = e.what();
  }
  observer.flush();
  bool requeue = false;
  {
    std::lock_guard lock(mutex_);
    running_.erase(id);
    // Cancelled by shutdown, not by a user: it runs again after a restart.
    requeue = final_state == store::JobState::kCancelled && stopping_;
  }
  const store::JobState stored_state = requeue ? store::JobState::kQueued : final_state;
  if (requeue) {
    store_.finish(id, stored_state, "", std::nullopt, "warn", "interrupted by shutdown; queued again");
  } else {
    store_.finish(id, stored_state, error, saved, final_state == store::JobState::kSucceeded ? "info" : "warn",
                  error.empty() ? "succeeded" : error);
  }
  // A job that ended keeps no checkpoint; one that is queued again resumes from it.
  if (!requeue && !control.checkpoint_path.empty()) {
    std::error_code ignored;
    std::filesystem::remove(control.checkpoint_path, ignored);
  }
  if (auto log = spdlog::get("jobs")) {
    log->info("job {} {}{}{}", id, store::to_string(stored_state), error.empty() ? "" : ": ", error);
  }
  event.state = stored_state;
  event.final = true;
  publish(event);
}

std::string JobQueue::output_dir(int64_t id) const {
  // Built from the integer id alone: no text from a request reaches a path.
  if (options_.output_root.empty()) return "";
  return (std::filesystem::path(options_.output_root) / std::to_string(id)).string();
}

}  // namespace snowpile::jobs
