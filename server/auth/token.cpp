#include "server/auth/token.h"

#include <fstream>
#include <stdexcept>

namespace snowpile::auth {

std::string read_token_file(const std::string& path) {
  std::ifstream in(path);
  std::string token;
  if (!in || !std::getline(in, token) || token.empty()) {
    throw std::runtime_error("token file '" + path + "' is missing, unreadable or empty");
  }
  return token;
}

bool constant_time_equal(std::string_view got, std::string_view expected) {
  unsigned char diff = got.size() == expected.size() ? 0 : 1;
  for (size_t i = 0; i < expected.size(); ++i) {
    diff |= static_cast<unsigned char>(expected[i] ^ (i < got.size() ? got[i] : 0));
  }
  return diff == 0;
}

bool bearer_matches(std::string_view header_value, std::string_view token) {
  constexpr std::string_view kScheme = "Bearer ";
  if (token.empty() || header_value.substr(0, kScheme.size()) != kScheme) return false;
  return constant_time_equal(header_value.substr(kScheme.size()), token);
}

}  // namespace snowpile::auth
