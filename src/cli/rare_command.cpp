// bipedmc rare STUDY --metric NAME --limit VALUE [--samples N] [--p0 P] [--seed S] [--threads K]
// [--json FILE]: probability that a headline metric is worse than a limit over the study's
// uncertainty box, by subset simulation (src/uq/subset_simulation.hpp) when it is too small for
// plain Monte Carlo.
//
// Subset simulation works on d standard normals z (the box's active coordinates), mapped into
// the box by Sampler::map_normal as the campaign's sampler maps its unit points: u = Phi(z)
// (Phi(L z) for the parameters of a study with correlation_m_I, the Gaussian copula), then each
// coordinate's marginal (E u one-sided, E (2u - 1) symmetric for the uniform default; the
// quantile of a truncated normal or triangular marginal otherwise, src/uq/README.md).
// Y = the metric (negated for low-is-bad metrics); a sample
// without a value (failed simulation) counts as failed (Y = +inf).  Each batch of candidate
// points is evaluated on the parallel loop writing slot i: the same result on any thread count.
// Exit status 0, 2 bad input, 3 output not written.
#include <chrono>
#include <cmath>
#include <cstdint>
#include <iostream>
#include <limits>
#include <memory>
#include <sstream>

#include <nlohmann/json.hpp>

#include "campaign/progress.hpp"
#include "campaign/sample_evaluation.hpp"
#include "cli/commands.hpp"
#include "cli/integer_option.hpp"
#include "exec/atomic_file.hpp"
#include "exec/errors.hpp"
#include "exec/parallel_for_samples.hpp"
#include "exec/thread_count.hpp"
#include "report/headline.hpp"
#include "uq/sampling.hpp"
#include "uq/subset_simulation.hpp"

