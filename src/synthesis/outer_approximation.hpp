// Outer approximation (cutting planes) for a semi-infinite program (src/synthesis/README.md):
//
//     min_x f(x)   subject to   g_c(x, t) <= 0   for every t in T, c = 0..C-1,   lo <= x <= hi,
//
// with T infinite (a box of uncertain parameters).  The solver keeps a finite scenario set
// S ⊂ T and alternates an inner step, the finite program over S solved with NLopt, and an
// adversary step, a search of T for the scenarios that the inner solution violates, which are
// added to S.  It stops when the adversary finds no violation (the solution is certified to the
// adversary's budget) or at the iteration cap.  The problem owns S (its scenarios are opaque to
// the solver); the solver owns the sequence and the choice of each inner step's solution.
#pragma once

#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "synthesis/synthesis_config.hpp"

namespace bipedmc::synthesis {

/// f and every g_c(x, t) at x for every scenario t of the current set, scenario-major:
/// constraints[s C + c] (finite: a problem maps a failure to a large penalty).  The inner step
/// hands NLopt each scenario's constraint separately: g_c(., t) is smooth where max_t g_c is
/// not, and the linear or quadratic models of COBYLA and BOBYQA fit it.
struct Evaluation {
  double objective = 0.0;
  std::vector<double> constraints;
};

/// What the adversary found at x.
struct AdversaryOutcome {
  std::vector<double> worst; ///< per constraint, the largest g_c(x, t) it found (<= 0: none violated)
  int added = 0;             ///< scenarios it added to the set
  long evaluations = 0;      ///< its cost (the problem's unit: simulations)
  std::string found_by;      ///< where the largest violation was found (empty: certified)
  bool certified() const {
    for (double w : worst)
      if (!(w <= 0.0)) return false;
    return true;
  }
};

/// A semi-infinite program.  evaluate() is over the current scenario set; adversary() searches
/// the whole of T at x and adds the violators it finds to the set.  Both deterministic.
class SemiInfiniteProblem {
public:
  virtual ~SemiInfiniteProblem() = default;
  virtual int dimension() const = 0;
  virtual int num_constraints() const = 0;
  virtual std::vector<double> lower() const = 0;
  virtual std::vector<double> upper() const = 0;
  virtual long scenarios() const = 0; ///< |S|
  virtual Evaluation evaluate(const std::vector<double>& x) = 0;
  virtual AdversaryOutcome adversary(const std::vector<double>& x) = 0;
};

/// One point the inner solver evaluated.
struct Candidate {
  int iteration = 0;
  std::vector<double> x;
  double objective = 0.0;
  std::vector<double> constraints;  ///< max over S of each g_c
  double max_constraint() const;    ///< max_c constraints[c] (-inf when C = 0)
  std::vector<double> per_scenario; ///< g_c(x, t) for each scenario (Evaluation's order; not stored)
  long violations = 0;              ///< pairs (scenario, c) with g_c(x, t) > -margin
};

/// One outer iteration: the inner step's solution and the adversary's answer to it.
struct Iteration {
  int iteration = 0;
  long scenarios = 0; ///< |S| the inner step solved over
  int inner_evaluations = 0;
  std::vector<double> x; ///< the inner step's solution
  double objective = 0.0;
  double max_constraint = 0.0; ///< max_c g_c over S at x
  bool feasible_on_set = false;
  AdversaryOutcome adversary;
};

struct Options {
  InnerMethod method = InnerMethod::kCobyla;
  int inner_evaluations = 200; ///< NLopt evaluations per inner step
  int max_iterations = 8;      ///< outer iterations
  /// The inner step asks g_c <= -constraint_margin on S (a margin against the scenarios it has
  /// not seen; 0: the plain finite program).
  double constraint_margin = 0.0;
  double xtol_rel = 1e-6; ///< NLopt's relative tolerance on x
  /// Starts of each inner step: the previous solution, then inner_starts - 1 points spread over
  /// the bounds (inner_start_point), each with inner_evaluations; the step's solution is chosen
  /// among all of them (select_candidate).  1: the previous solution only.
  int inner_starts = 1;
  unsigned long seed = 1; ///< ISRES's random seed (nlopt_srand)
};

struct Result {
  std::vector<Candidate> candidates; ///< every inner evaluation, in order
  std::vector<Iteration> iterations; ///< in order
  bool certified = false;            ///< the last iteration's adversary found no violation
  /// The answer: the last iteration's x (certified or the best the cap allowed).
  const Iteration* last() const { return iterations.empty() ? nullptr : &iterations.back(); }
};

/// The index of the inner step's solution among candidates [first, end): the feasible one
/// (max_constraint <= -margin) of least objective, the first of equals; when none is feasible,
/// the one that fails least: fewest violations (pairs of scenario and constraint), then least
/// max_constraint (the size of the worst), then least objective.
std::size_t select_candidate(const std::vector<Candidate>& candidates, std::size_t first, double margin);

/// Start s >= 1 of the inner step of `iteration`: coordinate i at lo_i + u (hi_i - lo_i), u the
/// fractional part of s a_i + shift_i (a Weyl sequence: a_i the fractional parts of the square
/// roots of the primes, shift_i from (seed, iteration, i) by splitmix64), so the starts are spread
/// evenly over the box, differ between iterations, and depend only on (seed, iteration, s).
std::vector<double> inner_start_point(const std::vector<double>& lo, const std::vector<double>& hi,
                                      unsigned long seed, int iteration, int s);

/// Solves `p` from x0 (clamped into the bounds).  `resume`, when given, holds the iterations of
/// an interrupted run (the problem's scenario set already restored to the state after the last
/// of them): the run continues from there and ends as the uninterrupted one.  `checkpoint` is
/// called after every iteration with the result so far; `stop()` true ends the run after the
/// current evaluation (the result then holds the completed iterations only).
Result solve(
    SemiInfiniteProblem& p, const std::vector<double>& x0, const Options& o, Result resume = {},
    const std::function<void(const Result&)>& checkpoint = nullptr,
    const std::function<bool()>& stop = [] { return false; });

} // namespace bipedmc::synthesis
