// Independent checks of src/uq/statistics: binomial probabilities are summed here from
// lgamma-based pmf terms (never with the library or Boost), Clopper–Pearson bounds are found
// by bisection on those sums, and the rank statistics are compared with hand-computed values
// and with PRCC from the inverse rank-correlation matrix.
#include <algorithm>
#include <cmath>
#include <cstring>
#include <functional>
#include <limits>
#include <numeric>
#include <random>
#include <stdexcept>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "uq/statistics.hpp"

namespace bipedmc::stats {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kPi = 3.14159265358979323846;

double binomial_pmf(long n, double p, long k) {
  const double nd = static_cast<double>(n), kd = static_cast<double>(k);
  return std::exp(std::lgamma(nd + 1.0) - std::lgamma(kd + 1.0) - std::lgamma(nd - kd + 1.0) +
                  kd * std::log(p) + (nd - kd) * std::log1p(-p));
}

/// P(a <= B <= b) for B ~ Binomial(n, p), summed term by term.
double binomial_mass(long n, double p, long a, long b) {
  double sum = 0.0;
  for (long k = std::max(a, 0L); k <= std::min(b, n); ++k)
    sum += binomial_pmf(n, p, k);
  return sum;
}

/// P(X_(l) <= q_p <= X_(u)) = P(l <= B <= u - 1).
double rank_coverage(long n, double p, long l, long u) {
  return binomial_mass(n, p, l, u - 1);
}

/// Root in (0, 1) of a monotone f(x) = target.
double bisect(const std::function<double(double)>& f, double target, bool increasing) {
  double a = 0.0, b = 1.0;
  for (int i = 0; i < 200 && b - a > 1e-16; ++i) {
    const double m = 0.5 * (a + b);
    ((f(m) < target) == increasing ? a : b) = m;
  }
  return 0.5 * (a + b);
}

/// 1, 2, ..., n: order statistic X_(r) is r itself.
std::vector<double> one_to(long n) {
  std::vector<double> x(static_cast<std::size_t>(n));
  std::iota(x.begin(), x.end(), 1.0);
  return x;
}

template <class F> void expect_invalid(F&& call, const std::string& argument) {
  try {
    call();
    ADD_FAILURE() << "no std::invalid_argument for " << argument;
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find(argument), std::string::npos) << e.what();
  }
}

/// Fixed-seed stream of uniforms in [0, 1) (53 random bits) and standard normals (Box–Muller).
class Stream {
public:
  explicit Stream(std::uint64_t seed) : engine_(seed) {}
  double uniform() { return static_cast<double>(engine_() >> 11) * 0x1p-53; }
  double normal() {
    const double radius = std::sqrt(-2.0 * std::log1p(-uniform()));
    return radius * std::cos(2.0 * kPi * uniform());
  }

private:
  std::mt19937_64 engine_;
};

/// Ranks 1..n of distinct values, by sorting indices (no ties in continuous samples).
Eigen::VectorXd distinct_ranks(const Eigen::VectorXd& v) {
  std::vector<Eigen::Index> order(static_cast<std::size_t>(v.size()));
  std::iota(order.begin(), order.end(), Eigen::Index{0});
  std::sort(order.begin(), order.end(), [&](Eigen::Index a, Eigen::Index b) { return v[a] < v[b]; });
  Eigen::VectorXd r(v.size());
  for (std::size_t i = 0; i < order.size(); ++i)
    r[order[i]] = static_cast<double>(i + 1);
  return r;
}

struct Synthetic {
  Eigen::MatrixXd X; // r1, r2, r3 ~ U(0, 1)
  Eigen::VectorXd y; // 3 r1 + 0.1 r2 + 0.2 z, z ~ N(0, 1); r3 plays no role
};

Synthetic synthetic(Eigen::Index n) {
  Stream stream(20240611);
  Synthetic s{Eigen::MatrixXd(n, 3), Eigen::VectorXd(n)};
  for (Eigen::Index i = 0; i < n; ++i) {
    for (Eigen::Index j = 0; j < 3; ++j)
      s.X(i, j) = stream.uniform();
    s.y[i] = 3.0 * s.X(i, 0) + 0.1 * s.X(i, 1) + 0.2 * stream.normal();
  }
  return s;
}

