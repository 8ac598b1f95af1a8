#include "report/compare.hpp"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <iomanip>
#include <limits>
#include <sstream>
#include <stdexcept>

#include <boost/math/distributions/binomial.hpp>
#include <boost/math/distributions/normal.hpp>

#include "campaign/campaign_data.hpp"
#include "campaign/campaign_file.hpp"
#include "campaign/sample_metrics.hpp"
#include "report/headline.hpp"
#include "requirements/requirements.hpp"
#include "sim/simulation_result.hpp"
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

double difference(double a, double b) {
  return a == b ? 0.0 : a - b; // inf - inf: no change
}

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

namespace {

using json = nlohmann::ordered_json;

json num(double v) {
  return json_number(v);
}

/// Tests of the verdict: one per headline metric (signed-rank or KS), one per rate.
constexpr int kTests = kNumHeadlines + 2;
constexpr double kIntervalLevel = 0.95;
const char* const kRateNames[] = {"failure_rate", "mu_exceedance_rate"};

/// What the comparison needs of one campaign, per sample (index = sample index).
struct Campaign {
  std::string path;
  CampaignIdentity id;
  long n = 0, done = 0, ok = 0, mu_exceed = 0, complete = 0;
  double mu_limit = 0.0;
  std::vector<signed char> failed; ///< -1 pending, else status != ok
  /// -1 pending or without a controller (design failure), else mu > mu_limit: a closed-loop
  /// failure counts as an exceedance (censored: a slip needed more than the ground has).
  std::vector<signed char> exceed;
  std::vector<std::vector<double>> headline; ///< per headline, oriented (larger = worse); NaN if absent
  std::vector<double> perturbation;          ///< n x kNumSampled
};

Campaign summarize(const CampaignData& d) {
  Campaign c;
  c.path = d.path;
  c.id = d.id;
  c.n = d.n;
  c.mu_limit = d.mu_limit();
  c.done = d.counts.done;
  c.ok = d.counts.ok();
  c.complete = static_cast<long>(d.ok_rows.size());
  c.perturbation = d.perturbation;
  c.failed.assign(static_cast<size_t>(d.n), -1);
  c.exceed.assign(static_cast<size_t>(d.n), -1);
  for (long i = 0; i < d.n; ++i)
    if (d.status[static_cast<size_t>(i)] >= 0)
      c.failed[static_cast<size_t>(i)] = d.status[static_cast<size_t>(i)] != static_cast<int>(SimStatus::kOk);
  for (long i : d.ok_rows) {
    const bool e = d.at(kMuRequired, i) > c.mu_limit;
    c.exceed[static_cast<size_t>(i)] = e;
    c.mu_exceed += e;
  }
  for (long i : d.failed_rows) {
    c.exceed[static_cast<size_t>(i)] = 1;
    ++c.mu_exceed;
  }
  // The headline tests compare the values of the samples that ended ok; the failures enter
  // through the two rates.
  for (const Headline& h : kHeadlines) {
    std::vector<double> v(static_cast<size_t>(d.n), std::numeric_limits<double>::quiet_NaN());
    for (long i : d.ok_rows) {
      const double x = headline_value(h, d.row(h.metric, i));
      if (!std::isnan(x)) v[static_cast<size_t>(i)] = h.larger_is_worse ? x : -x;
    }
    c.headline.push_back(std::move(v));
  }
  return c;
}

/// Throws CampaignMismatch unless both campaigns sample the same box with the same design.
void check_comparable(const CampaignData& a, const CampaignData& b) {
  const auto refuse = [&](const std::string& what, const std::string& va, const std::string& vb) {
    throw CampaignMismatch("not comparable: " + what + " differs (" + va + " in " + a.path + ", " + vb +
                           " in " + b.path + ")");
  };
  const UncertaintyConfig &ua = a.study.uncertainty, &ub = b.study.uncertainty;
  if (ua.mode != ub.mode) refuse("uncertainty mode", to_string(ua.mode), to_string(ub.mode));
  if (ua.side != ub.side) refuse("uncertainty side", to_string(ua.side), to_string(ub.side));
  if (a.id.design != b.id.design) refuse("sampling design", a.id.design, b.id.design);
  const auto values = [](const auto& v) { return std::vector<double>(v.data(), v.data() + v.size()); };
  const std::pair<const char*, std::vector<double>> bounds_a[] = {
      {"m", values(ua.bound.m)},
      {"I", values(ua.bound.I)},
      {"l", values(ua.bound.l)},
      {"d", values(ua.bound.d)},
      {"p_error", values(ua.p_error_bound)},
      {"p_dot_error", values(ua.p_dot_error_bound)}};
  const std::vector<double> bounds_b[] = {values(ub.bound.m),       values(ub.bound.I),
                                          values(ub.bound.l),       values(ub.bound.d),
                                          values(ub.p_error_bound), values(ub.p_dot_error_bound)};
  for (size_t k = 0; k < std::size(bounds_a); ++k) {
    const std::vector<double>&va = bounds_a[k].second, &vb = bounds_b[k];
    if (va != vb) {
      const auto text = [](const std::vector<double>& v) {
        std::ostringstream s;
        s << "[";
        for (size_t j = 0; j < v.size(); ++j)
          s << (j ? ", " : "") << v[j];
        return s.str() + "]";
      };
      refuse(std::string("uncertainty bound ") + bounds_a[k].first, text(va), text(vb));
    }
  }
  if (a.mu_limit() != b.mu_limit())
    refuse("mu_limit", std::to_string(a.mu_limit()), std::to_string(b.mu_limit()));
}

struct Pairing {
  bool paired = false;
  std::string why;
  long shared = 0; ///< samples done in both
};

/// Paired when both files evaluated the same samples: same seed, design and N (the box is
/// checked before), and every sample done in both has bitwise equal sampled values.
Pairing pairing(const Campaign& a, const Campaign& b, bool unpaired) {
  Pairing p;
  if (unpaired) {
    p.why = "unpaired tests requested (--unpaired)";
    return p;
  }
  if (a.id.seed != b.id.seed || a.id.samples != b.id.samples || a.n != b.n) {
    p.why = "different seed or N: independent samples";
    return p;
  }
  for (long i = 0; i < a.n; ++i) {
    if (a.failed[static_cast<size_t>(i)] < 0 || b.failed[static_cast<size_t>(i)] < 0) continue;
    ++p.shared;
    const size_t off = static_cast<size_t>(i) * kNumSampled;
    if (std::memcmp(&a.perturbation[off], &b.perturbation[off], kNumSampled * sizeof(double)) != 0) {
      p.shared = 0;
      p.why = "same seed, design and N but the sampled values of sample " + std::to_string(i) +
              " differ (another sampler version?): independent samples";
      return p;
    }
  }
  p.paired = true;
  p.why = "same box, design, seed and N, identical sampled values: sample i of one is sample i of the other";
  return p;
}

const Tolerance* tolerance_of(const CompareOptions& o, const std::string& name) {
  auto it = o.tolerances.find(name);
  if (it == o.tolerances.end()) it = o.tolerances.find("all");
  return it == o.tolerances.end() ? nullptr : &it->second;
}

/// z of the one-sided bounds of the tolerance decisions: Phi^-1(1 - threshold).
double one_sided_z(double threshold) {
  return boost::math::quantile(
      boost::math::complement(boost::math::normal_distribution<double>(), threshold));
}

json metric_json(const Headline& h, const std::vector<double>& va, const std::vector<double>& vb, bool paired,
                 const CompareOptions& o, std::uint64_t seed, double threshold, const Tolerance* tol) {
  // The values: unpaired, every non-NaN value of each side; paired, the samples with both.
  std::vector<double> x, y;
  if (paired) {
    for (size_t i = 0; i < va.size(); ++i)
      if (!std::isnan(va[i]) && !std::isnan(vb[i])) x.push_back(va[i]), y.push_back(vb[i]);
  } else {
    for (double v : va)
      if (!std::isnan(v)) x.push_back(v);
    for (double v : vb)
      if (!std::isnan(v)) y.push_back(v);
  }
  json j = {{"units", h.units}, {"larger_is_worse", h.larger_is_worse}};
  if (paired)
    j["pairs"] = x.size();
  else
    j["n_baseline"] = x.size(), j["n_candidate"] = y.size();
  if (x.empty() || y.empty()) {
    // Nothing to compare: no verdict (and none for the comparison: neither regressed nor improved).
    j["verdict"] = "n/a";
    j["note"] = paired ? "no sample ended ok in both" : "no sample ended ok on one side";
    return j;
  }
  double p = 1.0;
  if (paired) {
    std::vector<double> d(x.size()), rel;
    for (size_t i = 0; i < x.size(); ++i) {
      d[i] = difference(y[i], x[i]);
      if (x[i] != 0.0 && std::isfinite(x[i]) && std::isfinite(d[i])) rel.push_back(d[i] / std::abs(x[i]));
    }
    const WilcoxonResult w = wilcoxon_signed_rank(d);
    const SignTestResult st = sign_test(d);
    p = w.p;
    j["test"] = {{"name", "wilcoxon_signed_rank"},
                 {"n", w.n},
                 {"w_plus", w.w_plus},
                 {"z", w.z},
                 {"p", w.p},
                 {"exact", w.exact},
                 {"significant", w.p < threshold}};
    j["sign_test"] = {{"worse", st.positive}, {"better", st.negative}, {"equal", st.zero}, {"p", st.p}};
    std::vector<double> ds = stats::sorted_finite_or_inf(d);
    std::sort(rel.begin(), rel.end());
    const double n = static_cast<double>(d.size());
    j["paired_differences"] = {
        {"worse_fraction", static_cast<double>(st.positive) / n},
        {"better_fraction", static_cast<double>(st.negative) / n},
        {"median", ds.empty() ? json("nan") : num(stats::quantile(ds, 0.5))},
        {"median_relative", rel.empty() ? json("nan") : num(stats::quantile(rel, 0.5))}};
  } else {
    const KsResult ks = ks_two_sample(x, y);
    p = ks.p;
    j["ks"] = {{"d", ks.d}, {"p", ks.p}, {"significant", ks.p < threshold}};
  }
  const std::vector<double> levels = {0.5, 0.9, 0.99};
  const std::vector<QuantileShift> shifts =
      paired ? paired_bootstrap_quantile_shift(x, y, levels, kIntervalLevel, o.bootstrap, seed)
             : bootstrap_quantile_shift(x, y, levels, kIntervalLevel, o.bootstrap, seed);
  std::vector<double> xs = x;
  std::sort(xs.begin(), xs.end());
  const double z = one_sided_z(threshold);
  json q = json::array();
  bool worse = false, better = false, equivalent = true;
  for (size_t k = 0; k < shifts.size(); ++k) {
    const QuantileShift& s = shifts[k];
    json e = {{"p", h.larger_is_worse ? s.p : 1.0 - s.p},
              {"shift", num(s.shift)},
              {"ci", {num(s.lo), num(s.hi)}},
              {"se", num(s.se)}};
    const bool decides = k < 2; // the median and the 90 % quantile
    if (tol) {
      const double base = stats::quantile(xs, s.p);
      const double margin = tol->relative ? tol->value * std::abs(base) : tol->value;
      const double lo = s.shift - z * s.se, hi = s.shift + z * s.se;
      e["margin"] = num(margin);
      e["bound"] = {num(lo), num(hi)};
      if (decides) {
        worse |= lo > margin, better |= hi < -margin;
        equivalent &= lo > -margin && hi < margin;
      }
    } else if (decides) {
      worse |= s.lo > 0.0, better |= s.hi < 0.0;
    }
    q.push_back(e);
  }
  j["quantile_shifts"] = q;
  const double wx = *std::max_element(x.begin(), x.end()), wy = *std::max_element(y.begin(), y.end());
  j["worst"] = {{"baseline", num(h.larger_is_worse ? wx : -wx)},
                {"candidate", num(h.larger_is_worse ? wy : -wy)},
                {"change", num(difference(wy, wx))}};
  if (tol)
    j["tolerance"] = {
        {"value", tol->value}, {"relative", tol->relative}, {"z", z}, {"equivalent", equivalent}};
  j["verdict"] = p < threshold && worse ? "regressed" : p < threshold && better ? "improved" : "same";
  return j;
}

/// A rate (fraction of samples with a property) in both campaigns.  flags: per sample -1 (not
/// counted), 0 or 1.  Unpaired: every counted sample of each side, Fisher's exact test;
/// paired: the samples counted in both, McNemar's exact test on the discordant pairs.
json rate_json(const std::vector<signed char>& fa, const std::vector<signed char>& fb, bool paired,
               double threshold, const Tolerance* tol) {
  long k1 = 0, n1 = 0, k2 = 0, n2 = 0, worse = 0, better = 0;
  if (paired) {
    for (size_t i = 0; i < fa.size(); ++i) {
      if (fa[i] < 0 || fb[i] < 0) continue;
      ++n1, ++n2, k1 += fa[i], k2 += fb[i];
      worse += fa[i] == 0 && fb[i] == 1, better += fa[i] == 1 && fb[i] == 0;
    }
  } else {
    for (signed char f : fa)
      if (f >= 0) ++n1, k1 += f;
    for (signed char f : fb)
      if (f >= 0) ++n2, k2 += f;
  }
  const auto rate = [](long k, long n) {
    return n > 0 ? num(static_cast<double>(k) / static_cast<double>(n)) : json("nan");
  };
  const double r1 = n1 > 0 ? static_cast<double>(k1) / static_cast<double>(n1) : 0.0;
  const double r2 = n2 > 0 ? static_cast<double>(k2) / static_cast<double>(n2) : 0.0;
  double p = 1.0, se = 0.0;
  json j = {{"baseline", {{"k", k1}, {"n", n1}, {"rate", rate(k1, n1)}}},
            {"candidate", {{"k", k2}, {"n", n2}, {"rate", rate(k2, n2)}}},
            {"change", num(r2 - r1)}};
  if (paired) {
    std::vector<double> d(static_cast<size_t>(worse), 1.0);
    d.insert(d.end(), static_cast<size_t>(better), -1.0);
    p = sign_test(d).p;
    j["test"] = "mcnemar_exact";
    j["discordant"] = {{"worse", worse}, {"better", better}};
    j["p"] = p;
    if (n1 > 0) {
      const double n = static_cast<double>(n1), m = static_cast<double>(worse - better) / n;
      se = std::sqrt(std::max(0.0, static_cast<double>(worse + better) / n - m * m) / n);
    }
  } else {
    p = fisher_exact(k1, n1, k2, n2);
    j["fisher_p"] = p;
    if (n1 > 0 && n2 > 0)
      se = std::sqrt(r1 * (1.0 - r1) / static_cast<double>(n1) + r2 * (1.0 - r2) / static_cast<double>(n2));
  }
  j["significant"] = p < threshold;
  bool up = r2 > r1, down = r2 < r1;
  if (tol) {
    const double z = one_sided_z(threshold), lo = r2 - r1 - z * se, hi = r2 - r1 + z * se;
    j["tolerance"] = {{"value", tol->value},
                      {"bound", {num(lo), num(hi)}},
                      {"equivalent", lo > -tol->value && hi < tol->value}};
    up = lo > tol->value, down = hi < -tol->value;
  }
  j["verdict"] = p < threshold && up ? "regressed" : p < threshold && down ? "improved" : "same";
  return j;
}

/// A headline metric, a rate or "all".
bool known_name(const std::string& name) {
  bool known = name == "all";
  for (const Headline& h : kHeadlines)
    known |= name == h.name;
  for (const char* r : kRateNames)
    known |= name == r;
  return known;
}

json side_json(const Campaign& c) {
  return {{"file", c.path},
          {"seed", std::to_string(c.id.seed)},
          {"samples", c.id.samples},
          {"done", c.done},
          {"complete_trajectories", c.complete}};
}

} // namespace

