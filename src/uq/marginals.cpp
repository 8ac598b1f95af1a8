#include "uq/marginals.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include <boost/math/distributions/normal.hpp>
#include <boost/math/distributions/triangular.hpp>

namespace bipedmc::uq {

namespace {

const boost::math::normal_distribution<double> kStd;

} // namespace

void Marginal::validate() const {
  if (!(std::isfinite(lo) && std::isfinite(hi) && lo <= hi))
    throw std::invalid_argument("marginal: need lo <= hi, finite");
  if (kind == MarginalKind::kTruncatedNormal && !(sd > 0.0 && std::isfinite(sd) && std::isfinite(mean)))
    throw std::invalid_argument("marginal: truncated normal needs a finite mean and sd > 0");
  if (kind == MarginalKind::kTriangular && !(mode >= lo && mode <= hi))
    throw std::invalid_argument("marginal: triangular mode outside [lo, hi]");
}

double Marginal::quantile(double u) const {
  if (lo == hi) return lo;
  u = std::clamp(u, 0.0, 1.0);
  if (u == 0.0) return lo;
  if (u == 1.0) return hi;
  switch (kind) {
  case MarginalKind::kUniform: return lo + (hi - lo) * u;
  case MarginalKind::kTriangular: {
    if (mode == lo && mode == hi) return lo;
    const boost::math::triangular_distribution<double> t(lo, mode, hi);
    return std::clamp(boost::math::quantile(t, u), lo, hi);
  }
  case MarginalKind::kTruncatedNormal: {
    const double a = (lo - mean) / sd, b = (hi - mean) / sd;
    double z;
    if (a > 0.0) { // both bounds in the upper tail: work with the survival function
      const double qa = boost::math::cdf(boost::math::complement(kStd, a)),
                   qb = boost::math::cdf(boost::math::complement(kStd, b));
      z = boost::math::quantile(boost::math::complement(kStd, qa - u * (qa - qb)));
    } else {
      const double pa = boost::math::cdf(kStd, a), pb = boost::math::cdf(kStd, b);
      z = boost::math::quantile(kStd, pa + u * (pb - pa));
    }
    return std::clamp(mean + sd * z, lo, hi);
  }
  }
  return lo;
}

double Marginal::cdf(double x) const {
  if (x < lo) return 0.0;
  if (x >= hi) return 1.0;
  switch (kind) {
  case MarginalKind::kUniform: return (x - lo) / (hi - lo);
  case MarginalKind::kTriangular:
    return boost::math::cdf(boost::math::triangular_distribution<double>(lo, mode, hi), x);
  case MarginalKind::kTruncatedNormal: {
    const double a = (lo - mean) / sd, b = (hi - mean) / sd, z = (x - mean) / sd;
    if (a > 0.0) {
      const double qa = boost::math::cdf(boost::math::complement(kStd, a)),
                   qb = boost::math::cdf(boost::math::complement(kStd, b)),
                   qz = boost::math::cdf(boost::math::complement(kStd, z));
      return (qa - qz) / (qa - qb);
    }
    const double pa = boost::math::cdf(kStd, a), pb = boost::math::cdf(kStd, b);
    return (boost::math::cdf(kStd, z) - pa) / (pb - pa);
  }
  }
  return 0.0;
}

double Marginal::expectation() const {
  if (lo == hi) return lo;
  switch (kind) {
  case MarginalKind::kUniform: return 0.5 * (lo + hi);
  case MarginalKind::kTriangular: return (lo + mode + hi) / 3.0;
  case MarginalKind::kTruncatedNormal: {
    // E = mean + sd (phi(a) - phi(b)) / (Phi(b) - Phi(a)).
    const double a = (lo - mean) / sd, b = (hi - mean) / sd;
    const double mass = a > 0.0 ? boost::math::cdf(boost::math::complement(kStd, a)) -
                                      boost::math::cdf(boost::math::complement(kStd, b))
                                : boost::math::cdf(kStd, b) - boost::math::cdf(kStd, a);
    return mean + sd * (boost::math::pdf(kStd, a) - boost::math::pdf(kStd, b)) / mass;
  }
  }
  return lo;
}

MarginalKind marginal_kind_from_string(const std::string& s) {
  if (s == "uniform") return MarginalKind::kUniform;
  if (s == "truncated_normal") return MarginalKind::kTruncatedNormal;
  if (s == "triangular") return MarginalKind::kTriangular;
  throw std::invalid_argument("unknown marginal \"" + s + "\" (uniform, truncated_normal, triangular)");
}

const char* to_string(MarginalKind k) {
  return choice_name(kMarginalKindChoices, k);
}

} // namespace bipedmc::uq
