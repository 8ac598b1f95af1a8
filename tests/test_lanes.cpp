// The elementary functions of the lanes (sim/lanes.hpp): SLEEF's tanh and sincos in their
// SSE2 variants.  Each lane is the function of its own operand (the scalar form, which the
// scalar fused code uses, is lane 0 of the same call: the same bits in every lane); within the
// 3.5-ulp bound of SLEEF's u35 functions (measured here against glibc's libm, itself within an
// ulp or so, so at most 5 ulp apart); the special values where libm's are.  Four lanes (D4, the
// x86-64-v3 build's) are the pairs' bits.
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <random>

#include <gtest/gtest.h>

#include "sim/lanes.hpp"

namespace bipedmc {
namespace {

using lanes::D2;
using lanes::D4;

/// Distance in units in the last place between two finite doubles of one sign.
long long ulp_distance(double a, double b) {
  std::int64_t ia, ib;
  std::memcpy(&ia, &a, sizeof a);
  std::memcpy(&ib, &b, sizeof b);
  return std::llabs(ia - ib);
}

bool same_bits(double a, double b) {
  return std::memcmp(&a, &b, sizeof a) == 0;
}

/// Operands over many magnitudes, both signs: m 2^e with m in [1, 2), e in [-60, 6].
double random_operand(std::mt19937_64& rng) {
  const double m = std::uniform_real_distribution<double>(1.0, 2.0)(rng);
  const double x = std::ldexp(m, static_cast<int>(rng() % 67) - 60);
  return (rng() & 1u) ? -x : x;
}

TEST(Lanes, TanhIsLaneByLaneTheScalarFormWithinItsUlpBound) {
  std::mt19937_64 rng(20261223);
  long long worst = 0;
  for (int n = 0; n < 200000; ++n) {
    const double a = random_operand(rng), b = random_operand(rng);
    const D2 r = lanes::tanh(D2{a, b});
    ASSERT_TRUE(same_bits(r[0], lanes::tanh(a))) << a;
    ASSERT_TRUE(same_bits(r[1], lanes::tanh(b))) << b;
    worst = std::max(worst, ulp_distance(r[0], std::tanh(a)));
  }
  EXPECT_LE(worst, 5);
  RecordProperty("worst_ulp_against_libm", static_cast<int>(worst));
}

TEST(Lanes, SincosIsLaneByLaneTheScalarFormWithinItsUlpBound) {
  std::mt19937_64 rng(20261224);
  std::uniform_real_distribution<double> angle(-8.0, 8.0);
  long long worst = 0;
  for (int n = 0; n < 200000; ++n) {
    const double a = angle(rng), b = n % 2 ? angle(rng) : random_operand(rng);
    D2 s, c;
    lanes::sincos(D2{a, b}, s, c);
    double sa, ca, sb, cb;
    lanes::sincos(a, sa, ca);
    lanes::sincos(b, sb, cb);
    ASSERT_TRUE(same_bits(s[0], sa) && same_bits(c[0], ca)) << a;
    ASSERT_TRUE(same_bits(s[1], sb) && same_bits(c[1], cb)) << b;
    // An ulp of the value itself (near a zero of sin or cos both are far below 1).
    worst = std::max({worst, ulp_distance(sa, std::sin(a)), ulp_distance(ca, std::cos(a))});
  }
  EXPECT_LE(worst, 5);
  RecordProperty("worst_ulp_against_libm", static_cast<int>(worst));
}

TEST(Lanes, SpecialValuesAreLibms) {
  const double inf = std::numeric_limits<double>::infinity();
  EXPECT_TRUE(same_bits(lanes::tanh(0.0), 0.0));
  EXPECT_TRUE(same_bits(lanes::tanh(-0.0), -0.0));
  EXPECT_EQ(lanes::tanh(inf), 1.0);
  EXPECT_EQ(lanes::tanh(-inf), -1.0);
  EXPECT_EQ(lanes::tanh(40.0), 1.0);
  EXPECT_TRUE(std::isnan(lanes::tanh(std::nan(""))));
  const double tiny = 1e-300;
  EXPECT_EQ(lanes::tanh(tiny), tiny);
  double s, c;
  lanes::sincos(0.0, s, c);
  EXPECT_TRUE(same_bits(s, 0.0));
  EXPECT_EQ(c, 1.0);
  lanes::sincos(std::nan(""), s, c);
  EXPECT_TRUE(std::isnan(s) && std::isnan(c));
}

TEST(Lanes, FourLanesAreThePairsBitForBit) {
  std::mt19937_64 rng(20261225);
  for (int n = 0; n < 100000; ++n) {
    double v[4];
    for (double& x : v)
      x = n % 3 ? random_operand(rng) : std::uniform_real_distribution<double>(-8.0, 8.0)(rng);
    if (n % 7 == 0) v[n % 4] = -v[n % 4] * v[n % 4]; // a negative operand of sqrt: NaN
    const D4 x{v[0], v[1], v[2], v[3]};
    const D4 t = lanes::tanh(x), r = lanes::sqrt(x);
    D4 s, c;
    lanes::sincos(x, s, c);
    for (int i = 0; i < 4; ++i) {
      double si, ci;
      lanes::sincos(v[i], si, ci);
      ASSERT_TRUE(same_bits(t[i], lanes::tanh(v[i]))) << v[i];
      ASSERT_TRUE(same_bits(s[i], si) && same_bits(c[i], ci)) << v[i];
      const D2 pair = lanes::sqrt(D2{v[i], v[i]});
      ASSERT_TRUE(same_bits(r[i], pair[0])) << v[i];
      if (v[i] >= 0.0) {
        ASSERT_TRUE(same_bits(r[i], std::sqrt(v[i]))) << v[i];
      }
    }
  }
}

} // namespace
} // namespace bipedmc
