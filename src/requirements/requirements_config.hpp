// [requirements] of a study: what every sample must meet, and the yield the campaign must
// show (src/requirements/README.md).  Every key is optional and absent by default: a study
// without the section has no requirement, no verdict, and outputs exactly as before.
#pragma once

#include <limits>

#include "base/describe.hpp"
#include "base/types.hpp"

namespace bipedmc {

/// The requirements of a study.  A zero (or -inf) value means "not required".
struct RequirementsConfig {
  /// Absolute bounds of max|e_i| over the DSP [m, m, rad]; 0: no bound on that coordinate.
  Vec3 max_abs_e = Vec3::Zero();
  /// Bounds of max|e_i| as a fraction of the boundary-layer bound 2 eps_i / (e Lambda_i); 0: none.
  /// With both given for a coordinate the smaller bound applies.
  Vec3 max_abs_e_fraction = Vec3::Zero();
  double mu_available = 0.0; ///< friction available: mu_required <= mu_available; 0: none
  /// Both feet keep at least this normal force over the DSP [N]; -inf: none.
  double min_normal_force = -std::numeric_limits<double>::infinity();
  /// Peak |tau_j| limits per actuator (kActuatorNames order; the rear ankle is passive, its
  /// torque is 0) [N m]; 0: no limit on that actuator.
  Vec6 peak_tau = Vec6::Zero();
  bool nu_below_one = false; ///< realized nu_i < 1 of (20) for every i
  bool alpha_margin = false; ///< alpha margin alpha_i / alpha_required_i >= 1 of (21) for every i
  bool contact_kept = false; ///< status ok: no foot lost contact during the DSP
  double yield = 0.0;        ///< required P(every requirement met); 0: no verdict
  double confidence = 0.0;   ///< level of the Clopper-Pearson interval the verdict uses
};

/// [requirements] of a study file.
template <class Archive> void describe(Archive& a, RequirementsConfig& r) {
  constexpr double kNone = -std::numeric_limits<double>::infinity();
  a.field("max_abs_e", r.max_abs_e,
          {"m, m, rad", "bound of max|e_i| over the DSP per coordinate (0: none)", range::kNonNegative, 0.0});
  a.field(
      "max_abs_e_fraction", r.max_abs_e_fraction,
      {"1", "bound of max|e_i| as a fraction of 2 eps_i / (e Lambda_i) (0: none)", range::kNonNegative, 0.0});
  a.field("mu_available", r.mu_available,
          {"1", "friction coefficient available: mu_required <= mu_available", range::kPositive, 0.0});
  a.field("min_normal_force", r.min_normal_force,
          {"N", "least normal force each foot must keep over the DSP", range::kFinite, kNone});
  a.field("peak_tau", r.peak_tau,
          {"N m", "peak |tau_j| limit per actuator, rear ankle (passive) first (0: none)",
           range::kNonNegative, 0.0});
  a.field("nu_below_one", r.nu_below_one, {"", "require realized nu_i < 1 of (20) for every i", {}, 0.0});
  a.field("alpha_margin", r.alpha_margin,
          {"", "require alpha_i / alpha_required_i >= 1 of (21) for every i", {}, 0.0});
  a.field("contact_kept", r.contact_kept, {"", "require that no foot loses contact during the DSP", {}, 0.0});
  a.both_or_neither("yield", r.yield, "confidence", r.confidence,
                    {"1",
                     "required P(every requirement met) and the level of its Clopper-Pearson interval "
                     "(the verdict)",
                     range::kOpenUnit, 0.0});
  a.check("yield needs a requirement", [&r]() -> Problem {
    const bool any = (r.max_abs_e.array() > 0.0).any() || (r.max_abs_e_fraction.array() > 0.0).any() ||
                     r.mu_available > 0.0 || r.min_normal_force > -std::numeric_limits<double>::infinity() ||
                     (r.peak_tau.array() > 0.0).any() || r.nu_below_one || r.alpha_margin || r.contact_kept;
    if (r.yield > 0.0 && !any)
      return {"yield", "needs at least one requirement of [requirements] to apply to"};
    return {};
  });
}

} // namespace bipedmc
