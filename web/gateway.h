#pragma once
/// snowpile-web: serves the dashboard's static files and a JSON / Server-Sent
/// Events view of a snowpiled daemon, as a gRPC client of it. The browser never
/// sees the daemon's token; without one, requests that would change state get 403.
#include <atomic>
#include <memory>
#include <string>

#include "snowpile/v1/service.grpc.pb.h"

namespace httplib {
class Server;
}

namespace snowpile::web {

struct GatewayOptions {
  std::string server = "127.0.0.1:50051";  // the daemon
  std::string token;                        // the daemon's bearer token; empty: read-only dashboard
  std::string static_dir;                   // index.html and its scripts
  double poll_interval_s = 1.0;             // how often /api/events looks at the job list
};

class Gateway {
 public:
  explicit Gateway(GatewayOptions options);
  ~Gateway();

  /// Binds `host:port` (port 0: a free one) and returns the port.
  int bind(const std::string& host, int port);
  /// Serves until stop(); blocks.
  void serve();
  void stop();

 private:
  void routes();
  void prepare(grpc::ClientContext& context) const;
  /// One unary call to the daemon with the gateway's deadline and token.
  template <class Request, class Response>
  grpc::Status call(grpc::Status (v1::Snowpile::Stub::*method)(grpc::ClientContext*, const Request&, Response*),
                    const Request& request, Response* response) const {
    grpc::ClientContext context;
    prepare(context);
    return (stub_.get()->*method)(&context, request, response);
  }

  GatewayOptions options_;
  std::unique_ptr<v1::Snowpile::Stub> stub_;
  std::unique_ptr<httplib::Server> http_;
  std::atomic<bool> stopping_{false};
};

}  // namespace snowpile::web
