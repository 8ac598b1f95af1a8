// The recommended gain set of a tune sweep: the least objective among the gain sets that meet
// the [tune] constraints (src/tune/README.md, "Recommendation").
#pragma once

#include <string>
#include <vector>

#include "config/campaign_study.hpp"
#include "tune/tune_config.hpp"
#include "tune/tune_objectives.hpp"

namespace bipedmc {

/// The constraints of a tune study, resolved (mu_max = campaign.mu_limit when [tune] has none).
struct TuneConstraints {
  double mu_max = 0.4;           ///< mu_worst <= mu_max [-]
  double tau_max = 0.0;          ///< tau_peak <= tau_max [N m] (+inf: none)
  long max_failures = 0;         ///< failures <= max_failures
  bool require_lyapunov = false; ///< lyapunov_violations == 0
  double nu_design_max = 1.0;    ///< nu_design_worst <= nu_design_max (1: feasibility only)
  /// The study's [requirements] (when it states any): every sample meets every entry.
  bool requirements = false;
};
TuneConstraints tune_constraints(const CampaignStudy& study, const TuneConfig& tune);

/// Which constraints a gain set meets, and by how much it misses the others.
struct ConstraintCheck {
  bool mu = true, tau = true, failures = true, lyapunov = true, nu_design = true, requirements = true;
  /// Sum of the relative excesses: (mu_worst/mu_max - 1)+ + (tau_peak/tau_max - 1)+ +
  /// (failures - max_failures)+ / M + (required: lyapunov_violations / M) +
  /// (nu_design_worst/nu_design_max - 1)+ when nu_design_max < 1 + requirement failures / M;
  /// 0 when all are met.
  double violation = 0.0;
  bool all() const { return mu && tau && failures && lyapunov && nu_design && requirements; }
};
/// `requirement_failures`: the gain set's samples that break a [requirements] entry
/// (requirement_failures()).
ConstraintCheck check_constraints(const TuneObjectives& o, const TuneConstraints& c, long samples,
                                  long requirement_failures = 0);

/// Samples of one gain set whose row breaks a [requirements] entry (requirements_met == 0).
long requirement_failures(const std::vector<TuneRow>& rows);

/// How badly a gain set fails the constraints on its own samples (issue #28): the samples that
/// break one — mu_required > mu_max, peak |tau| > tau_max, a Lyapunov violation when required,
/// nu_design > nu_design_max when it is < 1, and the failures beyond max_failures — and the
/// largest relative excess among them (+inf for a failure).  Ranks the gain sets when none meets
/// the constraints, where every objective may be +inf.
struct FailureSeverity {
  long samples = 0;   ///< samples breaking a constraint
  double worst = 0.0; ///< the largest relative excess (x / limit - 1; +inf: a failure)
};
FailureSeverity failure_severity(const std::vector<TuneRow>& rows, const TuneConstraints& c);

struct Recommendation {
  long index = -1;    ///< recommended gain set, -1 when none meets the constraints
  long closest = -1;  ///< without a feasible set: the least violation (then objective, then index)
  long feasible = 0;  ///< gain sets meeting the constraints
  std::string reason; ///< one line saying why
};

/// Least `objective` among the feasible gain sets (ties: lowest index).  Without one, the
/// closest: with `severity` (one per gain set), the fewest samples breaking a constraint, then
/// the smallest worst excess, then the least summed violation of the objectives, then `objective`,
/// then index — so that a set is never recommended as closest only for its index when all
/// objectives are +inf; without it, the least summed violation, then `objective`, then index.
/// `requirement_failures`, when given: per gain set (requirement_failures()).
Recommendation recommend(const std::vector<TuneObjectives>& objectives, const TuneConstraints& c,
                         TuneObjective objective, long samples,
                         const std::vector<FailureSeverity>* severity = nullptr,
                         const std::vector<long>* requirement_failures = nullptr);

/// "mu_worst <= 0.4, tau_peak <= 100 N m, failures <= 0, lyapunov_violations = 0".
std::string describe(const TuneConstraints& c);

} // namespace bipedmc
