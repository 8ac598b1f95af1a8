// Bounded local search from the worst samples, pushing a metric beyond the sampled maximum.
#pragma once

#include <array>
#include <functional>
#include <string>
#include <vector>

#include "campaign/sample_metrics.hpp"
#include "config/campaign_study.hpp"
#include "uq/sampling.hpp"

namespace bipedmc {

/// What the search maximises, from a sample's metrics (NaN: the candidate failed numerically).
using SearchObjective = std::function<double(const SampleMetrics&)>;

struct SearchResult {
  long start_sample = -1;                 ///< campaign sample the search started from
  double start_value = 0.0;               ///< objective there
  double best_value = 0.0;                ///< best objective found
  std::array<double, kNumSampled> best{}; ///< sampled values of the best point
  int evaluations = 0;                    ///< simulations spent
  bool moved = false;                     ///< the search left the start (best != start)
  SampleMetrics best_metrics;             ///< metrics of the best point when moved
};

/// Compass (pattern) search over the active parameter coordinates of the uncertainty box,
/// from `start`: each sweep tries +-step on every coordinate (clamped to the box), evaluated
/// in parallel, moves to the best improvement or halves the step; stops after `budget`
/// simulations or when the step falls below 1/64 of the coordinate's range.  The initial
/// state error stays that of the start.  Deterministic.
SearchResult worst_case_search(const CampaignStudy& study, const Sampler& sampler, long start_sample,
                               const std::array<double, kNumSampled>& start, double start_value,
                               const SearchObjective& objective, int budget, int threads);

} // namespace bipedmc
