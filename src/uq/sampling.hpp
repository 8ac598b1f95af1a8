// Sampling of a campaign's uncertainty box (src/campaign/README.md, "Sampling").
//
// A sample's perturbation is a pure function of (design, active coordinates and their
// bounds, the distribution inside them (src/uq/README.md), N, seed, sample index i):
// bit-identical for any thread count, shard split or resume, and across runs (and, for the
// default uniform distribution, platforms).  No generator state is shared or advanced:
// every value is computed from 64 hashed bits converted as (x >> 11) * 2^-53.
#pragma once

#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "model/biped_params.hpp"
#include <Eigen/Core>

#include "sim/initial_state_config.hpp"
#include "uq/marginals.hpp"
#include "uq/uncertainty_config.hpp"

namespace bipedmc {

/// Number of sampled coordinates: 20 relative parameter errors and 6 initial state errors.
inline constexpr int kNumSampled = 26;
/// The first kNumSampledParams coordinates are relative parameter errors, the rest initial errors.
inline constexpr int kNumSampledParams = 20;

/// Names of the 26 sampled coordinates in storage order: m1..m5, I1..I5, l1..l5, d1..d5
/// (relative errors of link 1..5 in chain order), then e_x_h, e_y_h, e_theta_3, e_x_h_dot,
/// e_y_h_dot, e_theta_3_dot (initial state error p(0) - p_d(0), p_dot(0) - p_dot_d(0)).
extern const std::array<const char*, kNumSampled> kSampledNames;

/// Name of coordinate c of the extended index space the report ranks: c < kNumSampled a
/// sampled coordinate (kSampledNames), kNumSampled + f implementation factor f (kFactorInfo).
const char* coordinate_name(int c);

/// Bound of each of the 26 coordinates from an UncertaintyConfig: the relative bound E for
/// the 20 parameters, the absolute bound for the 6 initial errors.  A coordinate is ACTIVE
/// when its bound is > 0.
std::array<double, kNumSampled> sampled_bounds(const UncertaintyConfig& u);

/// Marginal of parameter coordinate c in [0, 20) (src/uq/README.md, "Distributions"): support
/// [-E, E] (symmetric) or [0, E] (one-sided), truncated normal N(0, (sd E)^2) or triangular
/// with mode (mode E), sd and mode from the coordinate's group and link.
uq::Marginal parameter_marginal(const UncertaintyConfig& u, int c);

/// One line naming the distribution inside the box: "uniform, independent" for the default,
/// else the non-uniform groups with their parameters and the correlation, e.g.
/// "m truncated_normal (sd 0.5 E), I truncated_normal (sd 0.5 E), others uniform; m-I correlation 0.8".
std::string distribution_summary(const UncertaintyConfig& u);

/// Normal-scores correlation matrix R of the 20 parameter coordinates: unit diagonal,
/// R(m_k, I_k) = correlation_m_I[k], zero elsewhere.
using ParameterCorrelation = Eigen::Matrix<double, kNumSampledParams, kNumSampledParams, Eigen::DontAlign>;
ParameterCorrelation parameter_correlation(const UncertaintyConfig& u);

/// Immutable, thread-safe sampler over the active coordinates (in storage order).
/// Throws std::invalid_argument for N < 1, a negative or non-finite bound, or a Latin
/// hypercube with N > 2^40.
class Sampler {
public:
  Sampler(SamplingDesign design, const UncertaintyConfig& u, long n, std::uint64_t seed);

  SamplingDesign design() const { return design_; }
  long samples() const { return n_; }
  std::uint64_t seed() const { return seed_; }
  /// k: number of coordinates with a bound > 0.
  int active_dimensions() const { return static_cast<int>(active_.size()); }
  /// Storage indices (into kSampledNames) of the active coordinates, increasing.
  const std::vector<int>& active_coordinates() const { return active_; }
  /// The 26 bounds the sampler maps into (sampled_bounds of its config).
  const std::array<double, kNumSampled>& bounds() const { return bounds_; }
  /// Varied implementation factors (u.factors, implementation_uncertainty_config.hpp), in
  /// factor order: further dimensions of the same design after the k active coordinates
  /// (keyed as coordinates kNumSampled + f, so adding factors changes no coordinate's values
  /// for the random, lhs and sobol designs; corners: extra columns of the two-level array).
  const std::vector<int>& varied_factors() const { return factors_; }
  int factor_dimensions() const { return static_cast<int>(factors_.size()); }
  /// Unit point of the factor dimensions of sample i, out[0..factor_dimensions()).
  void factor_unit_point(long i, double* out) const;
  /// Factor values of sample i (NaN for the factors not varied): the unit point mapped into
  /// each range, linearly or log-uniformly; corners give exactly lo or hi.
  FactorValues factor_values(long i) const;

