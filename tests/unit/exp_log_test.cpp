#include "server/dem/forces/exp_log.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

namespace snowpile::dem {
namespace {

// |a - b| in units of the last place of b.
double ulps_apart(double a, double b) {
  const double ulp = std::nextafter(std::abs(b), INFINITY) - std::abs(b);
  return std::abs(a - b) / ulp;
}

// Against glibc over the whole normal range and densely around 1, where ln x
// passes 0 and a careless reduction loses its relative accuracy.
TEST(ExpLog, TheLogarithmIsWithinTwoUnitsInTheLastPlaceOfGlibcs) {
  std::mt19937_64 random(1);
  std::uniform_real_distribution<double> exponent(-700.0, 700.0), near_one(0.5, 2.0);
  double worst = 0.0;
  for (int i = 0; i < 200000; ++i) {
    const double x = std::exp(exponent(random));
    worst = std::max(worst, ulps_apart(plain_log(x), std::log(x)));
    const double m = near_one(random);
    worst = std::max(worst, ulps_apart(plain_log(m), std::log(m)));
  }
  for (double x : {1.0, 2.0, 0.5, 1.4142135623730951, 1.4142135623730949, 1e-300, 1e300}) {
    worst = std::max(worst, ulps_apart(plain_log(x), std::log(x)));
  }
  EXPECT_EQ(plain_log(1.0), 0.0);
  EXPECT_LE(worst, 2.0);
}

TEST(ExpLog, TheExponentialIsWithinOneUnitInTheLastPlaceOfGlibcs) {
  std::mt19937_64 random(2);
  std::uniform_real_distribution<double> wide(-700.0, 700.0), drag(-1.0, 5.0);
  double worst = 0.0;
  for (int i = 0; i < 200000; ++i) {
    const double y = wide(random), z = drag(random);
    worst = std::max(worst, ulps_apart(plain_exp(y), std::exp(y)));
    worst = std::max(worst, ulps_apart(plain_exp(z), std::exp(z)));
  }
  EXPECT_EQ(plain_exp(0.0), 1.0);
  EXPECT_LE(worst, 1.0);
}

// The drag's power, (Re^2)^0.3435 = Re^0.687 for Re from its Stokes limit 0.5 to
// Newton's 1000, is as close to pow as glibc's exp of its log was (both round
// the exponent's product; 5 units in the last place measured).
TEST(ExpLog, TheDragsPowerIsAsCloseToPowAsGlibcsExpAndLog) {
  std::mt19937_64 random(3);
  std::uniform_real_distribution<double> log_re2(std::log(0.25), std::log(1e6));
  double worst_plain = 0.0, worst_glibc = 0.0;
  for (int i = 0; i < 200000; ++i) {
    const double re2 = std::exp(log_re2(random));
    const double exact = std::pow(re2, 0.3435);
    worst_plain = std::max(worst_plain, ulps_apart(plain_exp(0.3435 * plain_log(re2)), exact));
    worst_glibc = std::max(worst_glibc, ulps_apart(std::exp(0.3435 * std::log(re2)), exact));
  }
  EXPECT_LE(worst_plain, worst_glibc);
  EXPECT_LE(worst_plain, 8.0);
}

}  // namespace
}  // namespace snowpile::dem
