#include "tune/recommendation.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>

namespace bipedmc {

namespace {

std::string number(double x) {
  std::ostringstream s;
  s.precision(4);
  s << x;
  return s.str();
}

/// (x / limit - 1)+, +inf for x = +inf or NaN.
double excess(double x, double limit) {
  if (std::isnan(x)) return std::numeric_limits<double>::infinity();
  return x <= limit ? 0.0 : x / limit - 1.0;
}

} // namespace

TuneConstraints tune_constraints(const CampaignStudy& study, const TuneConfig& tune) {
  TuneConstraints c;
  c.mu_max = tune.mu_max > 0.0 ? tune.mu_max : study.campaign.mu_limit;
  c.tau_max = tune.tau_max;
  c.max_failures = tune.max_failures;
  c.require_lyapunov = tune.require_lyapunov;
  c.nu_design_max = tune.nu_design_max;
  return c;
}

ConstraintCheck check_constraints(const TuneObjectives& o, const TuneConstraints& c, long samples) {
  ConstraintCheck k;
  const double m = static_cast<double>(samples);
  k.mu = o[kMuWorst] <= c.mu_max;
  k.tau = o[kTauPeak] <= c.tau_max;
  k.failures = o[kFailures] <= static_cast<double>(c.max_failures);
  k.lyapunov = !c.require_lyapunov || o[kLyapunovViolations] == 0.0;
  // nu_design_max = 1 only restates feasibility, which `failures` already counts.
  k.nu_design = c.nu_design_max >= 1.0 || o[kNuDesignWorst] <= c.nu_design_max;
  k.violation = excess(o[kMuWorst], c.mu_max) + excess(o[kTauPeak], c.tau_max) +
                std::max(0.0, o[kFailures] - static_cast<double>(c.max_failures)) / m +
                (c.require_lyapunov ? o[kLyapunovViolations] / m : 0.0) +
                (c.nu_design_max < 1.0 ? excess(o[kNuDesignWorst], c.nu_design_max) : 0.0);
  return k;
}

std::string describe(const TuneConstraints& c) {
  std::string s = "mu_worst <= " + number(c.mu_max);
  if (std::isfinite(c.tau_max)) s += ", tau_peak <= " + number(c.tau_max) + " N m";
  s += ", failures <= " + std::to_string(c.max_failures);
  if (c.require_lyapunov) s += ", lyapunov_violations = 0";
  if (c.nu_design_max < 1.0) s += ", nu_design_worst <= " + number(c.nu_design_max);
  return s;
}

Recommendation recommend(const std::vector<TuneObjectives>& objectives, const TuneConstraints& c,
                         TuneObjective objective, long samples) {
  Recommendation r;
  const char* name = kTuneObjectiveNames[static_cast<size_t>(objective)];
  const auto better = [&](long a, long b) { // a before b: smaller objective, then index
    const double x = objectives[static_cast<size_t>(a)][objective],
                 y = objectives[static_cast<size_t>(b)][objective];
    return x < y || (!(y < x) && a < b);
  };
  std::vector<ConstraintCheck> checks;
  for (const TuneObjectives& o : objectives)
    checks.push_back(check_constraints(o, c, samples));
  for (long g = 0; g < static_cast<long>(objectives.size()); ++g) {
    if (!checks[static_cast<size_t>(g)].all()) continue;
    ++r.feasible;
    if (r.index < 0 || better(g, r.index)) r.index = g;
  }
  const std::string constraints = describe(c);
  if (r.index >= 0) {
    r.reason = "gain set " + std::to_string(r.index) + ": least " + name + " = " +
               number(objectives[static_cast<size_t>(r.index)][objective]) + " among the " +
               std::to_string(r.feasible) + " of " + std::to_string(objectives.size()) + " gain sets with " +
               constraints;
    return r;
  }
  for (long g = 0; g < static_cast<long>(objectives.size()); ++g) {
    if (r.closest < 0) {
      r.closest = g;
      continue;
    }
    const double v = checks[static_cast<size_t>(g)].violation,
                 w = checks[static_cast<size_t>(r.closest)].violation;
    if (v < w || (!(w < v) && better(g, r.closest))) r.closest = g;
  }
  r.reason = "no gain set satisfies " + constraints;
  if (r.closest >= 0) {
    const TuneObjectives& o = objectives[static_cast<size_t>(r.closest)];
    const ConstraintCheck& k = checks[static_cast<size_t>(r.closest)];
    std::string missed;
    const auto add = [&](bool ok, const std::string& what) {
      if (!ok) missed += (missed.empty() ? "" : ", ") + what;
    };
    add(k.mu, "mu_worst = " + number(o[kMuWorst]));
    add(k.tau, "tau_peak = " + number(o[kTauPeak]) + " N m");
    add(k.failures, "failures = " + number(o[kFailures]));
    add(k.lyapunov, "lyapunov_violations = " + number(o[kLyapunovViolations]));
    add(k.nu_design, "nu_design_worst = " + number(o[kNuDesignWorst]));
    r.reason += "; closest: gain set " + std::to_string(r.closest) + " (" + missed + ")";
  }
  return r;
}

} // namespace bipedmc
