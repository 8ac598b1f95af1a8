#include "campaign/campaign_block.hpp"

#include <atomic>

#include "campaign/sample_evaluation.hpp"
#include "exec/parallel_for_samples.hpp"
#include "exec/stop_signal.hpp"
#include "sim/integrate_on_grid.hpp"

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
  r.computed.assign(pending.size(), 0); // set by each sample that finishes
  r.rows.resize(pending.size());
  r.messages.resize(pending.size());
  std::vector<long> todo;
  for (size_t k = 0; k < pending.size(); ++k) {
    if (pending[k] != 0) todo.push_back(static_cast<long>(k));
  }
  // Sample todo[j] writes only rows[k] and messages[k] of its own index k.
  std::atomic<long> failed{0}, cancelled{0};
  parallel_for_samples(
      static_cast<long>(todo.size()), LoopSchedule{threads, 1},
      [&](long j) {
        const auto k = static_cast<size_t>(todo[static_cast<size_t>(j)]);
        try {
          const long i = first + static_cast<long>(k);
          r.rows[k] = evaluate_sample(study, study.uncertainty, sampler.sample(i), sampler.factor_values(i),
                                      r.messages[k], &g_stop_signal,
                                      SensingStream{sampler.seed(), static_cast<std::uint64_t>(i)});
        } catch (const ode::Cancelled&) {
          ++cancelled; // stopped in flight: stays pending, computed again on resume
          return;
        }
        r.computed[k] = 1;
        failed += r.rows[k].status != SimStatus::kOk;
      },
      stop_requested, // samples not started stay pending
      [&](long finished) {
        if (tick) tick(finished - cancelled.load(), failed.load());
      });
  return r;
}

} // namespace bipedmc
