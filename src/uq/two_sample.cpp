#include "uq/two_sample.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

#include <boost/math/distributions/binomial.hpp>
#include <boost/math/distributions/normal.hpp>

#include "base/splitmix64.hpp"
#include "uq/statistics.hpp"

namespace bipedmc {

namespace {
constexpr double kKsExactLimit = 1e6; ///< n m up to which ks_two_sample uses the exact p-value
} // namespace

double kolmogorov_q(double lambda) {
  if (lambda < 0.18) return 1.0;
  double sum = 0.0, sign = 1.0;
  for (int k = 1; k <= 200; ++k) {
    const double term = std::exp(-2.0 * k * k * lambda * lambda);
    sum += sign * term;
    if (term < 1e-17 * sum) break;
    sign = -sign;
  }
  return std::clamp(2.0 * sum, 0.0, 1.0);
}

double ks_exact_p(long n, long m, double d) {
  if (n < 1 || m < 1) throw std::invalid_argument("ks_exact_p: empty sample");
  if (d <= 0.0) return 1.0;
  // Every arrangement of the pooled sample is a monotone lattice path from (0, 0) to (n, m),
  // all C(n + m, n) equally likely; from (i, j) the next value is an x with probability
  // (n - i) / (n - i + m - j).  p is the mass of the paths that reach |i m - j n| >= d n m,
  // absorbed at their first such point (so p keeps its relative precision when tiny).
  const double bound = d * static_cast<double>(n) * static_cast<double>(m) * (1.0 - 1e-12);
  const auto outside = [&](long i, long j) { return std::abs(static_cast<double>(i * m - j * n)) >= bound; };
  std::vector<double> row(static_cast<size_t>(m + 1), 0.0), next(row.size());
  row[0] = 1.0;
  double p = 0.0;
  for (long i = 0; i <= n; ++i) {
    std::fill(next.begin(), next.end(), 0.0);
    for (long j = 0; j <= m; ++j) {
      const double w = row[static_cast<size_t>(j)];
      if (w == 0.0) continue;
      if (outside(i, j)) {
        p += w;
        continue;
      }
      const double left = static_cast<double>(n - i + m - j);
      if (left == 0.0) continue;
      if (i < n) next[static_cast<size_t>(j)] += w * static_cast<double>(n - i) / left;
      if (j < m) row[static_cast<size_t>(j + 1)] += w * static_cast<double>(m - j) / left;
    }
    row.swap(next);
  }
  return std::min(p, 1.0);
}

KsResult ks_two_sample(std::vector<double> x, std::vector<double> y) {
  const auto drop_nan = [](std::vector<double>& v) {
    v.erase(std::remove_if(v.begin(), v.end(), [](double a) { return std::isnan(a); }), v.end());
    std::sort(v.begin(), v.end());
  };
  drop_nan(x);
  drop_nan(y);
  if (x.empty() || y.empty()) throw std::invalid_argument("ks_two_sample: empty sample");
  const double n = static_cast<double>(x.size()), m = static_cast<double>(y.size());
  size_t i = 0, j = 0;
  double d = 0.0;
  while (i < x.size() && j < y.size()) {
    const double t = std::min(x[i], y[j]);
    while (i < x.size() && x[i] == t)
      ++i;
    while (j < y.size() && y[j] == t)
      ++j;
    d = std::max(d, std::abs(static_cast<double>(i) / n - static_cast<double>(j) / m));
  }
  if (n * m <= kKsExactLimit)
    return {d, ks_exact_p(static_cast<long>(x.size()), static_cast<long>(y.size()), d)};
  const double ne = std::sqrt(n * m / (n + m));
  return {d, kolmogorov_q((ne + 0.12 + 0.11 / ne) * d)};
}

double fisher_exact(long k1, long n1, long k2, long n2) {
  if (k1 < 0 || k2 < 0 || k1 > n1 || k2 > n2) throw std::invalid_argument("fisher_exact: need 0 <= k <= n");
  const long n = n1 + n2, k = k1 + k2;
  if (n1 == 0 || n2 == 0 || k == 0 || k == n) return 1.0;
  const auto lchoose = [](long a, long b) {
    return std::lgamma(a + 1.0) - std::lgamma(b + 1.0) - std::lgamma(a - b + 1.0);
  };
  // P(X = x), X ~ Hypergeometric(n, k, n1): x of the k samples with the property in group 1.
  const auto logp = [&](long x) { return lchoose(k, x) + lchoose(n - k, n1 - x) - lchoose(n, n1); };
  const double observed = logp(k1);
  double p = 0.0;
  for (long x = std::max(0L, n1 - (n - k)); x <= std::min(k, n1); ++x) {
    const double lp = logp(x);
    if (lp <= observed + 1e-7) p += std::exp(lp);
  }
  return std::min(p, 1.0);
}

namespace {

/// The point shifts of the sorted samples x, y and, from the resampled shifts, the percentile
/// interval at `level` and the bootstrap standard deviation (0 when not finite).
std::vector<QuantileShift> summarize_shifts(const std::vector<double>& x, const std::vector<double>& y,
                                            const std::vector<double>& ps, double level,
                                            std::vector<std::vector<double>>& shifts) {
  std::vector<QuantileShift> out;
  for (size_t q = 0; q < ps.size(); ++q) {
    std::vector<double>& s = shifts[q];
    double mean = 0.0, var = 0.0;
    for (double v : s)
      mean += v;
    mean /= static_cast<double>(s.size());
    for (double v : s)
      var += (v - mean) * (v - mean);
    const double se =
        s.size() > 1 && std::isfinite(var) ? std::sqrt(var / static_cast<double>(s.size() - 1)) : 0.0;
    std::sort(s.begin(), s.end());
    out.push_back({ps[q], difference(stats::quantile(y, ps[q]), stats::quantile(x, ps[q])),
                   stats::quantile(s, (1.0 - level) / 2.0), stats::quantile(s, (1.0 + level) / 2.0), se});
  }
  return out;
}

} // namespace

std::vector<QuantileShift> bootstrap_quantile_shift(const std::vector<double>& baseline,
                                                    const std::vector<double>& candidate,
                                                    const std::vector<double>& ps, double level,
                                                    int resamples, std::uint64_t seed) {
  if (baseline.empty() || candidate.empty())
    throw std::invalid_argument("bootstrap_quantile_shift: empty sample");
  if (resamples < 1) throw std::invalid_argument("bootstrap_quantile_shift: resamples < 1");
  if (!(level > 0.0 && level < 1.0)) throw std::invalid_argument("bootstrap_quantile_shift: level");
  const auto sorted = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v;
  };
  const std::vector<double> x = sorted(baseline), y = sorted(candidate);
  SplitMix64 rng(seed);
  const auto resample = [&rng](const std::vector<double>& v) {
    std::vector<double> r(v.size());
    const double n = static_cast<double>(v.size());
    for (double& e : r)
      e = v[std::min(v.size() - 1, static_cast<size_t>(rng.uniform() * n))];
    std::sort(r.begin(), r.end());
    return r;
  };
  std::vector<std::vector<double>> shifts(ps.size());
  for (int b = 0; b < resamples; ++b) {
    const std::vector<double> xb = resample(x), yb = resample(y);
    for (size_t q = 0; q < ps.size(); ++q)
      shifts[q].push_back(difference(stats::quantile(yb, ps[q]), stats::quantile(xb, ps[q])));
  }
  return summarize_shifts(x, y, ps, level, shifts);
}

