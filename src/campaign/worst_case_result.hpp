// What the worst-case search phase of a campaign found (stored as /worst_case in the campaign
// file, src/campaign/README.md, "Worst-case search").
#pragma once

#include <array>
#include <string>
#include <vector>

#include "campaign/sample_metrics.hpp"
#include "uq/sampling.hpp"

namespace bipedmc {

/// One compass search from one campaign sample.
struct WorstCaseRun {
  long start_sample = -1;                 ///< campaign sample the search started from
  double start_value = 0.0;               ///< objective there (from the stored metrics)
  double best_value = 0.0;                ///< best objective found
  int evaluations = 0;                    ///< simulations spent
  std::array<double, kNumSampled> best{}; ///< sampled values of the best point
  SampleMetrics best_metrics;             ///< its metrics (wall_time 0: a measurement)
};

/// The searches of one objective, from its worst_case_starts worst complete samples.
struct WorstCaseObjective {
  std::string name;
  std::string description;
  double sampled_max = 0.0;  ///< max of the objective over the complete samples (NaN: none)
  double searched_max = 0.0; ///< max of sampled_max and every run's best value
  std::vector<WorstCaseRun> runs;
};

/// Every objective of the search, in the order they are searched and reported.
struct WorstCaseSearch {
  int starts = 0; ///< the study's worst_case_starts
  int budget = 0; ///< the study's worst_case_evaluations (simulations per start)
  std::vector<WorstCaseObjective> objectives;
};

} // namespace bipedmc
