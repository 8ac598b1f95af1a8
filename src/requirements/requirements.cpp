#include "requirements/requirements.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>

#include "campaign/campaign_data.hpp"
#include "exec/exit_status.hpp"
#include "model/biped_params.hpp"
#include "uq/statistics.hpp"

namespace bipedmc {

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// A bound or a rate as text, 6 significant digits ("150", "0.000490506", "0.9119").
std::string number(double x, int digits = 6) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.*g", digits, x);
  return buf;
}

} // namespace

double boundary_layer_bound(const ControllerConfig& c, int i) {
  // |e_i| <= 2 eps_i / (e Lambda_i) once |s_i| <= eps_i (the paper's boundary layer,
  // src/control/README.md): the same bound as tracking_ratio of the worst-case search.
  return 2.0 * c.epsilon[i] / (std::exp(1.0) * c.Lambda[i]);
}

bool has_requirements(const RequirementsConfig& r) {
  return !requirement_list(r, ControllerConfig{}).empty();
}

std::vector<Requirement> requirement_list(const RequirementsConfig& r, const ControllerConfig& c) {
  std::vector<Requirement> out;
  static constexpr const char* kCoordUnits[kNumCoords] = {"m", "m", "rad"};
  for (int i = 0; i < kNumCoords; ++i) {
    double limit = kNaN;
    if (r.max_abs_e[i] > 0.0) limit = r.max_abs_e[i];
    if (r.max_abs_e_fraction[i] > 0.0) {
      const double f = r.max_abs_e_fraction[i] * boundary_layer_bound(c, i);
      limit = std::isnan(limit) ? f : std::min(limit, f);
    }
    if (std::isnan(limit)) continue;
    const std::string coord = kCoordNames[static_cast<size_t>(i)];
    out.push_back({RequirementKind::kTracking, i, "max_abs_e_" + coord,
                   "max|e_" + coord + "| <= " + number(limit) + " " + kCoordUnits[i], limit, kCoordUnits[i]});
  }
  if (r.mu_available > 0.0)
    out.push_back({RequirementKind::kMu, 0, "mu_required", "mu_required <= " + number(r.mu_available),
                   r.mu_available, "1"});
  if (std::isfinite(r.min_normal_force))
    out.push_back({RequirementKind::kNormalForce, 0, "min_normal_force",
                   "min normal force of both feet >= " + number(r.min_normal_force) + " N",
                   r.min_normal_force, "N"});
  for (int j = 0; j < kNumActuators; ++j) {
    if (!(r.peak_tau[j] > 0.0)) continue;
    const std::string a = kActuatorNames[static_cast<size_t>(j)];
    out.push_back({RequirementKind::kPeakTau, j, "peak_tau_" + a,
                   "peak |tau_" + a + "| <= " + number(r.peak_tau[j]) + " N m", r.peak_tau[j], "N m"});
  }
  if (r.nu_below_one)
    out.push_back(
        {RequirementKind::kNuBelowOne, 0, "nu_below_one", "realized nu_i < 1 of (20) for every i", 1.0, "1"});
  if (r.alpha_margin)
    out.push_back({RequirementKind::kAlphaMargin, 0, "alpha_margin",
                   "alpha_i / alpha_required_i >= 1 of (21) for every i", 1.0, "1"});
  if (r.contact_kept)
    out.push_back(
        {RequirementKind::kContactKept, 0, "contact_kept", "no foot loses contact during the DSP", kNaN, ""});
  return out;
}

bool breaks_by_failure(const Requirement& q, SimStatus status) {
  switch (status) {
  case SimStatus::kOk: return false;
  // A slip: the feet needed more friction than the ground has.
  case SimStatus::kSlip: return q.kind == RequirementKind::kMu;
  // A lost contact: a foot pulled on the floor (F_y <= 0), which no friction holds.
  case SimStatus::kContactLost:
    return q.kind == RequirementKind::kNormalForce || q.kind == RequirementKind::kMu ||
           q.kind == RequirementKind::kContactKept;
  // No controller (design) or a run that did not reach its end for another reason: nothing is
  // known to be met.
  default: return true;
  }
}

bool meets(const Requirement& q, const SampleMetrics& m) {
  if (breaks_by_failure(q, m.status)) return false;
  // Otherwise judged on the metric, for a slip or a lost contact of the rows up to the failure
  // (the value so far: a requirement it already breaks is broken).  Written so that a NaN
  // metric fails: every comparison with NaN is false.
  switch (q.kind) {
  case RequirementKind::kTracking: return m.at(kMaxAbsE, q.index) <= q.limit;
  case RequirementKind::kMu: return m.at(kMuRequired) <= q.limit;
  case RequirementKind::kNormalForce:
    return m.at(kMinNormalForce, 0) >= q.limit && m.at(kMinNormalForce, 1) >= q.limit;
  case RequirementKind::kPeakTau: return m.at(kPeakTau, q.index) <= q.limit;
  case RequirementKind::kNuBelowOne:
    for (int i = 0; i < kNumCoords; ++i)
      if (!(m.at(kNuRealized, i) < 1.0)) return false;
    return true;
  case RequirementKind::kAlphaMargin:
    for (int i = 0; i < kNumCoords; ++i)
      if (!(m.at(kAlphaMargin, i) >= 1.0)) return false;
    return true;
  case RequirementKind::kContactKept: return true; // a lost contact is a failure above
  }
  return false;
}

