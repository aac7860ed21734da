// snowpile-web: the dashboard, as a gRPC client of snowpiled.
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <CLI/CLI.hpp>
#include <csignal>
#include <cstdio>
#include <thread>

#include "server/auth/token.h"
#include "web/gateway.h"

namespace {
snowpile::web::Gateway* g_gateway = nullptr;
void on_signal(int) {
  if (g_gateway) g_gateway->stop();
}
}  // namespace

int main(int argc, char** argv) {
  CLI::App app{
      "snowpile-web: a dashboard of a snowpiled daemon's jobs and sweeps.\n"
      "Open http://<listen>/ in a browser. Without --token-file it is read-only: requests that would\n"
      "submit or cancel get 403. With it, the browser must present the same token to change anything."};
  std::string listen = "127.0.0.1:8080", token_file, log_level = "info";
  snowpile::web::GatewayOptions options;
  options.server = std::getenv("SNOWPILE_SERVER") ? std::getenv("SNOWPILE_SERVER") : "127.0.0.1:50051";
  options.static_dir = SNOWPILE_WEB_STATIC_DIR;
  app.add_option("--listen", listen, "address:port to serve on (default 127.0.0.1:8080; port 0 picks a free one)");
  app.add_option("--server", options.server, "the snowpiled daemon (default $SNOWPILE_SERVER or 127.0.0.1:50051)");
  app.add_option("--token-file", token_file, "the daemon's bearer token; without it the dashboard is read-only");
  app.add_option("--static-dir", options.static_dir, "the dashboard's files (default: the build's web/static)");
  app.add_option("--poll-interval-s", options.poll_interval_s, "how often live views look at the daemon")
      ->check(CLI::Range(0.05, 60.0));
  app.add_option("--log-level", log_level, "trace, debug, info, warn, error")
      ->check(CLI::IsMember({"trace", "debug", "info", "warn", "error"}));
  try {
    app.parse(argc, argv);
  } catch (const CLI::ParseError& e) {
    const int code = app.exit(e);
    return code == 0 ? 0 : 2;  // bad input exits 2, as snowpile's and snowpiled's do
  }

  spdlog::register_logger(std::make_shared<spdlog::logger>("web", std::make_shared<spdlog::sinks::stderr_color_sink_mt>()));
  spdlog::set_level(spdlog::level::from_str(log_level));
  try {
    if (!token_file.empty()) options.token = snowpile::auth::read_token_file(token_file);
    const auto colon = listen.rfind(':');
    if (colon == std::string::npos) throw std::runtime_error("--listen '" + listen + "' is not address:port");
    std::string host = listen.substr(0, colon);
    if (host.size() > 2 && host.front() == '[') host = host.substr(1, host.size() - 2);
    const int port = std::stoi(listen.substr(colon + 1));
    if (port < 0 || port > 65535) throw std::runtime_error("--listen port " + std::to_string(port) + " is outside [0, 65535]");
    snowpile::web::Gateway gateway(options);
    const int bound = gateway.bind(host, port);
    if (bound <= 0) throw std::runtime_error("cannot listen on " + listen);
    std::printf("snowpile-web listening on http://%s:%d/ (daemon %s%s)\n", host.c_str(), bound, options.server.c_str(),
                options.token.empty() ? ", read-only" : "");
    std::fflush(stdout);
    g_gateway = &gateway;
    std::signal(SIGTERM, on_signal);
    std::signal(SIGINT, on_signal);
    gateway.serve();
    g_gateway = nullptr;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "snowpile-web: %s\n", e.what());
    return 2;
  }
  return 0;
}
