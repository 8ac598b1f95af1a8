// A replay: one campaign point simulated again with its whole time series — a campaign sample
// (its 26 sampled values, its implementation factors and its sensing-noise stream (seed, i), so
// that the replay is that row, bit for bit) or a stored worst point of the search.  The one
// definition of what a replay is: `bipedmc simulate --sample / --from` and the Python module's
// simulate(sample=...) and Campaign.replay() call these functions (src/app/README.md).
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "config/study_config.hpp"
#include "sim/simulation_result.hpp"
#include "uq/sampling.hpp"

namespace bipedmc {

struct CampaignData;

/// Which point of a campaign: a sample index, or the stored worst point of one search objective.
struct ReplayRequest {
  long sample = -1;  ///< campaign sample i (>= 0), or -1
  std::string worst; ///< objective of the stored worst point (e.g. mu_required), or ""
};

/// A replayed point and where it came from.
struct Replay {
  /// The study as the point ran: the sample's perturbation, initial error and implementation
  /// factors written into it (what the simulate file records as its study).
  StudyConfig study;
  SimulationResult result;
  std::string what;                         ///< "sample 12" or "worst mu_required"
  std::string from;                         ///< the campaign file replayed from ("" for a study's campaign)
  ReplayRequest request;                    ///< as asked
  long samples = 0;                         ///< N of the campaign
  std::uint64_t seed = 0;                   ///< its seed
  std::string design;                       ///< its sampling design
  std::string study_hash;                   ///< its study hash ("" for a study's campaign)
  std::array<double, kNumSampled> values{}; ///< the 26 sampled values
  FactorValues factors = no_factors();      ///< the implementation factors (NaN: not varied)
  std::vector<int> factor_ids;              ///< the factors the campaign varies
};

/// Replays point `request` of the campaign `d` (loaded by load_campaign): its study, seed and N;
/// a sample's stored values and factors (the row, bit for bit: sensing noise (seed, i)); a worst
/// point's stored values with the factors of the sample its search started from (a corner: the
/// study's) and the noise of stream (seed, 0), as the search evaluated it.  Throws UsageError for
/// a request that names no stored point (the message names the choices).
Replay replay_point(const CampaignData& d, const ReplayRequest& request);

/// Replays sample `sample` of the campaign of `study` with N `samples` (0: the study's) and
/// `seed` (none: the study's), without its file: the values, factors and noise stream that
/// campaign gives sample i.  Throws UsageError when N is needed (LHS, corners) and not given, or
/// i is outside the campaign.
Replay replay_study_sample(const StudyConfig& study, long sample, long samples,
                           std::optional<std::uint64_t> seed);

/// The study's own [perturbation] and [initial] error (`bipedmc simulate STUDY`, Python
/// simulate(study)), with the sensing noise of stream (seed, 0).
Replay replay_study(const StudyConfig& study, std::uint64_t seed);

/// Simulates the 26 sampled values `values` of the study's box as a point that is no sample: the
/// study's implementation (no factors) and the sensing noise of stream (seed, 0) (Python
/// simulate(perturbation=...)).
Replay replay_values(const StudyConfig& study, const std::array<double, kNumSampled>& values,
                     std::uint64_t seed);

/// Writes the replay as a simulate file (write_simulation) with, for a replay from a campaign
/// file, the root attributes replay_of, replay_point, replay_sample, replay_worst,
/// replay_samples, replay_seed, replay_design, replay_study_hash, replay_values and the
/// factors' replay_factor_names / replay_factor_values.  Throws OutputError.
void write_replay(const std::string& path, const Replay& replay);

} // namespace bipedmc
