// The design variables of robust synthesis (src/synthesis/README.md): one log-scale factor per
// varied gain coordinate, y = ln(g / g_0), bounded by [synthesis]'s factor ranges.
#pragma once

#include <string>
#include <vector>

#include "config/campaign_study.hpp"
#include "control/controller_config.hpp"
#include "synthesis/synthesis_config.hpp"

namespace bipedmc::synthesis {

/// The gain vector a variable belongs to.
enum class GainVector { kLambda, kSigma, kEta, kEpsilon, kAlpha, kAlphaSafety, kKMin, kVelocityFilter };

/// One varied gain coordinate: g = base exp(y), y in [log_lo, log_hi].
struct GainVariable {
  GainVector vector = GainVector::kLambda;
  int index = 0;     ///< coordinate (x_h, y_h, theta_3) or actuator; 0 for a scalar
  std::string name;  ///< "Lambda_x_h", "eta_rear_knee", "alpha_safety", ...
  double base = 0.0; ///< the study's value [its unit]
  double log_lo = 0.0, log_hi = 0.0;
};

/// The varied coordinates of `c` (lo < hi), in the order Lambda, sigma, eta, epsilon, alpha,
/// alpha_safety, k_min, each vector in coordinate or actuator order, then the velocity filter
/// (base = its lower end [s], y in [0, ln(hi / lo)]).  A coordinate whose base value is 0
/// (sigma_i = 0, eta_k = 0) is left out: a factor cannot move it.
std::vector<GainVariable> gain_variables(const ControllerConfig& base, const SynthesisConfig& c);

/// The study with the variables y: its controller (apply_gains) and, when the filter is a
/// variable, implementation.velocity_filter.
CampaignStudy apply_variables(const CampaignStudy& study, const std::vector<GainVariable>& vars,
                              const std::vector<double>& y);

/// The controller of the variables y (base exp(y) for each, the rest the base's).
ControllerConfig apply_gains(const ControllerConfig& base, const std::vector<GainVariable>& vars,
                             const std::vector<double>& y);

/// The objective "change": sum of y_i^2 (0 at the study's gains).
double gain_change(const std::vector<double>& y);

/// Refusals of [synthesis] against the study (RefusalError naming the key, exit 2): nothing
/// varied; epsilon or alpha_safety varied without alpha_from_epsilon; alpha varied with it;
/// a range that would leave alpha_safety <= 1 or k_min outside (0, 2); a velocity filter varied
/// from 0 or without the differenced velocity.
void validate_gain_variables(const CampaignStudy& study, const SynthesisConfig& c, const std::string& file);

} // namespace bipedmc::synthesis
