#pragma once
/// Tables people download: one function per table, shared by the CLI
/// (`snowpile export --csv`) and the web dashboard's CSV download.
#include <string>

#include "snowpile/v1/service.pb.h"

namespace snowpile::client {

/// One header line (job_id, each axis path, seed, state, metrics with units) and
/// one line per job of the sweep.
std::string sweep_csv(const v1::Sweep& sweep);

}  // namespace snowpile::client
