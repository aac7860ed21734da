// libFuzzer target: the spec boundary (server/jobs/spec.cpp). Any bytes go
// through the JSON parser, the thesis defaults and validation, and, when
// accepted, back to canonical JSON that must parse to the same spec. A refusal
// must be a SpecError naming a field; anything else (a crash, a hang, another
// exception, a sanitizer report) is a bug.
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>

#include "server/jobs/spec.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const auto spec = snowpile::jobs::parse_spec_json(text);
    const auto canonical = snowpile::jobs::canonicalize(spec);
    const std::string json = snowpile::jobs::to_json(canonical);
    const auto again = snowpile::jobs::canonicalize(snowpile::jobs::parse_spec_json(json));
    if (snowpile::jobs::to_json(again) != json) {
      std::fprintf(stderr, "canonical spec is not a fixed point:\n%s\n%s\n", json.c_str(),
                   snowpile::jobs::to_json(again).c_str());
      std::abort();
    }
  } catch (const snowpile::jobs::SpecError& e) {
    if (std::string(e.what()).empty()) std::abort();  // a refusal must say why
  }
  return 0;
}