// ---------------------------------------------------------------- quantiles

TEST(Statistics, SortedFiniteOrInfDropsNaNAndKeepsInfinityLast) {
  const std::vector<double> out = sorted_finite_or_inf({3.0, kNaN, -1.0, kInf, 2.0, kNaN});
  EXPECT_EQ(out, (std::vector<double>{-1.0, 2.0, 3.0, kInf}));
  EXPECT_TRUE(sorted_finite_or_inf({kNaN}).empty());
}

TEST(Statistics, QuantileIsOrderStatisticAtCeilPN) {
  const std::vector<double> x = one_to(100);
  EXPECT_EQ(quantile(x, 0.9), 90.0);
  EXPECT_EQ(quantile(x, 0.07), 7.0); // 0.07 * 100 = 7.000000000000001 in double
  EXPECT_EQ(quantile(x, 0.901), 91.0);
  EXPECT_EQ(quantile(x, 1e-9), 1.0);
  EXPECT_EQ(quantile(x, 0.999), 100.0);
  EXPECT_EQ(quantile(one_to(5), 0.5), 3.0);
  EXPECT_EQ(quantile({1.0, 2.0, kInf}, 0.9), kInf);
}

TEST(Statistics, QuantileCiOfTheMedianIsTheClassicalOne) {
  const QuantileEstimate q = quantile_with_ci(one_to(100), 0.5);
  EXPECT_EQ(q.value, 50.0);
  EXPECT_EQ(q.lo_rank, 40);
  EXPECT_EQ(q.hi_rank, 61);
  EXPECT_EQ(q.lo, 40.0);
  EXPECT_EQ(q.hi, 61.0);
  EXPECT_TRUE(q.bounded);
  EXPECT_NEAR(q.coverage, rank_coverage(100, 0.5, 40, 61), 1e-12);
  EXPECT_NEAR(q.coverage, 0.9648, 1e-4);
  // The classical interval is the symmetric one, not the shortest: (41, 61) also has 0.954.
  EXPECT_GE(rank_coverage(100, 0.5, 41, 61), 0.95);

  const QuantileEstimate q20 = quantile_with_ci(one_to(20), 0.5); // tables: X_(6), X_(15)
  EXPECT_EQ(q20.lo_rank, 6);
  EXPECT_EQ(q20.hi_rank, 15);
}

struct CiCase {
  long n;
  double p;
};

class QuantileCiTest : public ::testing::TestWithParam<CiCase> {};

TEST_P(QuantileCiTest, CoverageReachesTheLevelAndNoEndCanShrink) {
  const auto [n, p] = GetParam();
  constexpr double level = 0.95;
  const QuantileEstimate q = quantile_with_ci(one_to(n), p, level);
  ASSERT_TRUE(q.bounded);
  ASSERT_LT(q.lo_rank, q.hi_rank);
  EXPECT_EQ(q.lo, static_cast<double>(q.lo_rank));
  EXPECT_EQ(q.hi, static_cast<double>(q.hi_rank));
  const auto r = static_cast<long>(std::llround(std::ceil(p * static_cast<double>(n))));
  EXPECT_LE(q.lo_rank, r);
  EXPECT_GE(q.hi_rank, r);

  const double coverage = rank_coverage(n, p, q.lo_rank, q.hi_rank);
  EXPECT_NEAR(q.coverage, coverage, 1e-12);
  EXPECT_GE(coverage, level);
  EXPECT_LT(rank_coverage(n, p, q.lo_rank + 1, q.hi_rank), level);
  EXPECT_LT(rank_coverage(n, p, q.lo_rank, q.hi_rank - 1), level);
}

INSTANTIATE_TEST_SUITE_P(Statistics, QuantileCiTest, ::testing::Values(CiCase{100, 0.9}, CiCase{1000, 0.99}));

