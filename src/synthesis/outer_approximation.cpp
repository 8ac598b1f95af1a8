#include "synthesis/outer_approximation.hpp"

#include <nlopt.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <stdexcept>

#include "base/splitmix64.hpp"

namespace bipedmc::synthesis {

double Candidate::max_constraint() const {
  double m = -std::numeric_limits<double>::infinity();
  for (double g : constraints)
    m = std::max(m, g);
  return m;
}

std::size_t select_candidate(const std::vector<Candidate>& candidates, std::size_t first, double margin) {
  std::size_t best = first;
  bool best_feasible = false;
  for (std::size_t i = first; i < candidates.size(); ++i) {
    const Candidate& c = candidates[i];
    const bool feasible = c.max_constraint() <= -margin;
    if (i == first) {
      best_feasible = feasible;
      continue;
    }
    const Candidate& b = candidates[best];
    bool better = false;
    if (feasible != best_feasible) {
      better = feasible;
    } else if (feasible) {
      better = c.objective < b.objective;
    } else {
      better = c.violations != b.violations               ? c.violations < b.violations
               : c.max_constraint() != b.max_constraint() ? c.max_constraint() < b.max_constraint()
                                                          : c.objective < b.objective;
    }
    if (better) best = i, best_feasible = feasible;
  }
  return best;
}

std::vector<double> inner_start_point(const std::vector<double>& lo, const std::vector<double>& hi,
                                      unsigned long seed, int iteration, int s) {
  // sqrt(p) mod 1 of the first primes: rationally independent, so every coordinate's sequence
  // is equidistributed and the coordinates are not aligned.
  static constexpr double kPrimes[] = {2,  3,  5,  7,  11, 13, 17, 19, 23, 29,  31,  37,  41,  43,  47,  53,
                                       59, 61, 67, 71, 73, 79, 83, 89, 97, 101, 103, 107, 109, 113, 127, 131};
  constexpr std::size_t kCount = sizeof kPrimes / sizeof kPrimes[0];
  std::vector<double> x(lo.size());
  for (std::size_t i = 0; i < lo.size(); ++i) {
    const double root = std::sqrt(kPrimes[i % kCount]) + static_cast<double>(i / kCount);
    const double a = root - std::floor(root);
    const std::uint64_t key = splitmix64(
        splitmix64(splitmix64(static_cast<std::uint64_t>(seed)) + static_cast<std::uint64_t>(iteration)) +
        static_cast<std::uint64_t>(i));
    const double v = static_cast<double>(s) * a + unit_double(key);
    const double u = v - std::floor(v);
    x[i] = lo[i] + u * (hi[i] - lo[i]);
  }
  return x;
}

namespace {

/// Raised inside an NLopt callback when a stop is requested (NLopt then returns
/// NLOPT_FORCED_STOP, and the step is dropped).
struct InnerContext {
  SemiInfiniteProblem& p;
  Result& r;
  int iteration;
  double margin;
  int budget;
  const std::function<bool()>& stop;
  nlopt_opt opt = nullptr;
  bool stopped = false;
  std::size_t first = 0; ///< this step's first candidate

