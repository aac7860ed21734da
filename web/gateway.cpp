#include "web/gateway.h"

#include <google/protobuf/struct.pb.h>
#include <google/protobuf/util/json_util.h>
#include <grpcpp/grpcpp.h>
#include <httplib.h>
#include <spdlog/spdlog.h>

#include <charconv>
#include <chrono>
#include <limits>
#include <thread>
#include <variant>

#include "client/tables.h"
#include "server/auth/token.h"

namespace snowpile::web {

namespace {

// The browser reads the proto's own field names (DESIGN.md, "The schema is the contract").
std::string to_json(const google::protobuf::Message& message) {
  google::protobuf::util::JsonPrintOptions options;
  options.always_print_primitive_fields = true;
  options.preserve_proto_field_names = true;
  std::string out;
  (void)google::protobuf::util::MessageToJsonString(message, &out, options);
  return out;
}

// /api/info's body: whether the dashboard may change anything (never the token
// itself), the daemon's address, and TimeBreakdown's sections in result.proto's
// order as their time_section options name them ([{"field": "force_s", "name":
// "force", "holds": ..., "part_of": ""}, ...]), so that the dashboard's table and
// the CLI's come from one place. A Struct, so that the printer escapes every string.
std::string info_json(const GatewayOptions& options) {
  google::protobuf::Struct info;
  auto& fields = *info.mutable_fields();
  fields["read_only"].set_bool_value(options.token.empty());
  fields["server"].set_string_value(options.server);
  auto& sections = *fields["time_sections"].mutable_list_value();
  for (const auto& [field, section] : client::time_sections()) {
    auto& row = *sections.add_values()->mutable_struct_value();
    (void)google::protobuf::util::JsonStringToMessage(to_json(section), &row);
    (*row.mutable_fields())["field"].set_string_value(field->name());
  }
  return to_json(info);
}

std::string error_json(const std::string& message) {
  std::string escaped;
  for (char c : message) {
    if (c == '"' || c == '\\') escaped += '\\';
    if (static_cast<unsigned char>(c) < 0x20) continue;
    escaped += c;
  }
  return "{\"error\":\"" + escaped + "\"}";
}

int http_status(grpc::StatusCode code) {
  switch (code) {
    case grpc::StatusCode::OK: return 200;
    case grpc::StatusCode::INVALID_ARGUMENT: return 400;
    case grpc::StatusCode::NOT_FOUND: return 404;
    case grpc::StatusCode::RESOURCE_EXHAUSTED: return 413;
    case grpc::StatusCode::PERMISSION_DENIED: return 403;
    case grpc::StatusCode::UNAVAILABLE:
    case grpc::StatusCode::DEADLINE_EXCEEDED: return 504;
    default: return 502;  // the daemon failed or refused the gateway (a wrong token)
  }
}

void reply(httplib::Response& res, const grpc::Status& status, const google::protobuf::Message& message) {
  if (status.ok()) {
    res.set_content(to_json(message), "application/json");
  } else {
    res.status = http_status(status.error_code());
    res.set_content(error_json(status.error_message()), "application/json");
  }
}

void refuse(httplib::Response& res, int code, const std::string& message) {
  res.status = code;
  res.set_content(error_json(message), "application/json");
}

// A whole number from a URL, all of `text`, within [lo, hi] (the range of the
// proto field it fills; the daemon checks its own limits after): the value, or
// the error that names the field and the range.
std::variant<int64_t, std::string> whole_number(const std::string& field, const std::string& text, int64_t lo,
                                                int64_t hi) {
  int64_t value = 0;
  const auto [end, error] = std::from_chars(text.data(), text.data() + text.size(), value);
  if (error == std::errc() && end == text.data() + text.size() && value >= lo && value <= hi) return value;
  return field + " = '" + text + "' is not a whole number in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]";
}

constexpr int64_t kMaxId = std::numeric_limits<int64_t>::max();

// The id in a route's path (its digits matched by `(\d+)`): false, with a 400
// sent, when it does not fit a job or sweep id.
bool id_of(const httplib::Request& req, httplib::Response& res, const std::string& field, int64_t& id) {
  auto parsed = whole_number(field, req.matches[1].str(), 0, kMaxId);
  if (auto* error = std::get_if<std::string>(&parsed)) {
    refuse(res, 400, *error);
    return false;
  }
  id = std::get<int64_t>(parsed);
  return true;
}

// Query parameters of /api/jobs and /api/events as a ListJobs request; an
// empty string when they are valid, else the error naming the parameter.
std::string list_request(const httplib::Request& req, v1::ListJobsRequest& out) {
  if (req.has_param("state") && !req.get_param_value("state").empty()) {
    v1::JobState state;
    if (!v1::JobState_Parse(req.get_param_value("state"), &state)) {
      return "state = '" + req.get_param_value("state") +
             "' is not a job state: allowed QUEUED, RUNNING, SUCCEEDED, FAILED, CANCELLED";
    }
    out.set_state(state);
  }
  const auto number = [&](const char* name, int64_t lo, int64_t hi, auto set) -> std::string {
    if (!req.has_param(name) || req.get_param_value(name).empty()) return "";
    auto parsed = whole_number(name, req.get_param_value(name), lo, hi);
    if (auto* error = std::get_if<std::string>(&parsed)) return *error;
    set(std::get<int64_t>(parsed));
    return "";
  };
  constexpr int64_t kInt32Min = std::numeric_limits<int32_t>::min(), kInt32Max = std::numeric_limits<int32_t>::max();
  for (const auto& error : {number("sweep", 0, kMaxId, [&](int64_t v) { out.set_sweep_id(v); }),
                            number("page_size", kInt32Min, kInt32Max,
                                   [&](int64_t v) { out.set_page_size(static_cast<int32_t>(v)); }),
                            number("after", 0, kMaxId, [&](int64_t v) { out.set_page_after_id(v); })}) {
    if (!error.empty()) return error;
  }
  if (req.has_param("kind")) out.set_kind(req.get_param_value("kind"));
  return "";
}

bool write_event(httplib::DataSink& sink, const std::string& data) {
  const std::string frame = "data: " + data + "\n\n";
  return sink.write(frame.data(), frame.size());
}

}  // namespace

Gateway::Gateway(GatewayOptions options)
    : options_(std::move(options)),
      stub_(v1::Snowpile::NewStub(grpc::CreateChannel(options_.server, grpc::InsecureChannelCredentials()))),
      http_(std::make_unique<httplib::Server>()) {
  // Each open event stream holds a thread: room for many dashboards.
  http_->new_task_queue = [] { return new httplib::ThreadPool(64); };
  http_->set_payload_max_length(1 << 20);  // a job spec is a few kB
  // A handler that throws answers in the API's JSON, saying what went wrong.
  http_->set_exception_handler([](const httplib::Request& req, httplib::Response& res, std::exception_ptr thrown) {
    std::string what = "an unknown error";
    try {
      std::rethrow_exception(thrown);
    } catch (const std::exception& e) {
      what = e.what();
    } catch (...) {
    }
    refuse(res, 500, req.method + " " + req.path + " failed: " + what);
  });
  routes();
}

Gateway::~Gateway() { stop(); }

int Gateway::bind(const std::string& host, int port) {
  if (port == 0) return http_->bind_to_any_port(host);
  return http_->bind_to_port(host, port) ? port : -1;
}

void Gateway::serve() { http_->listen_after_bind(); }

void Gateway::stop() {
  stopping_ = true;
  if (http_->is_running()) http_->stop();
}

void Gateway::prepare(grpc::ClientContext& context) const {
  context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(30));
  if (!options_.token.empty()) context.AddMetadata("authorization", "Bearer " + options_.token);
}

