#include "campaign/worst_case_search.hpp"

#include <algorithm>
#include <cmath>

#include "campaign/sample_evaluation.hpp"
#include "exec/parallel_for_samples.hpp"

namespace bipedmc {

SearchResult worst_case_search(const CampaignStudy& study, const Sampler& sampler, long start_sample,
                               const std::array<double, kNumSampled>& start, double start_value,
                               const SearchObjective& objective, int budget, int threads) {
  SearchResult r;
  r.start_sample = start_sample;
  r.start_value = start_value;
  r.best_value = start_value;
  r.best = start;
  // The box of every active parameter coordinate.
  std::vector<int> coords;
  std::vector<double> lo, hi, step;
  for (int c : sampler.active_coordinates()) {
    if (c >= kNumSampledParams) continue;
    const double b = sampler.bounds()[static_cast<size_t>(c)];
    coords.push_back(c);
    lo.push_back(study.uncertainty.side == BoundSide::kOneSided ? 0.0 : -b);
    hi.push_back(b);
    step.push_back(0.25 * (hi.back() - lo.back()));
  }
  const int k = static_cast<int>(coords.size());
  if (k == 0) return r;
  std::vector<std::array<double, kNumSampled>> candidates(static_cast<size_t>(2 * k));
  std::vector<double> values(static_cast<size_t>(2 * k));
  std::vector<SampleMetrics> metrics(static_cast<size_t>(2 * k));
  while (r.evaluations + 2 * k <= budget) {
    bool any_step = false;
    for (int j = 0; j < k; ++j) {
      for (int sgn = 0; sgn < 2; ++sgn) {
        auto& cand = candidates[static_cast<size_t>(2 * j + sgn)];
        cand = r.best;
        const auto c = static_cast<size_t>(coords[static_cast<size_t>(j)]);
        const double moved = cand[c] + (sgn == 0 ? 1.0 : -1.0) * step[static_cast<size_t>(j)];
        cand[c] = std::clamp(moved, lo[static_cast<size_t>(j)], hi[static_cast<size_t>(j)]);
      }
      any_step = any_step || step[static_cast<size_t>(j)] >
                                 (hi[static_cast<size_t>(j)] - lo[static_cast<size_t>(j)]) / 64.0;
    }
    if (!any_step) break;
    parallel_for_samples(2 * k, LoopSchedule{threads, 1}, [&](long q) {
      std::string message;
      metrics[static_cast<size_t>(q)] = evaluate_sample(study, candidates[static_cast<size_t>(q)], message);
      values[static_cast<size_t>(q)] = objective(metrics[static_cast<size_t>(q)]);
    });
    r.evaluations += 2 * k;
    int best_q = -1;
    for (int q = 0; q < 2 * k; ++q) {
      const double v = values[static_cast<size_t>(q)];
      if (!std::isnan(v) && v > r.best_value && (best_q < 0 || v > values[static_cast<size_t>(best_q)]))
        best_q = q;
    }
    if (best_q >= 0) {
      r.best = candidates[static_cast<size_t>(best_q)];
      r.best_value = values[static_cast<size_t>(best_q)];
      r.best_metrics = metrics[static_cast<size_t>(best_q)];
      r.moved = true;
    } else {
      for (double& s : step)
        s *= 0.5;
    }
  }
  return r;
}

} // namespace bipedmc
