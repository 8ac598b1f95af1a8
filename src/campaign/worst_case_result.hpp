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
  long start_sample = -1; ///< campaign sample the search started from (-1: a corner)
  int start_corner = -1;  ///< structured corner it started from (-1: a sample)
  /// Objective there (held_value: a sample that slipped or lost contact with the contact held).
  double start_value = 0.0;
  SimStatus start_status = SimStatus::kOk; ///< the start's status
  double best_value = 0.0;                 ///< best objective found (held_value: the contact held)
  int evaluations = 0;                     ///< simulations spent
  std::array<double, kNumSampled> best{};  ///< sampled values of the best point
  SampleMetrics best_metrics;              ///< its metrics as the robot runs, with its status (wall_time 0)
  std::string best_message;                ///< its failure reason (empty when ok)
};

/// The searches of one objective, from its worst_case_starts worst complete samples.
struct WorstCaseObjective {
  std::string name;
  std::string description;
  /// Max of the objective (held_value) over the samples that ended ok, slipped or lost contact
  /// (NaN: none).
  double sampled_max = 0.0;
  long sampled_failures = 0; ///< samples that failed in closed loop (those not ranked: +inf)
  double searched_max = 0.0; ///< max of sampled_max, corner_max and every run's best value
  double corner_max =
      std::numeric_limits<double>::quiet_NaN(); ///< max over the structured corners (NaN: none)
  int corner_best = -1;                         ///< the corner reaching it
  std::vector<WorstCaseRun> runs;
};

/// The run of `o` with the largest best value (the first of equal ones; nullptr without runs):
/// the objective's stored worst point (report, replay --worst).
inline const WorstCaseRun* best_run(const WorstCaseObjective& o) {
  const WorstCaseRun* best = nullptr;
  for (const WorstCaseRun& run : o.runs)
    if (best == nullptr || run.best_value > best->best_value) best = &run;
  return best;
}

/// Simulations the runs of `o` spent.
inline int run_evaluations(const WorstCaseObjective& o) {
  int evaluations = 0;
  for (const WorstCaseRun& run : o.runs)
    evaluations += run.evaluations;
  return evaluations;
}

/// One structured corner of the parameter box (worst_case_search.hpp, structured_corner).
struct WorstCaseCorner {
  std::string label;                       ///< "m+ I- l+ d-"
  std::array<double, kNumSampled> point{}; ///< its sampled values
  SampleMetrics metrics;                   ///< its metrics as the robot runs, with its status (wall_time 0)
  std::string message;                     ///< its failure reason (empty when ok)
};

/// Every objective of the search, in the order they are searched and reported.
struct WorstCaseSearch {
  int starts = 0;                 ///< the study's worst_case_starts
  int budget = 0;                 ///< the study's worst_case_evaluations (simulations per start)
  std::string method = "compass"; ///< "nlopt DIRECT-L + BOBYQA", or "compass" (a file of an older bipedmc)
  std::vector<WorstCaseCorner> corners; ///< the 16 structured corners (empty in an older file)
  /// The points' statuses and messages are stored (false in a file of an older bipedmc, whose
  /// corners and best points then read as ok).
  bool has_status = true;
  /// Simulations of the samples that slipped or lost contact with the contact held, to rank them.
  long held_evaluations = 0;
  std::vector<WorstCaseObjective> objectives;
};

} // namespace bipedmc
