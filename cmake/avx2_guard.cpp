// Linked into every target when SNOWPILE_AVX2 is on, and compiled without AVX
// itself: the rest of the build uses AVX2 instructions, and on a CPU without
// them a binary would die of SIGILL, before main, with no word of why. The
// constructor runs before the others (priority 101, the first one not reserved).
#include <cstdio>
#include <cstdlib>

namespace {

[[gnu::constructor(101)]] void require_avx2() {
  __builtin_cpu_init();
  if (__builtin_cpu_supports("avx2")) return;
  std::fputs(
      "snowpile was built with SNOWPILE_AVX2=ON and this CPU has no AVX2: configure again with "
      "-DSNOWPILE_AVX2=OFF (the results are the same to the bit, only slower)\n",
      stderr);
  std::_Exit(70);
}

}  // namespace
