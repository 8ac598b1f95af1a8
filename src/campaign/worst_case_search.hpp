// The worst case of the uncertainty box: the structured corners, and a bounded search pushing
// a metric beyond the sampled maximum (src/campaign/README.md, "Worst-case search").
#pragma once

#include <array>
#include <functional>
#include <string>
#include <vector>

#include "campaign/sample_evaluation.hpp"
#include "campaign/sample_metrics.hpp"
#include "config/campaign_study.hpp"
#include "uq/sampling.hpp"

namespace bipedmc {

/// What the search maximises, from a point's metrics with the contact held (NaN: never the best).
using SearchObjective = std::function<double(const SampleMetrics&)>;

struct SearchResult {
  long start_sample = -1;                 ///< campaign sample the search started from
  double start_value = 0.0;               ///< objective there
  double best_value = 0.0;                ///< best objective found
  std::array<double, kNumSampled> best{}; ///< sampled values of the best point
  int evaluations = 0;                    ///< simulations spent
  bool moved = false;                     ///< the search left the start (best != start)
  SampleMetrics best_metrics;             ///< metrics of the best point when moved (as the robot runs)
  std::string best_message;               ///< its failure reason (empty when ok)
};

/// Number of structured corners: the 2^4 group corners of (m, I, l, d).
inline constexpr int kNumStructuredCorners = 16;

/// Structured corner c of the parameter box (0 <= c < 16): every relative error of group g
/// (m, I, l, d = bits 0..3 of c) at its upper bound E when bit g is set, else at its lower
/// bound (-E symmetric, 0 one-sided); initial errors 0.  c = 15 is "all upper", c = 0 "all lower".
std::array<double, kNumSampled> structured_corner(const UncertaintyConfig& box, int c);
/// "m+ I- l+ d-" for corner c.
std::string corner_label(int c);

/// Compass (pattern) search over the active parameter coordinates of the uncertainty box,
/// from `start`: each sweep tries +-step on every coordinate (clamped to the box), evaluated
/// in parallel, moves to the best improvement or halves the step; stops after `budget`
/// simulations or when the step falls below 1/64 of the coordinate's range.  The initial
/// state error stays that of the start.  Deterministic.  (The search before NLopt, kept for
/// the comparison in results/worst_case_search.md.)
SearchResult worst_case_search(const CampaignStudy& study, const Sampler& sampler, long start_sample,
                               const std::array<double, kNumSampled>& start, double start_value,
                               const SearchObjective& objective, int budget, int threads);

/// Global-then-local maximisation with NLopt over the active parameter coordinates (the
/// initial state error of `start` kept): DIRECT-L (NLOPT_GN_DIRECT_L, deterministic) over the
/// whole box for half of `budget` simulations, then BOBYQA (NLOPT_LN_BOBYQA, bounded, no
/// derivatives) from the better of `start` and the global optimum for the rest.  The objective
/// takes each point's metrics with the contact held (evaluate_point); the best point keeps its
/// metrics as the robot runs.  A NaN objective is never the best; +inf ends the search (nothing
/// is worse).  Serial and deterministic; `stop()` true ends it early.  `global` false: BOBYQA
/// alone from `start` for the whole budget (the other starts of an objective, whose DIRECT-L
/// phase would repeat the first's: DIRECT-L does not depend on the start).
/// `space`: the coordinates the search moves, the active parameters (the campaign's search) or
/// the active initial-state errors (the margin's initial-state axis), the others kept at
/// `start`'s.  `seen`, when given, is called with every point evaluated (the margin records its
/// failures).
enum class SearchSpace { kParameters, kInitialState };
using PointObserver = std::function<void(const std::array<double, kNumSampled>&, const PointEvaluation&)>;
SearchResult nlopt_worst_case_search(
    const CampaignStudy& study, const Sampler& sampler, long start_sample,
    const std::array<double, kNumSampled>& start, double start_value, const SearchObjective& objective,
    int budget, const std::function<bool()>& stop = [] { return false; }, bool global = true,
    SearchSpace space = SearchSpace::kParameters, const PointObserver& seen = nullptr);

/// The same maximisation of an arbitrary function f over the box [lo, hi] (dimension
/// lo.size()) from x0: what nlopt_worst_case_search does with the simulation (tests).  Returns
/// the best x and f(x); `evaluations` receives the calls to f.
std::vector<double> nlopt_maximise(
    const std::function<double(const std::vector<double>&)>& f, const std::vector<double>& lo,
    const std::vector<double>& hi, const std::vector<double>& x0, int budget, double& best_value,
    int& evaluations, const std::function<bool()>& stop = [] { return false; }, bool global = true);

} // namespace bipedmc
