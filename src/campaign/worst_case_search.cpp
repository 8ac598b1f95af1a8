#include "campaign/worst_case_search.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>

#include <nlopt.h>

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

std::array<double, kNumSampled> structured_corner(const UncertaintyConfig& box, int c) {
  std::array<double, kNumSampled> v{};
  const Vec5* groups[4] = {&box.bound.m, &box.bound.I, &box.bound.l, &box.bound.d};
  for (int g = 0; g < 4; ++g) {
    const bool upper = ((c >> g) & 1) != 0;
    for (int k = 0; k < kNumLinks; ++k) {
      const double e = (*groups[g])[k];
      // The sampler's vertices exactly: +E, and -E or 0 (one-sided); a zero bound stays +0.
      v[static_cast<size_t>(5 * g + k)] = e == 0.0                           ? 0.0
                                          : upper                            ? e
                                          : box.side == BoundSide::kOneSided ? 0.0
                                                                             : -e;
    }
  }
  return v;
}

std::string corner_label(int c) {
  static constexpr const char* kGroups[4] = {"m", "I", "l", "d"};
  std::string out;
  for (int g = 0; g < 4; ++g)
    out += std::string(g ? " " : "") + kGroups[g] + (((c >> g) & 1) != 0 ? "+" : "-");
  return out;
}

namespace {

/// What the NLopt callback needs: the function, the incumbent, the budget.
struct MaximiseContext {
  const std::function<double(const std::vector<double>&)>* f;
  const std::function<bool()>* stop;
  nlopt_opt opt = nullptr; ///< the optimiser running (for nlopt_force_stop)
  int evaluations = 0, budget = 0;
  double best = -std::numeric_limits<double>::infinity();
  std::vector<double> best_x{};
  double lowest = std::numeric_limits<double>::infinity(); ///< the lowest finite value seen
  bool done = false;                                       ///< +inf reached, stop requested or budget spent
};

double maximise_callback(unsigned n, const double* x, double*, void* data) {
  MaximiseContext& c = *static_cast<MaximiseContext*>(data);
  const double neutral = std::isfinite(c.lowest) ? c.lowest : (std::isfinite(c.best) ? c.best : 0.0);
  if (c.done || c.evaluations >= c.budget) {
    c.done = true;
    nlopt_force_stop(c.opt);
    return neutral;
  }
  std::vector<double> xv(x, x + n);
  const double v = (*c.f)(xv);
  ++c.evaluations;
  if (!std::isnan(v) && v > c.best) {
    c.best = v;
    c.best_x = xv;
  }
  if (std::isfinite(v)) c.lowest = std::min(c.lowest, v);
  if (v == std::numeric_limits<double>::infinity() || (*c.stop)() || c.evaluations >= c.budget) {
    c.done = true;
    nlopt_force_stop(c.opt);
  }
  // The optimisers need finite values: a failed simulation (NaN) looks like the worst point
  // seen so far, so that they move away from it; +-inf is clipped.
  if (std::isnan(v)) return neutral;
  if (std::isinf(v)) return v > 0.0 ? 1e300 : -1e300;
  return v;
}

/// Runs one NLopt algorithm on the context for at most `evaluations` more calls from x.
void run_phase(nlopt_algorithm algorithm, MaximiseContext& c, const std::vector<double>& lo,
               const std::vector<double>& hi, std::vector<double> x, int evaluations) {
  if (c.done || evaluations <= 0) return;
  const auto n = static_cast<unsigned>(lo.size());
  std::unique_ptr<nlopt_opt_s, decltype(&nlopt_destroy)> opt(nlopt_create(algorithm, n), &nlopt_destroy);
  if (!opt) throw std::runtime_error("nlopt_create failed");
  c.opt = opt.get();
  nlopt_set_lower_bounds(opt.get(), lo.data());
  nlopt_set_upper_bounds(opt.get(), hi.data());
  nlopt_set_max_objective(opt.get(), maximise_callback, &c);
  nlopt_set_maxeval(opt.get(), evaluations);
  for (size_t k = 0; k < x.size(); ++k)
    x[k] = std::clamp(x[k], lo[k], hi[k]);
  double f = 0.0;
  nlopt_optimize(opt.get(), x.data(), &f); // the result is the context's incumbent, whatever it returns
  c.opt = nullptr;
}

} // namespace

