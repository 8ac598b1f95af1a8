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
#include "uq/two_sample.hpp" // the two-sample statistics the comparison uses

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
