#pragma once
/// The natural logarithm and exponential in plain IEEE arithmetic, without
/// branches, calls or tables, so that a loop over bodies calling them vectorises
/// (`#pragma omp simd`), and each lane gives the same bits as a scalar call
/// (IEEE operations in a fixed order; the default builds have no fused
/// multiply-adds: -mno-fma). glibc's exp and log are calls a body: in the thesis
/// scene's early pour the drag's pair of them was a fifth of the work
/// (docs/performance.md, eighteenth round).
///
/// Both reduce the argument by a power of two and sum a Taylor series on what
/// is left; the relative error is a few units in the last place (unit test
/// ExpLog.*, against glibc).
#include <array>
#include <bit>
#include <cstddef>
#include <cstdint>

namespace snowpile::dem {

namespace exp_log_detail {
// ln 2 in two parts: the high part has its low 21 bits zero, so that k ln2_hi is
// exact for any integer |k| < 2^21 (Cody and Waite's reduction).
inline constexpr double kLn2Hi = 6.93147180369123816490e-01;  // 0x3FE62E42FEE00000
inline constexpr double kLn2Lo = 1.90821492927058770002e-10;
inline constexpr double kLog2E = 1.44269504088896338700;
// 1.5 * 2^52: adding it rounds a double below 2^51 to the nearest integer, which
// then stands in its low mantissa bits.
inline constexpr double kRoundingShift = 6755399441055744.0;
inline constexpr double kSqrt2 = 1.41421356237309504880;

// c[0] x^(N-1) + ... + c[N-1] by Horner's rule, unrolled (a loop inside the
// callers' loops over bodies would keep those from vectorising).
template <size_t N>
[[gnu::always_inline]] inline double horner(double x, const std::array<double, N>& c) {
  double sum = c[0];
#pragma GCC unroll 16
  for (size_t i = 1; i < N; ++i) sum = sum * x + c[i];
  return sum;
}

// 1/19, 1/17, ..., 1/3: atanh's series after its first term, in s^2.
inline constexpr std::array<double, 9> kAtanhSeries = {1.0 / 19.0, 1.0 / 17.0, 1.0 / 15.0, 1.0 / 13.0, 1.0 / 11.0,
                                                       1.0 / 9.0,  1.0 / 7.0,  1.0 / 5.0,  1.0 / 3.0};
// 1/13!, 1/12!, ..., 1/2!: e^r's series after its first two terms.
inline constexpr std::array<double, 12> kExpSeries = {
    1.0 / 6227020800.0, 1.0 / 479001600.0, 1.0 / 39916800.0, 1.0 / 3628800.0, 1.0 / 362880.0, 1.0 / 40320.0,
    1.0 / 5040.0,       1.0 / 720.0,       1.0 / 120.0,      1.0 / 24.0,      1.0 / 6.0,      0.5};
}  // namespace exp_log_detail

/// ln x for normal positive finite x. For 0, subnormals, infinities and NaN the
/// result is meaningless (no trap): callers select it away.
[[gnu::always_inline]] inline double plain_log(double x) {
  using namespace exp_log_detail;
  // x = m 2^e with m in [sqrt(1/2), sqrt(2)).
  const uint64_t bits = std::bit_cast<uint64_t>(x);
  const uint64_t biased_exponent = (bits >> 52) & 0x7ff;
  double m = std::bit_cast<double>((bits & 0x000fffffffffffffull) | 0x3ff0000000000000ull);
  // The exponent as a double without an integer conversion (none vectorises on
  // AVX2): 2^52 + e_biased, less 2^52.
  double e = std::bit_cast<double>(0x4330000000000000ull | biased_exponent) - (4503599627370496.0 + 1023.0);
  const bool high = m > kSqrt2;
  m = high ? 0.5 * m : m;
  e = high ? e + 1.0 : e;
  // ln m = 2 atanh(s), s = (m - 1)/(m + 1), |s| < 0.1716: the series
  // 2 (s + s^3/3 + ... + s^19/19) leaves s^21/21 / s < 4e-17 out.
  const double s = (m - 1.0) / (m + 1.0);
  const double z = s * s;
  const double series = horner(z, kAtanhSeries);
  const double ln_m = 2.0 * s + 2.0 * s * (z * series);
  return e * kLn2Hi + (ln_m + e * kLn2Lo);
}

/// e^y for |y| < 700 (beyond, the scaling by 2^k overflows the exponent field).
[[gnu::always_inline]] inline double plain_exp(double y) {
  using namespace exp_log_detail;
  // y = k ln 2 + r, k the nearest integer to y / ln 2, |r| <= ln 2 / 2.
  const double shifted = y * kLog2E + kRoundingShift;
  const double k = shifted - kRoundingShift;
  const double r = (y - k * kLn2Hi) - k * kLn2Lo;
  // e^r to r^13/13!: the first term left out, r^14/14!, is below 5e-18.
  const double series = horner(r, kExpSeries);
  const double e_r = 1.0 + (r + r * (r * series));
  // 2^k from k's bits in `shifted`: its integer part is 1.5 * 2^52 + k.
  const int64_t k_int = std::bit_cast<int64_t>(shifted) - std::bit_cast<int64_t>(kRoundingShift);
  const double two_to_k = std::bit_cast<double>(static_cast<uint64_t>(k_int + 1023) << 52);
  return e_r * two_to_k;
}

}  // namespace snowpile::dem
