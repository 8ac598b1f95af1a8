// One block of a campaign: its pending samples computed in parallel (OpenMP).
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "campaign/sample_metrics.hpp"
#include "config/campaign_study.hpp"
#include "uq/sampling.hpp"

namespace bipedmc {

/// Samples first..first+size-1; entries with computed[k] == 0 were not computed.
struct BlockResult {
  long first = 0;
  std::vector<char> computed;
  std::vector<SampleMetrics> rows;
  std::vector<std::string> messages;
  long count() const;  ///< computed samples
  long failed() const; ///< computed samples whose status is not ok
};

/// Called by the calling thread (OpenMP thread 0) after each of its samples, with the
/// block's finished and failed counts so far.  It may do I/O or MPI: no other thread calls it.
using SampleTick = std::function<void(long finished, long failed)>;

/// Computes the samples k of [first, first + pending.size()) with pending[k] != 0 on
/// `threads` threads (dynamic schedule: samples differ in cost).  Each sample is a pure
/// function of (study, sampler, index), so the result does not depend on `threads`
/// (exec/parallel_for_samples.hpp).  An exception of a sample or of `tick` is rethrown once the
/// threads are done.  A stop request (g_stop_signal) leaves the samples not started pending
/// and cancels those in flight at their next integration step (computed[k] == 0 for both):
/// the block returns within a step of the signal, with every finished sample.
BlockResult compute_block(const CampaignStudy& study, const Sampler& sampler, long first,
                          const std::vector<char>& pending, int threads, const SampleTick& tick = {});

} // namespace bipedmc