TEST(Statistics, QuantileCiTooFewSamplesIsUnbounded) {
  const QuantileEstimate q = quantile_with_ci(one_to(10), 0.99);
  EXPECT_FALSE(q.bounded);
  EXPECT_EQ(q.hi_rank, 10); // no rank above the sample: unbounded above
  EXPECT_EQ(q.lo_rank, 1);  // lower end used as far as it goes
  EXPECT_NEAR(q.coverage, 1.0 - std::pow(0.99, 10) - std::pow(0.01, 10), 1e-12);

  const QuantileEstimate low = quantile_with_ci(one_to(10), 0.01);
  EXPECT_FALSE(low.bounded);
  EXPECT_EQ(low.lo_rank, 1);
  EXPECT_NEAR(low.coverage, rank_coverage(10, 0.01, low.lo_rank, low.hi_rank), 1e-12);

  const QuantileEstimate single = quantile_with_ci({4.0}, 0.5);
  EXPECT_FALSE(single.bounded);
  EXPECT_EQ(single.coverage, 0.0);
  EXPECT_EQ(single.lo, 4.0);
  EXPECT_EQ(single.hi, 4.0);
}

// ---------------------------------------------------------------- proportions

TEST(Statistics, ClopperPearsonTextbookValues) {
  const Proportion zero = clopper_pearson(0, 10);
  EXPECT_EQ(zero.lo, 0.0);
  EXPECT_NEAR(zero.hi, 1.0 - std::pow(0.025, 0.1), 1e-12);
  EXPECT_NEAR(zero.hi, 0.30850, 5e-6);

  const Proportion half = clopper_pearson(5, 10);
  EXPECT_EQ(half.estimate, 0.5);
  EXPECT_NEAR(half.lo, 0.18709, 5e-6);
  EXPECT_NEAR(half.hi, 0.81291, 5e-6);
  EXPECT_EQ(half.level, 0.95);

  const Proportion all = clopper_pearson(10, 10);
  EXPECT_NEAR(all.lo, std::pow(0.025, 0.1), 1e-12);
  EXPECT_EQ(all.hi, 1.0);
}

TEST(Statistics, ClopperPearsonMatchesBisectionOnTheBinomialCdf) {
  const std::vector<std::pair<long, long>> cases{{0, 10},  {1, 20},   {3, 50},  {5, 10},
                                                 {17, 40}, {99, 100}, {12, 500}};
  for (const double level : {0.9, 0.95, 0.99}) {
    const double half_alpha = 0.5 * (1.0 - level);
    for (const auto& [k, n] : cases) {
      SCOPED_TRACE("k = " + std::to_string(k) + ", n = " + std::to_string(n) + ", level " +
                   std::to_string(level));
      const Proportion cp = clopper_pearson(k, n, level);
      EXPECT_EQ(cp.k, k);
      EXPECT_EQ(cp.n, n);
      EXPECT_DOUBLE_EQ(cp.estimate, static_cast<double>(k) / static_cast<double>(n));
      const double lo =
          k == 0 ? 0.0 : bisect([&](double p) { return binomial_mass(n, p, k, n); }, half_alpha, true);
      const double hi =
          k == n ? 1.0 : bisect([&](double p) { return binomial_mass(n, p, 0, k); }, half_alpha, false);
      EXPECT_NEAR(cp.lo, lo, 1e-9);
      EXPECT_NEAR(cp.hi, hi, 1e-9);
    }
  }
}

TEST(Statistics, WorstCaseEpsilonInvertsTheSampleBound) {
  EXPECT_NEAR(worst_case_epsilon(459, 0.01), 0.00998, 1e-5);
  for (const double epsilon : {0.01, 0.05, 0.001}) {
    for (const double delta : {0.01, 0.05, 1e-6}) {
      const auto N = static_cast<long>(std::ceil(std::log(1.0 / delta) / std::log(1.0 / (1.0 - epsilon))));
      EXPECT_LE(worst_case_epsilon(N, delta), epsilon);
      EXPECT_GT(worst_case_epsilon(N - 1, delta), epsilon);
      EXPECT_NEAR(std::pow(1.0 - worst_case_epsilon(N, delta), static_cast<double>(N)), delta, 1e-12 * delta);
    }
  }
  EXPECT_EQ(std::ceil(std::log(1.0 / 0.01) / std::log(1.0 / (1.0 - 0.01))), 459.0);
}

