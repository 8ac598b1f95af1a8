#include "tune/gain_sets.hpp"

#include <cmath>
#include <limits>
#include <stdexcept>

#include "uq/sampling.hpp"

namespace bipedmc {

const std::array<const char*, kNumGainFactors> kGainFactorNames = {"lambda_scale", "sigma_scale", "eta_scale",
                                                                   "epsilon_scale", "alpha_scale"};

const ScaleRange& factor_range(const TuneConfig& tune, GainFactor f) {
  switch (f) {
  case kLambdaScale: return tune.lambda_scale;
  case kSigmaScale: return tune.sigma_scale;
  case kEtaScale: return tune.eta_scale;
  case kEpsilonScale: return tune.epsilon_scale;
  case kAlphaScale: return tune.alpha_scale;
  default: break;
  }
  throw std::out_of_range("factor_range: unknown factor");
}

std::vector<int> varied_factors(const TuneConfig& tune) {
  std::vector<int> out;
  for (int f = 0; f < kNumGainFactors; ++f) {
    if (factor_range(tune, static_cast<GainFactor>(f)).varied()) out.push_back(f);
  }
  return out;
}

namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

/// Factor at unit coordinate u in [0, 1] of [lo, hi]: linear, or uniform in log(factor).
/// u = 0 and u = 1 give lo and hi exactly.
double map_unit(const ScaleRange& r, double u, bool log_spacing) {
  if (u <= 0.0) return r.lo;
  if (u >= 1.0) return r.hi;
  if (log_spacing) return std::exp(std::log(r.lo) + u * (std::log(r.hi) - std::log(r.lo)));
  return r.lo + u * (r.hi - r.lo);
}

/// Gain set with every fixed factor at its range (lo == hi) and the varied ones from `unit`.
GainSet make_set(const TuneConfig& tune, const std::vector<int>& varied, const double* unit) {
  GainSet g;
  g.unit.fill(kNaN);
  for (int f = 0; f < kNumGainFactors; ++f)
    g.scale[static_cast<size_t>(f)] = factor_range(tune, static_cast<GainFactor>(f)).lo;
  for (size_t d = 0; d < varied.size(); ++d) {
    const auto f = static_cast<size_t>(varied[d]);
    g.unit[f] = unit[d];
    g.scale[f] = map_unit(factor_range(tune, static_cast<GainFactor>(varied[d])), unit[d], tune.log_spacing);
  }
  return g;
}

} // namespace

std::vector<GainSet> design_gain_sets(const TuneConfig& tune, long gain_sets) {
  const std::vector<int> varied = varied_factors(tune);
  const int k = static_cast<int>(varied.size());
  if (k == 0) throw std::invalid_argument("tune: no gain factor is varied (every range has lo == hi)");
  std::vector<GainSet> sets;
  if (tune.include_base) {
    GainSet base;
    base.unit.fill(kNaN);
    base.base = true;
    sets.push_back(base);
  }
  std::vector<double> unit(static_cast<size_t>(k));
  if (tune.design == GainDesign::kGrid) {
    const long n = tune.grid_points;
    long total = 1;
    for (int d = 0; d < k; ++d)
      total *= n;
    for (long i = 0; i < total; ++i) {
      long rest = i;
      for (int d = k - 1; d >= 0; --d) { // last varied factor fastest
        const long level = rest % n;
        rest /= n;
        unit[static_cast<size_t>(d)] = static_cast<double>(level) / static_cast<double>(n - 1);
      }
      sets.push_back(make_set(tune, varied, unit.data()));
    }
  } else {
    const long n = gain_sets > 0 ? gain_sets : tune.gain_sets;
    // The campaign's Latin hypercube over k unit dimensions: an uncertainty box whose first k
    // coordinates are active (any positive bound) gives unit points in [0, 1)^k, one per
    // stratum in every dimension (src/campaign/README.md, "Designs").
    UncertaintyConfig box;
    box.bound = RelativeErrors{Vec5::Zero(), Vec5::Zero(), Vec5::Zero(), Vec5::Zero()};
    for (int d = 0; d < k; ++d)
      box.bound.m[d] = 0.5;
    const Sampler sampler(SamplingDesign::kLatinHypercube, box, n, tune.seed);
    for (long i = 0; i < n; ++i) {
      sampler.unit_point(i, unit.data());
      sets.push_back(make_set(tune, varied, unit.data()));
    }
  }
  return sets;
}

ControllerConfig apply_gain_set(const ControllerConfig& base, const GainSet& g) {
  ControllerConfig c = base;
  c.Lambda = base.Lambda * g.scale[kLambdaScale];
  c.sigma = base.sigma * g.scale[kSigmaScale];
  c.eta = base.eta * g.scale[kEtaScale];
  c.epsilon = base.epsilon * g.scale[kEpsilonScale];
  c.alpha = base.alpha * g.scale[kAlphaScale];
  return c;
}

} // namespace bipedmc
