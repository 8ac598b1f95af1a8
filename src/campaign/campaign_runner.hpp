// The parallel campaign driver: samples in blocks, OpenMP across a block, one writer.
#pragma once

#include <array>
#include <atomic>
#include <string>

#include "config/study_config.hpp"
#include "sim/simulation_result.hpp"

namespace bipedmc {

/// Command-line choices of one campaign run (the study gives the defaults).
struct CampaignOptions {
  std::string out;  ///< campaign file
  long samples = 0; ///< 0: from the study (samples, or its (epsilon, delta) target)
  int threads = 0;  ///< 0: the study's, and 0 there means all cores
  bool seed_given = false;
  unsigned long long seed = 0;
  bool resume = false; ///< complete an existing file of the same campaign
  bool force = false;  ///< replace an existing file
  int shard_index = 0; ///< this process computes the blocks b with b % shard_count == shard_index
  int shard_count = 1;
  bool progress = true;
};

struct CampaignSummary {
  long samples = 0;                         ///< N of the campaign
  long computed = 0;                        ///< samples computed by this run
  long done = 0;                            ///< samples done in the file (this run and earlier ones)
  std::array<long, kNumSimStatus> counts{}; ///< per status, over all done samples
  bool interrupted = false;
  int signal = 0;
  double wall_time = 0.0;
  long failed() const;
};

/// N of a campaign: the options' value, else the (epsilon, delta) bound, else the study's.
long campaign_samples(const StudyConfig& study, const CampaignOptions& options);

/// Runs (or resumes) a campaign and writes it to options.out.  Throws std::runtime_error
/// (or CampaignMismatch) for a file it must not touch.  SIGINT and SIGTERM stop it after the
/// block in flight, with every finished sample kept.
CampaignSummary run_campaign(const StudyConfig& study, const CampaignOptions& options);

/// Request to stop (set by the signal handler; also usable by tests).
extern std::atomic<int> g_stop_signal;

} // namespace bipedmc