  /// Unit point of sample i in [0,1)^k, k = active_dimensions(), written to out[0..k).
  /// Corners give exactly 0 or 1.  Pure function of (design, active set, N, seed, i).
  /// Requires i >= 0, and i < N for the Latin hypercube (std::out_of_range otherwise);
  /// the other designs are defined for every i >= 0 (corners wrap, see README).
  void unit_point(long i, double* out) const;

  /// The 26 sampled values of sample i, inactive coordinates exactly 0: map_unit of
  /// unit_point(i).  Corners skip the copula and map to the box's vertices whatever the
  /// marginals (every marginal's quantile of 0 and 1 is its bound).
  std::array<double, kNumSampled> sample(long i) const;

  /// The 26 values of a unit point u[0..k) over the active coordinates: the Gaussian copula of
  /// correlation_m_I when one is given (u -> Phi^-1 -> L z -> Phi, src/uq/copula.hpp), then each
  /// coordinate's marginal quantile.  A uniform coordinate maps as E (2u - 1) in [-E, E]
  /// (symmetric) or E u in [0, E] (one-sided, the 20 parameters only; initial errors are
  /// always symmetric and uniform): with the default distribution the values are those of the
  /// independent uniform box, bit for bit.
  std::array<double, kNumSampled> map_unit(const double* u) const;
  /// The same from standard normal scores z[0..k) (subset simulation): u = Phi(L z) for the
  /// correlated parameters, Phi(z) for the others, then the marginals.
  std::array<double, kNumSampled> map_normal(const double* z) const;
  /// True when the study gives a nonzero correlation between two active coordinates.
  bool correlated() const { return correlated_; }
  /// True when every active coordinate is uniform and none is correlated (the paper's box).
  bool uniform_independent() const { return !correlated_ && non_uniform_count_ == 0; }

private:
  struct SobolTable; // the Boost.Random engine, kept out of this header

  // Each writes the unit values of point i's active coordinates to coords[0..k) and of its
  // factor dimensions to factors[0..F), skipping a null one.
  void random_point(std::uint64_t i, double* coords, double* factors) const;
  void latin_hypercube_point(std::uint64_t i, double* coords, double* factors) const;
  void sobol_point(std::uint64_t i, double* coords, double* factors) const;
  void corner_point(std::uint64_t i, double* coords, double* factors) const;
  void design_point(long i, double* coords, double* factors) const;
  /// Hash key of design dimension j: active coordinate c as c, factor f as kNumSampled + f.
  std::uint64_t dimension_key(std::size_t j) const;
  /// Values from unit values per storage coordinate (after the copula).
  std::array<double, kNumSampled> values_of(const std::array<double, kNumSampled>& unit) const;
  /// Unit values per storage coordinate of the active unit point u, through the copula if asked.
  std::array<double, kNumSampled> storage_unit(const double* u, bool copula) const;

  SamplingDesign design_;
  BoundSide side_;
  long n_;
  std::uint64_t seed_;
  std::array<double, kNumSampled> bounds_{};
  std::vector<int> active_;
  ImplementationUncertainty factor_config_;
  std::vector<int> factors_; ///< varied factors, increasing

  // Distribution: marginals of the 20 parameters (used where non_uniform_), the lower
  // Cholesky factor of the parameter correlation (active coordinates only) when correlated_.
  std::array<uq::Marginal, kNumSampledParams> marginal_{};
  std::array<bool, kNumSampledParams> non_uniform_{};
  int non_uniform_count_ = 0;
  bool correlated_ = false;
  ParameterCorrelation cholesky_ = ParameterCorrelation::Identity();

  // Latin hypercube: width of the Feistel domain 2^bits >= N and round keys per dimension.
  int perm_bits_ = 0;
  std::vector<std::uint64_t> perm_keys_;

  // Sobol: prototype engine (copied and seeked per point) and digital shift per dimension.
  std::shared_ptr<const SobolTable> sobol_;
  std::vector<std::uint64_t> shift_;

  // Corners: two-level array on 2^oa_bits_ rows, column j = parity(row & masks_[j]); the
  // full factorial is the special case oa_bits_ = k with unit masks.
  int oa_bits_ = 0;
  std::vector<std::uint64_t> masks_;
};

/// Splits the 26 values into the model's types.
RelativeErrors relative_errors_of(const std::array<double, kNumSampled>& v);
InitialStateConfig initial_error_of(const std::array<double, kNumSampled>& v);

/// Classical sample bound for a probabilistic worst case (Tempo, Calafiore, Dabbene): the
/// smallest N with N >= ln(1/delta) / ln(1/(1 - epsilon)).  A ratio within a relative 1e-12
/// of an integer counts as that integer (e.g. (0.5, 0.25) -> 2, not 3).  Throws
/// std::invalid_argument unless both lie in (0, 1), std::overflow_error when N exceeds long.
long required_samples(double epsilon, double delta);

} // namespace bipedmc