namespace bipedmc::cli {

namespace {

struct RareArgs {
  std::string study, metric, json;
  double limit = std::numeric_limits<double>::quiet_NaN();
  uq::SubsetOptions options;
  int threads = 0;
  bool quiet = false;
};

int run(const RareArgs& a) {
  StudyConfig study;
  if (!load_study_or_report(a.study, study)) return kExitBadInput;
  try {
    const Headline* h = nullptr;
    for (const Headline& x : kHeadlines)
      if (a.metric == x.name) h = &x;
    if (!h) throw UsageError("--metric " + a.metric + ": not a headline metric");
    if (!std::isfinite(a.limit)) throw UsageError("--limit must be a finite number");
    const Sampler sampler(study.campaign.design, study.uncertainty, 1, study.campaign.seed);
    const std::vector<int> active = sampler.active_coordinates();
    const int d = static_cast<int>(active.size());
    if (d < 1)
      throw UsageError("rare: the uncertainty box of " + a.study + " has no coordinate with a bound > 0");
    const int threads = thread_count(a.threads, study.campaign.threads);
    const double sign = h->larger_is_worse ? 1.0 : -1.0;
    long failed_sims = 0;
    Progress bar(-1, !a.quiet, stderr, "simulations"); // the number of levels is not known in advance
    const uq::BatchEvaluate evaluate = [&](const std::vector<double>& z, std::vector<double>& y) {
      const long m = static_cast<long>(z.size()) / d;
      y.assign(static_cast<size_t>(m), 0.0);
      std::vector<char> failed(static_cast<size_t>(m), 0);
      parallel_for_samples(m, LoopSchedule{threads, 1}, [&](long i) {
        const std::array<double, kNumSampled> v = sampler.map_normal(&z[static_cast<size_t>(i * d)]);
        std::string message;
        const SampleMetrics s = evaluate_sample(study, v, message);
        const double value =
            headline_value(*h, &s.values[static_cast<size_t>(kMetrics[h->metric].offset)]) * sign;
        const bool none = std::isnan(value);
        failed[static_cast<size_t>(i)] = none;
        y[static_cast<size_t>(i)] = none ? std::numeric_limits<double>::infinity() : value;
        bar.tick(none);
      });
      for (char f : failed)
        failed_sims += f;
    };
    const auto start = std::chrono::steady_clock::now();
    const uq::SubsetResult r = uq::subset_simulation(d, sign * a.limit, evaluate, a.options);
    bar.finish_ticks();
    const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    const double mc = r.probability > 0.0 && r.cv > 0.0
                          ? (1.0 - r.probability) / (r.probability * r.cv * r.cv)
                          : std::numeric_limits<double>::infinity();
    nlohmann::ordered_json j = {
        {"study", study.source_path},
        {"metric", h->name},
        {"units", h->units},
        {"event", std::string(h->name) + (h->larger_is_worse ? " >= " : " <= ") + std::to_string(a.limit)},
        {"limit", a.limit},
        {"d", d},
        {"distribution", distribution_summary(study.uncertainty)},
        {"method",
         sampler.uniform_independent()
             ? "subset simulation (Au & Beck 2001), modified Metropolis, standard normal -> Phi -> box"
             : "subset simulation (Au & Beck 2001), modified Metropolis, standard normal -> copula -> "
               "marginals inside the box"},
        {"samples_per_level", a.options.n},
        {"p0", a.options.p0},
        {"seed", std::to_string(a.options.seed)},
        {"probability", r.probability},
        {"cv", r.cv},
        {"converged", r.converged},
        {"levels", r.levels},
        {"evaluations", r.evaluations},
        {"simulations_without_value", failed_sims},
        {"thresholds", r.thresholds},
        {"level_cv", r.level_cv},
        {"acceptance", r.acceptance},
        {"plain_mc_samples_for_same_cv", mc},
        {"threads", threads},
        {"wall_time_s", wall}};
    std::ostringstream out;
    out << "rare event      " << j["event"].get<std::string>() << " over the box of " << study.source_path
        << " (d = " << d << "; " << distribution_summary(study.uncertainty) << ")\n"
        << "probability     " << r.probability << " (CV " << r.cv
        << (r.converged ? "" : ", NOT converged: a bound") << ")\nlevels          " << r.levels
        << ", thresholds";
    for (double t : r.thresholds)
      out << " " << sign * t;
    out << "\nsimulations     " << r.evaluations << " (" << a.options.n << " per level, p0 = " << a.options.p0
        << "; " << failed_sims << " without a value, counted as failures), " << wall << " s on " << threads
        << " threads\nplain MC        " << mc
        << " samples for the same CV; with 0 failures in n it only bounds P < "
        << "3/n (95 %)\n";
    std::cout << out.str();
    if (!a.json.empty()) write_text_file_atomically(a.json, j.dump(2) + "\n", true);
    return kExitOk;
  } catch (...) {
    return report_error();
  }
}

} // namespace

std::function<int()> add_rare_command(CLI::App& app) {
  auto args = std::make_shared<RareArgs>();
  CLI::App* sub = app.add_subcommand(
      "rare", "Probability of a headline metric worse than a limit over the box, by subset simulation");
  sub->add_option("study", args->study, "Study file (TOML)")->required();
  sub->add_option("--metric", args->metric, "Headline metric (e.g. mu_required)")->required();
  sub->add_option("--limit", args->limit,
                  "Failure: the metric at or beyond this value (>= , or <= when low is bad)")
      ->required();
  add_integer_option(sub, "--samples,-n", args->options.n, 10L, 10000000L,
                     "Samples per level (N p0 and 1/p0 integers)");
  sub->add_option("--p0", args->options.p0, "Conditional probability of each level")
      ->check(CLI::Range(0.01, 0.5));
  add_integer_option(sub, "--seed", args->options.seed, std::uint64_t{0},
                     std::numeric_limits<std::uint64_t>::max(), "Seed of the chains");
  add_integer_option(sub, "--threads,-j", args->threads, 0, kMaxThreads,
                     "OpenMP threads (default: the study's, 0 = all cores)");
  sub->add_option("--json", args->json, "Also write the result as JSON to FILE");
  sub->add_flag("--quiet,-q", args->quiet,
                "No progress output (the summary lines on stdout, the result, are still printed)");
  return [args] { return run(*args); };
}

} // namespace bipedmc::cli
