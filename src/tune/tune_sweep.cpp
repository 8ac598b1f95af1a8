#include "tune/tune_sweep.hpp"

#include "requirements/requirements.hpp"

#include <atomic>
#include <chrono>
#include <filesystem>
#include <stdexcept>

#include "base/errors.hpp"
#include "campaign/campaign_file.hpp"
#include "campaign/progress.hpp"
#include "campaign/sample_evaluation.hpp"
#include "exec/parallel_for_samples.hpp"
#include "exec/stop_signal.hpp"
#include "exec/thread_count.hpp"
#include "io/study_file.hpp"
#include "sim/integrate_on_grid.hpp"
#include "tune/pareto.hpp"
#include "tune/tune_file.hpp"

namespace bipedmc {

namespace {

/// Largest grid the tune command accepts (G x M simulations must stay affordable).
constexpr long kMaxGridPoints = 1000000;

long gain_set_count(const TuneConfig& tune, const TuneOptions& options) {
  return options.gain_sets > 0 ? options.gain_sets : tune.gain_sets;
}

} // namespace

long TuneSweep::pending() const {
  long n = 0;
  for (const TuneRow& r : rows)
    n += r.status < 0;
  return n;
}

void validate_tune(const CampaignStudy& study, const TuneConfig& tune, const TuneOptions& options) {
  const TuneConfig& t = tune;
  const std::string file = study_file_name(study);
  if (study.controller.alpha_from_epsilon && (t.alpha_scale.lo != 1.0 || t.alpha_scale.hi != 1.0))
    throw StudyError(file, "tune.alpha_scale",
                     "alpha comes from (21) (controller.alpha_from_epsilon = true): scale epsilon with "
                     "tune.epsilon_scale instead");
  if (!study.controller.alpha_from_epsilon && (t.epsilon_scale.lo != 1.0 || t.epsilon_scale.hi != 1.0))
    throw StudyError(
        file, "tune.epsilon_scale",
        "epsilon only sets alpha through (21), which needs controller.alpha_from_epsilon = true; "
        "scale alpha with tune.alpha_scale instead");
  const std::vector<int> varied = varied_factors(t);
  if (varied.empty())
    throw StudyError(file, "tune",
                     "no gain factor is varied: give at least one of lambda_scale, sigma_scale, eta_scale, "
                     "epsilon_scale, alpha_scale as [lo, hi] with lo < hi");
  if (t.design == GainDesign::kGrid) {
    if (options.gain_sets > 0)
      throw StudyError(file, "tune.design",
                       "--gain-sets applies to design = \"lhs\"; a grid has grid_points^k gain sets");
    double points = 1.0;
    for (size_t d = 0; d < varied.size(); ++d)
      points *= t.grid_points;
    if (points > static_cast<double>(kMaxGridPoints))
      throw StudyError(file, "tune.grid_points",
                       "the grid has " + std::to_string(static_cast<long long>(points)) +
                           " gain sets, more than " + std::to_string(kMaxGridPoints));
  } else if (gain_set_count(tune, options) > (1L << 40)) {
    throw StudyError(file, "tune.gain_sets", "must be <= 2^40");
  }
}

namespace {

/// plan_sweep of a study that validate_tune accepted.
TuneSweep plan_valid_sweep(const CampaignStudy& study, const TuneConfig& tune, const TuneOptions& options) {
  TuneSweep s;
  s.gain_sets = design_gain_sets(tune, options.gain_sets);
  for (const GainSet& g : s.gain_sets)
    s.controllers.push_back(apply_gain_set(study.controller, g));
  s.samples = options.samples > 0 ? options.samples : tune.samples;
  // Common random numbers: the campaign's sampler, N = M; gain set g runs sample j on exactly
  // sampler.sample(j), computed once here.
  const Sampler sampler(study.campaign.design, study.uncertainty, s.samples, study.campaign.seed);
  // Sample j is the campaign's row j: its values, its implementation factors and (at
  // evaluation) its sensing-noise stream (campaign.seed, j).
  s.perturbations.reserve(static_cast<size_t>(s.samples));
  s.factors.reserve(static_cast<size_t>(s.samples));
  for (long j = 0; j < s.samples; ++j) {
    s.perturbations.push_back(sampler.sample(j));
    s.factors.push_back(sampler.factor_values(j));
  }
  s.rows.assign(static_cast<size_t>(s.size() * s.samples), TuneRow{});
  s.tracking_scale = tune.tracking_scale;
  s.constraints = tune_constraints(study, tune);
  s.objective = tune_objective(tune.objective);
  for (const std::string& name : tune.pareto)
    s.pareto_objectives.push_back(tune_objective(name));
  return s;
}

} // namespace

TuneSweep plan_sweep(const CampaignStudy& study, const TuneConfig& tune, const TuneOptions& options) {
  validate_tune(study, tune, options);
  try {
    return plan_valid_sweep(study, tune, options);
  } catch (const std::invalid_argument& e) {
    // What validate_tune cannot see: the sample count M a design cannot draw (a Latin hypercube
    // of more than 2^40 from --samples).  The user's input, named by the study as before.
    throw UsageError(study_file_name(study) + ": " + e.what());
  }
}

CampaignStudy study_for_gain_set(const CampaignStudy& study, const TuneSweep& sweep, long g) {
  CampaignStudy s = study;
  s.controller = sweep.controllers[static_cast<size_t>(g)];
  return s;
}

long evaluate_sweep(const CampaignStudy& study, TuneSweep& sweep, int threads,
                    const std::function<void(long, long)>& tick) {
  std::vector<Scenario> scenarios; // one per gain set: the base scenario with controllers[g]
  // The study's [requirements] with each gain set's controller (a tracking bound given as a
  // fraction of 2 eps / (e Lambda) follows the gains), as a campaign of that set evaluates them.
  std::vector<std::vector<Requirement>> requirements;
  for (long g = 0; g < sweep.size(); ++g)
    requirements.push_back(requirement_list(study.requirements, sweep.controllers[static_cast<size_t>(g)]));
  for (long g = 0; g < sweep.size(); ++g) {
    scenarios.push_back(study);
    scenarios.back().controller = sweep.controllers[static_cast<size_t>(g)];
  }
  std::vector<long> todo;
  for (long k = 0; k < static_cast<long>(sweep.rows.size()); ++k) {
    if (sweep.rows[static_cast<size_t>(k)].status < 0) todo.push_back(k);
  }
  const long n = static_cast<long>(todo.size());
  const long m = sweep.samples;
  std::atomic<long> failed{0}, cancelled{0};
  // Pair todo[t] writes only its own row; a stop leaves the pairs not started pending and
  // cancels those in flight (pending too).
  const long finished = parallel_for_samples(
      n, LoopSchedule{threads, 1},
      [&](long t) {
        const long k = todo[static_cast<size_t>(t)];
        const long g = k / m, j = k % m;
        std::string message;
        SampleMetrics metrics;
        try {
          metrics = evaluate_sample(scenarios[static_cast<size_t>(g)], study.uncertainty,
                                    sweep.perturbations[static_cast<size_t>(j)],
                                    sweep.factors[static_cast<size_t>(j)], message, &g_stop_signal,
                                    SensingStream{study.campaign.seed, static_cast<std::uint64_t>(j)});
        } catch (const ode::Cancelled&) {
          ++cancelled; // stopped in flight: the pair stays pending
          return;
        }
        TuneRow& row = sweep.rows[static_cast<size_t>(k)];
        row = tune_row_of(metrics);
        const std::vector<Requirement>& q = requirements[static_cast<size_t>(g)];
        if (!q.empty())
          row.requirements_met =
              std::all_of(q.begin(), q.end(), [&](const Requirement& r) { return meets(r, metrics); }) ? 1
                                                                                                       : 0;
        failed += metrics.status != SimStatus::kOk;
      },
      stop_requested,
      [&](long done) {
        if (tick) tick(done - cancelled.load(), failed.load());
      });
  return finished - cancelled.load();
}

void finish_sweep(TuneSweep& sweep) {
  if (sweep.pending() > 0) throw std::logic_error("finish_sweep: pairs are pending");
  const long g_count = sweep.size(), m = sweep.samples;
  sweep.objectives.clear();
  std::vector<std::vector<double>> points;
  std::vector<FailureSeverity> severity;
  sweep.requirement_failures.clear();
  for (long g = 0; g < g_count; ++g) {
    const std::vector<TuneRow> rows(sweep.rows.begin() + g * m, sweep.rows.begin() + (g + 1) * m);
    sweep.objectives.push_back(compute_objectives(rows, sweep.tracking_scale));
    sweep.requirement_failures.push_back(requirement_failures(rows));
    severity.push_back(failure_severity(rows, sweep.constraints));
    std::vector<double> p;
    for (int k : sweep.pareto_objectives)
      p.push_back(sweep.objectives.back()[static_cast<size_t>(k)]);
    points.push_back(p);
  }
  sweep.pareto = pareto_set(points);
  sweep.recommendation = recommend(sweep.objectives, sweep.constraints, sweep.objective, m, &severity,
                                   &sweep.requirement_failures);
  sweep.complete = true;
}

TuneSweep run_tune(const CampaignStudy& study, const TuneConfig& tune, const TuneOptions& options) {
  const auto start = std::chrono::steady_clock::now();
  StopSignalGuard signals; // before any file exists: a signal stops the run cleanly
  TuneSweep sweep = plan_sweep(study, tune, options);
  if (options.resume) {
    read_tune_rows(options.out, study, sweep); // refuses another sweep
  } else if (!options.force && std::filesystem::exists(options.out)) {
    throw CampaignRefused(options.out + " exists: use --resume to complete it or --force to replace it");
  }
  sweep.threads = thread_count(options.threads, study.campaign.threads);
  const std::vector<TuneRow> before = sweep.rows;
  Progress progress(sweep.pending(), options.progress, stderr, "simulations");
  sweep.computed = evaluate_sweep(study, sweep, sweep.threads, [&](long finished, long failed) {
    progress.update(finished, failed);
    if (options.tick) options.tick(finished, failed);
  });
  long failed_now = 0;
  sweep.failed = 0;
  for (size_t k = 0; k < sweep.rows.size(); ++k) {
    const bool failed = sweep.rows[k].status > 0;
    sweep.failed += failed;
    failed_now += failed && before[k].status < 0;
  }
  progress.finish(sweep.computed, failed_now);
  sweep.signal = g_stop_signal.load();
  if (sweep.pending() == 0) finish_sweep(sweep);
  sweep.wall_time = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  write_tune_file(options.out, study, tune, sweep);
  return sweep;
}

} // namespace bipedmc