std::pair<std::string, Tolerance> parse_tolerance(const std::string& spec, const std::string& origin) {
  if (const std::string p = tolerance_item_problem(spec); !p.empty()) throw UsageError(origin + " " + p);
  const size_t eq = spec.find('=');
  const std::string name = spec.substr(0, eq);
  std::string value = spec.substr(eq + 1);
  if (!known_name(name)) {
    std::string names = "all";
    for (const Headline& h : kHeadlines)
      names += std::string(", ") + h.name;
    for (const char* r : kRateNames)
      names += std::string(", ") + r;
    throw UsageError(origin + " '" + spec + "': unknown metric " + name + " (one of " + names + ")");
  }
  Tolerance t;
  if (value.back() == '%') t.relative = true, value.pop_back();
  size_t used = 0;
  try {
    t.value = std::stod(value, &used);
  } catch (const std::exception&) {
    used = 0;
  }
  if (used != value.size() || value.empty() || !std::isfinite(t.value) || t.value < 0.0)
    throw UsageError(origin + " '" + spec + "': VALUE must be a finite number >= 0");
  if (t.relative) t.value /= 100.0;
  const bool rate = name == kRateNames[0] || name == kRateNames[1];
  if (rate) t.relative = false; // a rate's margin is a change of the rate (percent = points)
  return {name, t};
}

