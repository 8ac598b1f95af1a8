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

/// A headline metric over the complete samples with a value (NaN values dropped).
struct HeadlineSummary {
  const Headline* headline = nullptr;
  size_t n = 0;           ///< complete samples with a value; 0: no worst, no quantiles
  double worst = 0.0;     ///< largest (smallest for low-is-bad)
  SampleRef worst_sample; ///< the first sample reaching it
  /// The column of the metric the worst value is in (the actuator of peak_tau, the foot of
  /// min_normal_force, the coordinate of nu and alpha margin); -1 for single-column headlines.
  int worst_column = -1;
  std::vector<QuantileRow> quantiles; ///< of the bad tail: 50/90/99 % (50/10/1 % for low-is-bad)
};

/// Rank correlations of a headline with every active sampled coordinate.
struct Sensitivity {
  bool computed = false;        ///< at least coordinates + 3 samples with a value
  std::vector<int> coords;      ///< active coordinates, then varied factors (coordinate_name)
  std::vector<double> spearman; ///< per coordinate
  std::vector<double> prcc;     ///< per coordinate
  std::vector<int> ranking;     ///< coordinates by decreasing |PRCC| (|rho| where PRCC is NaN)
};

/// Does the theory's promise, (20)-(21), hold in simulation?
struct LyapunovSummary {
  long n = 0;                         ///< complete samples
  long nu_below_one = 0;              ///< realized nu_i < 1 for every i
  long alpha_margin_at_least_one = 0; ///< alpha margin >= 1 for every i
  double k_min_realized = 0.0;        ///< min over the samples of the realized K_ii (NaN: none)
  double k_min_design = 0.0;
  std::vector<long> margin_held_but_left_layer; ///< the first 50 such samples
};

/// The required friction against the centre-of-mass bound.
struct FrictionSummary {
  std::string distribution;
  size_t n = 0;            ///< complete samples (mu_required +inf where contact was lost)
  size_t contact_lost = 0; ///< of them, with mu_required = +inf (a normal force <= 0)
  /// Medians and worst values over the n samples, +inf counted as the worst value (the
  /// headline's convention); NaN when there is no sample.  The excess is over the samples
  /// with a finite mu_required and a positive mu_com_bound.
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
  double mu_limit = 0.0;
  RateEstimate mu_exceedance_rate; ///< complete samples with mu_required > mu_limit
  long worst_case_n = 0;           ///< complete samples of the probabilistic worst case
  double delta = 0.0;
  double epsilon = 0.0; ///< 1 - delta^(1/n); NaN when n = 0
  std::string valid_for_design;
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

/// The report of a loaded campaign; runs no simulation.  Throws CampaignMismatch for a file
/// of another metric layout.
RobustnessReport analyze(const CampaignData& d, const ReportOptions& options);

} // namespace bipedmc
