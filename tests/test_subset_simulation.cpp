// Subset simulation on a linear limit state in standard normal space, Y = sum_i x_i / sqrt(d)
// (Y ~ N(0, 1)), so P(Y >= beta) = Phi(-beta) exactly: the estimate of P = 1e-5 (beta = 4.265)
// in d = 10 against it over repeated runs, the reported CV against the runs' spread, the cost
// N + (m - 1) N (1 - p0), determinism; the probability level 0 sees directly; bad options.
#include <cmath>
#include <iostream>
#include <vector>

#include <boost/math/distributions/normal.hpp>
#include <gtest/gtest.h>

#include "uq/subset_simulation.hpp"

namespace bipedmc::uq {
namespace {

BatchEvaluate linear(int d, long* calls = nullptr) {
  return [d, calls](const std::vector<double>& x, std::vector<double>& y) {
    y.assign(x.size() / static_cast<size_t>(d), 0.0);
    for (size_t i = 0; i < y.size(); ++i) {
      for (int k = 0; k < d; ++k)
        y[i] += x[i * static_cast<size_t>(d) + static_cast<size_t>(k)];
      y[i] /= std::sqrt(static_cast<double>(d));
    }
    if (calls) *calls += static_cast<long>(y.size());
  };
}

TEST(SubsetSimulation, LinearLimitStateMatchesPhiOfMinusBeta) {
  const boost::math::normal_distribution<double> n;
  const double beta = -boost::math::quantile(n, 1e-5), exact = boost::math::cdf(n, -beta);
  EXPECT_NEAR(exact, 1e-5, 1e-15);
  const int runs = 40, d = 10;
  double sum = 0.0, sum2 = 0.0, sum_cv = 0.0;
  for (int k = 0; k < runs; ++k) {
    SubsetOptions o;
    o.n = 500;
    o.seed = 100 + static_cast<std::uint64_t>(k);
    long calls = 0;
    const SubsetResult r = subset_simulation(d, beta, linear(d, &calls), o);
    ASSERT_TRUE(r.converged);
    EXPECT_TRUE(r.levels == 5 || r.levels == 6) << r.levels; // 10^-5 = 0.1^4 * 0.1: at a level's edge
    EXPECT_EQ(r.evaluations, calls);
    EXPECT_EQ(r.evaluations, 500 + (r.levels - 1) * 450);
    sum += r.probability, sum2 += r.probability * r.probability, sum_cv += r.cv;
  }
  const double mean = sum / runs, sd = std::sqrt((sum2 - runs * mean * mean) / (runs - 1));
  const double mean_cv = sum_cv / runs;
  std::cout << "P = 1e-5, d = 10, N = 500, " << runs << " runs: mean estimate " << mean << ", sd " << sd
            << " (CV " << sd / mean << "), mean reported CV " << mean_cv << "\n";
  // The runs centre on P (the bias of subset simulation is O(1/N)): within 3 standard errors.
  EXPECT_NEAR(mean, exact, 3.0 * sd / std::sqrt(runs));
  // The reported CV is that of the runs' spread, within a factor 2.
  EXPECT_GT(mean_cv, 0.5 * sd / mean);
  EXPECT_LT(mean_cv, 2.0 * sd / mean);
  // Plain Monte Carlo with the same CV would need (1 - P) / (P CV^2) samples.
  EXPECT_GT((1.0 - exact) / (exact * mean_cv * mean_cv), 50.0 * (500 + 4 * 450));
}

TEST(SubsetSimulation, IsDeterministicAndSeesLargeProbabilitiesAtLevelZero) {
  SubsetOptions o;
  o.n = 200;
  const SubsetResult a = subset_simulation(4, 3.0, linear(4), o), b = subset_simulation(4, 3.0, linear(4), o);
  EXPECT_EQ(a.probability, b.probability);
  EXPECT_EQ(a.cv, b.cv);
  EXPECT_EQ(a.thresholds, b.thresholds);
  // P(Y >= 0) = 1/2: the first threshold (the 10 % quantile from the top, ~1.28) is above 0,
  // so level 0 decides it directly.
  const SubsetResult half = subset_simulation(4, 0.0, linear(4), o);
  EXPECT_EQ(half.levels, 1);
  EXPECT_NEAR(half.probability, 0.5, 4.0 * std::sqrt(0.25 / 200));
  EXPECT_NEAR(half.cv, std::sqrt(0.5 / (0.5 * 200)), 0.02);
  o.p0 = 0.3; // N p0 = 60 but 1 / p0 is not an integer
  EXPECT_THROW(subset_simulation(4, 3.0, linear(4), o), std::invalid_argument);
}

} // namespace
} // namespace bipedmc::uq
