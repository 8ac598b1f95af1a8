// What the worst-case search phase of a campaign found (stored as /worst_case in the campaign
// file, src/campaign/README.md, "Worst-case search").
#pragma once

#include <array>
#include <limits>
#include <string>
#include <vector>

#include "campaign/sample_metrics.hpp"
#include "uq/sampling.hpp"

namespace bipedmc {

/// One compass search from one campaign sample.
struct WorstCaseRun {
  long start_sample = -1;                 ///< campaign sample the search started from (-1: a corner)
  int start_corner = -1;                  ///< structured corner it started from (-1: a sample)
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
  double searched_max = 0.0; ///< max of sampled_max, corner_max and every run's best value
  double corner_max =
      std::numeric_limits<double>::quiet_NaN(); ///< max over the structured corners (NaN: none)
  int corner_best = -1;                         ///< the corner reaching it
  std::vector<WorstCaseRun> runs;
};

/// One structured corner of the parameter box (worst_case_search.hpp, structured_corner).
struct WorstCaseCorner {
  std::string label;                       ///< "m+ I- l+ d-"
  std::array<double, kNumSampled> point{}; ///< its sampled values
  SampleMetrics metrics;                   ///< its metrics (wall_time 0)
};

/// Every objective of the search, in the order they are searched and reported.
struct WorstCaseSearch {
  int starts = 0;                 ///< the study's worst_case_starts
  int budget = 0;                 ///< the study's worst_case_evaluations (simulations per start)
  std::string method = "compass"; ///< "nlopt DIRECT-L + BOBYQA", or "compass" (a file of an older bipedmc)
  std::vector<WorstCaseCorner> corners; ///< the 16 structured corners (empty in an older file)
  std::vector<WorstCaseObjective> objectives;
};

} // namespace bipedmc
