// snowpiled: the snowpile daemon. Serves snowpile.v1.Snowpile, the standard gRPC
// health and reflection services, runs jobs on worker threads and keeps every
// job and result in a SQLite file.
#include <grpcpp/ext/proto_server_reflection_plugin.h>
#include <grpcpp/grpcpp.h>
#include <grpcpp/health_check_service_interface.h>
#include <spdlog/sinks/basic_file_sink.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <arpa/inet.h>
#include <netinet/in.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <thread>
#include <vector>

#include "server/auth/token.h"
#include "server/dem/io/particles_io.h"
#include "server/jobs/field_path.h"
#include "server/rpc/service.h"

namespace {

std::atomic<int> g_signal{0};
void on_signal(int sig) { g_signal.store(sig); }

std::string default_state_dir() {
  if (const char* xdg = std::getenv("XDG_STATE_HOME"); xdg && *xdg) return std::string(xdg) + "/snowpile";
  if (const char* home = std::getenv("HOME"); home && *home) return std::string(home) + "/.local/state/snowpile";
  return "./snowpile-state";
}

// Only literal loopback addresses count: a host name such as "127.example.com"
// may resolve anywhere.
bool is_loopback(const std::string& listen) {
  const auto colon = listen.rfind(':');
  if (colon == std::string::npos) return false;
  std::string host = listen.substr(0, colon);
  if (host == "localhost") return true;
  if (host.size() > 2 && host.front() == '[' && host.back() == ']') host = host.substr(1, host.size() - 2);
  in_addr v4{};
  if (inet_pton(AF_INET, host.c_str(), &v4) == 1) return (ntohl(v4.s_addr) >> 24) == 127;
  in6_addr v6{};
  return inet_pton(AF_INET6, host.c_str(), &v6) == 1 && IN6_IS_ADDR_LOOPBACK(&v6);
}

// The port of an address:port, as typed: gRPC took 127.0.0.1:99999 as port 34463
// (99999 - 65536) and listened there.
bool port_in_range(const std::string& listen) {
  const auto colon = listen.rfind(':');
  return colon != std::string::npos && snowpile::jobs::whole_number(listen.substr(colon + 1), 0, 65535).has_value();
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"snowpiled: the snowpile daemon (gRPC service, job queue, SQLite store)"};
  std::string listen = "127.0.0.1:50051", db_path, token_file, log_level = "info", output_root, log_file;
  std::string tls_cert, tls_key;
  int workers = 1, threads_per_job = 0;
  double checkpoint_interval_s = 60.0;
  app.set_config("--config", "", "a config file (TOML or INI: the long flag names as keys)");
  app.add_option("--listen", listen, "address:port (default 127.0.0.1:50051; port 0 picks a free one and prints it)");
  app.add_option("--db", db_path, "SQLite file (default $XDG_STATE_HOME/snowpile/snowpile.db)");
  app.add_option("--workers", workers, "jobs run at once (default 1)")->check(CLI::Range(1, 256));
  app.add_option("--threads-per-job", threads_per_job, "threads of each job's force loop (default: the spec's)")
      ->check(CLI::Range(0, 256));
  app.add_option("--token-file", token_file, "file holding the bearer token every call must carry");
  app.add_option("--tls-cert", tls_cert, "PEM certificate chain: serve TLS");
  app.add_option("--tls-key", tls_key, "PEM private key of --tls-cert");
  app.add_option("--log-file", log_file, "also log here (default: <db folder>/snowpiled.log)");
  app.add_option("--output-root", output_root, "particle files of repose jobs go to <root>/<job id>/ (default: <db folder>/output; 'none': none)");
  app.add_option("--checkpoint-interval-s", checkpoint_interval_s,
                 "wall seconds between checkpoints of a running repose job, which a restart resumes from")
      ->check(CLI::Range(0.1, 86400.0));
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error"}));
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;  // bad input exits 2, as the CLI's does
  }
  if (!port_in_range(listen)) {
    std::fprintf(stderr, "snowpiled: --listen %s: the port must be a whole number in [0, 65535] (0: any free one)\n",
                 listen.c_str());
    return 2;
  }

  try {
    if (db_path.empty()) {
      std::filesystem::create_directories(default_state_dir());
      db_path = default_state_dir() + "/snowpile.db";
    }
    if (output_root.empty()) output_root = (std::filesystem::path(db_path).parent_path() / "output").string();
    if (output_root == "none") output_root.clear();
    // Checked at start: otherwise every repose job would fail on its first step.
    if (const auto why = output_root.empty() ? "" : snowpile::dem::make_output_folder(output_root); !why.empty()) {
      std::fprintf(stderr, "snowpiled: --output-root %s\n", why.c_str());
      return 2;
    }
    if (log_file.empty()) log_file = (std::filesystem::path(db_path).parent_path() / "snowpiled.log").string();
    // One named logger per subsystem, all to stderr and the log file.
    std::vector<spdlog::sink_ptr> sinks{std::make_shared<spdlog::sinks::stderr_color_sink_mt>(),
                                        std::make_shared<spdlog::sinks::basic_file_sink_mt>(log_file)};
    for (const char* name : {"rpc", "jobs", "store"}) {
      spdlog::register_logger(std::make_shared<spdlog::logger>(name, sinks.begin(), sinks.end()));
    }
    spdlog::set_level(spdlog::level::from_str(log_level));
    auto log = spdlog::get("rpc");
    std::string token;
    if (!token_file.empty()) {
      try {
        token = snowpile::auth::read_token_file(token_file);
      } catch (const std::exception& e) {
        std::fprintf(stderr, "snowpiled: --token-file: %s\n", e.what());
        return 2;
      }
    }
    if (!is_loopback(listen) && token.empty()) {
      std::fprintf(stderr, "snowpiled: --listen %s is not a loopback address: give --token-file\n", listen.c_str());
      return 2;
    }
    if (tls_cert.empty() != tls_key.empty()) {
      std::fprintf(stderr, "snowpiled: --tls-cert and --tls-key go together\n");
      return 2;
    }
    snowpile::store::JobStore store(db_path);
    spdlog::get("store")->info("opened {} (schema {})", db_path, store.schema_version());
    snowpile::jobs::JobQueue queue(store, {workers, 1.0, output_root, threads_per_job, checkpoint_interval_s});
    snowpile::rpc::SnowpileService service(queue, token);

    grpc::EnableDefaultHealthCheckService(true);
    grpc::reflection::InitProtoReflectionServerBuilderPlugin();
    grpc::ServerBuilder builder;
    // A job spec is a few kB: a request above 1 MiB is refused (RESOURCE_EXHAUSTED).
    builder.SetMaxReceiveMessageSize(1 << 20);
    int port = 0;
    std::shared_ptr<grpc::ServerCredentials> credentials = grpc::InsecureServerCredentials();
    if (!tls_cert.empty()) {
      auto read = [](const std::string& path) {
        std::ifstream in(path);
        if (!in) throw std::runtime_error("cannot read '" + path + "'");
        return std::string(std::istreambuf_iterator<char>(in), {});
      };
      grpc::SslServerCredentialsOptions tls;
      tls.pem_key_cert_pairs.push_back({read(tls_key), read(tls_cert)});
      credentials = grpc::SslServerCredentials(tls);
    }
    builder.AddListeningPort(listen, credentials, &port);
    builder.RegisterService(&service);
    auto server = builder.BuildAndStart();
    if (!server || port == 0) {
      std::fprintf(stderr, "snowpiled: cannot listen on %s\n", listen.c_str());
      return 3;
    }
    const std::string host = listen.substr(0, listen.rfind(':'));
    std::printf("snowpiled listening on %s:%d (db %s, %d workers)\n", host.c_str(), port, db_path.c_str(), workers);
    std::fflush(stdout);
    log->info("listening on {}:{}, db {}", host, port, db_path);

    std::signal(SIGTERM, on_signal);
    std::signal(SIGINT, on_signal);
    while (g_signal.load() == 0) std::this_thread::sleep_for(std::chrono::milliseconds(100));
    log->info("signal {}: stopping", g_signal.load());
    // Stop taking calls (watchers get up to 2 s), then stop the workers; running
    // jobs go back to QUEUED and run again at the next start.
    server->Shutdown(std::chrono::system_clock::now() + std::chrono::seconds(2));
    queue.shutdown();
    log->info("stopped cleanly");
    return 0;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "snowpiled: %s\n", e.what());
    return 1;
  }
}
