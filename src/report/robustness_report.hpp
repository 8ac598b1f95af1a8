// The robustness report of a campaign as typed data (src/campaign/README.md, "Report"):
// analyze() computes it from a loaded campaign without simulating; report_json.hpp and
// report_markdown.hpp render it.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "campaign/worst_case_result.hpp"
#include "config/campaign_study.hpp"
#include "report/headline.hpp"
#include "requirements/requirements.hpp"
#include "sim/simulation_result.hpp"
#include "uq/sampling.hpp"

namespace bipedmc {

struct CampaignData;

struct ReportOptions {
  /// Include the worst-case search stored in the file (`report --no-search`: leave it out).
  /// The report never simulates: the search is a phase of the campaign.
  bool search = true;
  int threads = 0;     ///< unused (the report runs no simulation); kept for the command line
  double level = 0.95; ///< confidence level of the intervals
  double delta = 0.01; ///< 1 - confidence of the probabilistic worst-case statement
};

/// k of n with its Clopper-Pearson interval at `level`; with n = 0 nothing is estimated
/// (estimate and interval NaN).
struct RateEstimate {
  long k = 0, n = 0;
  double estimate = 0.0, lo = 0.0, hi = 0.0, level = 0.0;
};

/// A campaign sample: its index and sampled values (replayable with `simulate --sample i`).
struct SampleRef {
  long index = -1;
  std::array<double, kNumSampled> values{};
};

/// Quantile p of a headline's values with its order-statistic interval.
struct QuantileRow {
  double p = 0.0, value = 0.0, lo = 0.0, hi = 0.0, coverage = 0.0;
  bool bounded = false;
  /// When N cannot give a two-sided interval at the level (q99 with N < ~300): the one-sided
  /// bound it supports, "lower" (q_p >= lo, hi = +inf) or "upper" (q_p <= hi, lo = -inf),
  /// with its coverage; "" for a two-sided interval (or none reaching the level either).
  std::string one_sided;
};

/// A headline metric over the samples with a controller (src/campaign/README.md, "Failures"):
/// the values of the samples that ended ok, and the samples that failed in closed loop as
/// censored observations, ranked beyond every value (+inf, or -inf for low-is-bad).  Design
/// failures have no closed loop and are counted by the report's design yield instead.
struct HeadlineSummary {
  const Headline* headline = nullptr;
  size_t n = 0;           ///< observations: ok samples with a value and censored samples; 0: none
  size_t censored = 0;    ///< of them, closed-loop failures
  double worst = 0.0;     ///< largest (smallest for low-is-bad); +-inf when a sample failed
  SampleRef worst_sample; ///< the first sample reaching it (a failed one when censored > 0)
  SimStatus worst_status = SimStatus::kOk; ///< its status
  /// The worst value of the samples that ended ok, and the first of them reaching it (NaN and
  /// index -1 when none did): the bound a censored quantile is known to lie beyond.
  double worst_completed = 0.0;
  SampleRef worst_completed_sample;
  /// The column of the metric the worst value is in (the actuator of peak_tau, the foot of
  /// min_normal_force, the coordinate of nu and alpha margin); -1 for single-column headlines.
  int worst_column = -1;
  /// Of the bad tail: 50/90/99 % (50/10/1 % for low-is-bad).  A quantile among the censored
  /// samples is +-inf: not identifiable, only known to lie beyond worst_completed.
  std::vector<QuantileRow> quantiles;
};

/// Rank correlations of a headline with every active sampled coordinate.
struct Sensitivity {
  bool computed = false;        ///< at least coordinates + 3 samples with a value, not all equal
  bool constant = false;        ///< every value the same (e.g. 0 without a torque limit): no ranking
  std::vector<int> coords;      ///< active coordinates, then varied factors (coordinate_name)
  std::vector<double> spearman; ///< per coordinate
  std::vector<double> prcc;     ///< per coordinate
  std::vector<int> ranking;     ///< coordinates by decreasing |PRCC| (|rho| where PRCC is NaN)
};

/// Does the theory's promise, (20)-(21), hold in simulation?
struct LyapunovSummary {
  long n = 0;                         ///< samples with a controller (ok and closed-loop failures)
  long failed = 0;                    ///< of them, failed in closed loop: counted as not holding
  long nu_below_one = 0;              ///< realized nu_i < 1 for every i
  long alpha_margin_at_least_one = 0; ///< alpha margin >= 1 for every i
  double k_min_realized = 0.0;        ///< min over the samples of the realized K_ii (NaN: none)
  double k_min_design = 0.0;
  std::vector<long> margin_held_but_left_layer; ///< the first 50 such samples
};

/// The required friction against the centre-of-mass bound.
struct FrictionSummary {
  std::string distribution;
  size_t n = 0;            ///< samples with a controller and a value: ok ones, and the failed (censored)
  size_t contact_lost = 0; ///< of them, lost contact: no mu holds a lifting foot (censored, +inf)
  size_t slip = 0;         ///< of them, slipped: needed more than ground_mu (censored, +inf)
  size_t failed = 0;       ///< of them, every closed-loop failure (slip and contact_lost included)
  double ground_mu = 0.0;  ///< implementation.ground_mu (0: unlimited)
  /// Medians and worst values over the n samples, a failed sample ranked as +inf (beyond every
  /// value); NaN when there is no sample.  worst_completed: over the ok samples.  The CoM bound
  /// and the excess are over the ok samples (a failure's ratio is not known).
  double mu_required_worst_completed = 0.0;
  double mu_required_median = 0.0, mu_required_worst = 0.0;
  double mu_com_bound_median = 0.0, mu_com_bound_worst = 0.0;
  double excess_median = 0.0, excess_worst = 0.0; ///< mu_required / mu_com_bound - 1
};

struct FailedSample {
  long index = 0;
  SimStatus status = SimStatus::kOk;
  std::string message;
};

/// What the report says about the worst-case search.
enum class SearchSection {
  kOmitted,   ///< not asked for (report --no-search)
  kNotStored, ///< the file holds no search (campaign --no-search, an older file, a shard)
  kStored,    ///< the stored search
};

struct RobustnessReport {
  std::string file;
  /// The study the campaign ran (the report's header: the box, the gains, the requirements).
  CampaignStudy study;
  /// The boundary-layer bound 2 eps_i / (e Lambda_i) of each coordinate [m, m, rad]: with s =
  /// e_dot + 2 Lambda e + Lambda^2 int e, E(p) = p / (p + Lambda)^2 S(p), whose impulse response
  /// exp(-Lambda t) (1 - Lambda t) has L1 norm 2 / (e Lambda): |s_i| <= eps_i from t = 0 keeps
  /// |e_i| <= 2 eps_i / (e Lambda_i) (src/campaign/README.md, "tracking_ratio").
  Vec3 boundary_layer_bound = Vec3::Zero();
  std::string study_name, study_hash, seed, design, mode, side;
  std::string distribution; ///< inside the box: distribution_summary (uq/sampling.hpp)
  long samples = 0, done = 0;
  size_t complete_trajectories = 0;
  std::array<long, kNumSimStatus> status{};
  std::vector<FailedSample> first_failures; ///< the first 20 samples with status > 0
  RateEstimate failure_rate;                ///< done samples not ok
  RateEstimate design_failure_rate;         ///< done samples the design gave no controller
  RateEstimate closed_loop_failure_rate;    ///< samples with a controller that failed in closed loop
  double mu_limit = 0.0;
  /// Samples with a controller that need mu > mu_limit: ok ones above it, and every closed-loop
  /// failure (censored: a slip needed more than ground_mu, a lost contact more than any mu).
  RateEstimate mu_exceedance_rate;
  long worst_case_n = 0; ///< complete samples of the probabilistic worst case
  double delta = 0.0;
  double epsilon = 0.0; ///< 1 - delta^(1/n); NaN when n = 0
  std::string valid_for_design;
  /// Metrics this version computes that the file lacks (an older bipedmc wrote it): said in the
  /// report; their values read NaN (CampaignData::missing_metrics).  Empty for a current file.
  std::string missing_metrics;
  std::array<HeadlineSummary, kNumHeadlines> metrics;
  std::array<Sensitivity, kNumHeadlines> sensitivity;
  LyapunovSummary lyapunov;
  FrictionSummary friction;
  SearchSection search_section = SearchSection::kOmitted;
  WorstCaseSearch search; ///< when kStored
  /// The study's [requirements] evaluated on every done sample, with the verdict (an empty
  /// list: the study states none, and the report says nothing of them).
  RequirementResults requirements;
};

/// The report of a campaign; runs no simulation.  `d` is loaded (load_campaign: every row in
/// memory) or a header (load_campaign_header): then the file is read one column at a time
/// (campaign/campaign_columns.hpp), and the report is the same, bit for bit.  Throws
/// CampaignMismatch for a file of another metric layout.
RobustnessReport analyze(const CampaignData& d, const ReportOptions& options);

} // namespace bipedmc
