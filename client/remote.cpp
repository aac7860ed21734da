#include "client/remote.h"

#include <grpcpp/grpcpp.h>
#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <fstream>
#include <iterator>

#include "client/progress_bar.h"
#include "client/tables.h"
#include "server/jobs/spec.h"
#include "snowpile/v1/service.grpc.pb.h"

namespace snowpile::client {

namespace {

constexpr int kOk = 0, kBadInput = 2, kUnreachable = 3, kJobFailed = 4, kNotAuthorized = 5;

std::unique_ptr<v1::Snowpile::Stub> stub(const Remote& r) {
  if (r.tls_ca_file.empty()) {
    return v1::Snowpile::NewStub(grpc::CreateChannel(r.server, grpc::InsecureChannelCredentials()));
  }
  std::ifstream in(r.tls_ca_file);
  grpc::SslCredentialsOptions tls;
  tls.pem_root_certs.assign(std::istreambuf_iterator<char>(in), {});
  return v1::Snowpile::NewStub(grpc::CreateChannel(r.server, grpc::SslCredentials(tls)));
}

void prepare(grpc::ClientContext& ctx, const Remote& r, int deadline_s = 30) {
  if (!r.token.empty()) ctx.AddMetadata("authorization", "Bearer " + r.token);
  if (deadline_s > 0) ctx.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(deadline_s));
}

int fail(const Remote& r, const grpc::Status& s) {
  std::fprintf(stderr, "snowpile: %s: %s\n", r.server.c_str(), s.error_message().c_str());
  switch (s.error_code()) {
    case grpc::StatusCode::UNAVAILABLE:
    case grpc::StatusCode::DEADLINE_EXCEEDED: return kUnreachable;
    case grpc::StatusCode::INVALID_ARGUMENT:
    case grpc::StatusCode::RESOURCE_EXHAUSTED:
    case grpc::StatusCode::NOT_FOUND: return kBadInput;
    case grpc::StatusCode::UNAUTHENTICATED:
    case grpc::StatusCode::PERMISSION_DENIED: return kNotAuthorized;
    default: return kJobFailed;
  }
}

int exit_for(v1::JobState s) { return s == v1::FAILED || s == v1::CANCELLED ? kJobFailed : kOk; }

grpc::Status get_job(const Remote& r, int64_t id, v1::Job& job) {
  v1::GetJobRequest req;
  req.set_job_id(id);
  grpc::ClientContext ctx;
  prepare(ctx, r);
  return stub(r)->GetJob(&ctx, req, &job);
}

dem::Progress from_proto(const v1::JobProgress& in) {
  dem::Progress p;
  p.simulated_time_s = in.simulated_time_s();
  p.fraction = in.fraction();
  p.particles = static_cast<uint32_t>(in.particles());
  p.frozen_particles = static_cast<uint32_t>(in.frozen_particles());
  p.steps = in.steps();
  p.pile_mass_kg = in.pile_mass_kg();
  p.pile_height_m = in.pile_height_m();
  p.steps_per_s = in.steps_per_s();
  return p;
}

}  // namespace

int submit(const Remote& r, const v1::JobSpec& spec, int64_t priority, bool rerun, bool then_watch) {
  v1::SubmitJobRequest req;
  *req.mutable_spec() = spec;
  req.set_priority(priority);
  req.set_rerun(rerun);
  v1::SubmitJobResponse resp;
  grpc::ClientContext ctx;
  prepare(ctx, r);
  const auto s = stub(r)->SubmitJob(&ctx, req, &resp);
  if (!s.ok()) return fail(r, s);
  if (r.json) {
    std::printf("%s\n", jobs::to_json(resp).c_str());
  } else {
    std::printf("job %lld%s\n", static_cast<long long>(resp.job_id()), resp.from_store() ? " (answered from the store)" : "");
  }
  return then_watch ? watch(r, resp.job_id()) : kOk;
}

int status(const Remote& r, int64_t id) {
  v1::Job job;
  const auto s = get_job(r, id, job);
  if (!s.ok()) return fail(r, s);
  if (r.json) {
    job.clear_result();
    std::printf("%s\n", jobs::to_json(job, true).c_str());
  } else {
    // The last stored report in words, once the job has one.
    const std::string words = job.progress().simulated_time_s() > 0.0 ? "  " + progress_words(from_proto(job.progress())) : "";
    std::printf("job %lld %s %s %.0f%%%s%s%s\n", static_cast<long long>(job.id()), job.kind().c_str(),
                v1::JobState_Name(job.state()).c_str(), 100.0 * job.progress().fraction(), words.c_str(),
                job.error().empty() ? "" : "  error: ", job.error().c_str());
  }
  return exit_for(job.state());
}

