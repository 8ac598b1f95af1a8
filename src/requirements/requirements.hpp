// Requirements of a study evaluated per sample, and the verdict on the yield
// (src/requirements/README.md).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "campaign/sample_metrics.hpp"
#include "control/controller_config.hpp"
#include "requirements/requirements_config.hpp"

namespace bipedmc {

struct CampaignData;

/// What a requirement bounds.
enum class RequirementKind {
  kTracking,    ///< max|e_i| <= limit (coordinate `index`)
  kMu,          ///< mu_required <= limit
  kNormalForce, ///< min normal force of both feet >= limit
  kPeakTau,     ///< peak |tau_j| <= limit (actuator `index`)
  kNuBelowOne,  ///< realized nu_i < 1 for every i (limit 1)
  kAlphaMargin, ///< alpha margin_i >= 1 for every i (limit 1)
  kContactKept, ///< status ok (limit unused)
};

/// One requirement: a column of the per-sample pass/fail table.
struct Requirement {
  RequirementKind kind = RequirementKind::kMu;
  int index = 0;         ///< coordinate or actuator
  std::string name;      ///< "max_abs_e_y_h", "mu_required", "peak_tau_rear_knee", ...
  std::string condition; ///< "max|e_y_h| <= 0.000123 m", readable
  double limit = 0.0;    ///< the bound in SI units (NaN for contact_kept)
  std::string units;
};

/// True when `r` states at least one requirement.
bool has_requirements(const RequirementsConfig& r);

/// The requirements `r` states, in a fixed order: tracking x_h, y_h, theta_3 (the smaller of the
/// absolute bound and the fraction of 2 eps_i / (e Lambda_i) of `c`), mu, normal force, peak
/// torques in actuator order, nu, alpha margin, contact.  Empty when none is given.
std::vector<Requirement> requirement_list(const RequirementsConfig& r, const ControllerConfig& c);

/// The boundary-layer bound of the tracking error, 2 eps_i / (e Lambda_i) [m, m, rad].
double boundary_layer_bound(const ControllerConfig& c, int i);

/// Whether a sample's failure breaks requirement `q` whatever its metrics (src/requirements/
/// README.md, "Failures"): a slip breaks the friction requirement (mu_required), a lost contact
/// the friction, normal-force and contact requirements, a design failure (no controller) or
/// another closed-loop failure (kinematics, integration, numerical) every requirement; ok none.
bool breaks_by_failure(const Requirement& q, SimStatus status);

/// Whether sample metrics `m` meet requirement `q`: not when its failure breaks it
/// (breaks_by_failure), else by its metric (for a slip or a lost contact the value up to the
/// failure: a requirement already broken then is broken); a NaN metric fails.
bool meets(const Requirement& q, const SampleMetrics& m);

/// Outcome of the yield requirement.
enum class Verdict { kNone, kPass, kFail, kInconclusive };
const char* to_string(Verdict v);

/// The yield P(every requirement met) against its target: Clopper-Pearson interval [lo, hi] of
/// k / n at `level`; pass when lo >= target, fail when hi < target, else inconclusive.
struct YieldVerdict {
  long k = 0, n = 0;
  double estimate = 0.0, lo = 0.0, hi = 0.0, level = 0.0, target = 0.0;
  Verdict verdict = Verdict::kNone;
  /// For an inconclusive verdict: how many more samples would decide it if the observed yield
  /// k / n stayed as it is (-1: none would, k / n equals the target or is 0 < n too far;
  /// 0 when decided).
  long more_samples = 0;
};

/// Pass, fail or inconclusive for k of n samples meeting every requirement (n = 0:
/// inconclusive with more_samples -1).  target and level in (0, 1).
YieldVerdict decide_yield(long k, long n, double target, double level);

/// Per-sample pass/fail of every requirement of a campaign, and the yields.
struct RequirementResults {
  std::vector<Requirement> list;
  long samples = 0;               ///< N
  std::vector<std::int64_t> pass; ///< N x list.size(), row major: 1 met, 0 not met, -1 pending
  std::vector<std::int64_t> all;  ///< N: 1 every requirement met, 0 not, -1 pending
  std::vector<long> met;          ///< per requirement: done samples meeting it
  long done = 0;                  ///< samples not pending
  long design_failures = 0;       ///< done samples the design gave no controller (is_design_failure)
  long all_met = 0;               ///< done samples meeting every requirement
  bool has_target = false;        ///< the study gives a yield (and so a verdict)
  YieldVerdict verdict;           ///< when has_target
};

/// Evaluates the study's requirements on every done sample of a campaign (needs this version's
/// metric layout): a whole one (load_campaign) or a header (load_campaign_header), whose samples
/// are then read block by block.  Empty list when the study states none.
RequirementResults evaluate_requirements(const CampaignData& d);

/// One line for stdout: "verdict         pass: 998 of 1000 samples meet every requirement, yield
/// 0.998 in [0.9928, 0.9998] (95 %) >= 0.99", or the yields without a target.
std::string verdict_line(const RequirementResults& r);

/// The exit status of a verdict: 0 pass, 1 fail, 4 inconclusive (kExitInconclusive).
int verdict_exit_status(Verdict v);

} // namespace bipedmc
