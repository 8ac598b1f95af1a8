#include "uq/sampling.hpp"
#include "base/splitmix64.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>
#include <string>

#include <Eigen/Cholesky>
#include <boost/math/distributions/normal.hpp>
#include <boost/random/sobol.hpp>

namespace bipedmc {

const std::array<const char*, kNumSampled> kSampledNames = {
    "m1", "m2", "m3",    "m4",    "m5",        "I1",        "I2",        "I3",           "I4",
    "I5", "l1", "l2",    "l3",    "l4",        "l5",        "d1",        "d2",           "d3",
    "d4", "d5", "e_x_h", "e_y_h", "e_theta_3", "e_x_h_dot", "e_y_h_dot", "e_theta_3_dot"};

const char* coordinate_name(int c) {
  if (c >= 0 && c < kNumSampled) return kSampledNames[static_cast<std::size_t>(c)];
  if (c >= kNumSampled && c < kNumSampled + kNumFactors)
    return kFactorInfo[static_cast<std::size_t>(c - kNumSampled)].name;
  return "unknown";
}

struct Sampler::SobolTable {
  explicit SobolTable(std::size_t dimension) : engine(dimension) {}
  boost::random::sobol engine; ///< never advanced: copied and seeked per point
};

namespace {

// Storage layout: six blocks (m, I, l, d, p_error, p_dot_error) at these offsets.
constexpr int kOffsetM = 0, kOffsetI = 5, kOffsetL = 10, kOffsetD = 15;
constexpr int kOffsetP = 20, kOffsetPDot = 23;

// Domain tags: every use of the seed hashes with its own tag, so the streams are unrelated.
constexpr std::uint64_t kDomainRandom = 1, kDomainJitter = 2, kDomainPermutation = 3, kDomainShift = 4;
constexpr int kFeistelRounds = 8;

template <class Vec> void put(std::array<double, kNumSampled>& v, int offset, const Vec& x) {
  for (int k = 0; k < x.size(); ++k)
    v[static_cast<std::size_t>(offset + k)] = x[k];
}

template <class Vec> void get(const std::array<double, kNumSampled>& v, int offset, Vec& x) {
  for (int k = 0; k < x.size(); ++k)
    x[k] = v[static_cast<std::size_t>(offset + k)];
}

/// 64 random bits as a pure function of (seed, domain, a, b).
std::uint64_t hash_bits(std::uint64_t seed, std::uint64_t domain, std::uint64_t a, std::uint64_t b) {
  return splitmix64(splitmix64(splitmix64(seed ^ splitmix64(domain)) ^ a) ^ b);
}

/// The top 53 bits as a double in [0, 1) (base/splitmix64.hpp).
double to_unit(std::uint64_t x) {
  return unit_double(x);
}

std::uint64_t low_mask(int bits) {
  return bits >= 64 ? ~0ULL : (1ULL << bits) - 1ULL;
}

int popcount(std::uint64_t x) {
  int count = 0;
  for (; x != 0; x &= x - 1)
    ++count;
  return count;
}

/// Smallest b with 2^b >= n (n >= 1).
int ceil_log2(std::uint64_t n) {
  int b = 0;
  while ((1ULL << b) < n)
    ++b;
  return b;
}

/// Keyed bijection of [0, 2^bits): an unbalanced Feistel network whose halves swap widths
/// every round (each round is invertible whatever the widths).
std::uint64_t feistel(std::uint64_t x, int bits, const std::uint64_t* keys) {
  int low = bits / 2;
  for (int r = 0; r < kFeistelRounds; ++r) {
    const int high = bits - low;
    const std::uint64_t right = x & low_mask(low);
    const std::uint64_t left = x >> low;
    const std::uint64_t mixed = (left ^ splitmix64(keys[r] ^ right)) & low_mask(high);
    x = (right << high) | mixed;
    low = high;
  }
  return x;
}

/// Keyed permutation of [0, n) by cycle-walking the Feistel bijection of [0, 2^bits), 2^bits >= n:
/// the walk from i < n stays on i's cycle, which returns to i, so it meets [0, n) again.
std::uint64_t permute(std::uint64_t i, std::uint64_t n, int bits, const std::uint64_t* keys) {
  std::uint64_t x = i;
  do {
    x = feistel(x, bits, keys);
  } while (x >= n);
  return x;
}

/// (p + u) / n, nudged by ulps so that floor(value * n) == p holds in double arithmetic too.
double in_stratum(std::uint64_t p, double u, long n) {
  const double nd = static_cast<double>(n), pd = static_cast<double>(p);
  double v = (pd + u) / nd;
  while (std::floor(v * nd) > pd)
    v = std::nextafter(v, 0.0);
  while (std::floor(v * nd) < pd)
    v = std::nextafter(v, 1.0);
  return v;
}

/// k distinct nonzero masks in [1, 2^m): the m unit vectors first (columns = bits of the row),
/// then masks of odd popcount >= 3 in increasing order (no column is then the product of two
/// others while these last), then masks of even popcount >= 2 in increasing order.
std::vector<std::uint64_t> orthogonal_array_masks(int k, int m) {
  std::vector<std::uint64_t> masks;
  const auto size = static_cast<std::size_t>(k);
  for (int j = 0; j < m && masks.size() < size; ++j)
    masks.push_back(1ULL << j);
  const auto add_masks = [&](int parity) {
    for (std::uint64_t x = 1; x < (1ULL << m) && masks.size() < size; ++x) {
      const int c = popcount(x);
      if (c >= 2 && c % 2 == parity) masks.push_back(x);
    }
  };
  add_masks(1);
  add_masks(0);
  return masks;
}

} // namespace

std::array<double, kNumSampled> sampled_bounds(const UncertaintyConfig& u) {
  std::array<double, kNumSampled> v{};
  put(v, kOffsetM, u.bound.m);
  put(v, kOffsetI, u.bound.I);
  put(v, kOffsetL, u.bound.l);
  put(v, kOffsetD, u.bound.d);
  put(v, kOffsetP, u.p_error_bound);
  put(v, kOffsetPDot, u.p_dot_error_bound);
  return v;
}

uq::Marginal parameter_marginal(const UncertaintyConfig& u, int c) {
  if (c < 0 || c >= kNumSampledParams) throw std::out_of_range("parameter_marginal: coordinate out of range");
  const int g = c / 5, k = c % 5;
  const double e = sampled_bounds(u)[static_cast<std::size_t>(c)];
  const GroupDistribution& d = u.group_distribution(g);
  uq::Marginal m;
  m.kind = d.kind;
  m.lo = u.side == BoundSide::kOneSided ? 0.0 : -e;
  m.hi = e;
  m.mean = 0.0;       // the nominal value
  m.sd = d.sd[k] * e; // > 0 when e > 0 (sd_g > 0 by the reader's range)
  m.mode = d.mode[k] * e;
  if (e == 0.0) m.sd = 1.0; // an inactive coordinate: the constant 0, any valid sd
  return m;
}

namespace {

/// "0.5" when the 5 entries agree, else "[0.5, 0.4, ...]".
std::string vec5_text(const Vec5& v) {
  if ((v.array() == v[0]).all()) return format_number(v[0]);
  std::string s = "[";
  for (int k = 0; k < 5; ++k)
    s += (k ? ", " : "") + format_number(v[k]);
  return s + "]";
}

} // namespace

std::string distribution_summary(const UncertaintyConfig& u) {
  static const char* const kGroups[4] = {"m", "I", "l", "d"};
  std::string s;
  for (int g = 0; g < 4; ++g) {
    const GroupDistribution& d = u.group_distribution(g);
    if (d.kind == uq::MarginalKind::kUniform) continue;
    s += (s.empty() ? "" : ", ") + std::string(kGroups[g]) + " " + uq::to_string(d.kind) + " (" +
         (d.kind == uq::MarginalKind::kTruncatedNormal ? "sd " + vec5_text(d.sd)
                                                       : "mode " + vec5_text(d.mode)) +
         " E)";
  }
  int uniform_groups = 0;
  for (int g = 0; g < 4; ++g)
    uniform_groups += u.group_distribution(g).kind == uq::MarginalKind::kUniform ? 1 : 0;
  s = s.empty() ? "uniform" : uniform_groups > 0 ? s + ", others uniform" : s;
  if (!u.correlation_m_I.isZero(0.0))
    s += "; m-I correlation " + vec5_text(u.correlation_m_I);
  else
    s += ", independent";
  return s;
}

ParameterCorrelation parameter_correlation(const UncertaintyConfig& u) {
  ParameterCorrelation r = ParameterCorrelation::Identity();
  for (int k = 0; k < 5; ++k) {
    r(kOffsetM + k, kOffsetI + k) = u.correlation_m_I[k];
    r(kOffsetI + k, kOffsetM + k) = u.correlation_m_I[k];
  }
  return r;
}

Problem distribution_problem(const UncertaintyConfig& u) {
  static const char* const kModeKeys[4] = {"mode_m", "mode_I", "mode_l", "mode_d"};
  if (u.side == BoundSide::kOneSided)
    for (int g = 0; g < 4; ++g) {
      const GroupDistribution& d = u.group_distribution(g);
      if (d.kind != uq::MarginalKind::kTriangular) continue;
      for (int k = 0; k < 5; ++k)
        if (d.mode[k] < 0.0)
          return {kModeKeys[g],
                  element_label(k, 5) +
                      "must be in [0, 1] with side = \"one_sided\" (the errors lie in [0, E]), got " +
                      format_number(d.mode[k])};
    }
  const Eigen::LLT<Eigen::Matrix<double, kNumSampledParams, kNumSampledParams>> llt(parameter_correlation(u));
  if (llt.info() != Eigen::Success)
    return {"correlation_m_I", "the correlation matrix is not positive definite"};
  return {};
}

RelativeErrors relative_errors_of(const std::array<double, kNumSampled>& v) {
  RelativeErrors e;
  get(v, kOffsetM, e.m);
  get(v, kOffsetI, e.I);
  get(v, kOffsetL, e.l);
  get(v, kOffsetD, e.d);
  return e;
}

InitialStateConfig initial_error_of(const std::array<double, kNumSampled>& v) {
  InitialStateConfig e;
  get(v, kOffsetP, e.p_error);
  get(v, kOffsetPDot, e.p_dot_error);
  return e;
}

Sampler::Sampler(SamplingDesign design, const UncertaintyConfig& u, long n, std::uint64_t seed)
    : design_(design), side_(u.side), n_(n), seed_(seed), bounds_(sampled_bounds(u)) {
  if (n < 1) throw std::invalid_argument("sampling: N must be >= 1, got " + std::to_string(n));
  for (int c = 0; c < kNumSampled; ++c) {
    const double b = bounds_[static_cast<std::size_t>(c)];
    if (!(std::isfinite(b) && b >= 0.0))
      throw std::invalid_argument(std::string("sampling: bound of ") +
                                  kSampledNames[static_cast<std::size_t>(c)] + " must be finite and >= 0");
    if (b > 0.0) active_.push_back(c);
  }
  factor_config_ = u.factors;
  for (int f = 0; f < kNumFactors; ++f)
    if (u.factors.range[static_cast<std::size_t>(f)].varied()) factors_.push_back(f);
  // The distribution: marginals of the active parameters, the copula over active pairs only (an
  // inactive coordinate is the constant 0, and its correlation would shrink its partner's
  // normal score: L z with a zero z is not standard normal).
  const Problem problem = distribution_problem(u);
  if (!problem.message.empty())
    throw std::invalid_argument("sampling: " + problem.key + ": " + problem.message);
  ParameterCorrelation r = parameter_correlation(u);
  for (int c = 0; c < kNumSampledParams; ++c) {
    const auto sc = static_cast<std::size_t>(c);
    if (bounds_[sc] == 0.0) {
      for (int j = 0; j < kNumSampledParams; ++j)
        if (j != c) r(c, j) = r(j, c) = 0.0;
      continue;
    }
    marginal_[sc] = parameter_marginal(u, c);
    try {
      marginal_[sc].validate();
    } catch (const std::invalid_argument& e) {
      throw std::invalid_argument(std::string("sampling: ") + kSampledNames[sc] + ": " + e.what());
    }
    non_uniform_[sc] = marginal_[sc].kind != uq::MarginalKind::kUniform;
    non_uniform_count_ += non_uniform_[sc] ? 1 : 0;
  }
  correlated_ = !(r - ParameterCorrelation::Identity()).isZero(0.0);
  if (correlated_) {
    const Eigen::LLT<Eigen::Matrix<double, kNumSampledParams, kNumSampledParams>> llt(r);
    if (llt.info() != Eigen::Success)
      throw std::invalid_argument(
          "sampling: correlation_m_I: the correlation matrix is not positive definite");
    cholesky_ = llt.matrixL();
  }
  const int k = active_dimensions() + factor_dimensions(); // the design's dimensions
  const auto un = static_cast<std::uint64_t>(n);
  switch (design) {
  case SamplingDesign::kRandom: break;
  case SamplingDesign::kLatinHypercube:
    if (un > (1ULL << 40)) throw std::invalid_argument("sampling: Latin hypercube needs N <= 2^40");
    perm_bits_ = ceil_log2(un);
    for (std::size_t j = 0; j < static_cast<std::size_t>(k); ++j)
      for (int r = 0; r < kFeistelRounds; ++r)
        perm_keys_.push_back(
            hash_bits(seed, kDomainPermutation, dimension_key(j), static_cast<std::uint64_t>(r)));
    break;
  case SamplingDesign::kSobol:
    if (k > 0) sobol_ = std::make_shared<const SobolTable>(static_cast<std::size_t>(k));
    for (std::size_t j = 0; j < static_cast<std::size_t>(k); ++j)
      shift_.push_back(seed == 0 ? 0 : hash_bits(seed, kDomainShift, dimension_key(j), 0));
    break;
  case SamplingDesign::kCorners:
    if (k <= 30 && un >= (1ULL << k)) {
      oa_bits_ = k; // full factorial
    } else {
      oa_bits_ = ceil_log2(std::max<std::uint64_t>(un, static_cast<std::uint64_t>(k) + 1));
    }
    masks_ = orthogonal_array_masks(k, oa_bits_);
    break;
  default: throw std::invalid_argument("sampling: unknown design");
  }
}

namespace {

/// Writes value x of design dimension j (j < k: active coordinate j, else factor j - k) to
/// coords or factors, whichever is given.
inline void put_dimension(std::size_t j, std::size_t k, double x, double* coords, double* factors) {
  if (j < k) {
    if (coords != nullptr) coords[j] = x;
  } else if (factors != nullptr) {
    factors[j - k] = x;
  }
}

} // namespace

std::uint64_t Sampler::dimension_key(std::size_t j) const {
  // Active coordinate c keys as c; factor f as kNumSampled + f: unrelated streams per dimension,
  // and a coordinate's stream does not depend on which factors are varied.
  return j < active_.size() ? static_cast<std::uint64_t>(active_[j])
                            : static_cast<std::uint64_t>(kNumSampled + factors_[j - active_.size()]);
}

void Sampler::random_point(std::uint64_t i, double* coords, double* factors) const {
  const std::size_t k = active_.size(), d = k + factors_.size();
  for (std::size_t j = 0; j < d; ++j)
    put_dimension(j, k, to_unit(hash_bits(seed_, kDomainRandom, i, dimension_key(j))), coords, factors);
}

void Sampler::latin_hypercube_point(std::uint64_t i, double* coords, double* factors) const {
  const auto n = static_cast<std::uint64_t>(n_);
  const std::size_t k = active_.size(), d = k + factors_.size();
  for (std::size_t j = 0; j < d; ++j) {
    if ((j < k ? coords : factors) == nullptr) continue;
    const std::uint64_t stratum = permute(i, n, perm_bits_, &perm_keys_[j * kFeistelRounds]);
    const double u = to_unit(hash_bits(seed_, kDomainJitter, i, dimension_key(j)));
    put_dimension(j, k, in_stratum(stratum, u, n_), coords, factors);
  }
}

void Sampler::sobol_point(std::uint64_t i, double* coords, double* factors) const {
  if (!sobol_) return; // no dimension
  boost::random::sobol engine = sobol_->engine;
  engine.seed(i); // Boost 1.74: the next dimension() outputs are the library's i-th vector
  const std::size_t k = active_.size(), d = k + factors_.size();
  for (std::size_t j = 0; j < d; ++j) {
    const std::uint64_t x = engine(); // dimension j of the vector (drawn whether used or not)
    put_dimension(j, k, to_unit(x ^ shift_[j]), coords, factors);
  }
}

void Sampler::corner_point(std::uint64_t i, double* coords, double* factors) const {
  const std::uint64_t row = i & low_mask(oa_bits_);
  const std::size_t k = active_.size();
  for (std::size_t j = 0; j < masks_.size(); ++j)
    put_dimension(j, k, (popcount(row & masks_[j]) & 1) ? 1.0 : 0.0, coords, factors);
}

void Sampler::design_point(long i, double* coords, double* factors) const {
  if (i < 0) throw std::out_of_range("sampling: negative sample index " + std::to_string(i));
  const auto ui = static_cast<std::uint64_t>(i);
  switch (design_) {
  case SamplingDesign::kRandom: random_point(ui, coords, factors); break;
  case SamplingDesign::kLatinHypercube:
    if (i >= n_)
      throw std::out_of_range("sampling: Latin hypercube index " + std::to_string(i) +
                              " >= N = " + std::to_string(n_));
    latin_hypercube_point(ui, coords, factors);
    break;
  case SamplingDesign::kSobol: sobol_point(ui, coords, factors); break;
  case SamplingDesign::kCorners: corner_point(ui, coords, factors); break;
  }
}

void Sampler::factor_unit_point(long i, double* out) const {
  design_point(i, nullptr, out);
}

FactorValues Sampler::factor_values(long i) const {
  FactorValues v = no_factors();
  if (factors_.empty()) return v;
  std::array<double, kNumFactors> u{};
  design_point(i, nullptr, u.data());
  for (std::size_t j = 0; j < factors_.size(); ++j)
    v[static_cast<std::size_t>(factors_[j])] = factor_config_.value(factors_[j], u[j]);
  return v;
}

void Sampler::unit_point(long i, double* out) const {
  design_point(i, out, nullptr);
}

std::array<double, kNumSampled> Sampler::storage_unit(const double* u, bool copula) const {
  std::array<double, kNumSampled> unit{};
  for (std::size_t j = 0; j < active_.size(); ++j)
    unit[static_cast<std::size_t>(active_[j])] = u[j];
  if (copula && correlated_) {
    // z = Phi^-1(u) (u clamped to [2^-53, 1 - 2^-53]: z within +-8.2), w = L z, u' = Phi(w):
    // normal scores with correlation L L^T = R (src/uq/copula.hpp).
    const boost::math::normal_distribution<double> normal;
    Eigen::Matrix<double, kNumSampledParams, 1> z = Eigen::Matrix<double, kNumSampledParams, 1>::Zero();
    for (int c : active_)
      if (c < kNumSampledParams)
        z(c) = boost::math::quantile(
            normal, std::clamp(unit[static_cast<std::size_t>(c)], 0x1.0p-53, 1.0 - 0x1.0p-53));
    const Eigen::Matrix<double, kNumSampledParams, 1> w = cholesky_.triangularView<Eigen::Lower>() * z;
    for (int c : active_)
      if (c < kNumSampledParams) unit[static_cast<std::size_t>(c)] = boost::math::cdf(normal, w(c));
  }
  return unit;
}

std::array<double, kNumSampled> Sampler::values_of(const std::array<double, kNumSampled>& unit) const {
  std::array<double, kNumSampled> v{};
  for (int ci : active_) {
    const auto c = static_cast<std::size_t>(ci);
    if (ci < kNumSampledParams && non_uniform_[c]) {
      v[c] = marginal_[c].quantile(unit[c]);
      continue;
    }
    const bool one_sided = side_ == BoundSide::kOneSided && ci < kNumSampledParams;
    v[c] = one_sided ? bounds_[c] * unit[c] : bounds_[c] * (2.0 * unit[c] - 1.0);
  }
  return v;
}

std::array<double, kNumSampled> Sampler::map_unit(const double* u) const {
  return values_of(storage_unit(u, true));
}

std::array<double, kNumSampled> Sampler::map_normal(const double* z) const {
  const boost::math::normal_distribution<double> normal;
  std::array<double, kNumSampled> unit{};
  Eigen::Matrix<double, kNumSampledParams, 1> zp = Eigen::Matrix<double, kNumSampledParams, 1>::Zero();
  for (std::size_t j = 0; j < active_.size(); ++j) {
    const int c = active_[j];
    if (correlated_ && c < kNumSampledParams)
      zp(c) = z[j];
    else
      unit[static_cast<std::size_t>(c)] = boost::math::cdf(normal, z[j]);
  }
  if (correlated_) {
    const Eigen::Matrix<double, kNumSampledParams, 1> w = cholesky_.triangularView<Eigen::Lower>() * zp;
    for (int c : active_)
      if (c < kNumSampledParams) unit[static_cast<std::size_t>(c)] = boost::math::cdf(normal, w(c));
  }
  return values_of(unit);
}

std::array<double, kNumSampled> Sampler::sample(long i) const {
  std::array<double, kNumSampled> u{};
  unit_point(i, u.data());
  // Corners are the box's vertices, not draws of the distribution: no copula (which would
  // pull them inside), and every marginal maps 0 and 1 to its bounds.
  return values_of(storage_unit(u.data(), design_ != SamplingDesign::kCorners));
}

long required_samples(double epsilon, double delta) {
  if (!(epsilon > 0.0 && epsilon < 1.0) || !(delta > 0.0 && delta < 1.0))
    throw std::invalid_argument("required_samples: epsilon and delta must lie in (0, 1)");
  const double ratio = std::log(delta) / std::log1p(-epsilon); // ln(1/delta) / ln(1/(1 - epsilon)) > 0
  const double n = std::ceil(ratio * (1.0 - 1e-12));
  if (!(n < static_cast<double>(std::numeric_limits<long>::max())))
    throw std::overflow_error("required_samples: N does not fit a long");
  return std::max(1L, static_cast<long>(n));
}

} // namespace bipedmc
