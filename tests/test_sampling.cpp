// Checks of src/uq/sampling: the storage layout, purity of every sample, the box
// mapping, each design's defining property (Latin hypercube strata, Sobol' against Boost's
// own sequence, corners' factorial and orthogonal arrays) and the (epsilon, delta) bound.
#include <algorithm>
#include <array>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <set>
#include <string>
#include <thread>
#include <tuple>
#include <utility>
#include <vector>

#include <boost/random/sobol.hpp>
#include <gtest/gtest.h>

#include "uq/sampling.hpp"

namespace bipedmc {
namespace {

using Values = std::array<double, kNumSampled>;

constexpr std::array<SamplingDesign, 4> kDesigns = {SamplingDesign::kRandom, SamplingDesign::kLatinHypercube,
                                                    SamplingDesign::kSobol, SamplingDesign::kCorners};

std::uint64_t bits_of(double x) {
  std::uint64_t b;
  std::memcpy(&b, &x, sizeof b);
  return b;
}

/// Integer representation of a unit value (x >> 11) * 2^-53, i.e. the top 53 bits.
std::uint64_t bits53(double u) {
  return static_cast<std::uint64_t>(u * 0x1.0p53);
}

/// The uncertainty box with these 26 bounds (inverse of sampled_bounds).
UncertaintyConfig box(const Values& bounds, BoundSide side = BoundSide::kSymmetric) {
  UncertaintyConfig u;
  u.side = side;
  u.bound = relative_errors_of(bounds);
  const InitialStateConfig e = initial_error_of(bounds);
  u.p_error_bound = e.p_error;
  u.p_dot_error_bound = e.p_dot_error;
  return u;
}

/// The first k coordinates active with bound 1, the others inactive.
UncertaintyConfig first_active(int k) {
  Values b{};
  for (int c = 0; c < k; ++c)
    b[static_cast<std::size_t>(c)] = 1.0;
  return box(b);
}

/// Distinct bounds, inactive m4, l3, e_y_h and e_theta_3_dot: 22 active coordinates.
Values mixed_bounds() {
  Values b{};
  for (int c = 0; c < kNumSampled; ++c)
    b[static_cast<std::size_t>(c)] = 0.05 + 0.01 * c;
  for (int c : {3, 12, 21, 25})
    b[static_cast<std::size_t>(c)] = 0.0;
  return b;
}

/// Unit points 0..count-1, row-major (count x k).
std::vector<double> unit_points(const Sampler& s, long count) {
  const auto k = static_cast<std::size_t>(s.active_dimensions());
  std::vector<double> u(static_cast<std::size_t>(count) * k);
  for (long i = 0; i < count; ++i)
    s.unit_point(i, &u[static_cast<std::size_t>(i) * k]);
  return u;
}

void expect_bitwise_equal(const Values& a, const Values& b, long i) {
  for (std::size_t c = 0; c < a.size(); ++c)
    EXPECT_EQ(bits_of(a[c]), bits_of(b[c])) << "i=" << i << " c=" << c;
}

TEST(SamplingLayout, NamesBoundsAndSplit) {
  EXPECT_STREQ(kSampledNames[0], "m1");
  EXPECT_STREQ(kSampledNames[5], "I1");
  EXPECT_STREQ(kSampledNames[14], "l5");
  EXPECT_STREQ(kSampledNames[19], "d5");
  EXPECT_STREQ(kSampledNames[20], "e_x_h");
  EXPECT_STREQ(kSampledNames[22], "e_theta_3");
  EXPECT_STREQ(kSampledNames[25], "e_theta_3_dot");
  EXPECT_EQ(std::set<std::string>(kSampledNames.begin(), kSampledNames.end()).size(), 26u);

  UncertaintyConfig u;
  u.bound.I[2] = 0.7;
  u.bound.d[4] = 0.2;
  u.p_error_bound[0] = 0.01;
  u.p_dot_error_bound[1] = 0.3;
  const Values b = sampled_bounds(u);
  EXPECT_EQ(b[0], 0.4);  // default m bound
  EXPECT_EQ(b[7], 0.7);  // I3
  EXPECT_EQ(b[19], 0.2); // d5
  EXPECT_EQ(b[20], 0.01);
  EXPECT_EQ(b[21], 0.0);
  EXPECT_EQ(b[24], 0.3); // e_y_h_dot

  Values v{};
  for (int c = 0; c < kNumSampled; ++c)
    v[static_cast<std::size_t>(c)] = c + 1.0;
  const RelativeErrors e = relative_errors_of(v);
  const InitialStateConfig x = initial_error_of(v);
  for (int k = 0; k < 5; ++k) {
    EXPECT_EQ(e.m[k], 1.0 + k);
    EXPECT_EQ(e.I[k], 6.0 + k);
    EXPECT_EQ(e.l[k], 11.0 + k);
    EXPECT_EQ(e.d[k], 16.0 + k);
  }
  for (int k = 0; k < 3; ++k) {
    EXPECT_EQ(x.p_error[k], 21.0 + k);
    EXPECT_EQ(x.p_dot_error[k], 24.0 + k);
  }
  EXPECT_EQ(sampled_bounds(box(v)), v);
}

TEST(SamplingLayout, ActiveCoordinatesAndErrors) {
  const Sampler s(SamplingDesign::kRandom, box(mixed_bounds()), 10, 1);
  EXPECT_EQ(s.active_dimensions(), 22);
  EXPECT_EQ(s.active_coordinates().front(), 0);
  EXPECT_EQ(s.active_coordinates()[3], 4); // m4 skipped
  EXPECT_EQ(s.active_coordinates().back(), 24);

  EXPECT_THROW(Sampler(SamplingDesign::kRandom, box(mixed_bounds()), 0, 1), std::invalid_argument);
  Values bad = mixed_bounds();
  bad[7] = -0.1;
  EXPECT_THROW(Sampler(SamplingDesign::kSobol, box(bad), 10, 1), std::invalid_argument);
  bad[7] = std::numeric_limits<double>::quiet_NaN();
  EXPECT_THROW(Sampler(SamplingDesign::kSobol, box(bad), 10, 1), std::invalid_argument);

  for (SamplingDesign d : kDesigns) {
    const Sampler t(d, box(mixed_bounds()), 10, 1);
    EXPECT_THROW(t.sample(-1), std::out_of_range) << to_string(d);
    if (d == SamplingDesign::kLatinHypercube) {
      EXPECT_THROW(t.sample(10), std::out_of_range);
    } else {
      EXPECT_NO_THROW(t.sample(10)) << to_string(d); // defined beyond N
    }
    // Nothing active: every sample is the nominal point.
    const Sampler none(d, box(Values{}), 10, 1);
    EXPECT_EQ(none.active_dimensions(), 0);
    for (long i = 0; i < 10; ++i)
      EXPECT_EQ(none.sample(i), Values{}) << to_string(d);
  }
}

class SamplingDesignTest : public ::testing::TestWithParam<SamplingDesign> {};

TEST_P(SamplingDesignTest, SampleIsPureFunctionOfIndex) {
  constexpr long n = 256;
  const UncertaintyConfig u = box(mixed_bounds());
  const Sampler a(GetParam(), u, n, 42), b(GetParam(), u, n, 42);
  std::vector<Values> forward;
  for (long i = 0; i < n; ++i)
    forward.push_back(a.sample(i));
  for (long i = n - 1; i >= 0; --i)
    expect_bitwise_equal(b.sample(i), forward[static_cast<std::size_t>(i)], i);

  // A fresh sampler that draws nothing before sample 137, and a copy.
  expect_bitwise_equal(Sampler(GetParam(), u, n, 42).sample(137), forward[137], 137);
  const Sampler copy = a;
  expect_bitwise_equal(copy.sample(5), forward[5], 5);

  // Four threads sharing one sampler, interleaved indices.
  std::vector<Values> parallel(n);
  std::vector<std::thread> threads;
  for (long t = 0; t < 4; ++t)
    threads.emplace_back([&, t] {
      for (long i = t; i < n; i += 4)
        parallel[static_cast<std::size_t>(i)] = a.sample(i);
    });
  for (std::thread& t : threads)
    t.join();
  for (long i = 0; i < n; ++i)
    expect_bitwise_equal(parallel[static_cast<std::size_t>(i)], forward[static_cast<std::size_t>(i)], i);
}

TEST_P(SamplingDesignTest, SeedChangesPointsExceptCorners) {
  constexpr long n = 64;
  const Sampler a(GetParam(), first_active(6), n, 1), b(GetParam(), first_active(6), n, 2);
  const bool same = unit_points(a, n) == unit_points(b, n);
  EXPECT_EQ(same, GetParam() == SamplingDesign::kCorners) << to_string(GetParam());
}

INSTANTIATE_TEST_SUITE_P(Designs, SamplingDesignTest, ::testing::ValuesIn(kDesigns),
                         [](const auto& info) { return std::string(to_string(info.param)); });

class SamplingBoxTest : public ::testing::TestWithParam<std::tuple<SamplingDesign, BoundSide>> {};

TEST_P(SamplingBoxTest, SamplesInsideBoundsAndInactiveExactlyZero) {
  const auto [design, side] = GetParam();
  const Values bounds = mixed_bounds();
  constexpr long n = 300; // corners: 22 active > log2(300), so the orthogonal array
  const Sampler s(design, box(bounds, side), n, 7);
  const auto k = static_cast<std::size_t>(s.active_dimensions());
  const std::vector<double> u = unit_points(s, n);
  std::array<bool, kNumSampled> negative{};
  for (long i = 0; i < n; ++i) {
    for (std::size_t j = 0; j < k; ++j) {
      const double x = u[static_cast<std::size_t>(i) * k + j];
      if (design == SamplingDesign::kCorners) {
        EXPECT_TRUE(x == 0.0 || x == 1.0) << x;
      } else {
        EXPECT_TRUE(x >= 0.0 && x < 1.0) << x;
      }
    }
    const Values v = s.sample(i);
    for (std::size_t c = 0; c < v.size(); ++c) {
      const double E = bounds[c];
      if (E == 0.0) {
        EXPECT_EQ(bits_of(v[c]), 0u) << "inactive " << kSampledNames[c]; // +0.0 exactly
        continue;
      }
      const double lo = (side == BoundSide::kOneSided && c < kNumSampledParams) ? 0.0 : -E;
      EXPECT_GE(v[c], lo) << kSampledNames[c];
      EXPECT_LE(v[c], E) << kSampledNames[c];
      if (design == SamplingDesign::kCorners) {
        EXPECT_TRUE(v[c] == lo || v[c] == E) << v[c];
      }
      negative[c] = negative[c] || v[c] < 0.0;
    }
  }
  // Initial errors are symmetric whatever the side; parameters only when symmetric.
  EXPECT_TRUE(negative[20] && negative[22] && negative[23]);
  EXPECT_EQ(negative[0], side == BoundSide::kSymmetric);
  EXPECT_EQ(negative[19], side == BoundSide::kSymmetric);
}

INSTANTIATE_TEST_SUITE_P(DesignsAndSides, SamplingBoxTest,
                         ::testing::Combine(::testing::ValuesIn(kDesigns),
                                            ::testing::Values(BoundSide::kSymmetric, BoundSide::kOneSided)),
                         [](const auto& info) {
                           return std::string(to_string(std::get<0>(info.param))) + "_" +
                                  to_string(std::get<1>(info.param));
                         });

TEST(LatinHypercube, OnePointPerStratumInEveryDimension) {
  for (long n : {1L, 2L, 3L, 37L, 1000L, 1024L}) {
    for (std::uint64_t seed : {0ULL, 1ULL, 987654321ULL}) {
      const Sampler s(SamplingDesign::kLatinHypercube, first_active(26), n, seed);
      const std::vector<double> u = unit_points(s, n);
      std::vector<std::vector<long>> strata(26);
      for (std::size_t j = 0; j < 26; ++j) {
        std::vector<int> count(static_cast<std::size_t>(n), 0);
        for (long i = 0; i < n; ++i) {
          const double x = u[static_cast<std::size_t>(i) * 26 + j];
          const auto stratum = static_cast<long>(std::floor(x * static_cast<double>(n)));
          ASSERT_GE(stratum, 0);
          ASSERT_LT(stratum, n);
          ++count[static_cast<std::size_t>(stratum)];
          strata[j].push_back(stratum);
        }
        for (long p = 0; p < n; ++p)
          EXPECT_EQ(count[static_cast<std::size_t>(p)], 1) << "n=" << n << " dim " << j;
      }
      if (n >= 37) {
        // The permutations differ between dimensions and are not the identity.
        EXPECT_NE(strata[0], strata[1]) << n;
        std::vector<long> identity(static_cast<std::size_t>(n));
        for (long i = 0; i < n; ++i)
          identity[static_cast<std::size_t>(i)] = i;
        EXPECT_NE(strata[5], identity) << n;
      }
    }
  }
}

TEST(Sobol, SeedZeroEqualsBoostSequence) {
  for (int k : {1, 5, 26}) {
    constexpr long n = 1024;
    const Sampler s(SamplingDesign::kSobol, first_active(k), n, 0);
    const std::vector<double> u = unit_points(s, n);
    boost::random::sobol gen(static_cast<std::size_t>(k));
    for (long i = 0; i < n; ++i) {
      for (int j = 0; j < k; ++j) {
        const std::uint64_t x = gen();
        const double expected = static_cast<double>(x >> 11) * 0x1.0p-53;
        ASSERT_EQ(bits_of(u[static_cast<std::size_t>(i * k + j)]), bits_of(expected)) << i << " " << j;
        ASSERT_EQ(expected, static_cast<double>(x) * 0x1.0p-64); // only top bits set this early
      }
    }
    // The library skips the origin: its first point is (1/2, ..., 1/2).
    EXPECT_EQ(u[0], 0.5);
    // Far into the sequence: seeking equals discarding i vectors.
    boost::random::sobol far(static_cast<std::size_t>(k));
    constexpr long i = 123456;
    far.discard(static_cast<std::uintmax_t>(i) * static_cast<std::uintmax_t>(k));
    std::vector<double> point(static_cast<std::size_t>(k));
    s.unit_point(i, point.data());
    for (int j = 0; j < k; ++j)
      EXPECT_EQ(point[static_cast<std::size_t>(j)], static_cast<double>(far() >> 11) * 0x1.0p-53);
  }
}

TEST(Sobol, SeedGivesDigitalShiftOfBoostSequence) {
  constexpr int k = 26;
  constexpr long n = 1024;
  const Sampler s(SamplingDesign::kSobol, first_active(k), n, 2024);
  const std::vector<double> u = unit_points(s, n);
  boost::random::sobol gen(k);
  std::vector<std::uint64_t> shift(k);
  for (long i = 0; i < n; ++i) {
    for (std::size_t j = 0; j < k; ++j) {
      const std::uint64_t lib = gen() >> 11;
      const std::uint64_t got = bits53(u[static_cast<std::size_t>(i) * k + j]);
      if (i == 0) shift[j] = got ^ lib;
      ASSERT_EQ(got, lib ^ shift[j]) << i << " " << j;
    }
  }
  EXPECT_EQ(std::set<std::uint64_t>(shift.begin(), shift.end()).size(), static_cast<std::size_t>(k));
  EXPECT_EQ(std::count(shift.begin(), shift.end(), 0u), 0);
  // The shift keeps the net: Sobol' points 0..2^10-1, i.e. the shifted origin (which the library
  // skips) and samples 0..1022, are one per interval of width 2^-10 in each dimension.
  for (std::size_t j = 0; j < k; ++j) {
    std::set<std::uint64_t> strata{shift[j] >> 43};
    for (long i = 0; i + 1 < n; ++i)
      strata.insert(bits53(u[static_cast<std::size_t>(i) * k + j]) >> 43);
    EXPECT_EQ(strata.size(), static_cast<std::size_t>(n)) << j;
  }
}

TEST(Random, MeanAndChiSquare) {
  constexpr int k = 26;
  constexpr long n = 20000;
  const Sampler s(SamplingDesign::kRandom, first_active(k), n, 12345);
  const std::vector<double> u = unit_points(s, n);
  for (std::size_t j = 0; j < k; ++j) {
    double sum = 0.0, cross = 0.0;
    std::array<long, 10> bins{};
    for (long i = 0; i < n; ++i) {
      const double x = u[static_cast<std::size_t>(i) * k + j];
      sum += x;
      cross += (x - 0.5) * (u[static_cast<std::size_t>(i) * k + (j + 1) % k] - 0.5);
      ++bins[static_cast<std::size_t>(x * 10.0)];
    }
    // Standard error of the mean: sqrt(1/12 / n) = 0.002; of the covariance: 1/12 / sqrt(n) = 6e-4.
    EXPECT_NEAR(sum / n, 0.5, 0.01) << j;
    EXPECT_NEAR(cross / n, 0.0, 0.004) << j;
    double chi2 = 0.0;
    for (long b : bins)
      chi2 += (b - n / 10.0) * (b - n / 10.0) / (n / 10.0);
    EXPECT_LT(chi2, 27.88) << j; // 9 degrees of freedom, p = 0.001
  }
}

/// The two-level design of the corners sampler with k = `k` active dimensions and N = `n`:
/// columns of 0/1 values, one per dimension.
std::vector<std::vector<int>> corner_columns(int k, long n, std::uint64_t seed = 3) {
  const std::vector<double> u = unit_points(Sampler(SamplingDesign::kCorners, first_active(k), n, seed), n);
  std::vector<std::vector<int>> cols(static_cast<std::size_t>(k));
  for (long i = 0; i < n; ++i)
    for (int j = 0; j < k; ++j) {
      const double x = u[static_cast<std::size_t>(i * k + j)];
      EXPECT_TRUE(x == 0.0 || x == 1.0) << x;
      cols[static_cast<std::size_t>(j)].push_back(x == 1.0 ? 1 : 0);
    }
  return cols;
}

/// Number of distinct rows of a two-level design given by its columns.
std::size_t distinct_rows(const std::vector<std::vector<int>>& cols) {
  std::set<std::vector<int>> rows;
  for (std::size_t i = 0; i < cols.front().size(); ++i) {
    std::vector<int> row;
    for (const std::vector<int>& c : cols)
      row.push_back(c[i]);
    rows.insert(row);
  }
  return rows.size();
}

TEST(Corners, FullFactorialGivesAllVertices) {
  constexpr int k = 4;
  const std::vector<std::vector<int>> cols = corner_columns(k, 40);
  for (std::size_t i = 0; i < 40; ++i)
    for (std::size_t j = 0; j < k; ++j)
      EXPECT_EQ(cols[j][i], ((i % 16) >> j) & 1) << i; // wraps after 2^k
  EXPECT_EQ(distinct_rows(corner_columns(k, 16)), 16u);
  const Sampler s(SamplingDesign::kCorners, first_active(k), 16, 3);
  EXPECT_EQ(s.sample(0)[0], -1.0);
  EXPECT_EQ(s.sample(15)[3], 1.0);
}

TEST(Corners, OrthogonalArrayIsBalancedAndOrthogonal) {
  constexpr int k = 20;
  constexpr long n = 32;
  const std::vector<std::vector<int>> cols = corner_columns(k, n);
  EXPECT_EQ(cols, corner_columns(k, n, 999)); // seed unused
  for (std::size_t a = 0; a < k; ++a) {
    EXPECT_EQ(std::count(cols[a].begin(), cols[a].end(), 1), 16) << a;
    for (std::size_t b = a + 1; b < k; ++b) {
      std::array<int, 4> combos{};
      for (std::size_t i = 0; i < n; ++i)
        ++combos[static_cast<std::size_t>(2 * cols[a][i] + cols[b][i])];
      EXPECT_EQ(combos, (std::array<int, 4>{8, 8, 8, 8})) << a << " " << b;
    }
  }
  EXPECT_EQ(distinct_rows(cols), static_cast<std::size_t>(n));
}

TEST(Corners, OddMasksKeepMainEffectsClearOfInteractions) {
  // k = 26, N = 64: 2^6 rows with 32 odd-popcount masks available, so no column is the
  // product (XOR) of two others.
  constexpr int k = 26;
  constexpr long n = 64;
  const std::vector<std::vector<int>> cols = corner_columns(k, n);
  for (std::size_t a = 0; a < k; ++a)
    for (std::size_t b = a + 1; b < k; ++b) {
      std::vector<int> product(n);
      for (std::size_t i = 0; i < n; ++i)
        product[i] = cols[a][i] ^ cols[b][i];
      for (std::size_t c = 0; c < k; ++c)
        EXPECT_NE(product, cols[c]) << a << " " << b << " " << c;
    }
}

TEST(RequiredSamples, ClassicalBound) {
  // ceil(ln(1/delta) / ln(1/(1 - eps))), computed by hand: 458.21, 89.78, 13808.60.
  EXPECT_EQ(required_samples(0.01, 0.01), 459);
  EXPECT_EQ(required_samples(0.05, 0.01), 90);
  EXPECT_EQ(required_samples(0.001, 1e-6), 13809);
  // Ratios that are integers: (1/2)^2 = 1/4, (1/2)^3 = 1/8, (1/4)^2 = 1/16, (1/2)^1 = 1/2.
  EXPECT_EQ(required_samples(0.5, 0.25), 2);
  EXPECT_EQ(required_samples(0.5, 0.125), 3);
  EXPECT_EQ(required_samples(0.75, 0.0625), 2);
  EXPECT_EQ(required_samples(0.5, 0.5), 1);
  // Just either side of an integer: 2.0006 -> 3, 1.9994 -> 2; ratios below 1 -> 1.
  EXPECT_EQ(required_samples(0.5, 0.2499), 3);
  EXPECT_EQ(required_samples(0.5, 0.2501), 2);
  EXPECT_EQ(required_samples(0.5, 0.9), 1);
  EXPECT_EQ(required_samples(0.999, 0.5), 1);
  // The definition: (1 - eps)^N <= delta < (1 - eps)^(N - 1).
  for (double eps : {0.003, 0.02, 0.1, 0.3})
    for (double delta : {1e-9, 1e-3, 0.05, 0.3}) {
      const long n = required_samples(eps, delta);
      EXPECT_LE(std::pow(1.0 - eps, static_cast<double>(n)), delta) << eps << " " << delta;
      EXPECT_GT(std::pow(1.0 - eps, static_cast<double>(n - 1)), delta) << eps << " " << delta;
    }
  const double nan = std::numeric_limits<double>::quiet_NaN();
  for (auto [eps, delta] : std::vector<std::pair<double, double>>{
           {0.0, 0.1}, {1.0, 0.1}, {0.1, 0.0}, {0.1, 1.0}, {-0.1, 0.5}, {0.1, 1.5}, {nan, 0.5}, {0.5, nan}})
    EXPECT_THROW(required_samples(eps, delta), std::invalid_argument) << eps << " " << delta;
  EXPECT_THROW(required_samples(1e-300, 0.5), std::overflow_error);
}

} // namespace
} // namespace bipedmc