int watch(const Remote& r, int64_t id) {
  v1::WatchJobRequest req;
  req.set_job_id(id);
  grpc::ClientContext ctx;
  prepare(ctx, r, 0);
  auto reader = stub(r)->WatchJob(&ctx, req);
  v1::JobEvent e;
  ProgressBar bar(stderr);
  const bool tty = isatty(STDERR_FILENO);
  v1::JobState last = v1::JOB_STATE_UNSPECIFIED;
  while (reader->Read(&e)) {
    last = e.state();
    if (r.json) {
      std::printf("%s\n", jobs::to_json(e).c_str());
      std::fflush(stdout);
    } else if (tty && e.state() == v1::RUNNING) {
      bar.on_progress(from_proto(e.progress()));
    }
    if (e.final()) break;
  }
  const auto s = reader->Finish();
  bar.finish();
  if (!s.ok()) return fail(r, s);
  if (!r.json) std::printf("job %lld %s\n", static_cast<long long>(id), v1::JobState_Name(last).c_str());
  return exit_for(last);
}

int result(const Remote& r, int64_t id, bool csv) {
  v1::Job job;
  const auto s = get_job(r, id, job);
  if (!s.ok()) return fail(r, s);
  if (job.state() != v1::SUCCEEDED) {
    std::fprintf(stderr, "snowpile: job %lld is %s%s%s\n", static_cast<long long>(id),
                 v1::JobState_Name(job.state()).c_str(), job.error().empty() ? "" : ": ", job.error().c_str());
    return job.state() == v1::FAILED || job.state() == v1::CANCELLED ? kJobFailed : kBadInput;
  }
  if (csv) {
    // One header line and one row: the result's scalar fields, proto names.
    const auto& res = job.result();
    const google::protobuf::Message* kind = nullptr;
    if (res.has_repose()) kind = &res.repose();
    else if (res.has_impact()) kind = &res.impact();
    else if (res.has_pulloff()) kind = &res.pulloff();
    std::string header = "job_id", row = std::to_string(id);
    auto add = [&](const google::protobuf::Message& m) {
      const auto* d = m.GetDescriptor();
      const auto* refl = m.GetReflection();
      for (int i = 0; i < d->field_count(); ++i) {
        const auto* f = d->field(i);
        if (f->is_repeated() || f->cpp_type() == google::protobuf::FieldDescriptor::CPPTYPE_MESSAGE) continue;
        header += "," + f->name();
        char text[64];
        switch (f->cpp_type()) {
          case google::protobuf::FieldDescriptor::CPPTYPE_DOUBLE: std::snprintf(text, sizeof text, "%.9g", refl->GetDouble(m, f)); break;
          case google::protobuf::FieldDescriptor::CPPTYPE_UINT64: std::snprintf(text, sizeof text, "%llu", static_cast<unsigned long long>(refl->GetUInt64(m, f))); break;
          case google::protobuf::FieldDescriptor::CPPTYPE_UINT32: std::snprintf(text, sizeof text, "%u", refl->GetUInt32(m, f)); break;
          case google::protobuf::FieldDescriptor::CPPTYPE_BOOL: std::snprintf(text, sizeof text, "%s", refl->GetBool(m, f) ? "true" : "false"); break;
          case google::protobuf::FieldDescriptor::CPPTYPE_ENUM: std::snprintf(text, sizeof text, "%s", refl->GetEnum(m, f)->name().c_str()); break;
          case google::protobuf::FieldDescriptor::CPPTYPE_STRING: std::snprintf(text, sizeof text, "%s", refl->GetString(m, f).c_str()); break;
          default: text[0] = 0;
        }
        row += std::string(",") + text;
      }
    };
    if (kind) add(*kind);
    add(res.stats());
    std::printf("%s\n%s\n", header.c_str(), row.c_str());
  } else {
    std::printf("%s\n", jobs::to_json(job.result(), true).c_str());
  }
  return kOk;
}

