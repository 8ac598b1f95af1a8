// Marginals inside the bounds and the Gaussian copula against closed forms: F(F^-1(u)) = u,
// the bounds at u = 0 and 1, the means of the truncated normal (also deep in a tail) and of the
// triangular distribution, stratification kept by the inverse CDF, and the rank correlation
// rho_S = (6 / pi) asin(rho / 2) of the copula whatever the marginals.
#include <cmath>
#include <cstdint>
#include <vector>

#include <gtest/gtest.h>

#include "uq/copula.hpp"
#include "uq/marginals.hpp"
#include "uq/statistics.hpp"

namespace bipedmc::uq {
namespace {

constexpr double kPi = 3.14159265358979323846;

double uniform(std::uint64_t& state) { // SplitMix64
  std::uint64_t z = (state += 0x9E3779B97F4A7C15ULL);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return static_cast<double>((z ^ (z >> 31)) >> 11) * 0x1.0p-53;
}

std::vector<Marginal> examples() {
  Marginal u{MarginalKind::kUniform, 0.0, 0.4};
  Marginal tn{MarginalKind::kTruncatedNormal, -0.1, 0.1, 0.0, 0.05};
  Marginal tail{MarginalKind::kTruncatedNormal, 0.3, 0.4, 0.0, 0.02}; // bounds 15 and 20 sd out
  Marginal skew{MarginalKind::kTruncatedNormal, 0.0, 0.4, 0.1, 0.1};
  Marginal tri{MarginalKind::kTriangular, 0.0, 0.4, 0.0, 1.0, 0.1};
  return {u, tn, tail, skew, tri};
}

TEST(Marginals, QuantileInvertsTheCdfAndStaysInTheBounds) {
  for (const Marginal& m : examples()) {
    SCOPED_TRACE(to_string(m.kind));
    m.validate();
    EXPECT_EQ(m.quantile(0.0), m.lo);
    EXPECT_EQ(m.quantile(1.0), m.hi);
    double last = m.lo;
    for (int k = 1; k < 1000; ++k) {
      const double u = k / 1000.0, x = m.quantile(u);
      ASSERT_GE(x, m.lo);
      ASSERT_LE(x, m.hi);
      ASSERT_GE(x, last); // monotone: LHS strata map to equal-probability intervals
      last = x;
      EXPECT_NEAR(m.cdf(x), u, 1e-9) << u;
    }
  }
}

TEST(Marginals, MeansMatchTheClosedForms) {
  // Triangular (0, 0.1, 0.4): (a + c + b) / 3.  Symmetric truncation: the centre.  Deep upper
  // tail, a = 15 sd: E - lo = sd (phi(a) / Q(a) - a) ~ sd (1/a - 2/a^3 + 10/a^5) (Mills ratio).
  const std::vector<Marginal> ms = examples();
  EXPECT_NEAR(ms[4].expectation(), 0.5 / 3.0, 1e-15);
  EXPECT_NEAR(ms[1].expectation(), 0.0, 1e-15);
  EXPECT_NEAR(ms[2].expectation(), 0.3 + 0.02 * (1.0 / 15 - 2.0 / std::pow(15, 3) + 10.0 / std::pow(15, 5)),
              1e-8);
  // The sample mean of the inverse-CDF transform of a midpoint rule in u converges to it.
  for (const Marginal& m : ms) {
    double sum = 0.0;
    const int n = 200000;
    for (int k = 0; k < n; ++k)
      sum += m.quantile((k + 0.5) / n);
    EXPECT_NEAR(sum / n, m.expectation(), 1e-6 * (m.hi - m.lo)) << to_string(m.kind);
  }
  EXPECT_THROW((Marginal{MarginalKind::kTriangular, 0.0, 0.4, 0.0, 1.0, 0.5}.validate()),
               std::invalid_argument);
  EXPECT_THROW((Marginal{MarginalKind::kTruncatedNormal, 0.0, 0.4, 0.0, 0.0}.validate()),
               std::invalid_argument);
  EXPECT_EQ(marginal_kind_from_string("triangular"), MarginalKind::kTriangular);
  EXPECT_THROW(marginal_kind_from_string("beta"), std::invalid_argument);
}

TEST(GaussianCopula, RankCorrelationIsTheClosedForm) {
  const double rho = 0.8;
  Eigen::MatrixXd r(3, 3);
  r << 1.0, rho, 0.0, rho, 1.0, 0.0, 0.0, 0.0, 1.0;
  const GaussianCopula c(r);
  const std::vector<Marginal> ms = examples();
  std::uint64_t state = 42;
  std::vector<double> x0, x1, x2;
  const int n = 20000;
  for (int k = 0; k < n; ++k) {
    double u[3] = {uniform(state), uniform(state), uniform(state)};
    c.apply(u);
    x0.push_back(ms[3].quantile(u[0])); // a skewed truncated normal
    x1.push_back(ms[4].quantile(u[1])); // a triangular
    x2.push_back(u[2]);
  }
  // se of Spearman's rho at n = 20000, rho_S ~ 0.79: ~ (1 - rho_S^2) / sqrt(n) ~ 0.003.
  EXPECT_NEAR(stats::spearman(x0, x1), 6.0 / kPi * std::asin(rho / 2.0), 0.012);
  EXPECT_NEAR(stats::spearman(x0, x2), 0.0, 0.03);
  // The identity leaves u bit for bit unchanged (the default box stays as it was).
  const GaussianCopula id(Eigen::MatrixXd::Identity(3, 3));
  double u[3] = {0.1, 0.5, 0.999};
  id.apply(u);
  EXPECT_EQ(u[0], 0.1);
  EXPECT_EQ(u[2], 0.999);
  Eigen::MatrixXd bad(2, 2);
  bad << 1.0, 1.0, 1.0, 1.0;
  EXPECT_THROW(GaussianCopula{bad}, std::invalid_argument);
  Eigen::MatrixXd npd(3, 3);
  npd << 1.0, 0.9, -0.9, 0.9, 1.0, 0.9, -0.9, 0.9, 1.0;
  EXPECT_THROW(GaussianCopula{npd}, std::invalid_argument);
}

} // namespace
} // namespace bipedmc::uq
