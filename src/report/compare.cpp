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

#include "campaign/campaign_columns.hpp"
#include "campaign/campaign_data.hpp"
#include "campaign/campaign_file.hpp"
#include "campaign/sample_metrics.hpp"
#include "report/headline.hpp"
#include "requirements/requirements.hpp"
#include "sim/simulation_result.hpp"
#include "uq/statistics.hpp"

namespace bipedmc {

namespace {

using json = nlohmann::ordered_json;

json num(double v) {
  return json_number(v);
}

/// Tests of the verdict: one per headline metric (signed-rank or KS), one per rate.
/// The tests of the verdict: the headlines in compare's regression test (Headline::compared),
/// and the two rates.
int verdict_tests() {
  int n = 2;
  for (const Headline& h : kHeadlines)
    n += h.compared ? 1 : 0;
  return n;
}
constexpr double kIntervalLevel = 0.95;
const char* const kRateNames[] = {"failure_rate", "mu_exceedance_rate"};

/// What the comparison needs of one campaign, per sample (index = sample index); the headline
/// values and the sampled values are read from `columns` when needed, one headline at a time.
struct Campaign {
  const CampaignColumns* columns = nullptr;
  std::string path;
  CampaignIdentity id;
  long n = 0, done = 0, ok = 0, mu_exceed = 0, complete = 0;
  double mu_limit = 0.0;
  std::vector<signed char> failed; ///< -1 pending, else status != ok
  /// -1 pending or without a controller (design failure), else mu > mu_limit: a closed-loop
  /// failure counts as an exceedance (censored: a slip needed more than the ground has).
  std::vector<signed char> exceed;
};

/// The headline values of the samples that ended ok, oriented (larger = worse), NaN for the
/// others: the headline tests compare them; the failures enter through the two rates.
std::vector<double> headline_values(const Campaign& c, const Headline& h) {
  const CampaignColumns& cols = *c.columns;
  const std::vector<double>& column = cols.metric(h.metric);
  std::vector<double> v(static_cast<size_t>(c.n), std::numeric_limits<double>::quiet_NaN());
  for (long i : cols.ok_rows()) {
    const double x = headline_value(h, &column[static_cast<size_t>(i * kMetrics[h.metric].cols)]);
    if (!std::isnan(x)) v[static_cast<size_t>(i)] = h.larger_is_worse ? x : -x;
  }
  return v;
}

Campaign summarize(const CampaignColumns& cols) {
  const CampaignData& d = cols.data();
  Campaign c;
  c.columns = &cols;
  c.path = d.path;
  c.id = d.id;
  c.n = d.n;
  c.mu_limit = d.mu_limit();
  c.done = d.counts.done;
  c.ok = d.counts.ok();
  c.complete = static_cast<long>(cols.ok_rows().size());
  c.failed.assign(static_cast<size_t>(d.n), -1);
  c.exceed.assign(static_cast<size_t>(d.n), -1);
  const std::vector<std::int64_t>& status = cols.status();
  for (long i = 0; i < d.n; ++i)
    if (status[static_cast<size_t>(i)] >= 0)
      c.failed[static_cast<size_t>(i)] = status[static_cast<size_t>(i)] != static_cast<int>(SimStatus::kOk);
  const std::vector<double>& mu = cols.metric(kMuRequired);
  for (long i : cols.ok_rows()) {
    const bool e = mu[static_cast<size_t>(i)] > c.mu_limit;
    c.exceed[static_cast<size_t>(i)] = e;
    c.mu_exceed += e;
  }
  for (long i : cols.failed_rows()) {
    c.exceed[static_cast<size_t>(i)] = 1;
    ++c.mu_exceed;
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
  // The sampled values read block by block from both files.
  for (long first = 0; first < a.n; first += kSampleBlockRows) {
    const long count = std::min(kSampleBlockRows, a.n - first);
    const std::vector<double> pa = a.columns->samples(first, count), pb = b.columns->samples(first, count);
    for (long i = first; i < first + count; ++i) {
      if (a.failed[static_cast<size_t>(i)] < 0 || b.failed[static_cast<size_t>(i)] < 0) continue;
      ++p.shared;
      const size_t off = static_cast<size_t>(i - first) * kNumSampled;
      if (std::memcmp(&pa[off], &pb[off], kNumSampled * sizeof(double)) != 0) {
        p.shared = 0;
        p.why = "same seed, design and N but the sampled values of sample " + std::to_string(i) +
                " differ (another sampler version?): independent samples";
        return p;
      }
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
  // Headers: the columns are read one at a time (campaign/campaign_columns.hpp), memory flat
  // in all but the one headline compared and the per-sample flags.
  const CampaignData da = load_campaign_header(baseline), db = load_campaign_header(candidate);
  check_comparable(da, db);
  // The candidate study's [compare] margins (src/report/compare_config.hpp) under those of the
  // command line: emplace keeps a NAME the command line gave.
  CompareOptions options = command_line;
  json from_study = json::object();
  for (const std::string& item : tolerance_items(db.study.compare.tolerance)) {
    const auto [name, t] = parse_tolerance(item, candidate + ": compare.tolerance");
    if (options.tolerances.emplace(name, t).second) from_study[name] = item;
  }
  const CampaignColumns ca(da), cb(db);
  const Campaign a = summarize(ca), b = summarize(cb);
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
  const double threshold = options.alpha / verdict_tests();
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
  out["tests"] = verdict_tests();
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
    if (!h.compared) continue;
    json m =
        metric_json(h, headline_values(a, h), headline_values(b, h), pair.paired, options,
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
  fa << "false-alarm rate <= " << options.alpha << ": each of the " << verdict_tests() << " tests ("
     << (pair.paired ? "signed-rank per metric, McNemar per rate" : "KS per metric, Fisher per rate")
     << ") must reject at alpha/" << verdict_tests() << " = " << threshold
     << " (Bonferroni) for a verdict other than same";
  if (!options.tolerances.empty())
    fa << "; with a tolerance, also the one-sided bound at level 1 - alpha/" << verdict_tests()
       << " must clear the margin";
  out["false_alarm_rate"] = options.alpha;
  out["tolerances_from_study"] = from_study; // the candidate study's [compare] margins that applied
  out["statement"] = fa.str();
  return out;
}

} // namespace bipedmc
