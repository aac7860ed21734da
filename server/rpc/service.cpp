#include "server/rpc/service.h"

#include <chrono>
#include <condition_variable>
#include <deque>
#include <mutex>

#include <google/protobuf/struct.pb.h>
#include <google/protobuf/util/json_util.h>

#include "server/jobs/spec.h"

namespace snowpile::rpc {

namespace {

v1::JobState to_proto(store::JobState s) {
  switch (s) {
    case store::JobState::kQueued: return v1::QUEUED;
    case store::JobState::kRunning: return v1::RUNNING;
    case store::JobState::kSucceeded: return v1::SUCCEEDED;
    case store::JobState::kFailed: return v1::FAILED;
    case store::JobState::kCancelled: return v1::CANCELLED;
  }
  return v1::JOB_STATE_UNSPECIFIED;
}

void fill_progress(v1::JobProgress* out, const dem::Progress& p) {
  out->set_simulated_time_s(p.simulated_time_s);
  out->set_fraction(p.fraction);
  out->set_particles(p.particles);
  out->set_pile_mass_kg(p.pile_mass_kg);
  out->set_steps_per_s(p.steps_per_s);
}

void fill_job(v1::Job* out, const store::JobRecord& r, store::JobStore& store, bool full) {
  out->set_id(r.id);
  out->set_sweep_id(r.sweep_id.value_or(0));
  out->set_kind(r.kind);
  out->set_state(to_proto(r.state));
  out->set_spec_hash(r.spec_hash);
  out->set_core_version(r.core_version);
  out->set_created_at_unix_s(r.created_at);
  out->set_started_at_unix_s(r.started_at);
  out->set_finished_at_unix_s(r.finished_at);
  out->set_error(r.error);
  if (const auto p = store.progress(r.id)) {
    auto* pr = out->mutable_progress();
    pr->set_simulated_time_s(p->simulated_time_s);
    pr->set_fraction(p->fraction);
    pr->set_particles(static_cast<uint64_t>(p->particles));
    pr->set_pile_mass_kg(p->pile_mass_kg);
    pr->set_steps_per_s(p->steps_per_s);
  }
  if (!full) return;
  google::protobuf::util::JsonParseOptions lenient;
  lenient.ignore_unknown_fields = true;  // a result stored by an older core
  (void)google::protobuf::util::JsonStringToMessage(r.spec_json, out->mutable_spec(), lenient);
  if (const auto res = store.result(r.id)) {
    (void)google::protobuf::util::JsonStringToMessage(res->result_json, out->mutable_result(), lenient);
  }
  for (const auto& line : store.log(r.id)) out->add_log(line);
}

}  // namespace

// A submission's failure as a status: a refused spec names its field.
template <class Submit>
grpc::Status submit_status(Submit submit) {
  try {
    submit();
    return grpc::Status::OK;
  } catch (const jobs::SpecError& e) {
    return {grpc::StatusCode::INVALID_ARGUMENT, e.what()};
  } catch (const store::StoreError& e) {
    return {grpc::StatusCode::INTERNAL, e.what()};
  }
}

SnowpileService::SnowpileService(jobs::JobQueue& queue, std::string token) : queue_(queue), token_(std::move(token)) {}

grpc::Status SnowpileService::authorize(const grpc::ServerContext* context) const {
  if (token_.empty()) return grpc::Status::OK;
  const auto& md = context->client_metadata();
  const auto it = md.find("authorization");
  const std::string expected = "Bearer " + token_;
  if (it == md.end()) return {grpc::StatusCode::UNAUTHENTICATED, "missing authorization: Bearer <token>"};
  const std::string got(it->second.data(), it->second.size());
  // Constant-time compare: the time taken does not tell how much matched.
  unsigned char diff = got.size() == expected.size() ? 0 : 1;
  for (size_t i = 0; i < expected.size(); ++i) diff |= static_cast<unsigned char>(expected[i] ^ (i < got.size() ? got[i] : 0));
  if (diff != 0) return {grpc::StatusCode::UNAUTHENTICATED, "wrong token"};
  return grpc::Status::OK;
}

grpc::Status SnowpileService::SubmitJob(grpc::ServerContext* context, const v1::SubmitJobRequest* request,
                                        v1::SubmitJobResponse* response) {
  if (auto s = authorize(context); !s.ok()) return s;
  return submit_status([&] {
    const auto out = queue_.submit(request->spec(), request->priority(), request->rerun());
    response->set_job_id(out.job_id);
    response->set_from_store(out.from_store);
  });
}

grpc::Status SnowpileService::GetJob(grpc::ServerContext* context, const v1::GetJobRequest* request,
                                     v1::Job* response) {
  if (auto s = authorize(context); !s.ok()) return s;
  const auto job = queue_.store().job(request->job_id());
  if (!job) return {grpc::StatusCode::NOT_FOUND, "job_id " + std::to_string(request->job_id()) + " does not exist"};
  fill_job(response, *job, queue_.store(), true);
  return grpc::Status::OK;
}

grpc::Status SnowpileService::ListJobs(grpc::ServerContext* context, const v1::ListJobsRequest* request,
                                       v1::ListJobsResponse* response) {
  if (auto s = authorize(context); !s.ok()) return s;
  if (request->page_size() < 0 || request->page_size() > 10000) {
    return {grpc::StatusCode::INVALID_ARGUMENT, "page_size = " + std::to_string(request->page_size()) +
                                                    " is out of range: allowed [0, 10000] (0: 100)"};
  }
  store::JobFilter f;
  f.limit = request->page_size() == 0 ? 100 : request->page_size();
  f.after_id = request->page_after_id();
  f.kind = request->kind();
  if (request->sweep_id() != 0) f.sweep_id = request->sweep_id();
  switch (request->state()) {
    case v1::QUEUED: f.state = store::JobState::kQueued; break;
    case v1::RUNNING: f.state = store::JobState::kRunning; break;
    case v1::SUCCEEDED: f.state = store::JobState::kSucceeded; break;
    case v1::FAILED: f.state = store::JobState::kFailed; break;
    case v1::CANCELLED: f.state = store::JobState::kCancelled; break;
    default: break;
  }
  const auto jobs = queue_.store().jobs(f);
  for (const auto& j : jobs) fill_job(response->add_jobs(), j, queue_.store(), false);
  response->set_next_page_after_id(static_cast<int64_t>(jobs.size()) == f.limit ? jobs.back().id : 0);
  return grpc::Status::OK;
}

grpc::Status SnowpileService::WatchJob(grpc::ServerContext* context, const v1::WatchJobRequest* request,
                                       grpc::ServerWriter<v1::JobEvent>* writer) {
  if (auto s = authorize(context); !s.ok()) return s;
  const int64_t id = request->job_id();
  std::mutex m;
  std::condition_variable cv;
  std::deque<v1::JobEvent> events;
  const uint64_t token = queue_.subscribe(id, [&](const jobs::JobEvent& e) {
    v1::JobEvent out;
    out.set_job_id(e.job_id);
    out.set_state(to_proto(e.state));
    fill_progress(out.mutable_progress(), e.progress);
    out.set_final(e.final);
    std::lock_guard lock(m);
    // Keep the stream bounded for slow readers: older progress gives way.
    if (events.size() > 64 && !events.front().final()) events.pop_front();
    events.push_back(std::move(out));
    cv.notify_one();
  });
  struct Unsubscribe {
    jobs::JobQueue& q;
    uint64_t t;
    ~Unsubscribe() { q.unsubscribe(t); }
  } unsubscribe{queue_, token};

  const auto job = queue_.store().job(id);
  if (!job) return {grpc::StatusCode::NOT_FOUND, "job_id " + std::to_string(id) + " does not exist"};
  const bool done = job->state == store::JobState::kSucceeded || job->state == store::JobState::kFailed ||
                    job->state == store::JobState::kCancelled;
  v1::JobEvent first;
  first.set_job_id(id);
  first.set_state(to_proto(job->state));
  first.set_final(done);
  if (!writer->Write(first) || done) return grpc::Status::OK;
  for (;;) {
    std::unique_lock lock(m);
    cv.wait_for(lock, std::chrono::milliseconds(200), [&] { return !events.empty(); });
    if (context->IsCancelled()) return {grpc::StatusCode::CANCELLED, "watcher went away"};
    while (!events.empty()) {
      v1::JobEvent e = std::move(events.front());
      events.pop_front();
      lock.unlock();
      if (!writer->Write(e)) return grpc::Status::OK;
      if (e.final()) return grpc::Status::OK;
      lock.lock();
    }
  }
}

grpc::Status SnowpileService::CancelJob(grpc::ServerContext* context, const v1::CancelJobRequest* request,
                                        v1::CancelJobResponse* response) {
  if (auto s = authorize(context); !s.ok()) return s;
  const auto job = queue_.store().job(request->job_id());
  if (!job) return {grpc::StatusCode::NOT_FOUND, "job_id " + std::to_string(request->job_id()) + " does not exist"};
  response->set_accepted(queue_.cancel(request->job_id()));
  response->set_state(to_proto(queue_.store().job(request->job_id())->state));
  return grpc::Status::OK;
}

grpc::Status SnowpileService::SubmitSweep(grpc::ServerContext* context, const v1::SubmitSweepRequest* request,
                                          v1::SubmitSweepResponse* response) {
  if (auto s = authorize(context); !s.ok()) return s;
  std::vector<jobs::Axis> axes;
  for (const auto& a : request->axes()) axes.push_back({a.path(), {a.values().begin(), a.values().end()}});
  return submit_status([&] {
    const auto out = queue_.submit_sweep(request->base(), axes, request->mode() == v1::SWEEP_ZIP, request->repeats(),
                                         request->priority());
    response->set_sweep_id(out.sweep_id);
    for (int64_t id : out.job_ids) response->add_job_ids(id);
  });
}

grpc::Status SnowpileService::GetSweep(grpc::ServerContext* context, const v1::GetSweepRequest* request,
                                       v1::Sweep* response) {
  if (auto s = authorize(context); !s.ok()) return s;
  store::JobFilter f;
  f.sweep_id = request->sweep_id();
  f.limit = 1 << 30;
  const auto jobs = queue_.store().jobs(f);
  if (jobs.empty()) {
    return {grpc::StatusCode::NOT_FOUND, "sweep_id " + std::to_string(request->sweep_id()) + " does not exist"};
  }
  response->set_id(request->sweep_id());
  google::protobuf::util::JsonParseOptions lenient;
  lenient.ignore_unknown_fields = true;
  for (const auto& j : jobs) {
    auto* row = response->add_rows();
    row->set_job_id(j.id);
    row->set_state(to_proto(j.state));
    row->set_error(j.error);
    google::protobuf::ListValue values;
    if (google::protobuf::util::JsonStringToMessage(j.axis_values_json, &values).ok()) {
      for (const auto& v : values.values()) row->add_axis_values(v.string_value());
    }
    v1::JobSpec spec;
    if (google::protobuf::util::JsonStringToMessage(j.spec_json, &spec, lenient).ok()) row->set_seed(spec.seed());
    if (const auto res = queue_.store().result(j.id)) {
      v1::JobResult result;
      if (google::protobuf::util::JsonStringToMessage(res->result_json, &result, lenient).ok()) {
        row->set_angle_of_repose_deg(result.repose().angle_of_repose_deg());
        row->set_angle_of_repose_std_deg(result.repose().angle_of_repose_std_deg());
        row->set_pile_mass_kg(result.repose().pile_mass_kg());
        row->set_bulk_density_kg_m3(result.repose().bulk_density_kg_m3());
        row->set_wall_time_s(result.stats().wall_time_s());
      }
    }
  }
  if (const auto axes_json = queue_.store().sweep_axes_json(request->sweep_id())) {
    google::protobuf::ListValue axes;
    if (google::protobuf::util::JsonStringToMessage(*axes_json, &axes).ok()) {
      for (const auto& a : axes.values()) {
        const auto& fields = a.struct_value().fields();
        const auto path = fields.find("path");
        if (path == fields.end()) continue;  // the mode entry
        auto* axis = response->add_axes();
        axis->set_path(path->second.string_value());
        if (const auto v = fields.find("values"); v != fields.end()) {
          for (const auto& value : v->second.list_value().values()) axis->add_values(value.string_value());
        }
      }
    }
  }
  return grpc::Status::OK;
}

}  // namespace snowpile::rpc