// ---------------------------------------------------------------- ranks and correlations

TEST(Statistics, RanksAverageTies) {
  EXPECT_EQ(ranks({10.0, 20.0, 10.0, 30.0, 20.0, 10.0}), (std::vector<double>{2.0, 4.5, 2.0, 6.0, 4.5, 2.0}));
  EXPECT_EQ(ranks({kInf, 1.0, kInf, -kInf}), (std::vector<double>{3.5, 2.0, 3.5, 1.0}));
  EXPECT_EQ(ranks({7.0}), (std::vector<double>{1.0}));
  EXPECT_TRUE(ranks({}).empty());
}

TEST(Statistics, SpearmanOfMonotoneTransformsAndHandExamples) {
  Stream stream(7);
  std::vector<double> x(50), up(50), down(50);
  for (std::size_t i = 0; i < x.size(); ++i) {
    x[i] = stream.normal();
    up[i] = std::exp(x[i]);
    down[i] = -x[i] * x[i] * x[i];
  }
  EXPECT_NEAR(spearman(x, up), 1.0, 1e-15);
  EXPECT_NEAR(spearman(x, down), -1.0, 1e-15);
  // No ties: 1 - 6 sum d^2 / (n (n^2 - 1)) with d = (-1, 1, -1, 1, 0): 1 - 24/120.
  EXPECT_NEAR(spearman({10, 20, 30, 40, 50}, {2, 1, 4, 3, 5}), 0.8, 1e-15);
  // Ties: ranks of y are (1, 2, 3.5, 5, 3.5); sum dx dy = 8, sxx = 10, syy = 9.5.
  EXPECT_NEAR(spearman({1, 2, 3, 4, 5}, {5, 6, 7, 8, 7}), 8.0 / std::sqrt(95.0), 1e-15);
  EXPECT_TRUE(std::isnan(spearman({1, 2, 3}, {4, 4, 4})));
  EXPECT_TRUE(std::isnan(spearman({1}, {2})));
}

TEST(Statistics, PrccSeparatesStrongWeakAndIrrelevantInputs) {
  constexpr Eigen::Index n = 2000;
  const Synthetic s = synthetic(n);
  const Eigen::VectorXd c = prcc(s.X, s.y);
  ASSERT_EQ(c.size(), 3);
  EXPECT_GT(c[0], 0.9);
  EXPECT_GT(c[1], 3.0 / std::sqrt(static_cast<double>(n))); // weak but resolved (~0.14)
  EXPECT_LT(c[1], c[0]);
  EXPECT_LT(std::abs(c[2]), 0.1);

  // Independently: PRCC_j = -P_jy / sqrt(P_jj P_yy) with P the inverse correlation matrix of
  // the ranked data.
  Eigen::MatrixXd R(n, 4);
  for (Eigen::Index j = 0; j < 3; ++j)
    R.col(j) = distinct_ranks(s.X.col(j));
  R.col(3) = distinct_ranks(s.y);
  const Eigen::MatrixXd centred = R.rowwise() - R.colwise().mean();
  const Eigen::MatrixXd cov = centred.transpose() * centred;
  const Eigen::VectorXd scale = cov.diagonal().cwiseSqrt().cwiseInverse();
  const Eigen::MatrixXd P = (scale.asDiagonal() * cov * scale.asDiagonal()).inverse();
  for (Eigen::Index j = 0; j < 3; ++j)
    EXPECT_NEAR(c[j], -P(j, 3) / std::sqrt(P(j, j) * P(3, 3)), 1e-10);
}

TEST(Statistics, PrccOfAMonotoneTransformOfYIsOne) {
  const Synthetic s = synthetic(500);
  Eigen::MatrixXd X(500, 2);
  X.col(0) = s.X.col(0);
  X.col(1) = s.y.array().exp();
  const Eigen::VectorXd c = prcc(X, s.y);
  EXPECT_NEAR(c[1], 1.0, 1e-12);
  EXPECT_TRUE(std::isnan(c[0])); // y is a function of column 1: nothing left to correlate
}

