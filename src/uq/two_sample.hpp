// Two-sample statistics of `bipedmc compare` (src/report/README.md, "compare"): the
// Kolmogorov-Smirnov test (exact and asymptotic), Fisher's exact test, percentile-bootstrap
// shifts of quantiles (independent and paired), the sign test (and McNemar's exact test) and
// Wilcoxon's signed-rank test.  Pure functions of their samples; checked against scipy's and R's
// values in tests/test_compare.cpp.
#pragma once

#include <cstdint>
#include <vector>

namespace bipedmc {

/// a - b, with a == b (inf - inf included) no change: the shift between two values of one metric.
inline double difference(double a, double b) {
  return a == b ? 0.0 : a - b;
}

struct KsResult {
  double d; ///< sup_t |F_x(t) - F_y(t)|
  double p; ///< asymptotic p-value with Stephens' small-sample correction
};

/// Two-sample Kolmogorov-Smirnov test.  D over the pooled sample (ties handled by stepping
/// over equal values in both samples at once).  p-value: exact (ks_exact_p) when n m <= 10^6,
/// which covers campaigns of up to 1000 samples each; otherwise Kolmogorov's limit law with
/// Stephens' (1970) small-sample correction, p = Q_KS((sqrt(ne) + 0.12 + 0.11 / sqrt(ne)) D),
/// ne = n m / (n + m), as Numerical Recipes' kstwo.  Both assume continuous distributions (no
/// ties); with ties the p-value is conservative.  NaN values are dropped; throws
/// std::invalid_argument when a sample is empty then.
KsResult ks_two_sample(std::vector<double> x, std::vector<double> y);

/// Exact P(D_{n,m} >= d) under the null hypothesis (continuous F, no ties), by dynamic
/// programming over the lattice paths of the merged sample in O(n m).
double ks_exact_p(long n, long m, double d);

/// Kolmogorov's survival function Q_KS(lambda) = 2 sum (-1)^(k-1) exp(-2 k^2 lambda^2); 1 for
/// lambda < 0.18, where the series converges slowly and 1 - Q < 1e-15.
double kolmogorov_q(double lambda);

/// Two-sided Fisher exact test of k1 of n1 against k2 of n2: the sum of the hypergeometric
/// probabilities (margins fixed, computed with lgamma) of every table no more probable than the
/// observed one (relative tolerance 1e-7).  1 when a group is empty or no (or every) sample
/// has the property.  Throws std::invalid_argument for k < 0 or k > n.
double fisher_exact(long k1, long n1, long k2, long n2);

struct QuantileShift {
  double p;     ///< quantile level (of the oriented values)
  double shift; ///< quantile(candidate, p) - quantile(baseline, p) (stats::quantile definition)
  double lo;    ///< percentile-bootstrap interval at `level`
  double hi;
  double se = 0.0; ///< standard deviation of the bootstrap shifts (0 when a shift is infinite)
};

/// Shift of the p-quantiles (each p in ps) from `baseline` to `candidate` with percentile-
/// bootstrap intervals: `resamples` times, both samples are resampled independently (with
/// replacement, indices floor(u n) from SplitMix64(seed)), and the interval is the
/// (1 -+ level) / 2 empirical quantiles of the resampled shifts.  inf - inf counts as 0.
/// Throws std::invalid_argument for an empty sample, resamples < 1 or level outside (0, 1).
std::vector<QuantileShift> bootstrap_quantile_shift(const std::vector<double>& baseline,
                                                    const std::vector<double>& candidate,
                                                    const std::vector<double>& ps, double level,
                                                    int resamples, std::uint64_t seed);

/// The same with the pairs resampled together: `baseline` and `candidate` have equal lengths,
/// element i of both belongs to sample i, and each resample draws n indices floor(u n) and
/// takes both values of each.  Throws std::invalid_argument also for unequal lengths.
std::vector<QuantileShift> paired_bootstrap_quantile_shift(const std::vector<double>& baseline,
                                                           const std::vector<double>& candidate,
                                                           const std::vector<double>& ps, double level,
                                                           int resamples, std::uint64_t seed);

struct SignTestResult {
  long positive, negative, zero;
  double p; ///< two-sided exact: 2 min(P(K <= k), P(K >= k)), K ~ Binomial(positive + negative, 1/2), <= 1
};

/// Sign test of the differences d (zeros dropped, NaN dropped): are positive and negative
/// differences equally likely?  Also McNemar's exact test when d holds +1 / -1 per discordant
/// pair.  Binomial tail from Boost.Math.
SignTestResult sign_test(const std::vector<double>& d);

struct WilcoxonResult {
  long n;        ///< non-zero differences (NaN and zeros dropped, Wilcoxon's convention)
  double w_plus; ///< sum of the ranks (midranks for ties) of |d| over the positive d
  double z;      ///< (w_plus - n(n+1)/4 -+ 1/2) / sd, sd tie-corrected (0 when exact)
  double p;      ///< two-sided
  bool exact;    ///< p from the exact null distribution (n <= 50, no ties), else normal
};

/// Wilcoxon's signed-rank test of the differences d against symmetry about 0.  Exact for
/// n <= 50 without ties (the 2^n equally likely sign patterns counted by dynamic programming
/// over the rank sum), else the normal approximation with the tie correction of the variance,
/// n(n+1)(2n+1)/24 - sum(t^3 - t)/48, and a continuity correction of 1/2, as R's wilcox.test
/// and scipy.stats.wilcoxon(correction=True).
WilcoxonResult wilcoxon_signed_rank(const std::vector<double>& d);

} // namespace bipedmc
