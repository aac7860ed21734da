#include "server/rpc/service.h"

#include <chrono>
#include <condition_variable>
#include <deque>
#include <filesystem>
#include <mutex>

#include <google/protobuf/struct.pb.h>
#include <google/protobuf/util/json_util.h>

#include "server/auth/token.h"
#include "server/dem/io/particles_io.h"
#include "server/jobs/field_path.h"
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

// A live report (dem::Progress) or a stored one (store::ProgressRecord): the same fields.
template <class ProgressLike>
void fill_progress(v1::JobProgress* out, const ProgressLike& p) {
  out->set_simulated_time_s(p.simulated_time_s);
  out->set_fraction(p.fraction);
  out->set_particles(static_cast<uint64_t>(p.particles));
  out->set_pile_mass_kg(p.pile_mass_kg);
  out->set_pile_height_m(p.pile_height_m);
  out->set_steps_per_s(p.steps_per_s);
  out->set_frozen_particles(static_cast<uint64_t>(p.frozen_particles));
  out->set_steps(static_cast<uint64_t>(p.steps));
}

// The parameters a table of jobs shows: the sweep's axes, then a few per kind.
void fill_key_parameters(v1::Job* out, const v1::JobSpec& spec, const std::vector<std::string>& axis_paths) {
  static const std::vector<std::string> kRepose = {
      "repose.interactions[0].work_of_adhesion_j_m2", "repose.fall_height_m", "repose.platform_diameter_m",
      "repose.numerics.youngs_modulus_scale"};
  static const std::vector<std::string> kImpact = {"impact.radius_m", "impact.normal_speed_m_s",
                                                   "impact.work_of_adhesion_j_m2"};
  static const std::vector<std::string> kPulloff = {"pulloff.radius_m", "pulloff.work_of_adhesion_j_m2"};
  std::vector<std::string> paths = axis_paths;
  const auto& per_kind = spec.has_repose() ? kRepose : spec.has_impact() ? kImpact : kPulloff;
  paths.insert(paths.end(), per_kind.begin(), per_kind.end());
  auto& map = *out->mutable_key_parameters();
  for (const auto& path : paths) {
    std::string value, error;
    if (jobs::get_field(spec, path, value, error)) map[path] = value;
  }
}

// A sweep's axes as stored: a JSON list of {path, values} (and one mode entry).
std::vector<v1::SweepAxis> stored_axes(store::JobStore& store, int64_t sweep_id) {
  std::vector<v1::SweepAxis> out;
  const auto axes_json = store.sweep_axes_json(sweep_id);
  google::protobuf::ListValue axes;
  if (!axes_json || !google::protobuf::util::JsonStringToMessage(*axes_json, &axes).ok()) return out;
  for (const auto& a : axes.values()) {
    const auto& fields = a.struct_value().fields();
    const auto path = fields.find("path");
    if (path == fields.end()) continue;  // the mode entry
    auto& axis = out.emplace_back();
    axis.set_path(path->second.string_value());
    if (const auto v = fields.find("values"); v != fields.end()) {
      for (const auto& value : v->second.list_value().values()) axis.add_values(value.string_value());
    }
  }
  return out;
}

std::vector<std::string> axis_paths(store::JobStore& store, const store::JobRecord& r) {
  std::vector<std::string> paths;
  if (r.sweep_id) {
    for (const auto& axis : stored_axes(store, *r.sweep_id)) paths.push_back(axis.path());
  }
  return paths;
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
  if (const auto p = store.progress(r.id)) fill_progress(out->mutable_progress(), *p);
  google::protobuf::util::JsonParseOptions lenient;
  lenient.ignore_unknown_fields = true;  // a result stored by an older core
  v1::JobSpec spec;
  (void)google::protobuf::util::JsonStringToMessage(r.spec_json, &spec, lenient);
  fill_key_parameters(out, spec, axis_paths(store, r));
  const auto res = store.result(r.id);
  if (res && res->angle_of_repose_deg) out->set_angle_of_repose_deg(*res->angle_of_repose_deg);
  if (!full) return;
  *out->mutable_spec() = std::move(spec);
  if (res) (void)google::protobuf::util::JsonStringToMessage(res->result_json, out->mutable_result(), lenient);
  for (const auto& line : store.log(r.id)) out->add_log(line);
  for (const auto& p : store.progress_history(r.id)) fill_progress(out->add_progress_history(), p);
}

}  // namespace

// A submission's failure as a status: a refused spec names its field.
template <class Submit>
grpc::Status submit_status(Submit submit) {
  try {
    submit();
    return grpc::Status::OK;
  } catch (const jobs::LimitError& e) {
    return {grpc::StatusCode::RESOURCE_EXHAUSTED, e.what()};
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
  if (it == md.end()) return {grpc::StatusCode::UNAUTHENTICATED, "missing authorization: Bearer <token>"};
  if (!auth::bearer_matches(std::string_view(it->second.data(), it->second.size()), token_)) {
    return {grpc::StatusCode::UNAUTHENTICATED, "wrong token"};
  }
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
  // The kinds are the JobSpec's oneof: a typo would list no jobs and say nothing.
  if (!request->kind().empty()) {
    const auto* kinds = v1::JobSpec::descriptor()->FindOneofByName("kind");
    std::string names;
    bool known = false;
    for (int k = 0; k < kinds->field_count(); ++k) {
      known = known || kinds->field(k)->name() == request->kind();
      names += (k ? ", " : "") + kinds->field(k)->name();
    }
    if (!known) {
      return {grpc::StatusCode::INVALID_ARGUMENT,
              "kind = '" + request->kind() + "' is not a job kind: allowed " + names + " (empty: any)"};
    }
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
  for (auto& axis : stored_axes(queue_.store(), request->sweep_id())) *response->add_axes() = std::move(axis);
  return grpc::Status::OK;
}

grpc::Status SnowpileService::GetParticles(grpc::ServerContext* context, const v1::GetParticlesRequest* request,
                                           v1::Particles* response) {
  if (auto s = authorize(context); !s.ok()) return s;
  const int64_t id = request->job_id();
  if (!queue_.store().job(id)) return {grpc::StatusCode::NOT_FOUND, "job_id " + std::to_string(id) + " does not exist"};
  const std::string dir = queue_.output_dir(id);
  const std::string path = dir.empty() ? "" : dir + "/final.vtp";
  if (path.empty() || !std::filesystem::exists(path)) {
    return {grpc::StatusCode::NOT_FOUND, "job " + std::to_string(id) + " has no final particles (a repose job that "
                                         "finished, with the daemon's --output-root set)"};
  }
  std::vector<dem::PileSphere> spheres;
  try {
    spheres = dem::read_particles(path);
  } catch (const std::exception& e) {
    return {grpc::StatusCode::INTERNAL, e.what()};
  }
  const size_t limit = request->max_particles() == 0 ? 20000 : request->max_particles();
  const size_t stride = spheres.empty() ? 1 : (spheres.size() + limit - 1) / limit;
  response->set_job_id(id);
  response->set_total(spheres.size());
  for (size_t i = 0; i < spheres.size(); i += stride) {
    response->add_x_m(spheres[i].pos.x());
    response->add_y_m(spheres[i].pos.y());
    response->add_z_m(spheres[i].pos.z());
    response->add_radius_m(spheres[i].radius_m);
  }
  return grpc::Status::OK;
}

}  // namespace snowpile::rpc
