// The parallel campaign driver: samples in blocks, OpenMP across a block, one writer.
#pragma once

#include <array>
#include <chrono>
#include <memory>
#include <string>
#include <vector>

#include "config/campaign_study.hpp"
#include "exec/stop_signal.hpp" // g_stop_signal and StopSignalGuard, formerly declared here
#include "sim/simulation_result.hpp"
#include "uq/sampling.hpp"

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
long campaign_samples(const CampaignStudy& study, const CampaignOptions& options);

class CampaignFile;
struct BlockResult;

/// One run of a campaign on its file: the identity, the sampler, what is pending.  Used by
/// the single-process driver and by rank 0 of the MPI driver (mpi_campaign.hpp).
class CampaignRun {
public:
  /// Creates or opens (resume) the file; throws CampaignRefused / CampaignMismatch, UsageError
  /// for a sample count the design cannot draw.
  CampaignRun(const CampaignStudy& study, const CampaignOptions& options);
  ~CampaignRun();
  CampaignRun(const CampaignRun&) = delete;
  CampaignRun& operator=(const CampaignRun&) = delete;

  const Sampler& sampler() const { return *sampler_; }
  long samples() const { return n_; }
  long block_size() const { return block_; }
  int threads() const { return threads_; }
  /// Blocks of this shard that have pending samples, in order.
  const std::vector<long>& blocks() const { return blocks_; }
  /// Pending mask of block b (1 = to compute).
  std::vector<char> pending(long b) const;
  long todo() const { return todo_; } ///< pending samples of this shard at the start
  /// Writes a computed block to the file and counts it.
  void commit(const BlockResult& r);
  /// Marks the file complete or not and returns the summary.
  CampaignSummary finish(int signal);

private:
  const CampaignStudy& study_;
  long n_ = 0, block_ = 0;
  int threads_ = 1;
  std::unique_ptr<Sampler> sampler_;
  std::unique_ptr<CampaignFile> file_;
  std::vector<std::int64_t> status_;
  std::vector<long> blocks_;
  long todo_ = 0;
  CampaignSummary summary_;
  std::chrono::steady_clock::time_point start_;
};

/// Runs (or resumes) a campaign and writes it to options.out.  Throws std::runtime_error
/// (or CampaignMismatch) for a file it must not touch.  SIGINT and SIGTERM stop it after the
/// block in flight, with every finished sample kept.
CampaignSummary run_campaign(const CampaignStudy& study, const CampaignOptions& options);

} // namespace bipedmc
