#include "tune/recommendation.hpp"

#include <algorithm>
#include <limits>
#include <optional>

#include "campaign/status_counts.hpp"
#include "requirements/requirements.hpp"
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
  c.requirements = has_requirements(study.requirements);
  return c;
}

long requirement_failures(const std::vector<TuneRow>& rows) {
  long n = 0;
  for (const TuneRow& r : rows)
    n += r.requirements_met == 0 ? 1 : 0;
  return n;
}

ConstraintCheck check_constraints(const TuneObjectives& o, const TuneConstraints& c, long samples,
                                  long requirement_failures) {
  ConstraintCheck k;
  k.requirements = !c.requirements || requirement_failures == 0;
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
                (c.nu_design_max < 1.0 ? excess(o[kNuDesignWorst], c.nu_design_max) : 0.0) +
                (c.requirements ? static_cast<double>(requirement_failures) / m : 0.0);
  return k;
}

FailureSeverity failure_severity(const std::vector<TuneRow>& rows, const TuneConstraints& c) {
  FailureSeverity out;
  long failed = 0;
  for (const TuneRow& r : rows) {
    const std::optional<SimStatus> status = status_of(r.status);
    if (status != SimStatus::kOk) {
      ++failed;
      continue;
    }
    double worst =
        std::max(excess(r.mu_required, c.mu_max), excess(r.peak_tau.cwiseAbs().maxCoeff(), c.tau_max));
    if (c.nu_design_max < 1.0) worst = std::max(worst, excess(r.nu_design.maxCoeff(), c.nu_design_max));
    bool broken = worst > 0.0 || (c.requirements && r.requirements_met == 0);
    if (c.require_lyapunov) {
      const double nu = r.nu_realized.maxCoeff();
      if (!(nu < 1.0)) {
        broken = true;
        worst = std::max(worst, std::isnan(nu) ? std::numeric_limits<double>::infinity() : nu - 1.0);
      }
    }
    if (broken) {
      ++out.samples;
      out.worst = std::max(out.worst, worst);
    }
  }
  if (failed > c.max_failures) {
    out.samples += failed - c.max_failures;
    out.worst = std::numeric_limits<double>::infinity();
  }
  return out;
}

std::string describe(const TuneConstraints& c) {
  std::string s = "mu_worst <= " + number(c.mu_max);
  if (std::isfinite(c.tau_max)) s += ", tau_peak <= " + number(c.tau_max) + " N m";
  s += ", failures <= " + std::to_string(c.max_failures);
  if (c.require_lyapunov) s += ", lyapunov_violations = 0";
  if (c.nu_design_max < 1.0) s += ", nu_design_worst <= " + number(c.nu_design_max);
  if (c.requirements) s += ", every [requirements] entry met on every sample";
  return s;
}

Recommendation recommend(const std::vector<TuneObjectives>& objectives, const TuneConstraints& c,
                         TuneObjective objective, long samples, const std::vector<FailureSeverity>* severity,
                         const std::vector<long>* requirement_failures) {
  Recommendation r;
  const char* name = kTuneObjectiveNames[static_cast<size_t>(objective)];
  const auto better = [&](long a, long b) { // a before b: smaller objective, then index
    const double x = objectives[static_cast<size_t>(a)][objective],
                 y = objectives[static_cast<size_t>(b)][objective];
    return x < y || (!(y < x) && a < b);
  };
  std::vector<ConstraintCheck> checks;
  for (size_t g = 0; g < objectives.size(); ++g)
    checks.push_back(check_constraints(objectives[g], c, samples,
                                       requirement_failures != nullptr ? (*requirement_failures)[g] : 0));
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
    if (severity) { // fewer samples breaking a constraint, then a smaller worst excess
      const FailureSeverity& a = (*severity)[static_cast<size_t>(g)];
      const FailureSeverity& b = (*severity)[static_cast<size_t>(r.closest)];
      if (a.samples != b.samples) {
        if (a.samples < b.samples) r.closest = g;
        continue;
      }
      if (a.worst < b.worst) {
        r.closest = g;
        continue;
      }
      if (b.worst < a.worst) continue;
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
    if (severity) {
      const FailureSeverity& f = (*severity)[static_cast<size_t>(r.closest)];
      missed += "; " + std::to_string(f.samples) + " of " + std::to_string(samples) +
                " samples break a constraint, the fewest of the " + std::to_string(objectives.size()) +
                " gain sets";
    }
    r.reason += "; closest: gain set " + std::to_string(r.closest) + " (" + missed + ")";
  }
  return r;
}

} // namespace bipedmc
