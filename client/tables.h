#pragma once
/// Tables people download: one function per table, shared by the CLI
/// (`snowpile export --csv`) and the web dashboard's CSV download.
#include <string>
#include <utility>
#include <vector>

#include "snowpile/v1/service.pb.h"

namespace snowpile::client {

/// One header line (job_id, each axis path, seed, state, metrics with units) and
/// one line per job of the sweep.
std::string sweep_csv(const v1::Sweep& sweep);

/// The rows of a run's timing breakdown: TimeBreakdown's fields that have a
/// time_section option, in result.proto's order, each with its section (the CLI's
/// table after a run and the dashboard's, through the gateway's /api/info).
std::vector<std::pair<const google::protobuf::FieldDescriptor*, v1::TimeSection>> time_sections();

}  // namespace snowpile::client