int cancel(const Remote& r, int64_t id) {
  v1::CancelJobRequest req;
  req.set_job_id(id);
  v1::CancelJobResponse resp;
  grpc::ClientContext ctx;
  prepare(ctx, r);
  const auto s = stub(r)->CancelJob(&ctx, req, &resp);
  if (!s.ok()) return fail(r, s);
  std::printf("job %lld: %s (%s)\n", static_cast<long long>(id), resp.accepted() ? "cancel accepted" : "not cancelled",
              v1::JobState_Name(resp.state()).c_str());
  return kOk;
}

int list(const Remote& r, const std::string& state, int64_t sweep, const std::string& kind) {
  v1::ListJobsRequest req;
  if (!state.empty()) {
    v1::JobState s;
    if (!v1::JobState_Parse(state, &s)) {
      std::fprintf(stderr, "snowpile: --state '%s' is not one of QUEUED, RUNNING, SUCCEEDED, FAILED, CANCELLED\n", state.c_str());
      return kBadInput;
    }
    req.set_state(s);
  }
  req.set_sweep_id(sweep);
  req.set_kind(kind);
  // Every page, so a script sees all jobs.
  v1::ListJobsResponse resp;
  auto client = stub(r);
  for (;;) {
    v1::ListJobsResponse page;
    grpc::ClientContext ctx;
    prepare(ctx, r);
    req.set_page_size(1000);
    const auto s = client->ListJobs(&ctx, req, &page);
    if (!s.ok()) return fail(r, s);
    for (auto& j : *page.mutable_jobs()) *resp.add_jobs() = std::move(j);
    if (page.next_page_after_id() == 0) break;
    req.set_page_after_id(page.next_page_after_id());
  }
  if (r.json) {
    std::printf("%s\n", jobs::to_json(resp, true).c_str());
    return kOk;
  }
  std::printf("%8s  %-8s  %-10s  %6s  %s\n", "id", "kind", "state", "done", "error");
  for (const auto& j : resp.jobs()) {
    std::printf("%8lld  %-8s  %-10s  %5.0f%%  %s\n", static_cast<long long>(j.id()), j.kind().c_str(),
                v1::JobState_Name(j.state()).c_str(), 100.0 * j.progress().fraction(), j.error().c_str());
  }
  return kOk;
}

int sweep(const Remote& r, const v1::JobSpec& base, const std::vector<std::string>& axes, bool zip, unsigned repeats,
          int64_t priority) {
  v1::SubmitSweepRequest req;
  *req.mutable_base() = base;
  for (const auto& text : axes) {
    const auto eq = text.find('=');
    if (eq == std::string::npos || eq == 0) {
      std::fprintf(stderr, "snowpile: --axis '%s' is not PATH=V1,V2,...\n", text.c_str());
      return kBadInput;
    }
    auto* axis = req.add_axes();
    axis->set_path(text.substr(0, eq));
    size_t start = eq + 1;
    while (start <= text.size()) {
      const auto comma = text.find(',', start);
      const auto value = text.substr(start, comma == std::string::npos ? std::string::npos : comma - start);
      if (!value.empty()) axis->add_values(value);
      if (comma == std::string::npos) break;
      start = comma + 1;
    }
  }
  req.set_mode(zip ? v1::SWEEP_ZIP : v1::SWEEP_GRID);
  req.set_repeats(repeats);
  req.set_priority(priority);
  v1::SubmitSweepResponse resp;
  grpc::ClientContext ctx;
  prepare(ctx, r);
  const auto s = stub(r)->SubmitSweep(&ctx, req, &resp);
  if (!s.ok()) return fail(r, s);
  if (r.json) {
    std::printf("%s\n", jobs::to_json(resp).c_str());
  } else {
    std::printf("sweep %lld: %d jobs\n", static_cast<long long>(resp.sweep_id()), resp.job_ids_size());
  }
  return kOk;
}

int export_sweep(const Remote& r, int64_t sweep_id, bool csv) {
  v1::GetSweepRequest req;
  req.set_sweep_id(sweep_id);
  v1::Sweep sweep;
  grpc::ClientContext ctx;
  prepare(ctx, r);
  const auto s = stub(r)->GetSweep(&ctx, req, &sweep);
  if (!s.ok()) return fail(r, s);
  if (!csv) {
    std::printf("%s\n", jobs::to_json(sweep, true).c_str());
    return kOk;
  }
  std::fputs(sweep_csv(sweep).c_str(), stdout);
  return kOk;
}

}  // namespace snowpile::client
