// The uncertainty box a campaign samples and the sampling design over it
// (src/campaign/README.md, "Sampling").  Units are SI.
#pragma once

#include "model/biped_params.hpp"
#include "model/types.hpp"
#include "sim/perturbation_config.hpp"

namespace bipedmc {

/// Sampling design of a campaign over the unit hypercube (src/campaign/README.md).
enum class SamplingDesign {
  kRandom,         ///< independent uniform points, one counter-based stream per sample
  kLatinHypercube, ///< one point per stratum and dimension
  kSobol,          ///< Sobol' sequence (Boost.Random) with a random digital shift from the seed
  kCorners,        ///< vertices of the box: all 2^k, or a balanced two-level orthogonal array
};
inline constexpr Choices<SamplingDesign, 4> kSamplingDesignChoices = {
    {{"random", SamplingDesign::kRandom},
     {"lhs", SamplingDesign::kLatinHypercube},
     {"sobol", SamplingDesign::kSobol},
     {"corners", SamplingDesign::kCorners}}};
inline const char* to_string(SamplingDesign d) {
  return choice_name(kSamplingDesignChoices, d);
}

/// Whether a relative error is drawn from [-E, +E] or, as the paper's phi_hat = (1 + E) phi, [0, E].
enum class BoundSide { kSymmetric, kOneSided };
inline constexpr Choices<BoundSide, 2> kBoundSideChoices = {
    {{"symmetric", BoundSide::kSymmetric}, {"one_sided", BoundSide::kOneSided}}};
inline const char* to_string(BoundSide s) {
  return choice_name(kBoundSideChoices, s);
}

/// The uncertainty box a campaign samples: per link and group a relative bound E >= 0.
struct UncertaintyConfig {
  UncertaintyMode mode = UncertaintyMode::kModelError;
  BoundSide side = BoundSide::kSymmetric;
  RelativeErrors bound{Vec5::Constant(0.4), Vec5::Constant(0.4), Vec5::Constant(0.1), Vec5::Constant(0.1)};
  /// Optional symmetric bounds of the initial state error (DSP starts right after an
  /// impact); zero bounds are not sampled.  [m, m, rad] and [m/s, m/s, rad/s].
  Vec3 p_error_bound = Vec3::Zero();
  Vec3 p_dot_error_bound = Vec3::Zero();
};

/// [uncertainty] of a study file.
template <class Archive> void describe(Archive& a, UncertaintyConfig& u) {
  a.choice("mode", u.mode, kUncertaintyModeChoices,
           {"", "which side of the loop the sampled error is applied to"});
  a.choice("side", u.side, kBoundSideChoices,
           {"", "errors drawn from [-E, +E] (symmetric) or [0, E] (one_sided)"});
  a.field("m", u.bound.m, {"1", "relative bounds E of the link masses", range::kUnitFraction});
  a.field("I", u.bound.I, {"1", "relative bounds E of the link inertias", range::kUnitFraction});
  a.field("l", u.bound.l, {"1", "relative bounds E of the link lengths", range::kUnitFraction});
  a.field("d", u.bound.d, {"1", "relative bounds E of the CoM offsets", range::kUnitFraction});
  a.field("p_error", u.p_error_bound,
          {"m, m, rad", "symmetric bounds of the initial error p(0) - p_d(0)", range::closed(0.0, 1.0)});
  a.field("p_dot_error", u.p_dot_error_bound,
          {"m/s, m/s, rad/s", "symmetric bounds of the initial error p_dot(0) - p_dot_d(0)",
           range::closed(0.0, 10.0)});
}

} // namespace bipedmc
