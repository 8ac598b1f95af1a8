// Issue #13's accuracy bar, shared by tests/test_fast_path.cpp, the comparison tool
// tests/bench/sundials_compare.cpp and the benchmarks (results/work_precision.md, "The fast path"): the error
// of a metric against a reference run (dopri5 at 1e-12) is
//     |a - b| / max(|b|, floor of the metric),
// so that a metric that vanishes in exact arithmetic (the nominal tracking error: e ≡ 0 with
// the exact model, what is left is integration error) is compared absolutely, to the bar
// times its floor; alpha_margin = alpha / alpha_required is compared through its reciprocal
// alpha_required / alpha (the fraction of alpha the trajectory needs), since a margin of
// 10^14 (nu at rounding level, the nominal case) is no number to compare.
#pragma once

#include <algorithm>
#include <cmath>
#include <string>

#include "campaign/sample_metrics.hpp"
#include "config/study_config.hpp"

namespace bipedmc {

/// The study with the default integrator (IntegratorConfig{}: the fast path), whatever it
/// pins: stepper, right-hand side, tolerances, Jacobian rate and Newton tolerance.
inline StudyConfig with_default_integrator(StudyConfig s) {
  const IntegratorConfig d;
  s.integrator.stepper = d.stepper;
  s.integrator.rhs = d.rhs;
  s.integrator.abs_tol = d.abs_tol;
  s.integrator.rel_tol = d.rel_tol;
  s.integrator.jacobian_rate = d.jacobian_rate;
  s.integrator.newton_tolerance = d.newton_tolerance;
  return s;
}

/// The study with the integrator every study used before issue #13 (dopri5 at abs = rel =
/// 1e-7, the reference right-hand side): the baseline "today's path" of the issue's speed
/// targets, and the path the results committed before the fast path were computed with.
inline StudyConfig with_previous_integrator(StudyConfig s) {
  s.integrator.stepper = "dopri5";
  s.integrator.rhs = "reference";
  s.integrator.abs_tol = s.integrator.rel_tol = 1e-7;
  return s;
}

/// The scale below which a metric is at the level of the integration error, in its unit.
inline double metric_floor(Metric m) {
  switch (m) {
  case kMaxAbsE:
  case kRmsE: return 1e-4;          // m, rad: 1e-8 absolute at the bar of 1e-4
  case kMaxAbsEDot: return 1e-3;    // m/s, rad/s
  case kMinNormalForce: return 1.0; // N
  case kPeakTau:
  case kTorqueTv: return 1e-2;        // N m
  case kChatterFrequency: return 1.0; // Hz
  case kAlphaRequired: return 1e-1;   // s/m, s/rad
  case kAlpha: return 1.0;            // s/m, s/rad
  case kFailureTime: return 1e-3;     // s
  default: return 1e-3;               // dimensionless: mu, K_min, nu, ratios, fractions
  }
}

/// The metrics the issue's bar names: max |e|, mu (per foot and of the total force), min
/// normal force, peak tau, realized nu, alpha margin, realized K_min.
inline bool in_issue_bar(Metric m) {
  return m == kMaxAbsE || m == kMuRequired || m == kMuComBound || m == kMinNormalForce || m == kPeakTau ||
         m == kNuRealized || m == kAlphaMargin || m == kKMinRealized;
}

/// Steps, right-hand sides and wall time are costs, not results.
inline bool is_cost(Metric m) {
  return m == kSteps || m == kRhsEvaluations || m == kWallTime;
}

/// The error of one metric column; NaN in both is 0 (equal), NaN in one is +inf.
inline double metric_error(Metric m, double a, double b) {
  if (std::isnan(a) && std::isnan(b)) return 0.0;
  if (m == kAlphaMargin) {
    a = 1.0 / a;
    b = 1.0 / b;
  }
  if (a == b) return 0.0;
  const double e = std::abs(a - b) / std::max(std::abs(b), metric_floor(m));
  return std::isnan(e) ? INFINITY : e;
}

/// The largest error seen and where.
struct WorstError {
  double value = 0.0;
  std::string which = "-";
  void take(double e, const std::string& where) {
    if (!(e <= value)) {
      value = e;
      which = where;
    }
  }
};

/// Worst error over the issue's metrics (`bar`) and over every metric but the costs (`all`);
/// `tag` is appended to the metric's name in `which`.
inline void metric_errors(const SampleMetrics& m, const SampleMetrics& ref, const std::string& tag,
                          WorstError& bar, WorstError& all) {
  for (int k = 0; k < kNumMetrics; ++k) {
    const Metric metric = static_cast<Metric>(k);
    if (is_cost(metric)) continue;
    for (int c = 0; c < kMetrics[static_cast<size_t>(k)].cols; ++c) {
      const double e = metric_error(metric, m.at(metric, c), ref.at(metric, c));
      const std::string w =
          std::string(kMetrics[static_cast<size_t>(k)].name) + "[" + std::to_string(c) + "]" + tag;
      all.take(e, w);
      if (in_issue_bar(metric)) bar.take(e, w);
    }
  }
}

} // namespace bipedmc
