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
inline const char* to_string(SamplingDesign d) {
  switch (d) {
  case SamplingDesign::kRandom: return "random";
  case SamplingDesign::kLatinHypercube: return "lhs";
  case SamplingDesign::kSobol: return "sobol";
  case SamplingDesign::kCorners: return "corners";
  }
  return "unknown";
}

/// Whether a relative error is drawn from [-E, +E] or, as the paper's phi_hat = (1 + E) phi, [0, E].
enum class BoundSide { kSymmetric, kOneSided };
inline const char* to_string(BoundSide s) {
  return s == BoundSide::kSymmetric ? "symmetric" : "one_sided";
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

} // namespace bipedmc
