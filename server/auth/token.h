#pragma once
/// Bearer tokens: reading the token file and comparing in constant time. The one
/// place the daemon and the web gateway decide whether a caller holds the token.
#include <string>
#include <string_view>

namespace snowpile::auth {

/// The first line of `path`. Throws std::runtime_error naming the file when it
/// is missing, unreadable or empty.
std::string read_token_file(const std::string& path);

/// Equal in time that depends only on `expected`'s length, not on how much matched.
bool constant_time_equal(std::string_view got, std::string_view expected);

/// Whether an "authorization" header value is "Bearer <token>".
bool bearer_matches(std::string_view header_value, std::string_view token);

}  // namespace snowpile::auth
