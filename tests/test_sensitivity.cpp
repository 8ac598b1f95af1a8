// Sobol' indices (Saltelli design, Saltelli-2010 / Jansen estimators) and Morris screening
// against known answers: the Ishigami function and the Sobol' g-function with their analytic
// indices (inside the 95 % bootstrap interval at N = 2^13, and within 0.03), Morris' elementary
// effects of a linear function (exact, sigma = 0) and the g-function's ranking.
#include <algorithm>
#include <cmath>
#include <vector>

#include <gtest/gtest.h>

#include "uq/morris_screening.hpp"
#include "uq/sobol_indices.hpp"

namespace bipedmc::sensitivity {
namespace {

/// f on the N (d + 2) points of saltelli_base(n, d), in sobol_indices' order.
template <class F> std::vector<double> evaluate(const SaltelliBase& base, F&& f) {
  std::vector<double> values, u(static_cast<size_t>(base.d));
  for (int block = 0; block < base.d + 2; ++block)
    for (long j = 0; j < base.n; ++j) {
      base.point(block, j, u.data());
      values.push_back(f(u.data()));
    }
  return values;
}

TEST(SaltelliDesign, BlocksAreAWithOneColumnOfB) {
  const SaltelliBase base = saltelli_base(64, 3);
  EXPECT_EQ(base.evaluations(), 64 * 5);
  std::vector<double> a(3), b(3), ab(3);
  for (long j = 0; j < 64; ++j) {
    base.point(0, j, a.data());
    base.point(1, j, b.data());
    for (int i = 0; i < 3; ++i) {
      base.point(2 + i, j, ab.data());
      for (int k = 0; k < 3; ++k)
        EXPECT_EQ(ab[static_cast<size_t>(k)], k == i ? b[static_cast<size_t>(k)] : a[static_cast<size_t>(k)]);
    }
    for (int k = 0; k < 3; ++k) {
      EXPECT_GE(a[static_cast<size_t>(k)], 0.0);
      EXPECT_LT(a[static_cast<size_t>(k)], 1.0);
    }
  }
  // Point 1 of the Sobol' sequence is (1/2, ..., 1/2).
  base.point(0, 0, a.data());
  EXPECT_EQ(a[0], 0.5);
  EXPECT_THROW(saltelli_base(1, 3), std::invalid_argument);
}

TEST(SobolIndices, IshigamiMatchesTheAnalyticIndices) {
  double first[3], total[3];
  ishigami_indices(7.0, 0.1, first, total);
  EXPECT_NEAR(first[0], 0.3139, 1e-4); // Saltelli et al. 2008, Table 4.3 (rounded)
  EXPECT_NEAR(first[1], 0.4424, 1e-4);
  EXPECT_NEAR(total[0], 0.5576, 1e-4);
  EXPECT_NEAR(total[2], 0.2437, 1e-4);
  const long n = 8192; // cost N (d + 2) = 40 960 evaluations
  const SaltelliBase base = saltelli_base(n, 3);
  const SobolIndices s =
      sobol_indices(evaluate(base, [](const double* u) { return ishigami(u); }), n, 3, 300);
  for (int i = 0; i < 3; ++i) {
    const size_t k = static_cast<size_t>(i);
    EXPECT_NEAR(s.first[k], first[i], 0.03) << i;
    EXPECT_NEAR(s.total[k], total[i], 0.03) << i;
    EXPECT_LE(s.first_lo[k], first[i]) << i;
    EXPECT_GE(s.first_hi[k], first[i]) << i;
    EXPECT_LE(s.total_lo[k], total[i]) << i;
    EXPECT_GE(s.total_hi[k], total[i]) << i;
    EXPECT_LT(s.first_hi[k] - s.first_lo[k], 0.1) << i;
  }
  // Deterministic.
  const SobolIndices again =
      sobol_indices(evaluate(base, [](const double* u) { return ishigami(u); }), n, 3, 300);
  EXPECT_EQ(again.first_lo, s.first_lo);
  EXPECT_EQ(again.total, s.total);
}

TEST(SobolIndices, GFunctionMatchesTheAnalyticIndices) {
  const std::vector<double> a = {0, 1, 4.5, 9, 99, 99, 99, 99};
  std::vector<double> first, total;
  g_function_indices(a, first, total);
  EXPECT_NEAR(first[0], 0.7162, 1e-4); // V_1 = 1/3, V = prod(1 + V_i) - 1
  const long n = 8192;                 // cost N (d + 2) = 81 920 evaluations
  const SaltelliBase base = saltelli_base(n, 8);
  const SobolIndices s =
      sobol_indices(evaluate(base, [&](const double* u) { return g_function(u, a); }), n, 8, 300);
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_NEAR(s.first[i], first[i], 0.03) << i;
    EXPECT_NEAR(s.total[i], total[i], 0.03) << i;
    EXPECT_LE(s.first_lo[i], first[i]) << i;
    EXPECT_GE(s.first_hi[i], first[i]) << i;
    EXPECT_LE(s.total_lo[i], total[i]) << i;
    EXPECT_GE(s.total_hi[i], total[i]) << i;
  }
  // Interactions: ST > S for the influential inputs (the product couples them).
  EXPECT_GT(total[0] - first[0], 0.05);
  EXPECT_GT(s.total[0] - s.first[0], 0.03);
}

TEST(SobolIndices, AnAdditiveFunctionHasNoInteraction) {
  // f = u1 + 2 u2: V_i = c_i^2 / 12, S = ST = (1/5, 4/5); u3 is inert (S = ST = 0 exactly).
  const long n = 4096;
  const SaltelliBase base = saltelli_base(n, 3);
  const SobolIndices s =
      sobol_indices(evaluate(base, [](const double* u) { return u[0] + 2.0 * u[1]; }), n, 3, 100);
  EXPECT_NEAR(s.first[0], 0.2, 0.01);
  EXPECT_NEAR(s.first[1], 0.8, 0.01);
  EXPECT_NEAR(s.total[0], 0.2, 0.01);
  EXPECT_NEAR(s.total[1], 0.8, 0.01);
  EXPECT_EQ(s.first[2], 0.0);
  EXPECT_EQ(s.total[2], 0.0);
  EXPECT_THROW(sobol_indices(std::vector<double>(10, 0.0), n, 3), std::invalid_argument);
}

TEST(Morris, LinearFunctionHasExactElementaryEffects) {
  const std::vector<double> c = {3.0, -1.0, 0.0, 0.5};
  const MorrisDesign m = morris_design(20, 4, 4, 7);
  EXPECT_EQ(m.evaluations(), 20 * 5);
  std::vector<double> values;
  for (long k = 0; k < m.evaluations(); ++k) {
    const double* x = &m.points[static_cast<size_t>(k * 4)];
    double f = 0.0;
    for (int i = 0; i < 4; ++i) {
      f += c[static_cast<size_t>(i)] * x[i];
      EXPECT_GE(x[i], -1e-15);
      EXPECT_LE(x[i], 1.0 + 1e-15);
    }
    values.push_back(f);
  }
  const MorrisResult r = morris_effects(m, values);
  for (size_t i = 0; i < 4; ++i) {
    EXPECT_NEAR(r.mu[i], c[i], 1e-12) << i;
    EXPECT_NEAR(r.mu_star[i], std::abs(c[i]), 1e-12) << i;
    EXPECT_NEAR(r.sigma[i], 0.0, 1e-12) << i;
  }
  // Each step moves one coordinate, by +-Delta = +-2/3 for 4 levels.
  for (int t = 0; t < m.r; ++t)
    for (int s = 0; s < m.d; ++s) {
      const double* x0 = &m.points[static_cast<size_t>((t * 5 + s) * 4)];
      const double* x1 = x0 + 4;
      int moved = 0;
      for (int i = 0; i < 4; ++i)
        if (x0[i] != x1[i]) {
          ++moved;
          EXPECT_NEAR(std::abs(x1[i] - x0[i]), 2.0 / 3.0, 1e-15);
        }
      EXPECT_EQ(moved, 1);
    }
}

TEST(Morris, RanksTheGFunctionInputs) {
  const std::vector<double> a = {0, 1, 4.5, 9, 99, 99, 99, 99};
  const MorrisDesign m = morris_design(50, 8, 4, 3);
  std::vector<double> values;
  for (long k = 0; k < m.evaluations(); ++k)
    values.push_back(g_function(&m.points[static_cast<size_t>(k * 8)], a));
  const MorrisResult r = morris_effects(m, values);
  EXPECT_GT(r.mu_star[0], r.mu_star[1]);
  EXPECT_GT(r.mu_star[1], r.mu_star[2]);
  EXPECT_GT(r.mu_star[2], r.mu_star[3]);
  for (size_t i = 4; i < 8; ++i)
    EXPECT_LT(r.mu_star[i], 0.1 * r.mu_star[0]) << i;
  // |4u - 2| is V-shaped: effects of both signs, mu* >> |mu| for x1.
  EXPECT_GT(r.mu_star[0], 3.0 * std::abs(r.mu[0]));
}

} // namespace
} // namespace bipedmc::sensitivity
