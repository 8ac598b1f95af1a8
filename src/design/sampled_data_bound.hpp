// The boundary layer's fast modes under sampled-data control (issue #14): the control rate a
// designed gain set needs when the controller runs at f_c with zero-order hold and a delay of d
// periods.  The derivation is in src/design/README.md, "Sampled-data control".
#pragma once

#include "design/gain_design.hpp"
#include "sim/implementation_config.hpp"

namespace bipedmc {

/// Largest h lambda for which s_{j+1} = s_j - h lambda s_{j-D} is stable, D = ceil(delay):
/// 2 sin(pi / (2 (2D + 1))) (2 without delay, 1 with one period, 0.618 with two) [-].
double zoh_stability_limit(double delay_periods);

/// The fast mode of each sliding variable inside its boundary layer and the rate it needs.
struct SampledDataBound {
  /// lambda_i = K_ii,max alpha_i ((|C_hat| eta)_i + sigma_i): the slope of the switching term
  /// K diag((|C_hat| eta) + sigma) tanh(alpha s) at s = 0, with the box's largest K_ii [1/s].
  Vec3 lambda = Vec3::Zero();
  double limit = 2.0;            ///< zoh_stability_limit(delay) [-]
  Vec3 min_rate = Vec3::Zero();  ///< lambda_i / limit: f_c below it makes coordinate i unstable [Hz]
  double min_control_rate = 0.0; ///< max_i min_rate_i [Hz]
  /// At the study's rate f_c: the boundary layer epsilon_i that brings lambda_i to limit f_c
  /// (alpha of (21) scales as 1 / epsilon); the study's epsilon_i where it already holds.
  Vec3 epsilon_needed = Vec3::Zero();
  bool sampled = false; ///< the study runs a sampled controller (implementation.control_rate > 0)
  bool holds = true;    ///< !sampled, or control_rate >= min_control_rate
};

/// The bound of a design `r` (its alpha, sigma, worst (|C_hat| eta) and worst |K_ii|) at the
/// study's implementation.  An estimate from the linearised sliding dynamics: it neglects Lambda
/// and the coupling between the rows (results/implementation: 2.4 kHz estimated against the
/// 2.05 kHz the paper's case needs in simulation).
SampledDataBound sampled_data_bound(const GainDesignResult& r, const ControllerConfig& controller,
                                    const ImplementationConfig& implementation);

} // namespace bipedmc
