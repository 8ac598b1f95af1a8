// Statistical regression test between two campaigns of the same uncertainty box (`bipedmc
// compare BASELINE CANDIDATE`): per headline metric the two-sample Kolmogorov-Smirnov test,
// bootstrap intervals of the shift of the 50/90/99 % quantiles and the worst-case change; the
// failure and mu > mu_limit rates with Fisher's exact test; a Bonferroni-corrected verdict.
//
// Orientation: every shift and change is candidate - baseline, signed so that positive = worse
// (for min_normal_force, where low is bad, the values are negated first, so its "q90" is the
// 10 % quantile of the force).
//
// Verdict (per metric, then overall), with m = 9 tests (7 KS + 2 Fisher) and threshold alpha/m:
//   regressed  KS p < alpha/m and the bootstrap interval of the q50 or q90 shift lies entirely
//              above 0, or a rate increases with Fisher p < alpha/m;
//   improved   nothing regressed, and symmetrically something improved;
//   same       otherwise.
// When both campaigns come from the same distribution, "regressed" needs at least one of the
// m tests to reject at alpha/m, so P(false alarm) <= alpha (Bonferroni; Fisher's test is exact
// and conservative, the KS p-value is asymptotic, see ks_two_sample).  The interval condition
// only guards the direction of the effect and never adds false alarms.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

namespace bipedmc {

struct CompareOptions {
  double alpha = 0.01;    ///< false-alarm rate of the verdict (family-wise, Bonferroni over the tests)
  int bootstrap = 2000;   ///< bootstrap resamples of the quantile-shift intervals
  std::uint64_t seed = 1; ///< seed of the bootstrap
};

/// SplitMix64 (Steele, Lea, Flood 2014): the bootstrap's deterministic generator.
class SplitMix64 {
public:
  explicit SplitMix64(std::uint64_t seed) : state_(seed) {}
  std::uint64_t next();
  /// Uniform on [0, 1): (next() >> 11) * 2^-53.
  double uniform() { return static_cast<double>(next() >> 11) * 0x1.0p-53; }

private:
  std::uint64_t state_;
};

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

/// Compares two campaign files (JSON: baseline, candidate, alpha, tests, threshold, metrics,
/// rates, verdict, false_alarm_rate, statement).  Throws
/// CampaignMismatch (with the reason) when they do not sample the same uncertainty box: mode,
/// side, bounds, sampling design or mu_limit differ (seeds and N may differ); other errors
/// (missing file, not a campaign) as std::exception.
nlohmann::ordered_json compare_campaigns(const std::string& baseline, const std::string& candidate,
                                         const CompareOptions& options);

/// The comparison as Markdown: a table per metric, the rates and the verdict.
std::string compare_markdown(const nlohmann::ordered_json& comparison);

} // namespace bipedmc
