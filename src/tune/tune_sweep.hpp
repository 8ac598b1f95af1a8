// A tune sweep: G gain sets x M common perturbation samples, evaluated in parallel, and what
// follows from it — objectives, Pareto set, recommendation (src/tune/README.md).
#pragma once

#include <array>
#include <functional>
#include <string>
#include <vector>

#include "config/campaign_study.hpp"
#include "exec/stop_signal.hpp"
#include "tune/gain_sets.hpp"
#include "tune/recommendation.hpp"
#include "tune/tune_config.hpp"
#include "tune/tune_objectives.hpp"
#include "uq/sampling.hpp"

namespace bipedmc {

/// Command-line choices of one tune run (the study gives the defaults).
struct TuneOptions {
  std::string out;    ///< sweep file
  int threads = 0;    ///< 0: campaign.threads of the study, and 0 there means all cores
  long gain_sets = 0; ///< 0: tune.gain_sets (Latin hypercube only)
  long samples = 0;   ///< 0: tune.samples
  bool progress = true;
  bool resume = false; ///< complete an interrupted sweep file of the same study, G and M
  bool force = false;  ///< replace an existing file
  /// Called by OpenMP thread 0 after each of its pairs with the pairs finished by this run so
  /// far (progress output, tests).  May set g_stop_signal (exec/stop_signal.hpp).
  std::function<void(long finished, long failed)> tick;
};

/// The whole sweep in memory.  Pair (g, j) is row g * M + j of `rows`.
struct TuneSweep {
  std::vector<GainSet> gain_sets;            ///< G
  std::vector<ControllerConfig> controllers; ///< G: the base [controller] with each set's factors
  long samples = 0;                          ///< M
  std::vector<std::array<double, kNumSampled>> perturbations; ///< M: Sampler::sample(j), shared by every set
  /// M: Sampler::factor_values(j), sample j's implementation factors of [implementation_uncertainty]
  /// (NaN: the study's own value), shared by every set
  std::vector<FactorValues> factors;
  std::vector<TuneRow> rows;                  ///< G x M, status -1 until computed
  Vec3 tracking_scale = Vec3::Constant(1e-3); ///< tune.tracking_scale [m, m, rad]
  TuneConstraints constraints;
  TuneObjective objective = kEWorst;
  std::vector<int> pareto_objectives; ///< TuneObjective indices of the Pareto set

  // Filled by finish_sweep once every pair is computed.
  bool complete = false;
  std::vector<TuneObjectives> objectives; ///< G
  std::vector<long> requirement_failures; ///< G: samples breaking a [requirements] entry
  std::vector<char> pareto;               ///< G: 1 = non-dominated
  Recommendation recommendation;

  // Bookkeeping of the run.
  long computed = 0;      ///< pairs computed by this run
  long failed = 0;        ///< pairs (of the whole sweep) whose status is not ok
  int signal = 0;         ///< SIGINT / SIGTERM that stopped the run, 0 when it ran to the end
  double wall_time = 0.0; ///< [s] of this run
  int threads = 1;

  long size() const { return static_cast<long>(gain_sets.size()); }
  const TuneRow& row(long g, long j) const { return rows[static_cast<size_t>(g * samples + j)]; }
  long pending() const;
};

/// Cross-section checks of a tune study and of the options; throws StudyError naming the key
/// (and the study's file) for alpha_scale with alpha_from_epsilon, epsilon_scale without it,
/// a box with nothing varied, --gain-sets on a grid, a grid of more than 10^6 points.
void validate_tune(const CampaignStudy& study, const TuneConfig& tune, const TuneOptions& options);

/// The gain sets, their controllers and the M common samples (campaign.design, campaign.seed and
/// [uncertainty], N = M), every pair pending.
TuneSweep plan_sweep(const CampaignStudy& study, const TuneConfig& tune, const TuneOptions& options);

/// The study that gain set g runs: the base study with controllers[g].
CampaignStudy study_for_gain_set(const CampaignStudy& study, const TuneSweep& sweep, long g);

/// Computes the pending pairs on `threads` threads (OpenMP, dynamic schedule).  Pair (g, j) is
/// evaluate_sample(study for gain set g, perturbations[j], factors[j], sensing stream (campaign.seed,
/// j)), campaign sample j with gain set g's controller: a pure function of (study, g, j), so
/// the rows do not depend on the thread count.  Pairs not yet started when g_stop_signal is set
/// stay pending.  Returns the pairs computed.  An exception of a pair (or of tick) is rethrown
/// once the threads are done (exec/parallel_for_samples.hpp).
long evaluate_sweep(const CampaignStudy& study, TuneSweep& sweep, int threads,
                    const std::function<void(long finished, long failed)>& tick = {});

/// Objectives, Pareto set and recommendation of a sweep without pending pairs.
void finish_sweep(TuneSweep& sweep);

/// Plans (or resumes from options.out), evaluates and writes the sweep file (atomically:
/// a temporary file beside it, then rename, also when SIGINT / SIGTERM stop it — then with the pending pairs
/// marked and complete = 0).  Throws StudyError, UsageError (M that the design cannot draw),
/// CampaignRefused (file exists without --force,
/// nothing to resume), CampaignMismatch (resume of another sweep), std::runtime_error (I/O).
TuneSweep run_tune(const CampaignStudy& study, const TuneConfig& tune, const TuneOptions& options);

} // namespace bipedmc
