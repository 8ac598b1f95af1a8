#include "app/rare_event.hpp"

#include <chrono>
#include <cmath>
#include <limits>
#include <sstream>

#include "app/point_evaluation.hpp"
#include "base/errors.hpp"
#include "campaign/progress.hpp"
#include "exec/thread_count.hpp"
#include "report/headline.hpp"
#include "uq/sampling.hpp"

namespace bipedmc {

std::string RareEvent::event() const {
  return std::string(headline->name) + (headline->larger_is_worse ? " >= " : " <= ") +
         std::to_string(options.limit);
}

RareEvent rare_event(const StudyConfig& study, const RareEventOptions& options) {
  RareEvent out;
  out.study_path = study.source_path;
  out.options = options;
  for (const Headline& x : kHeadlines)
    if (options.metric == x.name) out.headline = &x;
  if (!out.headline) {
    std::string names;
    for (const Headline& x : kHeadlines)
      names += (names.empty() ? "" : ", ") + std::string(x.name);
    throw UsageError("--metric " + options.metric + ": not a headline metric (one of " + names + ")");
  }
  if (!std::isfinite(options.limit)) throw UsageError("--limit must be a finite number");
  const Sampler sampler(study.campaign.design, study.uncertainty, 1, study.campaign.seed);
  const std::vector<int> active = sampler.active_coordinates();
  const int d = static_cast<int>(active.size());
  out.d = d;
  if (d < 1)
    throw UsageError("rare: the uncertainty box of " + study.source_path +
                     " has no coordinate with a bound > 0");
  out.distribution = distribution_summary(study.uncertainty);
  out.uniform_independent = sampler.uniform_independent();
  out.threads = thread_count(options.threads, study.campaign.threads);
  const Headline& h = *out.headline;
  const double sign = h.larger_is_worse ? 1.0 : -1.0;
  Progress bar(-1, options.progress, stderr, "simulations"); // the number of levels is not known in advance
  const uq::BatchEvaluate evaluate = [&](const std::vector<double>& z, std::vector<double>& y) {
    const long m = static_cast<long>(z.size()) / d;
    const std::vector<PointResult> results = evaluate_points(
        study, m, [&](long i) { return Point::free(sampler.map_normal(&z[static_cast<size_t>(i * d)])); },
        out.threads, &bar);
    y.assign(static_cast<size_t>(m), 0.0);
    for (long i = 0; i < m; ++i) {
      const SampleMetrics& s = results[static_cast<size_t>(i)].metrics;
      const double value =
          headline_value(h, &s.values[static_cast<size_t>(kMetrics[h.metric].offset)]) * sign;
      const bool none = std::isnan(value);
      out.without_value += none;
      y[static_cast<size_t>(i)] = none ? std::numeric_limits<double>::infinity() : value;
    }
  };
  const auto start = std::chrono::steady_clock::now();
  out.result = uq::subset_simulation(d, sign * options.limit, evaluate, options.subset);
  bar.finish_ticks();
  out.wall_time = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  const uq::SubsetResult& r = out.result;
  out.plain_mc = r.probability > 0.0 && r.cv > 0.0 ? (1.0 - r.probability) / (r.probability * r.cv * r.cv)
                                                   : std::numeric_limits<double>::infinity();
  return out;
}

nlohmann::ordered_json rare_event_json(const RareEvent& e) {
  const uq::SubsetResult& r = e.result;
  return {{"study", e.study_path},
          {"metric", e.headline->name},
          {"units", e.headline->units},
          {"event", e.event()},
          {"limit", e.options.limit},
          {"d", e.d},
          {"distribution", e.distribution},
          {"method",
           e.uniform_independent
               ? "subset simulation (Au & Beck 2001), modified Metropolis, standard normal -> Phi -> box"
               : "subset simulation (Au & Beck 2001), modified Metropolis, standard normal -> copula -> "
                 "marginals inside the box"},
          {"samples_per_level", e.options.subset.n},
          {"p0", e.options.subset.p0},
          {"seed", std::to_string(e.options.subset.seed)},
          {"probability", r.probability},
          {"cv", r.cv},
          {"converged", r.converged},
          {"levels", r.levels},
          {"evaluations", r.evaluations},
          {"simulations_without_value", e.without_value},
          {"thresholds", r.thresholds},
          {"level_cv", r.level_cv},
          {"acceptance", r.acceptance},
          {"plain_mc_samples_for_same_cv", e.plain_mc},
          {"threads", e.threads},
          {"wall_time_s", e.wall_time}};
}

std::string rare_event_text(const RareEvent& e) {
  const uq::SubsetResult& r = e.result;
  const double sign = e.headline->larger_is_worse ? 1.0 : -1.0;
  std::ostringstream out;
  out << "rare event      " << e.event() << " over the box of " << e.study_path << " (d = " << e.d << "; "
      << e.distribution << ")\n"
      << "probability     " << r.probability << " (CV " << r.cv
      << (r.converged ? "" : ", NOT converged: a bound") << ")\nlevels          " << r.levels
      << ", thresholds";
  for (double t : r.thresholds)
    out << " " << sign * t;
  out << "\nsimulations     " << r.evaluations << " (" << e.options.subset.n
      << " per level, p0 = " << e.options.subset.p0 << "; " << e.without_value
      << " without a value, counted as failures), " << e.wall_time << " s on " << e.threads
      << " threads\nplain MC        " << e.plain_mc
      << " samples for the same CV; with 0 failures in n it only bounds P < "
      << "3/n (95 %)\n";
  return out.str();
}

} // namespace bipedmc
