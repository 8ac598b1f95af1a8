#include "campaign/campaign_block.hpp"

#include <atomic>

#include "campaign/sample_evaluation.hpp"
#include "exec/parallel_for_samples.hpp"

namespace bipedmc {

long BlockResult::count() const {
  long c = 0;
  for (char k : computed)
    c += k != 0;
  return c;
}

long BlockResult::failed() const {
  long f = 0;
  for (size_t k = 0; k < computed.size(); ++k)
    f += computed[k] != 0 && rows[k].status != SimStatus::kOk;
  return f;
}

BlockResult compute_block(const CampaignStudy& study, const Sampler& sampler, long first,
                          const std::vector<char>& pending, int threads, const SampleTick& tick) {
  BlockResult r;
  r.first = first;
  r.computed = pending;
  r.rows.resize(pending.size());
  r.messages.resize(pending.size());
  std::vector<long> todo;
  for (size_t k = 0; k < pending.size(); ++k) {
    if (pending[k] != 0) todo.push_back(static_cast<long>(k));
  }
  // Sample todo[j] writes only rows[k] and messages[k] of its own index k.
  std::atomic<long> failed{0};
  parallel_for_samples(
      static_cast<long>(todo.size()), LoopSchedule{threads, 1},
      [&](long j) {
        const auto k = static_cast<size_t>(todo[static_cast<size_t>(j)]);
        r.rows[k] = evaluate_sample(study, sampler.sample(first + static_cast<long>(k)), r.messages[k]);
        failed += r.rows[k].status != SimStatus::kOk;
      },
      NeverStop{}, // a block runs to its end: the campaign stops between blocks
      [&](long finished) {
        if (tick) tick(finished, failed.load());
      });
  return r;
}

} // namespace bipedmc