json compare_campaigns(const std::string& baseline, const std::string& candidate,
                       const CompareOptions& command_line) {
  if (!(command_line.alpha > 0.0 && command_line.alpha < 1.0))
    throw std::invalid_argument("alpha must lie in (0, 1)");
  if (command_line.bootstrap < 1) throw std::invalid_argument("bootstrap must be at least 1");
  for (const auto& [name, t] : command_line.tolerances)
    if (!known_name(name)) throw std::invalid_argument("tolerance of an unknown metric: " + name);
  const CampaignData da = load_campaign(baseline), db = load_campaign(candidate);
  check_comparable(da, db);
  // The candidate study's [compare] margins (src/report/compare_config.hpp) under those of the
  // command line: emplace keeps a NAME the command line gave.
  CompareOptions options = command_line;
  json from_study = json::object();
  for (const std::string& item : tolerance_items(db.study.compare.tolerance)) {
    const auto [name, t] = parse_tolerance(item, candidate + ": compare.tolerance");
    if (options.tolerances.emplace(name, t).second) from_study[name] = item;
  }
  const Campaign a = summarize(da), b = summarize(db);
  json incomplete = json::array();
  for (const Campaign* c : {&a, &b}) {
    if (c->done >= c->id.samples) continue;
    const std::string what = (c == &a ? "baseline " : "candidate ") + c->path + " has " +
                             std::to_string(c->done) + " of " + std::to_string(c->id.samples) +
                             " samples done";
    if (!options.allow_incomplete)
      throw CampaignIncomplete(what + "; finish it (bipedmc campaign --resume) or pass --allow-incomplete");
    incomplete.push_back(what);
  }
  const Pairing pair = pairing(a, b, options.unpaired);
  const double threshold = options.alpha / kTests;
  json out;
  out["baseline"] = side_json(a);
  out["candidate"] = side_json(b);
  // Each campaign's own [requirements] verdict beside the statistics (src/requirements/README.md).
  for (const auto& [side, d] :
       {std::pair<const char*, const CampaignData*>{"baseline", &da}, {"candidate", &db}}) {
    if (!d->compatible_layout()) continue; // an older file: compare still reads it, without a verdict
    const RequirementResults q = evaluate_requirements(*d);
    if (q.list.empty()) continue;
    json r = {{"all_met", q.all_met}, {"done", q.done}, {"design_failures", q.design_failures}};
    if (q.has_target)
      r["verdict"] = {{"verdict", to_string(q.verdict.verdict)},
                      {"yield", num(q.verdict.estimate)},
                      {"ci", {num(q.verdict.lo), num(q.verdict.hi)}},
                      {"target", q.verdict.target}};
    out[side]["requirements"] = r;
  }
  out["design"] = a.id.design;
  out["paired"] = pair.paired;
  out["pairing"] = pair.why;
  if (!incomplete.empty()) out["incomplete"] = incomplete;
  out["alpha"] = options.alpha;
  out["tests"] = kTests;
  out["threshold"] = threshold;
  out["bootstrap"] = {{"resamples", options.bootstrap},
                      {"seed", std::to_string(options.seed)},
                      {"level", kIntervalLevel},
                      {"method", pair.paired ? "percentile, pairs resampled together"
                                             : "percentile, both campaigns resampled independently"}};
  if (pair.paired)
    out["paired_tests"] =
        "Wilcoxon signed-rank on candidate - baseline per sample (exact for n <= 50 without "
        "ties, else normal with tie and continuity corrections); McNemar's exact test "
        "for the rates";
  else
    out["ks_p_value"] = "exact (interleaving count) when n m <= 1e6, else the asymptotic Kolmogorov "
                        "distribution with Stephens' small-sample correction";
  out["orientation"] = "candidate - baseline, positive = worse (low-is-bad metrics negated)";
  json metrics = json::object();
  bool regressed = false, improved = false;
  for (size_t k = 0; k < kHeadlines.size(); ++k) {
    const Headline& h = kHeadlines[k];
    json m =
        metric_json(h, a.headline[k], b.headline[k], pair.paired, options,
                    options.seed + static_cast<std::uint64_t>(k), threshold, tolerance_of(options, h.name));
    regressed |= m["verdict"] == "regressed";
    improved |= m["verdict"] == "improved";
    metrics[h.name] = std::move(m);
  }
  out["metrics"] = metrics;
  json rates = json::object();
  rates["failure_rate"] =
      rate_json(a.failed, b.failed, pair.paired, threshold, tolerance_of(options, "failure_rate"));
  rates["mu_exceedance_rate"] =
      rate_json(a.exceed, b.exceed, pair.paired, threshold, tolerance_of(options, "mu_exceedance_rate"));
  rates["mu_exceedance_rate"]["mu_limit"] = a.mu_limit;
  for (const auto& [name, r] : rates.items()) {
    regressed |= r["verdict"] == "regressed";
    improved |= r["verdict"] == "improved";
  }
  out["rates"] = rates;
  out["verdict"] = regressed ? "regressed" : improved ? "improved" : "same";
  std::ostringstream fa;
  fa << "false-alarm rate <= " << options.alpha << ": each of the " << kTests << " tests ("
     << (pair.paired ? "signed-rank per metric, McNemar per rate" : "KS per metric, Fisher per rate")
     << ") must reject at alpha/" << kTests << " = " << threshold
     << " (Bonferroni) for a verdict other than same";
  if (!options.tolerances.empty())
    fa << "; with a tolerance, also the one-sided bound at level 1 - alpha/" << kTests
       << " must clear the margin";
  out["false_alarm_rate"] = options.alpha;
  out["tolerances_from_study"] = from_study; // the candidate study's [compare] margins that applied
  out["statement"] = fa.str();
  return out;
}