const char* to_string(Verdict v) {
  switch (v) {
  case Verdict::kNone: return "none";
  case Verdict::kPass: return "pass";
  case Verdict::kFail: return "fail";
  case Verdict::kInconclusive: return "inconclusive";
  }
  return "unknown";
}

namespace {

Verdict classify(const stats::Proportion& p, double target) {
  if (p.lo >= target) return Verdict::kPass;
  if (p.hi < target) return Verdict::kFail;
  return Verdict::kInconclusive;
}

/// Decided at n samples of which round(rate n) met every requirement?
bool decides(double rate, long n, double target, double level) {
  const long k = std::clamp(std::lround(rate * static_cast<double>(n)), 0L, n);
  return classify(stats::clopper_pearson(k, n, level), target) != Verdict::kInconclusive;
}

} // namespace

YieldVerdict decide_yield(long k, long n, double target, double level) {
  YieldVerdict v;
  v.k = k;
  v.n = n;
  v.level = level;
  v.target = target;
  if (n == 0) {
    v.estimate = v.lo = v.hi = kNaN;
    v.verdict = Verdict::kInconclusive;
    v.more_samples = -1;
    return v;
  }
  const stats::Proportion p = stats::clopper_pearson(k, n, level);
  v.estimate = p.estimate;
  v.lo = p.lo;
  v.hi = p.hi;
  v.verdict = classify(p, target);
  if (v.verdict != Verdict::kInconclusive) return v;
  // More samples at the observed rate: the interval narrows like 1/sqrt(n), so a rate other
  // than the target is eventually decided.  Bracket by doubling, then bisect (the rounding of
  // k = rate n makes "decided" not exactly monotone in n: the count is the first decided n of
  // the bisection, exact up to that rounding).
  const double rate = static_cast<double>(k) / static_cast<double>(n);
  constexpr long kMaxSamples = 1L << 40;
  if (rate == target) {
    v.more_samples = -1;
    return v;
  }
  long hi = n;
  while (!decides(rate, hi, target, level)) {
    if (hi > kMaxSamples / 2) {
      v.more_samples = -1;
      return v;
    }
    hi *= 2;
  }
  long lo = hi / 2 > n ? hi / 2 : n; // not decided at lo
  while (hi - lo > 1) {
    const long mid = lo + (hi - lo) / 2;
    (decides(rate, mid, target, level) ? hi : lo) = mid;
  }
  v.more_samples = hi - n;
  return v;
}

RequirementResults evaluate_requirements(const CampaignData& d) {
  RequirementResults out;
  const RequirementsConfig& cfg = d.study.requirements;
  out.list = requirement_list(cfg, d.study.controller);
  out.samples = d.n;
  out.has_target = cfg.yield > 0.0;
  const size_t r = out.list.size();
  out.met.assign(r, 0);
  if (r == 0) return out;
  require_current_layout(d, "evaluate its requirements");
  out.pass.assign(static_cast<size_t>(d.n) * r, -1);
  out.all.assign(static_cast<size_t>(d.n), -1);
  for_each_sample_block(d, [&](const CampaignData& block) {
    for (long k = 0; k < block.rows(); ++k) {
      if (block.status[static_cast<size_t>(k)] < 0) continue; // pending
      const auto i = static_cast<size_t>(block.first + k);
      ++out.done;
      const SampleMetrics m = block.sample_metrics(k);
      // A design failure has no controller: it meets nothing, and is counted apart so that each
      // requirement's yield is that of the samples the design gave a controller.
      if (is_design_failure(m.status)) ++out.design_failures;
      // Met only by a sample that ended ok: a failure breaks at least the requirement it belongs to.
      bool all = m.status == SimStatus::kOk;
      for (size_t q = 0; q < r; ++q) {
        const bool ok = meets(out.list[q], m);
        out.pass[i * r + q] = ok ? 1 : 0;
        out.met[q] += ok ? 1 : 0;
        all = all && ok;
      }
      out.all[i] = all ? 1 : 0;
      out.all_met += all ? 1 : 0;
    }
  });
  if (out.has_target) out.verdict = decide_yield(out.all_met, out.done, cfg.yield, cfg.confidence);
  return out;
}

std::string verdict_line(const RequirementResults& r) {
  std::ostringstream out;
  out << "requirements    " << r.all_met << " of " << r.done << " samples meet all " << r.list.size()
      << " requirements";
  if (r.design_failures > 0)
    out << " (" << r.design_failures << " have no controller: the design of (20)-(21) failed for them)";
  if (!r.has_target) return out.str();
  const YieldVerdict& v = r.verdict;
  out << "\nverdict         " << to_string(v.verdict) << ": yield " << number(v.estimate, 4) << ", "
      << number(100.0 * v.level, 4) << " % interval [" << number(v.lo, 4) << ", " << number(v.hi, 4)
      << "], target " << number(v.target, 4);
  if (v.verdict == Verdict::kInconclusive) {
    if (v.more_samples > 0)
      out << " (about " << v.more_samples << " more samples at this yield would decide it)";
    else
      out << " (the observed yield equals the target: more samples cannot decide it)";
  }
  return out.str();
}

int verdict_exit_status(Verdict v) {
  switch (v) {
  case Verdict::kPass: return kExitOk;
  case Verdict::kFail: return kExitRunFailed;
  case Verdict::kInconclusive: return kExitInconclusive;
  case Verdict::kNone: return kExitOk;
  }
  return kExitOk;
}

} // namespace bipedmc
