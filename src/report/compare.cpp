#include "report/compare.hpp"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "campaign/campaign_data.hpp"
#include "campaign/campaign_file.hpp"
#include "campaign/sample_metrics.hpp"
#include "report/headline.hpp"
#include "uq/statistics.hpp"

namespace bipedmc {

std::uint64_t SplitMix64::next() {
  std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ULL);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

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
  std::vector<QuantileShift> out;
  for (size_t q = 0; q < ps.size(); ++q) {
    std::sort(shifts[q].begin(), shifts[q].end());
    out.push_back({ps[q], difference(stats::quantile(y, ps[q]), stats::quantile(x, ps[q])),
                   stats::quantile(shifts[q], (1.0 - level) / 2.0),
                   stats::quantile(shifts[q], (1.0 + level) / 2.0)});
  }
  return out;
}

namespace {

using json = nlohmann::ordered_json;

json num(double v) {
  return json_number(v);
}

/// Number of tests of the verdict: KS for every regression-tested headline (headline.hpp),
/// Fisher for the two rates.
int test_count() {
  int n = 2;
  for (const Headline& h : kHeadlines)
    n += h.compared;
  return n;
}
constexpr double kIntervalLevel = 0.95;

/// What the comparison needs of one campaign.
struct Campaign {
  std::string path;
  CampaignIdentity id;
  long done = 0, ok = 0, mu_exceed = 0;
  double mu_limit = 0.0;
  std::vector<long> complete;                ///< sample indices, status ok or contact_lost
  std::vector<std::vector<double>> headline; ///< per compared headline, values of the complete samples
};

Campaign summarize(const CampaignData& d) {
  Campaign c;
  c.path = d.path;
  c.id = d.id;
  c.mu_limit = d.mu_limit();
  c.done = d.counts.done;
  c.ok = d.counts.ok();
  c.complete = d.complete;
  for (long i : c.complete)
    c.mu_exceed += d.at(kMuRequired, i) > c.mu_limit;
  for (const Headline& h : kHeadlines) {
    if (!h.compared) continue;
    std::vector<double> v;
    for (long i : c.complete) {
      const double x = headline_value(h, d.row(h.metric, i));
      if (!std::isnan(x)) v.push_back(h.larger_is_worse ? x : -x); // oriented: larger = worse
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

json metric_json(const Headline& h, const std::vector<double>& x, const std::vector<double>& y,
                 const CompareOptions& o, std::uint64_t seed, double threshold) {
  json j = {{"units", h.units},
            {"larger_is_worse", h.larger_is_worse},
            {"n_baseline", x.size()},
            {"n_candidate", y.size()}};
  if (x.empty() || y.empty()) {
    j["verdict"] = "same";
    j["note"] = "no complete sample on one side";
    return j;
  }
  const KsResult ks = ks_two_sample(x, y);
  j["ks"] = {{"d", ks.d}, {"p", ks.p}, {"significant", ks.p < threshold}};
  const std::vector<QuantileShift> shifts =
      bootstrap_quantile_shift(x, y, {0.5, 0.9, 0.99}, kIntervalLevel, o.bootstrap, seed);
  json q = json::array();
  bool worse = false, better = false;
  for (size_t k = 0; k < shifts.size(); ++k) {
    const QuantileShift& s = shifts[k];
    q.push_back({{"p", h.larger_is_worse ? s.p : 1.0 - s.p},
                 {"shift", num(s.shift)},
                 {"ci", {num(s.lo), num(s.hi)}}});
    if (k < 2) worse |= s.lo > 0.0, better |= s.hi < 0.0; // the median and the 90 % quantile
  }
  j["quantile_shifts"] = q;
  const double wx = *std::max_element(x.begin(), x.end()), wy = *std::max_element(y.begin(), y.end());
  j["worst"] = {{"baseline", num(h.larger_is_worse ? wx : -wx)},
                {"candidate", num(h.larger_is_worse ? wy : -wy)},
                {"change", num(difference(wy, wx))}};
  j["verdict"] = ks.p < threshold && worse ? "regressed" : ks.p < threshold && better ? "improved" : "same";
  return j;
}

json rate_json(long k1, long n1, long k2, long n2, double threshold) {
  const auto rate = [](long k, long n) {
    return n > 0 ? num(static_cast<double>(k) / static_cast<double>(n)) : json("nan");
  };
  const double p = fisher_exact(k1, n1, k2, n2);
  const double r1 = n1 > 0 ? static_cast<double>(k1) / static_cast<double>(n1) : 0.0;
  const double r2 = n2 > 0 ? static_cast<double>(k2) / static_cast<double>(n2) : 0.0;
  return {{"baseline", {{"k", k1}, {"n", n1}, {"rate", rate(k1, n1)}}},
          {"candidate", {{"k", k2}, {"n", n2}, {"rate", rate(k2, n2)}}},
          {"change", num(r2 - r1)},
          {"fisher_p", p},
          {"significant", p < threshold},
          {"verdict", p < threshold ? (r2 > r1 ? "regressed" : "improved") : "same"}};
}

json side_json(const Campaign& c) {
  return {{"file", c.path},
          {"seed", std::to_string(c.id.seed)},
          {"samples", c.id.samples},
          {"done", c.done},
          {"complete_trajectories", c.complete.size()}};
}

} // namespace

json compare_campaigns(const std::string& baseline, const std::string& candidate,
                       const CompareOptions& options) {
  if (!(options.alpha > 0.0 && options.alpha < 1.0)) throw std::invalid_argument("alpha must lie in (0, 1)");
  if (options.bootstrap < 1) throw std::invalid_argument("bootstrap must be at least 1");
  const CampaignData da = load_campaign(baseline), db = load_campaign(candidate);
  check_comparable(da, db);
  const Campaign a = summarize(da), b = summarize(db);
  const double threshold = options.alpha / test_count();
  json out;
  out["baseline"] = side_json(a);
  out["candidate"] = side_json(b);
  out["design"] = a.id.design;
  out["alpha"] = options.alpha;
  out["tests"] = test_count();
  out["threshold"] = threshold;
  out["bootstrap"] = {{"resamples", options.bootstrap},
                      {"seed", std::to_string(options.seed)},
                      {"level", kIntervalLevel},
                      {"method", "percentile, both campaigns resampled independently"}};
  out["ks_p_value"] = "exact (interleaving count) when n m <= 1e6, else the asymptotic Kolmogorov "
                      "distribution with Stephens' small-sample correction";
  out["orientation"] = "candidate - baseline, positive = worse (low-is-bad metrics negated)";
  json metrics = json::object();
  bool regressed = false, improved = false;
  int k = 0; // index among the compared headlines, as summarize() stores them
  for (const Headline& h : kHeadlines) {
    if (!h.compared) continue;
    json m = metric_json(h, a.headline[static_cast<size_t>(k)], b.headline[static_cast<size_t>(k)], options,
                         options.seed + static_cast<std::uint64_t>(k), threshold);
    regressed |= m["verdict"] == "regressed";
    improved |= m["verdict"] == "improved";
    metrics[h.name] = std::move(m);
    ++k;
  }
  out["metrics"] = metrics;
  json rates = json::object();
  rates["failure_rate"] = rate_json(a.done - a.ok, a.done, b.done - b.ok, b.done, threshold);
  rates["mu_exceedance_rate"] = rate_json(a.mu_exceed, static_cast<long>(a.complete.size()), b.mu_exceed,
                                          static_cast<long>(b.complete.size()), threshold);
  rates["mu_exceedance_rate"]["mu_limit"] = a.mu_limit;
  for (const auto& [name, r] : rates.items()) {
    regressed |= r["verdict"] == "regressed";
    improved |= r["verdict"] == "improved";
  }
  out["rates"] = rates;
  out["verdict"] = regressed ? "regressed" : improved ? "improved" : "same";
  std::ostringstream fa;
  fa << "false-alarm rate <= " << options.alpha << ": each of the " << test_count()
     << " tests (KS per metric, Fisher per rate) must reject at alpha/" << test_count() << " = " << threshold
     << " (Bonferroni) for a verdict other than same";
  out["false_alarm_rate"] = options.alpha;
  out["statement"] = fa.str();
  return out;
}

namespace {

std::string fmt(const json& v, int precision = 3) {
  return json_text(v, precision);
}

} // namespace

std::string compare_markdown(const json& c) {
  std::ostringstream md;
  md << "# Campaign comparison\n\nBaseline `" << c["baseline"]["file"].get<std::string>() << "` (seed "
     << c["baseline"]["seed"].get<std::string>() << ", " << c["baseline"]["complete_trajectories"]
     << " complete of " << c["baseline"]["done"] << " done), candidate `"
     << c["candidate"]["file"].get<std::string>() << "` (seed " << c["candidate"]["seed"].get<std::string>()
     << ", " << c["candidate"]["complete_trajectories"] << " complete of " << c["candidate"]["done"]
     << " done).\n\n";
  md << "| metric | n (base/cand) | KS D | KS p | q50 shift [CI] | q90 shift [CI] | q99 shift [CI] | worst "
        "change | verdict |\n|---|---|---|---|---|---|---|---|---|\n";
  for (const auto& [name, m] : c["metrics"].items()) {
    md << "| " << name << (m["larger_is_worse"].get<bool>() ? "" : " (low is bad)") << " | "
       << m["n_baseline"] << "/" << m["n_candidate"] << " | ";
    if (!m.contains("ks")) {
      md << "- | - | - | - | - | - | " << m["verdict"].get<std::string>() << " |\n";
      continue;
    }
    md << fmt(m["ks"]["d"]) << " | " << fmt(m["ks"]["p"]) << (m["ks"]["significant"].get<bool>() ? "*" : "");
    for (const json& q : m["quantile_shifts"])
      md << " | " << fmt(q["shift"]) << " [" << fmt(q["ci"][0]) << ", " << fmt(q["ci"][1]) << "]";
    md << " | " << fmt(m["worst"]["change"]) << " | " << m["verdict"].get<std::string>() << " |\n";
  }
  md << "\nShifts and changes are candidate - baseline in the metric's unit, positive = worse (for "
        "low-is-bad "
        "metrics the 50/10/1 % quantiles, sign flipped); intervals: "
     << 100 * c["bootstrap"]["level"].get<double>() << " % percentile bootstrap, "
     << c["bootstrap"]["resamples"] << " resamples; * KS p below the threshold " << fmt(c["threshold"])
     << ".\n\n| rate | baseline | candidate | change | Fisher p | verdict |\n|---|---|---|---|---|---|\n";
  for (const auto& [name, r] : c["rates"].items()) {
    md << "| " << name << (r.contains("mu_limit") ? " (mu > " + fmt(r["mu_limit"]) + ")" : "") << " | "
       << r["baseline"]["k"] << "/" << r["baseline"]["n"] << " | " << r["candidate"]["k"] << "/"
       << r["candidate"]["n"] << " | " << fmt(r["change"]) << " | " << fmt(r["fisher_p"]) << " | "
       << r["verdict"].get<std::string>() << " |\n";
  }
  md << "\n**Verdict: " << c["verdict"].get<std::string>() << "** (" << c["statement"].get<std::string>()
     << ").\n";
  return md.str();
}

} // namespace bipedmc