namespace {

std::string fmt(const json& v, int precision = 3) {
  return json_text(v, precision);
}

/// A shift with its unit: "0.0012 m", or "0.0012" for dimensionless metrics.
std::string with_unit(const json& v, const std::string& units) {
  return units == "1" ? fmt(v) : fmt(v) + " " + units;
}

/// A value of a headline metric in the report's engineering units (µm, mrad; headline.hpp's
/// display_units and display_scale), as the robustness report shows it; the JSON stays in SI.
struct DisplayUnit {
  std::string units = "1";
  double scale = 1.0;
};
DisplayUnit display_unit(const std::string& metric, const std::string& si_units) {
  for (const Headline& h : kHeadlines)
    if (metric == h.name) return {h.display_units, h.display_scale};
  return {si_units, 1.0};
}
json scaled(const json& v, double scale) {
  return v.is_number() ? json(v.get<double>() * scale) : v;
}

} // namespace

std::string compare_markdown(const json& c) {
  const bool paired = c.value("paired", false);
  std::ostringstream md;
  md << "# Campaign comparison\n\nBaseline `" << c["baseline"]["file"].get<std::string>() << "` (seed "
     << c["baseline"]["seed"].get<std::string>() << ", " << c["baseline"]["complete_trajectories"]
     << " ended ok of " << c["baseline"]["done"] << " done), candidate `"
     << c["candidate"]["file"].get<std::string>() << "` (seed " << c["candidate"]["seed"].get<std::string>()
     << ", " << c["candidate"]["complete_trajectories"] << " ended ok of " << c["candidate"]["done"]
     << " done).\n\n"
     << (paired ? "**Paired**: " : "**Unpaired**: ") << c["pairing"].get<std::string>() << ".\n\n";
  for (const char* side : {"baseline", "candidate"}) {
    if (!c[side].contains("requirements")) continue;
    const json& r = c[side]["requirements"];
    md << "Requirements of the " << side << "'s study: " << r["all_met"] << " of " << r["done"]
       << " samples meet every requirement";
    if (r.contains("verdict"))
      md << ", verdict **" << r["verdict"]["verdict"].get<std::string>() << "** (yield "
         << fmt(r["verdict"]["yield"], 4) << " in [" << fmt(r["verdict"]["ci"][0], 4) << ", "
         << fmt(r["verdict"]["ci"][1], 4) << "], target " << fmt(r["verdict"]["target"], 4) << ")";
    md << ".\n\n";
  }
  if (c.contains("incomplete"))
    for (const json& w : c["incomplete"])
      md << "**Warning: incomplete campaign**: " << w.get<std::string>()
         << "; the pending samples are left out.\n\n";
  bool tolerance = false;
  for (const auto& [name, m] : c["metrics"].items())
    tolerance |= m.contains("tolerance");
  if (paired)
    md << "| metric [unit] | pairs | worse / better | median diff (relative) | signed-rank p |";
  else
    md << "| metric [unit] | n (base/cand) | KS D | KS p |";
  md << " q50 shift [CI] | q90 shift [CI] | q99 shift [CI] | worst change |"
     << (tolerance ? " tolerance |" : "") << " verdict |\n|---|---|---|---|---|---|---|---|---|"
     << (tolerance ? "---|" : "") << "\n";
  for (const auto& [name, m] : c["metrics"].items()) {
    const DisplayUnit du = display_unit(name, m["units"].get<std::string>());
    const std::string& units = du.units;
    const auto in_units = [&du](const json& v) { return scaled(v, du.scale); };
    md << "| " << name << " [" << units << "]" << (m["larger_is_worse"].get<bool>() ? "" : " (low is bad)")
       << " | ";
    if (paired)
      md << m["pairs"] << " | ";
    else
      md << m["n_baseline"] << "/" << m["n_candidate"] << " | ";
    if (!m.contains("quantile_shifts")) {
      md << "- | - | - | - | - | - | " << (tolerance ? "- | " : "") << m["verdict"].get<std::string>()
         << " |\n";
      continue;
    }
    if (paired) {
      const json& d = m["paired_differences"];
      md << fmt(100.0 * d["worse_fraction"].get<double>()) << " % / "
         << fmt(100.0 * d["better_fraction"].get<double>()) << " % | "
         << with_unit(in_units(d["median"]), units) << " ("
         << (d["median_relative"].is_number() ? fmt(100.0 * d["median_relative"].get<double>()) + " %" : "-")
         << ") | " << fmt(m["test"]["p"]) << (m["test"]["significant"].get<bool>() ? "*" : "");
    } else {
      md << fmt(m["ks"]["d"]) << " | " << fmt(m["ks"]["p"])
         << (m["ks"]["significant"].get<bool>() ? "*" : "");
    }
    for (const json& q : m["quantile_shifts"])
      md << " | " << with_unit(in_units(q["shift"]), units) << " [" << fmt(in_units(q["ci"][0])) << ", "
         << fmt(in_units(q["ci"][1])) << "]";
    md << " | " << with_unit(in_units(m["worst"]["change"]), units) << " | ";
    if (tolerance) {
      if (m.contains("tolerance")) {
        const json& q50 = m["quantile_shifts"][0];
        md << "±" << with_unit(in_units(q50["margin"]), units)
           << " (q50): " << (m["tolerance"]["equivalent"].get<bool>() ? "equivalent" : "not shown within")
           << " | ";
      } else {
        md << "- | ";
      }
    }
    md << m["verdict"].get<std::string>() << " |\n";
  }
  md << "\nShifts and changes are candidate - baseline in the unit shown (the robustness report's: µm, mrad; "
        "the JSON is in SI), positive = worse (for "
        "low-is-bad metrics the 50/10/1 % quantiles, sign flipped); intervals: "
     << 100 * c["bootstrap"]["level"].get<double>() << " % percentile bootstrap ("
     << c["bootstrap"]["method"].get<std::string>() << "), " << c["bootstrap"]["resamples"]
     << " resamples; * p below the threshold " << fmt(c["threshold"]) << ".";
  if (paired)
    md << " worse / better: share of the pairs where the candidate is worse / better; median diff: median of "
          "the per-sample differences (relative: of the difference over |baseline value|).";
  if (tolerance)
    md << " tolerance: the margin at the baseline's median; equivalent when, for q50 and q90, shift -+ z se "
          "lies inside the margin (TOST, z = Phi^-1(1 - threshold)).";
  md << "\n\n| rate | baseline | candidate | change | " << (paired ? "McNemar p" : "Fisher p") << " |"
     << (tolerance ? " tolerance |" : "") << " verdict |\n|---|---|---|---|---|" << (tolerance ? "---|" : "")
     << "---|\n";
  for (const auto& [name, r] : c["rates"].items()) {
    md << "| " << name << (r.contains("mu_limit") ? " (mu > " + fmt(r["mu_limit"]) + ")" : "") << " | "
       << r["baseline"]["k"] << "/" << r["baseline"]["n"] << " | " << r["candidate"]["k"] << "/"
       << r["candidate"]["n"] << " | " << fmt(r["change"]) << " | " << fmt(paired ? r["p"] : r["fisher_p"])
       << " | ";
    if (tolerance)
      md << (r.contains("tolerance")
                 ? "±" + fmt(r["tolerance"]["value"]) + ": " +
                       (r["tolerance"]["equivalent"].get<bool>() ? "equivalent" : "not shown within")
                 : std::string("-"))
         << " | ";
    md << r["verdict"].get<std::string>() << " |\n";
  }
  md << "\n**Verdict: " << c["verdict"].get<std::string>() << "** (" << c["statement"].get<std::string>()
     << ").\n";
  if (c.contains("tolerances_from_study") && !c["tolerances_from_study"].empty()) {
    md << "\nMargins from the candidate study's `[compare] tolerance`:";
    for (const auto& [name, item] : c["tolerances_from_study"].items())
      md << " " << item.get<std::string>();
    md << " (the command line's --tolerance replaces a NAME).\n";
  }
  return md.str();
}

} // namespace bipedmc
