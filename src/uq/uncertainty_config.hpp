// The uncertainty box a campaign samples and the sampling design over it
// (src/campaign/README.md, "Sampling").  Units are SI.
#pragma once

#include "base/types.hpp"
#include "model/biped_params.hpp"
#include "sim/perturbation_config.hpp"
#include "uq/implementation_uncertainty_config.hpp"
#include "uq/marginals.hpp"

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

/// Marginal distribution of one group (m, I, l or d) of relative errors inside its bounds
/// (src/uq/README.md, "Distributions"): the parameters are fractions of the link's bound E, so
/// a study states the shape once for every box size.
struct GroupDistribution {
  uq::MarginalKind kind = uq::MarginalKind::kUniform;
  Vec5 sd = Vec5::Constant(0.5); ///< truncated normal: sd of the normal (mean 0, the nominal) / E
  Vec5 mode = Vec5::Zero();      ///< triangular: mode / E, in [-1, 1] symmetric, [0, 1] one-sided
};

/// The uncertainty box a campaign samples: per link and group a relative bound E >= 0, and
/// the distribution inside it (uniform and independent unless the study says otherwise).
struct UncertaintyConfig {
  UncertaintyMode mode = UncertaintyMode::kModelError;
  BoundSide side = BoundSide::kSymmetric;
  RelativeErrors bound{Vec5::Constant(0.4), Vec5::Constant(0.4), Vec5::Constant(0.1), Vec5::Constant(0.1)};
  /// Optional symmetric bounds of the initial state error (DSP starts right after an
  /// impact); zero bounds are not sampled.  [m, m, rad] and [m/s, m/s, rad/s].
  Vec3 p_error_bound = Vec3::Zero();
  Vec3 p_dot_error_bound = Vec3::Zero();
  /// Marginals of the 20 parameter errors, per group m, I, l, d (the initial errors stay uniform).
  GroupDistribution dist_m, dist_I, dist_l, dist_d;
  /// Gaussian-copula (normal-scores) correlation of m_k and I_k, per link k, in (-1, 1).
  Vec5 correlation_m_I = Vec5::Zero();
  /// Implementation factors sampled beside the 26 coordinates ([implementation_uncertainty],
  /// described by its own section; none varied by default).
  ImplementationUncertainty factors;

  /// The distribution of group g = 0..3 (m, I, l, d).
  const GroupDistribution& group_distribution(int g) const {
    const GroupDistribution* d[4] = {&dist_m, &dist_I, &dist_l, &dist_d};
    return *d[g];
  }
  /// True when every group is uniform and no correlation is given: the independent box.
  bool uniform_independent() const {
    for (int g = 0; g < 4; ++g)
      if (group_distribution(g).kind != uq::MarginalKind::kUniform) return false;
    return correlation_m_I.isZero(0.0);
  }
};

/// Cross-key problems of the distribution (a triangular mode below 0 on the one-sided box, a
/// correlation matrix that is not positive definite), empty when there are none
/// (uq/parameter_distribution.cpp).
Problem distribution_problem(const UncertaintyConfig& u);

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
  struct GroupKeys {
    const char *distribution, *sd, *mode;
    GroupDistribution* g;
  };
  const GroupKeys groups[4] = {{"distribution_m", "sd_m", "mode_m", &u.dist_m},
                               {"distribution_I", "sd_I", "mode_I", &u.dist_I},
                               {"distribution_l", "sd_l", "mode_l", &u.dist_l},
                               {"distribution_d", "sd_d", "mode_d", &u.dist_d}};
  for (const GroupKeys& k : groups) {
    a.choice(
        k.distribution, k.g->kind, uq::kMarginalKindChoices,
        {"", "marginal of the group's errors inside their bounds (src/uq/README.md, \"Distributions\")"});
    a.field(k.sd, k.g->sd,
            {"1",
             "truncated_normal: sd of the normal centred on the nominal value, as a fraction of the bound E",
             range::left_open(0.0, 10.0)});
    a.field(k.mode, k.g->mode,
            {"1", "triangular: most likely error as a fraction of the bound E ([0, 1] when one_sided)",
             range::closed(-1.0, 1.0)});
  }
  a.field("correlation_m_I", u.correlation_m_I,
          {"1", "normal-scores (Gaussian copula) correlation of the mass and inertia errors of each link",
           Interval{-1.0, 1.0, true, true}});
  a.check("distribution parameters inside the bounds, correlation positive definite",
          [&u]() -> Problem { return distribution_problem(u); });
}

} // namespace bipedmc
