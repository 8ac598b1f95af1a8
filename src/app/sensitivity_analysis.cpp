#include "app/sensitivity_analysis.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <iostream>
#include <limits>

#include <Eigen/Dense>

#include "app/point_evaluation.hpp"
#include "base/errors.hpp"
#include "campaign/progress.hpp"
#include "exec/thread_count.hpp"
#include "report/headline.hpp"
#include "uq/sampling.hpp"
#include "uq/statistics.hpp"

namespace bipedmc {

namespace {

/// Headline values of every unit point (row-major points x kNumHeadlines), NaN without a value;
/// `failed` counts the points whose status is not ok.
std::vector<double> evaluate_unit_points(const StudyConfig& study, const Sampler& sampler, int d,
                                         const std::vector<double>& unit, int threads, long& failed,
                                         bool progress) {
  const long n = static_cast<long>(unit.size()) / d;
  Progress bar(n, progress, stderr, "simulations");
  const std::vector<PointResult> results = evaluate_points(
      study, n, [&](long i) { return Point::free(sampler.map_unit(&unit[static_cast<size_t>(i * d)])); },
      threads, &bar);
  bar.finish_ticks();
  std::vector<double> out(static_cast<size_t>(n) * kNumHeadlines, std::numeric_limits<double>::quiet_NaN());
  failed = 0;
  for (long i = 0; i < n; ++i) {
    const SampleMetrics& m = results[static_cast<size_t>(i)].metrics;
    failed += m.status != SimStatus::kOk;
    for (size_t h = 0; h < kHeadlines.size(); ++h)
      out[static_cast<size_t>(i) * kNumHeadlines + h] = headline_value(
          kHeadlines[h], &m.values[static_cast<size_t>(kMetrics[kHeadlines[h].metric].offset)]);
  }
  return out;
}

std::vector<double> column(const std::vector<double>& values, size_t h) {
  std::vector<double> c;
  for (size_t k = h; k < values.size(); k += kNumHeadlines)
    c.push_back(values[k]);
  return c;
}

bool all_finite(const std::vector<double>& v) {
  return std::all_of(v.begin(), v.end(), [](double x) { return std::isfinite(x); });
}

} // namespace

long SensitivityAnalysis::simulations() const {
  return base.evaluations() + (morris ? morris->evaluations() : 0);
}

SensitivityAnalysis sensitivity_analysis(const StudyConfig& study, const SensitivityOptions& options) {
  SensitivityAnalysis a;
  a.study = study;
  a.options = options;
  const Sampler sampler(study.campaign.design, study.uncertainty, 1, study.campaign.seed);
  // Saltelli's estimators and the Morris design assume independent inputs: with dependent
  // ones the variance decomposition is not unique (src/uq/README.md, "Distributions").
  if (sampler.correlated())
    throw RefusalError("sensitivity: " + study.source_path +
                       ": uncertainty.correlation_m_I is nonzero; Sobol' indices and Morris effects are "
                       "defined for independent inputs: set it to 0 for this command");
  a.active = sampler.active_coordinates();
  a.uniform_independent = sampler.uniform_independent();
  const int d = a.d();
  if (d < 1)
    throw UsageError("sensitivity: the uncertainty box of " + study.source_path +
                     " has no coordinate with a bound > 0");
  a.threads = thread_count(options.threads, study.campaign.threads);
  const auto start = std::chrono::steady_clock::now();
  a.base = sensitivity::saltelli_base(options.samples, d);
  a.unit.resize(static_cast<size_t>(a.base.evaluations() * d));
  for (int block = 0; block < d + 2; ++block)
    for (long j = 0; j < a.base.n; ++j)
      a.base.point(block, j, &a.unit[static_cast<size_t>((block * a.base.n + j) * d)]);
  if (options.progress)
    std::cerr << "sensitivity: " << a.base.evaluations() << " Saltelli simulations (N = " << a.base.n
              << ", d = " << d << ") on " << a.threads << " threads\n";
  long failed = 0, morris_failed = 0;
  a.values = evaluate_unit_points(study, sampler, d, a.unit, a.threads, failed, options.progress);
  if (options.morris > 0) {
    a.morris = std::make_unique<sensitivity::MorrisDesign>(
        sensitivity::morris_design(options.morris, d, 4, study.campaign.seed));
    if (options.progress) std::cerr << "sensitivity: " << a.morris->evaluations() << " Morris simulations\n";
    a.morris_values =
        evaluate_unit_points(study, sampler, d, a.morris->points, a.threads, morris_failed, options.progress);
  }
  a.failed = failed + morris_failed;
  a.wall_time = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  a.metrics.resize(kHeadlines.size());
  for (size_t h = 0; h < kHeadlines.size(); ++h) {
    SensitivityMetric& r = a.metrics[h];
    const std::vector<double> f = column(a.values, h);
    if (!all_finite(f)) {
      r.note = std::to_string(std::count_if(f.begin(), f.end(), [](double x) { return !std::isfinite(x); })) +
               " of " + std::to_string(f.size()) + " evaluations without a finite value";
      continue;
    }
    if (std::all_of(f.begin(), f.end(), [&](double x) { return x == f.front(); })) {
      r.note = "the same value in all " + std::to_string(f.size()) + " evaluations (variance 0): no index";
      continue;
    }
    r.estimated = true;
    r.sobol = sensitivity::sobol_indices(f, a.base.n, d, options.bootstrap, 0.95, study.campaign.seed + h);
    Eigen::MatrixXd X(2 * a.base.n, d);
    Eigen::VectorXd y(2 * a.base.n);
    for (long j = 0; j < 2 * a.base.n; ++j) {
      for (int k = 0; k < d; ++k)
        X(j, k) = a.unit[static_cast<size_t>(j * d + k)];
      y(j) = f[static_cast<size_t>(j)];
    }
    const Eigen::VectorXd p = stats::prcc(X, y);
    r.prcc.assign(p.data(), p.data() + p.size());
    if (a.morris) {
      const std::vector<double> fm = column(a.morris_values, h);
      if (all_finite(fm)) {
        r.morris = sensitivity::morris_effects(*a.morris, fm);
        r.morris_estimated = true;
      }
    }
  }
  return a;
}

} // namespace bipedmc