std::vector<QuantileShift> paired_bootstrap_quantile_shift(const std::vector<double>& baseline,
                                                           const std::vector<double>& candidate,
                                                           const std::vector<double>& ps, double level,
                                                           int resamples, std::uint64_t seed) {
  if (baseline.empty() || candidate.empty())
    throw std::invalid_argument("paired_bootstrap_quantile_shift: empty sample");
  if (baseline.size() != candidate.size())
    throw std::invalid_argument("paired_bootstrap_quantile_shift: samples of unequal length");
  if (resamples < 1) throw std::invalid_argument("paired_bootstrap_quantile_shift: resamples < 1");
  if (!(level > 0.0 && level < 1.0)) throw std::invalid_argument("paired_bootstrap_quantile_shift: level");
  const size_t n = baseline.size();
  const auto sorted = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v;
  };
  const std::vector<double> x = sorted(baseline), y = sorted(candidate);
  SplitMix64 rng(seed);
  std::vector<std::vector<double>> shifts(ps.size());
  std::vector<double> xb(n), yb(n);
  for (int b = 0; b < resamples; ++b) {
    for (size_t k = 0; k < n; ++k) {
      const size_t i = std::min(n - 1, static_cast<size_t>(rng.uniform() * static_cast<double>(n)));
      xb[k] = baseline[i];
      yb[k] = candidate[i];
    }
    std::sort(xb.begin(), xb.end());
    std::sort(yb.begin(), yb.end());
    for (size_t q = 0; q < ps.size(); ++q)
      shifts[q].push_back(difference(stats::quantile(yb, ps[q]), stats::quantile(xb, ps[q])));
  }
  return summarize_shifts(x, y, ps, level, shifts);
}