std::vector<double> nlopt_maximise(const std::function<double(const std::vector<double>&)>& f,
                                   const std::vector<double>& lo, const std::vector<double>& hi,
                                   const std::vector<double>& x0, int budget, double& best_value,
                                   int& evaluations, const std::function<bool()>& stop, bool global) {
  MaximiseContext c{&f, &stop};
  c.budget = budget;
  c.best = best_value; // the incumbent: x0 with its known value (-inf: unknown)
  c.best_x = x0;
  if (std::isfinite(best_value)) c.lowest = best_value;
  if (!lo.empty()) {
    // Global: DIRECT-L divides the normalised box into hyper-rectangles, deterministic (and
    // independent of x0: a second global run of the same objective would repeat it).
    if (global) run_phase(NLOPT_GN_DIRECT_L, c, lo, hi, x0, budget / 2);
    // Local: BOBYQA (quadratic models in a trust region, bounds respected) from the incumbent.
    run_phase(NLOPT_LN_BOBYQA, c, lo, hi, c.best_x, budget - c.evaluations);
  }
  best_value = c.best;
  evaluations = c.evaluations;
  return c.best_x;
}

SearchResult nlopt_worst_case_search(const CampaignStudy& study, const Sampler& sampler, long start_sample,
                                     const std::array<double, kNumSampled>& start, double start_value,
                                     const SearchObjective& objective, int budget,
                                     const std::function<bool()>& stop, bool global, SearchSpace space,
                                     const PointObserver& seen) {
  SearchResult r;
  r.start_sample = start_sample;
  r.start_value = start_value;
  r.best_value = start_value;
  r.best = start;
  std::vector<int> coords;
  std::vector<double> lo, hi, x0;
  const bool initial = space == SearchSpace::kInitialState;
  for (int c : sampler.active_coordinates()) {
    if ((c >= kNumSampledParams) != initial) continue;
    const double b = sampler.bounds()[static_cast<size_t>(c)];
    coords.push_back(c);
    // The initial-state box is symmetric whatever the parameter box's side.
    lo.push_back(!initial && study.uncertainty.side == BoundSide::kOneSided ? 0.0 : -b);
    hi.push_back(b);
    x0.push_back(start[static_cast<size_t>(c)]);
  }
  if (coords.empty()) return r;
  const auto point = [&](const std::vector<double>& x) {
    std::array<double, kNumSampled> v = start;
    for (size_t k = 0; k < coords.size(); ++k)
      v[static_cast<size_t>(coords[k])] = x[k];
    return v;
  };
  SampleMetrics best_metrics;
  std::string best_message;
  double best_seen = std::isnan(start_value) ? -std::numeric_limits<double>::infinity() : start_value;
  // The objective sees the point with the contact held (its uncensored value); the best point is
  // kept as the robot runs, with its status and message.
  const auto f = [&](const std::vector<double>& x) {
    const std::array<double, kNumSampled> v_point = point(x);
    const PointEvaluation e = evaluate_point(study, v_point);
    if (seen) seen(v_point, e);
    const double v = objective(e.held);
    if (!std::isnan(v) && v > best_seen) {
      best_seen = v;
      best_metrics = e.metrics;
      best_message = e.message;
    }
    return v;
  };
  double best_value = best_seen;
  const std::vector<double> x =
      nlopt_maximise(f, lo, hi, x0, budget, best_value, r.evaluations, stop, global);
  if (best_value > r.best_value || (std::isnan(r.best_value) && !std::isnan(best_value) &&
                                    best_value > -std::numeric_limits<double>::infinity())) {
    r.best_value = best_value;
    r.best = point(x);
    r.best_metrics = best_metrics;
    r.best_message = best_message;
    r.moved = true;
  }
  return r;
}

} // namespace bipedmc