TEST(Statistics, PrccOfOneColumnIsSpearman) {
  const Synthetic s = synthetic(200);
  const std::vector<double> x(s.X.col(1).data(), s.X.col(1).data() + 200);
  const std::vector<double> y(s.y.data(), s.y.data() + 200);
  EXPECT_NEAR(prcc(s.X.col(1), s.y)[0], spearman(x, y), 1e-12);
}

TEST(Statistics, FromTheRanksIsBitForBitFromTheValues) {
  // The report ranks every coordinate once and correlates from the ranks: the same bits.
  const Synthetic s = synthetic(300);
  const auto column = [](const Eigen::VectorXd& v) {
    return std::vector<double>(v.data(), v.data() + v.size());
  };
  const auto ranked = [&](const Eigen::VectorXd& v) {
    const std::vector<double> r = ranks(column(v));
    return Eigen::VectorXd(Eigen::Map<const Eigen::VectorXd>(r.data(), static_cast<Eigen::Index>(r.size())));
  };
  Eigen::MatrixXd R(300, 4);
  for (Eigen::Index j = 0; j < 3; ++j)
    R.col(j) = ranked(s.X.col(j));
  R.col(3) = ranked(s.y);
  const Eigen::VectorXd a = prcc(s.X, s.y), b = prcc_of_ranks(R);
  ASSERT_EQ(a.size(), b.size());
  for (Eigen::Index j = 0; j < 3; ++j) {
    EXPECT_EQ(std::memcmp(&a[j], &b[j], sizeof(double)), 0) << j << ": " << a[j] << " vs " << b[j];
    const double rho = spearman(column(s.X.col(j)), column(s.y)),
                 from_ranks = spearman_of_ranks(R.col(j), R.col(3));
    EXPECT_EQ(std::memcmp(&rho, &from_ranks, sizeof(double)), 0) << j;
  }
  // Ties among equal values, whatever order the sort leaves them in, share one mid-rank.
  EXPECT_EQ(ranks({0.0, -0.0, 1.0, 0.0}), (std::vector<double>{2.0, 2.0, 4.0, 2.0}));
}

// ---------------------------------------------------------------- validation

TEST(Statistics, InvalidArgumentsAreNamed) {
  const std::vector<double> x = one_to(10);
  expect_invalid([] { quantile({}, 0.5); }, "n = 0");
  expect_invalid([] { quantile({2.0, 1.0}, 0.5); }, "sorted");
  for (const double p : {0.0, 1.0, -0.5, kNaN}) {
    expect_invalid([&] { quantile(x, p); }, "p must");
    expect_invalid([&] { quantile_with_ci(x, p); }, "p must");
    expect_invalid([&] { clopper_pearson(1, 10, p); }, "level must");
    expect_invalid([&] { quantile_with_ci(x, 0.5, p); }, "level must");
    expect_invalid([&] { worst_case_epsilon(10, p); }, "delta must");
  }
  expect_invalid([] { quantile_with_ci({}, 0.5); }, "n = 0");
  expect_invalid([] { clopper_pearson(11, 10); }, "k must");
  expect_invalid([] { clopper_pearson(-1, 10); }, "k must");
  expect_invalid([] { clopper_pearson(0, 0); }, "n must");
  expect_invalid([] { worst_case_epsilon(0, 0.01); }, "n must");
  expect_invalid([] { ranks({1.0, kNaN}); }, "NaN");
  expect_invalid([] { spearman({}, {}); }, "n = 0");
  expect_invalid([] { spearman({1.0, 2.0}, {1.0}); }, "y has");
  expect_invalid([] { prcc(Eigen::MatrixXd(3, 2), Eigen::VectorXd(2)); }, "y has");
  expect_invalid([] { prcc(Eigen::MatrixXd(0, 2), Eigen::VectorXd(0)); }, "X must");
}

} // namespace
} // namespace bipedmc::stats