void Gateway::routes() {
  auto& http = *http_;
  auto log = spdlog::get("web");
  http.set_default_headers({{"X-Content-Type-Options", "nosniff"},
                            {"Content-Security-Policy", "default-src 'self'; img-src 'self' data:"},
                            {"Cache-Control", "no-store"}});
  if (!options_.static_dir.empty() && !http.set_mount_point("/", options_.static_dir)) {
    throw std::runtime_error("--static-dir '" + options_.static_dir + "' is not a folder");
  }
  http.set_logger([log](const httplib::Request& req, const httplib::Response& res) {
    if (log) log->debug("{} {} -> {}", req.method, req.path, res.status);
  });

  http.Get("/api/info", [this](const httplib::Request&, httplib::Response& res) {
    res.set_content(info_json(options_), "application/json");
  });

  http.Get("/api/jobs", [this](const httplib::Request& req, httplib::Response& res) {
    v1::ListJobsRequest request;
    if (const auto error = list_request(req, request); !error.empty()) return refuse(res, 400, error);
    v1::ListJobsResponse response;
    reply(res, call(&v1::Snowpile::Stub::ListJobs, request, &response), response);
  });

  http.Get(R"(/api/jobs/(\d+))", [this](const httplib::Request& req, httplib::Response& res) {
    v1::GetJobRequest request;
    int64_t id = 0;
    if (!id_of(req, res, "job_id", id)) return;
    request.set_job_id(id);
    v1::Job job;
    reply(res, call(&v1::Snowpile::Stub::GetJob, request, &job), job);
  });

  http.Get(R"(/api/jobs/(\d+)/particles)", [this](const httplib::Request& req, httplib::Response& res) {
    v1::GetParticlesRequest request;
    int64_t id = 0;
    if (!id_of(req, res, "job_id", id)) return;
    request.set_job_id(id);
    if (req.has_param("max")) {
      auto max = whole_number("max", req.get_param_value("max"), 0, std::numeric_limits<uint32_t>::max());
      if (auto* error = std::get_if<std::string>(&max)) return refuse(res, 400, *error + " (particles)");
      request.set_max_particles(static_cast<uint32_t>(std::get<int64_t>(max)));
    }
    v1::Particles particles;
    reply(res, call(&v1::Snowpile::Stub::GetParticles, request, &particles), particles);
  });

  // A job's progress as Server-Sent Events (the JobEvent JSON), until it ends.
  http.Get(R"(/api/jobs/(\d+)/events)", [this](const httplib::Request& req, httplib::Response& res) {
    int64_t id = 0;
    if (!id_of(req, res, "job_id", id)) return;
    res.set_chunked_content_provider("text/event-stream", [this, id](size_t, httplib::DataSink& sink) {
      // Streams of a few seconds each, so that a dashboard that went away while
      // the job waited in the queue frees its thread.
      while (!stopping_ && sink.is_writable()) {
        v1::WatchJobRequest request;
        request.set_job_id(id);
        grpc::ClientContext context;
        prepare(context);
        context.set_deadline(std::chrono::system_clock::now() + std::chrono::seconds(5));
        auto reader = stub_->WatchJob(&context, request);
        v1::JobEvent event;
        bool final = false;
        while (!stopping_ && reader->Read(&event)) {
          if (!write_event(sink, to_json(event))) {
            context.TryCancel();
            break;
          }
          final = event.final();
        }
        const auto status = reader->Finish();
        if (final || (!status.ok() && status.error_code() != grpc::StatusCode::DEADLINE_EXCEEDED &&
                      status.error_code() != grpc::StatusCode::CANCELLED)) {
          if (!status.ok()) write_event(sink, error_json(status.error_message()));
          break;
        }
      }
      sink.done();
      return true;
    });
  });

  // The job list (as GET /api/jobs with the same filters) whenever it changes.
  http.Get("/api/events", [this](const httplib::Request& req, httplib::Response& res) {
    v1::ListJobsRequest request;
    if (const auto error = list_request(req, request); !error.empty()) return refuse(res, 400, error);
    res.set_chunked_content_provider("text/event-stream", [this, request](size_t, httplib::DataSink& sink) {
      std::string last;
      auto quiet_since = std::chrono::steady_clock::now();
      while (!stopping_ && sink.is_writable()) {
        v1::ListJobsResponse response;
        const auto status = call(&v1::Snowpile::Stub::ListJobs, request, &response);
        const std::string now = status.ok() ? to_json(response) : error_json(status.error_message());
        bool ok = true;
        if (now != last) {
          ok = write_event(sink, now);
          last = now;
          quiet_since = std::chrono::steady_clock::now();
        } else if (std::chrono::steady_clock::now() - quiet_since > std::chrono::seconds(10)) {
          ok = sink.write(": keep-alive\n\n", 14);  // finds a dashboard that went away
          quiet_since = std::chrono::steady_clock::now();
        }
        if (!ok) break;
        std::this_thread::sleep_for(std::chrono::duration<double>(options_.poll_interval_s));
      }
      sink.done();
      return true;
    });
  });

  http.Get(R"(/api/sweeps/(\d+))", [this](const httplib::Request& req, httplib::Response& res) {
    v1::GetSweepRequest request;
    int64_t id = 0;
    if (!id_of(req, res, "sweep_id", id)) return;
    request.set_sweep_id(id);
    v1::Sweep sweep;
    reply(res, call(&v1::Snowpile::Stub::GetSweep, request, &sweep), sweep);
  });

  http.Get(R"(/api/sweeps/(\d+)\.csv)", [this](const httplib::Request& req, httplib::Response& res) {
    v1::GetSweepRequest request;
    int64_t id = 0;
    if (!id_of(req, res, "sweep_id", id)) return;
    request.set_sweep_id(id);
    v1::Sweep sweep;
    const auto status = call(&v1::Snowpile::Stub::GetSweep, request, &sweep);
    if (!status.ok()) return reply(res, status, sweep);
    res.set_header("Content-Disposition", "attachment; filename=\"sweep-" + req.matches[1].str() + ".csv\"");
    res.set_content(client::sweep_csv(sweep), "text/csv");
  });

  // Requests that change state: only with a token configured, and only from a
  // caller that presents it (the browser asks its user; the gateway never sends it).
  auto authorized = [this](const httplib::Request& req, httplib::Response& res) {
    if (options_.token.empty()) {
      refuse(res, 403, "read-only dashboard: snowpile-web was started without --token-file");
      return false;
    }
    if (!auth::bearer_matches(req.get_header_value("Authorization"), options_.token)) {
      refuse(res, 403, "this request changes state: send Authorization: Bearer <the daemon's token>");
      return false;
    }
    return true;
  };
  auto parse = [](const httplib::Request& req, httplib::Response& res, google::protobuf::Message& message) {
    const auto status = google::protobuf::util::JsonStringToMessage(req.body, &message);
    if (!status.ok()) refuse(res, 400, "request body: " + std::string(status.message()));
    return status.ok();
  };

  http.Post("/api/jobs", [this, authorized, parse](const httplib::Request& req, httplib::Response& res) {
    v1::SubmitJobRequest request;
    if (!authorized(req, res) || !parse(req, res, request)) return;
    v1::SubmitJobResponse response;
    reply(res, call(&v1::Snowpile::Stub::SubmitJob, request, &response), response);
  });

  http.Post("/api/sweeps", [this, authorized, parse](const httplib::Request& req, httplib::Response& res) {
    v1::SubmitSweepRequest request;
    if (!authorized(req, res) || !parse(req, res, request)) return;
    v1::SubmitSweepResponse response;
    reply(res, call(&v1::Snowpile::Stub::SubmitSweep, request, &response), response);
  });

  http.Post(R"(/api/jobs/(\d+)/cancel)", [this, authorized](const httplib::Request& req, httplib::Response& res) {
    if (!authorized(req, res)) return;
    v1::CancelJobRequest request;
    int64_t id = 0;
    if (!id_of(req, res, "job_id", id)) return;
    request.set_job_id(id);
    v1::CancelJobResponse response;
    reply(res, call(&v1::Snowpile::Stub::CancelJob, request, &response), response);
  });

  // Any other method that could change state: refused the same way.
  auto other = [authorized](const httplib::Request& req, httplib::Response& res) {
    if (authorized(req, res)) refuse(res, 404, req.method + " " + req.path + " is not part of the dashboard's API");
  };
  http.Post(".*", other);
  http.Put(".*", other);
  http.Patch(".*", other);
  http.Delete(".*", other);
}

}  // namespace snowpile::web
