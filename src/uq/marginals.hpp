// Marginal distributions of a sampled coordinate inside its stated bounds [lo, hi], applied to a
// design's unit point through the inverse CDF, so Latin hypercube and Sobol' designs keep their
// stratification in the new distribution (u -> F^-1(u) is monotone: strata map to
// equal-probability intervals).
//
//   uniform           x = lo + (hi - lo) u: the campaign's default and the paper's reading of the
//                     box (nothing is known but the bound).
//   truncated normal  N(mean, sd) conditioned on [lo, hi]: x = mean + sd Phi^-1(Phi(a) + u (Phi(b)
//                     - Phi(a))), a, b the standardised bounds.  For an error known to be
//                     centred with a spread, the bound a hard physical limit (a mass within a
//                     tolerance class).  Tails: for bounds beyond ~8 sd on one side, the
//                     complement form keeps precision (both sides computed in the tail where
//                     the CDF is small).
//   triangular        mode c in [lo, hi]: x = lo + sqrt(u (hi - lo)(c - lo)) for u < F(c), else
//                     hi - sqrt((1 - u)(hi - lo)(hi - c)).  For an expert's "most likely value
//                     and range", no more.
// Distributions from Boost.Math (normal, triangular); the truncation is ours (two CDF values
// and one quantile).
#pragma once

#include <string>

#include "base/describe.hpp"

namespace bipedmc::uq {

enum class MarginalKind { kUniform, kTruncatedNormal, kTriangular };
inline constexpr Choices<MarginalKind, 3> kMarginalKindChoices = {
    {{"uniform", MarginalKind::kUniform},
     {"truncated_normal", MarginalKind::kTruncatedNormal},
     {"triangular", MarginalKind::kTriangular}}};

struct Marginal {
  MarginalKind kind = MarginalKind::kUniform;
  double lo = 0.0, hi = 1.0;   ///< the bounds, lo < hi (lo == hi: the constant lo)
  double mean = 0.5, sd = 1.0; ///< truncated normal: of the normal before truncation, sd > 0
  double mode = 0.5;           ///< triangular, in [lo, hi]

  /// F^-1(u) for u in [0, 1]; 0 and 1 give the bounds.
  double quantile(double u) const;
  /// F(x), 0 below lo and 1 above hi.
  double cdf(double x) const;
  /// Mean of the distribution inside the bounds (closed form).
  double expectation() const;
  /// Throws std::invalid_argument naming the problem unless the parameters are valid.
  void validate() const;
};

MarginalKind marginal_kind_from_string(const std::string& s); ///< "uniform", "truncated_normal", "triangular"
const char* to_string(MarginalKind k);

} // namespace bipedmc::uq
