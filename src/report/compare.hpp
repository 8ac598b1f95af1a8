// Statistical regression test between two campaigns of the same uncertainty box (`bipedmc
// compare BASELINE CANDIDATE`), per headline metric (all nine of the report, the Lyapunov ones
// included) and for the failure and mu > mu_limit rates, with a Bonferroni-corrected verdict.
// When to use which, and the error statements: src/campaign/README.md, "Compare".
//
// Two regimes, chosen from the files:
//   paired    both campaigns evaluated the same samples: same box, design, seed and N, and the
//             stored sampled values of every sample done in both are bitwise equal.  Sample i
//             of one is sample i of the other, and the differences d_i = y_i - x_i carry the
//             effect without the sample-to-sample spread: Wilcoxon's signed-rank test on d
//             (the sign test beside it), a paired bootstrap (pairs resampled together) of the
//             50/90/99 % quantile shifts, McNemar's exact test for the rates.
//   unpaired  otherwise (another seed or N): the two-sample Kolmogorov-Smirnov test, bootstrap
//             intervals with the campaigns resampled independently, Fisher's exact test.
//
// Orientation: every shift and change is candidate - baseline, signed so that positive = worse
// (for min_normal_force and alpha_margin, where low is bad, the values are negated first, so
// their "q90" is the 10 % quantile).
//
// Verdict (per metric, then overall), with m = 11 tests (9 metrics + 2 rates), threshold alpha/m:
//   regressed  the metric's test (signed-rank or KS) has p < alpha/m and the interval of the
//              q50 or q90 shift lies entirely above the margin (0 without a tolerance: the 95 %
//              percentile interval, as before; with a tolerance: the one-sided normal-bootstrap
//              bound shift - z se, z = Phi^-1(1 - alpha/m)), or a rate increases with p < alpha/m
//              (and, with a tolerance, by more than it at the same level);
//   improved   nothing regressed, and symmetrically something improved;
//   same       otherwise.  With a tolerance a metric is also reported `equivalent` (TOST: both
//              shift - z se > -margin and shift + z se < margin, for q50 and q90).
// When both campaigns come from the same distribution (or, paired, the differences are
// symmetric about 0), "regressed" needs one of the m tests to reject at alpha/m, so
// P(false alarm) <= alpha (Bonferroni).  With a tolerance, a true shift inside the margin also
// needs a one-sided bound at level 1 - alpha/m to miss it, so P(false alarm) <= alpha again
// (to the normal approximation of the bootstrap distribution).
#pragma once

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "base/errors.hpp"
#include "base/splitmix64.hpp"

namespace bipedmc {

/// An equivalence margin: a shift smaller than this does not matter.
struct Tolerance {
  double value = 0.0;    ///< >= 0
  bool relative = false; ///< value is a fraction of |baseline quantile| (metrics; for rates: absolute)
};

/// Parses "NAME=VALUE" or "NAME=VALUE%" (NAME a headline metric, failure_rate,
/// mu_exceedance_rate or `all`; VALUE >= 0 in the metric's unit, or percent of the baseline's
/// quantile; for a rate, the change of the rate, percent = percentage points).  Throws
/// UsageError naming the problem, after `origin` (the option, or the study file and key).
std::pair<std::string, Tolerance> parse_tolerance(const std::string& spec,
                                                  const std::string& origin = "--tolerance");

struct CompareOptions {
  double alpha = 0.01;    ///< false-alarm rate of the verdict (family-wise, Bonferroni over the tests)
  int bootstrap = 2000;   ///< bootstrap resamples of the quantile-shift intervals
  std::uint64_t seed = 1; ///< seed of the bootstrap
  std::map<std::string, Tolerance> tolerances; ///< per metric or rate name, or "all"
  bool allow_incomplete = false; ///< compare a campaign with pending samples (flagged) instead of refusing
  bool unpaired = false;         ///< use the unpaired tests even when the samples are shared
};

/// A campaign with pending samples given to compare without allow_incomplete.
class CampaignIncomplete : public RefusalError {
public:
  using RefusalError::RefusalError;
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

/// Compares two campaign files (JSON: baseline, candidate, paired, alpha, tests, threshold,
/// metrics, rates, verdict, false_alarm_rate, statement).  Throws CampaignMismatch (with the
/// reason) when they do not sample the same uncertainty box: mode, side, bounds, sampling design
/// or mu_limit differ (seeds and N may differ); CampaignIncomplete when a campaign has pending
/// samples and options.allow_incomplete is false; std::invalid_argument for a tolerance of an
/// unknown metric; other errors (missing file, not a campaign) as std::exception.  The
/// candidate study's `[compare] tolerance` (compare_config.hpp) adds its margins under those of
/// options.tolerances (JSON: tolerances_from_study); a bad item throws UsageError naming the
/// candidate file and compare.tolerance.
nlohmann::ordered_json compare_campaigns(const std::string& baseline, const std::string& candidate,
                                         const CompareOptions& options);

/// The comparison as Markdown: a table per metric, the rates and the verdict.
std::string compare_markdown(const nlohmann::ordered_json& comparison);

} // namespace bipedmc
