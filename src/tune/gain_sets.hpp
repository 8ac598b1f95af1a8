// The gain sets of a tune study: scale factors on the study's [controller] vectors, laid out
// as a grid or a Latin hypercube over the [tune] box (src/tune/README.md, "Gain sets").
#pragma once

#include <array>
#include <string>
#include <vector>

#include "control/controller_config.hpp"
#include "tune/tune_config.hpp"

namespace bipedmc {

/// The five scale factors of a gain set, in storage order.
enum GainFactor : int { kLambdaScale, kSigmaScale, kEtaScale, kEpsilonScale, kAlphaScale, kNumGainFactors };

/// "lambda_scale", "sigma_scale", "eta_scale", "epsilon_scale", "alpha_scale" (the [tune] keys).
extern const std::array<const char*, kNumGainFactors> kGainFactorNames;

/// The range of factor f in a tune config.
const ScaleRange& factor_range(const TuneConfig& tune, GainFactor f);

/// Storage indices of the varied factors (lo < hi), increasing.
std::vector<int> varied_factors(const TuneConfig& tune);

/// One gain set: a scale factor per GainFactor, and where it came from.
struct GainSet {
  std::array<double, kNumGainFactors> scale{1.0, 1.0, 1.0, 1.0, 1.0}; ///< [-]
  /// Unit coordinate in [0, 1] of every varied factor (NaN for fixed factors and the base set):
  /// grid level / (levels - 1), or the Latin hypercube point.
  std::array<double, kNumGainFactors> unit{};
  bool base = false; ///< the study's own gains (every factor exactly 1)
};

/// The gain sets of the study's [tune] design: with include_base, set 0 is the base (every
/// factor 1); then the design points.  Grid: grid_points^k points, the last varied factor
/// changing fastest, levels lo + (hi - lo) i / (n - 1) (log spacing: lo (hi/lo)^(i/(n-1))),
/// lo and hi exact.  Latin hypercube: gain_sets points from the campaign's Sampler over k unit
/// dimensions (seed tune.seed): exactly one point per stratum [s/G, (s+1)/G) of each factor's
/// unit coordinate, mapped linearly (or in log) onto [lo, hi].  `gain_sets` > 0 replaces
/// tune.gain_sets (Latin hypercube only).  Throws std::invalid_argument when nothing is varied.
std::vector<GainSet> design_gain_sets(const TuneConfig& tune, long gain_sets = 0);

/// The base controller with gain set g's factors applied: Lambda, sigma, eta, epsilon, alpha
/// each multiplied by its factor (alpha is then overwritten by (21) per sample when
/// alpha_from_epsilon is set).
ControllerConfig apply_gain_set(const ControllerConfig& base, const GainSet& g);

} // namespace bipedmc
