#pragma once
/// Named presets: spec files shipped in presets/ and embedded in the binary at
/// build time. A preset is data, not a code path.
#include <map>
#include <string>

namespace snowpile::jobs {

/// Preset name -> scene file (protobuf JSON of JobSpec).
const std::map<std::string, std::string>& presets();

}  // namespace snowpile::jobs