  /// The candidate at x: evaluated once, whichever callback asks first (NLopt asks the
  /// objective and the constraints at the same x separately).
  const Candidate& at(const double* x) {
    const int n = p.dimension();
    if (r.candidates.size() > first) {
      const Candidate& last = r.candidates.back();
      if (std::equal(last.x.begin(), last.x.end(), x)) return last;
    }
    if (stop()) {
      stopped = true;
      nlopt_force_stop(opt);
    }
    if (static_cast<int>(r.candidates.size() - first) >= budget) nlopt_force_stop(opt);
    Candidate c;
    c.iteration = iteration;
    c.x.assign(x, x + n);
    if (stopped) {
      // NLopt stops after this callback; the value is never used.
      c.objective = 0.0;
      c.constraints.assign(static_cast<std::size_t>(p.num_constraints()), 0.0);
      c.per_scenario.assign(static_cast<std::size_t>(p.num_constraints() * p.scenarios()), 0.0);
      scratch = std::move(c);
      return scratch;
    }
    Evaluation e = p.evaluate(c.x);
    c.objective = e.objective;
    const std::size_t C = static_cast<std::size_t>(p.num_constraints());
    c.constraints.assign(C, -std::numeric_limits<double>::infinity());
    for (std::size_t k = 0; k < e.constraints.size(); ++k) {
      c.constraints[k % C] = std::max(c.constraints[k % C], e.constraints[k]);
      if (e.constraints[k] > -margin) ++c.violations;
    }
    c.per_scenario = std::move(e.constraints);
    r.candidates.push_back(std::move(c));
    return r.candidates.back();
  }
  Candidate scratch;
};

double objective_callback(unsigned n, const double* x, double* grad, void* data) {
  (void)n;
  (void)grad; // derivative-free methods only
  auto& c = *static_cast<InnerContext*>(data);
  return c.at(x).objective;
}

void constraints_callback(unsigned m, double* result, unsigned n, const double* x, double* grad, void* data) {
  (void)n;
  (void)grad;
  auto& c = *static_cast<InnerContext*>(data);
  const Candidate& k = c.at(x);
  for (unsigned i = 0; i < m; ++i)
    result[i] = k.per_scenario[i] + c.margin; // g_c(x, t) + margin <= 0, every scenario t
}

using Opt = std::unique_ptr<nlopt_opt_s, decltype(&nlopt_destroy)>;

Opt make(nlopt_algorithm a, int n) {
  Opt o(nlopt_create(a, static_cast<unsigned>(n)), &nlopt_destroy);
  if (!o) throw std::runtime_error("nlopt_create failed");
  return o;
}

/// The inner step from x (in place: the solution).  Returns the index of its solution.
std::size_t inner_step(SemiInfiniteProblem& p, const Options& o, Result& r, int iteration,
                       std::vector<double>& x, const std::function<bool()>& stop, bool& stopped) {
  const int n = p.dimension();
  const int m = p.num_constraints() * static_cast<int>(p.scenarios());
  const std::vector<double> lo = p.lower(), hi = p.upper();
  InnerContext ctx{p, r, iteration, o.constraint_margin, o.inner_evaluations, stop, nullptr, false, 0, {}};
  ctx.first = r.candidates.size();
  nlopt_algorithm algorithm = NLOPT_LN_COBYLA;
  switch (o.method) {
  case InnerMethod::kCobyla: algorithm = NLOPT_LN_COBYLA; break;
  case InnerMethod::kAuglagBobyqa:
  case InnerMethod::kAuglagCobyla: algorithm = NLOPT_AUGLAG; break;
  case InnerMethod::kIsres: algorithm = NLOPT_GN_ISRES; break;
  }
  Opt opt = make(algorithm, n);
  Opt local(nullptr, &nlopt_destroy);
  if (algorithm == NLOPT_AUGLAG) {
    local = make(o.method == InnerMethod::kAuglagBobyqa ? NLOPT_LN_BOBYQA : NLOPT_LN_COBYLA, n);
    nlopt_set_xtol_rel(local.get(), o.xtol_rel);
    nlopt_set_maxeval(local.get(), o.inner_evaluations);
    nlopt_set_local_optimizer(opt.get(), local.get());
  }
  if (algorithm == NLOPT_GN_ISRES) nlopt_srand(o.seed + static_cast<unsigned long>(iteration));
  ctx.opt = opt.get();
  nlopt_set_lower_bounds(opt.get(), lo.data());
  nlopt_set_upper_bounds(opt.get(), hi.data());
  nlopt_set_min_objective(opt.get(), objective_callback, &ctx);
  if (m > 0) {
    const std::vector<double> tol(static_cast<std::size_t>(m), 0.0);
    nlopt_add_inequality_mconstraint(opt.get(), static_cast<unsigned>(m), constraints_callback, &ctx,
                                     tol.data());
  }
  nlopt_set_maxeval(opt.get(), o.inner_evaluations);
  nlopt_set_xtol_rel(opt.get(), o.xtol_rel);
  const int starts = std::max(1, o.inner_starts);
  for (int s = 0; s < starts && !ctx.stopped; ++s) {
    // Start 0 is the previous solution; each start has its own budget of inner_evaluations.
    std::vector<double> x_start = s == 0 ? x : inner_start_point(lo, hi, o.seed, iteration, s);
    ctx.budget = static_cast<int>(r.candidates.size() - ctx.first) + o.inner_evaluations;
    if (algorithm == NLOPT_GN_ISRES) nlopt_srand(o.seed + static_cast<unsigned long>(iteration) + 7919ul * s);
    nlopt_set_force_stop(opt.get(), 0); // a start that ran out of budget was force-stopped
    const std::size_t before = r.candidates.size();
    double f = 0.0;
    (void)nlopt_optimize(opt.get(), x_start.data(), &f); // the solution is chosen from the candidates
    if (r.candidates.size() == before && !ctx.stopped) {
      // NLopt returned before any evaluation (a degenerate box): evaluate the start itself.
      (void)ctx.at(x_start.data());
    }
  }
  for (std::size_t k = ctx.first; k < r.candidates.size(); ++k)
    r.candidates[k].per_scenario = {}; // the step's models only: the file keeps the maxima
  stopped = ctx.stopped || stop();     // a stop during the last evaluation: its values are not the problem's
  if (stopped) return 0;
  const std::size_t best = select_candidate(r.candidates, ctx.first, o.constraint_margin);
  x = r.candidates[best].x;
  return best;
}

} // namespace

Result solve(SemiInfiniteProblem& p, const std::vector<double>& x0, const Options& o, Result resume,
             const std::function<void(const Result&)>& checkpoint, const std::function<bool()>& stop) {
  const int n = p.dimension();
  if (static_cast<int>(x0.size()) != n)
    throw std::invalid_argument("outer approximation: x0 has the wrong size");
  const std::vector<double> lo = p.lower(), hi = p.upper();
  Result r = std::move(resume);
  std::vector<double> x = r.iterations.empty() ? x0 : r.iterations.back().x;
  for (int i = 0; i < n; ++i)
    x[static_cast<std::size_t>(i)] = std::clamp(
        x[static_cast<std::size_t>(i)], lo[static_cast<std::size_t>(i)], hi[static_cast<std::size_t>(i)]);
  r.certified = !r.iterations.empty() && r.iterations.back().adversary.certified();
  for (int it = static_cast<int>(r.iterations.size()); it < o.max_iterations && !r.certified; ++it) {
    const std::size_t first = r.candidates.size();
    Iteration step;
    step.iteration = it;
    step.scenarios = p.scenarios();
    bool stopped = false;
    const std::size_t best = inner_step(p, o, r, it, x, stop, stopped);
    if (stopped) {
      r.candidates.resize(first); // the completed iterations only
      return r;
    }
    const Candidate& c = r.candidates[best];
    step.inner_evaluations = static_cast<int>(r.candidates.size() - first);
    step.x = c.x;
    step.objective = c.objective;
    step.max_constraint = c.max_constraint();
    step.feasible_on_set = step.max_constraint <= -o.constraint_margin;
    step.adversary = p.adversary(step.x);
    if (stop()) {
      r.candidates.resize(first);
      return r;
    }
    r.certified = step.adversary.certified();
    const bool stuck = !r.certified && step.adversary.added == 0;
    r.iterations.push_back(std::move(step));
    if (checkpoint) checkpoint(r);
    if (stuck) break; // a violation the set already holds: the next step would repeat this one
  }
  return r;
}

} // namespace bipedmc::synthesis
