#pragma once
/// Field paths into protobuf messages ("impact.normal_speed_m_s",
/// "repose.interactions[0].work_of_adhesion_j_m2"): the one way CLI overrides and
/// sweep axes address a parameter.
#include <google/protobuf/message.h>

#include <cstdint>
#include <optional>
#include <string>

namespace snowpile::jobs {

/// Sets the field at `path` from its text form (numbers, true/false, enum names).
/// Returns an empty string on success, else an error that names the path.
std::string set_field(google::protobuf::Message& root, const std::string& path, const std::string& value);

/// The whole number `text` spells, all of it and exactly (no exponent), when it
/// lies in [lo, hi]: the CLI's and the daemon's integer options read through it.
std::optional<int64_t> whole_number(const std::string& text, int64_t lo, int64_t hi);

/// Reads the field at `path` as text; empty optional-like: returns false if absent.
bool get_field(const google::protobuf::Message& root, const std::string& path, std::string& value,
               std::string& error);

}  // namespace snowpile::jobs