SignTestResult sign_test(const std::vector<double>& d) {
  SignTestResult r{0, 0, 0, 1.0};
  for (double v : d) {
    if (std::isnan(v)) continue;
    v > 0.0 ? ++r.positive : v < 0.0 ? ++r.negative : ++r.zero;
  }
  const long n = r.positive + r.negative;
  if (n == 0) return r;
  const boost::math::binomial_distribution<double> k(static_cast<double>(n), 0.5);
  const long small = std::min(r.positive, r.negative);
  // P(K <= small) doubled (the distribution is symmetric); the observed table counts on both tails.
  r.p = std::min(1.0, 2.0 * boost::math::cdf(k, static_cast<double>(small)));
  return r;
}

WilcoxonResult wilcoxon_signed_rank(const std::vector<double>& d) {
  std::vector<double> a; // |d| of the non-zero differences, sign kept beside
  std::vector<bool> positive;
  for (double v : d) {
    if (std::isnan(v) || v == 0.0) continue;
    a.push_back(std::abs(v));
    positive.push_back(v > 0.0);
  }
  const long n = static_cast<long>(a.size());
  WilcoxonResult r{n, 0.0, 0.0, 1.0, false};
  if (n == 0) return r;
  std::vector<size_t> order(a.size());
  for (size_t k = 0; k < order.size(); ++k)
    order[k] = k;
  std::stable_sort(order.begin(), order.end(), [&](size_t i, size_t j) { return a[i] < a[j]; });
  double tie_sum = 0.0; // sum over tie groups of t^3 - t
  for (size_t k = 0; k < order.size();) {
    size_t e = k;
    while (e < order.size() && a[order[e]] == a[order[k]])
      ++e;
    const double t = static_cast<double>(e - k), midrank = 0.5 * static_cast<double>(k + 1 + e);
    tie_sum += t * t * t - t;
    for (size_t j = k; j < e; ++j)
      if (positive[order[j]]) r.w_plus += midrank;
    k = e;
  }
  const double nn = static_cast<double>(n), mean = nn * (nn + 1.0) / 4.0;
  if (n <= 50 && tie_sum == 0.0) {
    // Under H0 each rank carries a + sign independently with probability 1/2: count the sign
    // patterns by rank sum, c[s] = #{subsets of {1..n} with sum s} / 2^n.
    const long total = n * (n + 1) / 2;
    std::vector<double> c(static_cast<size_t>(total + 1), 0.0);
    c[0] = 1.0;
    for (long k = 1; k <= n; ++k) {
      for (long s = total; s >= k; --s)
        c[static_cast<size_t>(s)] = 0.5 * (c[static_cast<size_t>(s)] + c[static_cast<size_t>(s - k)]);
      for (long s = k - 1; s >= 0; --s)
        c[static_cast<size_t>(s)] *= 0.5;
    }
    const long w = std::lround(r.w_plus), lower = std::min(w, total - w); // symmetric about total/2
    double tail = 0.0;
    for (long s = 0; s <= lower; ++s)
      tail += c[static_cast<size_t>(s)];
    r.exact = true;
    r.p = std::min(1.0, 2.0 * tail);
    return r;
  }
  const double sd = std::sqrt(nn * (nn + 1.0) * (2.0 * nn + 1.0) / 24.0 - tie_sum / 48.0);
  const double diff = r.w_plus - mean;
  const double corrected = diff > 0.0 ? diff - 0.5 : diff < 0.0 ? diff + 0.5 : 0.0;
  r.z = sd > 0.0 ? corrected / sd : 0.0;
  r.p = std::min(1.0, 2.0 * boost::math::cdf(boost::math::complement(
                                boost::math::normal_distribution<double>(), std::abs(r.z))));
  return r;
}

} // namespace bipedmc
