#include "campaign/campaign_block.hpp"

#include <omp.h>

#include <atomic>

#include "campaign/sample_evaluation.hpp"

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
  const long n = static_cast<long>(todo.size());
  std::atomic<long> finished{0}, failed{0};
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads)
  for (long j = 0; j < n; ++j) {
    const auto k = static_cast<size_t>(todo[static_cast<size_t>(j)]);
    r.rows[k] = evaluate_sample(study, sampler.sample(first + static_cast<long>(k)), r.messages[k]);
    failed += r.rows[k].status != SimStatus::kOk;
    ++finished;
    if (tick && omp_get_thread_num() == 0) tick(finished.load(), failed.load());
  }
  return r;
}

} // namespace bipedmc
