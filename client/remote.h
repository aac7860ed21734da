#pragma once
/// The CLI's service commands: a gRPC client of snowpiled.
#include <string>
#include <vector>

#include "snowpile/v1/spec.pb.h"

namespace snowpile::client {

struct Remote {
  std::string server = "127.0.0.1:50051";
  std::string token;
  std::string tls_ca_file;  // PEM roots: talk TLS to a daemon started with --tls-cert
  bool json = false;
};

/// Each returns the process exit code: 0 ok, 2 bad input (or too large), 3 server
/// unreachable, 4 job failed, 5 not authorized (no or wrong token).
int submit(const Remote& r, const v1::JobSpec& spec, int64_t priority, bool rerun, bool watch);
int status(const Remote& r, int64_t id);
int watch(const Remote& r, int64_t id);
int result(const Remote& r, int64_t id, bool csv);
int cancel(const Remote& r, int64_t id);
int list(const Remote& r, const std::string& state, int64_t sweep, const std::string& kind);
/// axes: "PATH=V1,V2,..." each.
int sweep(const Remote& r, const v1::JobSpec& base, const std::vector<std::string>& axes, bool zip, unsigned repeats,
          int64_t priority);
int export_sweep(const Remote& r, int64_t sweep_id, bool csv);

}  // namespace snowpile::client
