#include "campaign/report.hpp"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <limits>
#include <sstream>

#include "campaign/campaign_file.hpp"
#include "campaign/headline.hpp"
#include "uq/statistics.hpp"
#include "campaign/worst_case_search.hpp"
#include "io/study_file.hpp"

namespace bipedmc {

namespace {

using json = nlohmann::ordered_json;
constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();

json num(double v) {
  return json_number(v);
}

struct CampaignData {
  long n = 0;
  std::vector<std::int64_t> status;
  std::vector<double> pert; ///< n x kNumSampled
  std::array<std::vector<double>, kNumMetrics> metric;
  std::vector<std::string> messages;
  StudyConfig study;
  CampaignIdentity id;

  double at(Metric m, long i, int col = 0) const {
    return metric[m][static_cast<size_t>(i * kMetrics[m].cols + col)];
  }
  bool complete(long i) const {
    const std::int64_t s = status[static_cast<size_t>(i)];
    return s == static_cast<std::int64_t>(SimStatus::kOk) ||
           s == static_cast<std::int64_t>(SimStatus::kContactLost);
  }
  std::array<double, kNumSampled> sample(long i) const {
    std::array<double, kNumSampled> v{};
    std::copy(pert.begin() + i * kNumSampled, pert.begin() + (i + 1) * kNumSampled, v.begin());
    return v;
  }
};

CampaignData load(const std::string& path) {
  CampaignData d;
  const CampaignFile f = CampaignFile::open_read(path);
  {
    const H5Group root = f.file().root();
    const std::string layout = root.has_attribute("metrics") ? root.read_string_attribute("metrics") : "";
    if (layout != metric_layout()) {
      throw CampaignMismatch(path + " was written by a bipedmc with another set of metrics (" +
                             (layout.empty() ? std::string("before the metric list was recorded") : layout) +
                             "): run the campaign again to report on it (compare still reads it)");
    }
  }
  d.n = f.samples();
  d.id = f.identity();
  d.status = f.read_all_status();
  d.pert = f.read_perturbations(0, d.n);
  d.messages = f.read_messages(0, d.n);
  for (int m = 0; m < kNumMetrics; ++m)
    d.metric[static_cast<size_t>(m)] = f.read_metric(kMetrics[m], 0, d.n);
  const H5Group root = f.file().root();
  d.study = parse_study(root.read_string_attribute("study_text"), root.read_string_attribute("study_path"));
  return d;
}

/// Headline value h of sample i.
double value(const CampaignData& d, const Headline& h, long i) {
  return headline_value(h, &d.metric[h.metric][static_cast<size_t>(i * kMetrics[h.metric].cols)]);
}

double max_over(const CampaignData& d, Metric m, long i) {
  double v = -std::numeric_limits<double>::infinity();
  for (int c = 0; c < kMetrics[m].cols; ++c)
    v = std::max(v, d.at(m, i, c));
  return v;
}
double min_over(const CampaignData& d, Metric m, long i) {
  double v = std::numeric_limits<double>::infinity();
  for (int c = 0; c < kMetrics[m].cols; ++c)
    v = std::min(v, d.at(m, i, c));
  return v;
}
json sample_json(const CampaignData& d, long i) {
  json params = json::object();
  const auto v = d.sample(i);
  for (int c = 0; c < kNumSampled; ++c) {
    if (v[static_cast<size_t>(c)] != 0.0)
      params[kSampledNames[static_cast<size_t>(c)]] = v[static_cast<size_t>(c)];
  }
  return {{"index", i}, {"values", params}};
}

json headline_json(const CampaignData& d, const Headline& h, const std::vector<long>& complete,
                   double level) {
  std::vector<double> values;
  long worst = -1;
  double worst_v = kNaN;
  for (long i : complete) {
    const double v = value(d, h, i);
    if (std::isnan(v)) continue;
    values.push_back(v);
    if (worst < 0 || (h.larger_is_worse ? v > worst_v : v < worst_v)) worst = i, worst_v = v;
  }
  json j = {{"units", h.units}, {"larger_is_worse", h.larger_is_worse}, {"n", values.size()}};
  if (values.empty()) return j;
  j["worst"] = num(worst_v);
  j["worst_sample"] = sample_json(d, worst);
  const std::vector<double> sorted = stats::sorted_finite_or_inf(values);
  json q = json::array();
  for (double p : {0.5, 0.9, 0.99}) {
    const double pq = h.larger_is_worse ? p : 1.0 - p;
    const stats::QuantileEstimate e = stats::quantile_with_ci(sorted, pq, level);
    q.push_back({{"p", pq},
                 {"value", num(e.value)},
                 {"ci", {num(e.lo), num(e.hi)}},
                 {"coverage", e.coverage},
                 {"bounded", e.bounded}});
  }
  j["quantiles"] = q;
  return j;
}

json sensitivity_json(const CampaignData& d, const Headline& h, const std::vector<long>& complete,
                      const std::vector<int>& coords) {
  std::vector<long> rows;
  for (long i : complete) {
    if (!std::isnan(value(d, h, i))) rows.push_back(i);
  }
  const auto k = static_cast<Eigen::Index>(coords.size());
  json j = json::object();
  if (rows.size() < static_cast<size_t>(k) + 3) return j;
  Eigen::MatrixXd X(static_cast<Eigen::Index>(rows.size()), k);
  Eigen::VectorXd y(static_cast<Eigen::Index>(rows.size()));
  std::vector<double> yv(rows.size());
  for (size_t r = 0; r < rows.size(); ++r) {
    for (Eigen::Index c = 0; c < k; ++c)
      X(static_cast<Eigen::Index>(r), c) =
          d.pert[static_cast<size_t>(rows[r] * kNumSampled + coords[static_cast<size_t>(c)])];
    yv[r] = value(d, h, rows[r]);
    y[static_cast<Eigen::Index>(r)] = yv[r];
  }
  const Eigen::VectorXd prcc = stats::prcc(X, y);
  json sp = json::object(), pr = json::object();
  std::vector<std::pair<double, std::string>> order;
  for (Eigen::Index c = 0; c < k; ++c) {
    const std::string name = kSampledNames[static_cast<size_t>(coords[static_cast<size_t>(c)])];
    std::vector<double> xc(rows.size());
    for (size_t r = 0; r < rows.size(); ++r)
      xc[r] = X(static_cast<Eigen::Index>(r), c);
    const double rho = stats::spearman(xc, yv);
    sp[name] = num(rho);
    pr[name] = num(prcc[c]);
    order.emplace_back(std::isnan(prcc[c]) ? (std::isnan(rho) ? 0.0 : std::abs(rho)) : std::abs(prcc[c]),
                       name);
  }
  std::stable_sort(order.begin(), order.end(),
                   [](const auto& a, const auto& b) { return a.first > b.first; });
  json ranking = json::array();
  for (const auto& [score, name] : order)
    ranking.push_back(name);
  j["spearman"] = sp;
  j["prcc"] = pr;
  j["ranking"] = ranking;
  return j;
}

/// k of n with its Clopper-Pearson interval; with n = 0 there is nothing to estimate (nan).
json proportion_json(long k, long n, double level) {
  if (n == 0) return {{"k", 0}, {"n", 0}, {"estimate", "nan"}, {"ci", {"nan", "nan"}}, {"level", level}};
  const stats::Proportion p = stats::clopper_pearson(k, n, level);
  return {{"k", p.k}, {"n", p.n}, {"estimate", p.estimate}, {"ci", {p.lo, p.hi}}, {"level", p.level}};
}

/// Tracking error relative to the boundary-layer bound 2 eps / (e Lambda), worst coordinate.
double tracking_ratio(const StudyConfig& study, const SampleMetrics& m) {
  double r = kNaN;
  for (int i = 0; i < kNumCoords; ++i) {
    const double bound = 2.0 * study.controller.epsilon[i] / (std::exp(1.0) * study.controller.Lambda[i]);
    const double v = m.at(kMaxAbsE, i) / bound;
    if (!std::isnan(v)) r = std::isnan(r) ? v : std::max(r, v);
  }
  return r;
}

json search_json(const CampaignData& d, const std::vector<long>& complete, const ReportOptions& options) {
  const StudyConfig& study = d.study;
  const Sampler sampler(study.campaign.design, study.uncertainty, d.n, d.id.seed);
  const int threads = options.threads > 0 ? options.threads : omp_get_max_threads();
  struct Objective {
    const char* name;
    const char* description;
    SearchObjective f;
  };
  const Objective objectives[] = {
      {"tracking_ratio",
       "max_i max|e_i| / (2 eps_i / (e Lambda_i)), the tracking error relative to its bound",
       [&study](const SampleMetrics& m) { return tracking_ratio(study, m); }},
      {"mu_required", "required friction coefficient",
       [](const SampleMetrics& m) { return m.at(kMuRequired); }},
  };
  json out = json::object();
  for (const Objective& obj : objectives) {
    // Objective value of every complete sample, from the stored metrics.
    std::vector<std::pair<double, long>> ranked;
    for (long i : complete) {
      SampleMetrics m;
      for (int mm = 0; mm < kNumMetrics; ++mm)
        for (int c = 0; c < kMetrics[mm].cols; ++c)
          m.at(static_cast<Metric>(mm), c) = d.at(static_cast<Metric>(mm), i, c);
      const double v = obj.f(m);
      if (std::isfinite(v)) ranked.emplace_back(v, i);
    }
    std::stable_sort(ranked.begin(), ranked.end(),
                     [](const auto& a, const auto& b) { return a.first > b.first; });
    json runs = json::array();
    double sampled_max = ranked.empty() ? kNaN : ranked.front().first, found_max = sampled_max;
    const int starts = std::min<int>(study.campaign.worst_case_starts, static_cast<int>(ranked.size()));
    for (int s = 0; s < starts; ++s) {
      const long i = ranked[static_cast<size_t>(s)].second;
      const SearchResult r =
          worst_case_search(study, sampler, i, d.sample(i), ranked[static_cast<size_t>(s)].first, obj.f,
                            study.campaign.worst_case_evaluations, threads);
      json best = json::object();
      for (int c = 0; c < kNumSampled; ++c) {
        if (r.best[static_cast<size_t>(c)] != 0.0)
          best[kSampledNames[static_cast<size_t>(c)]] = r.best[static_cast<size_t>(c)];
      }
      runs.push_back({{"start_sample", i},
                      {"start_value", num(r.start_value)},
                      {"best_value", num(r.best_value)},
                      {"evaluations", r.evaluations},
                      {"best_values", best}});
      found_max = std::max(found_max, r.best_value);
    }
    out[obj.name] = {{"description", obj.description},
                     {"sampled_max", num(sampled_max)},
                     {"searched_max", num(found_max)},
                     {"runs", runs}};
  }
  return out;
}

} // namespace

json make_report(const std::string& campaign_file, const ReportOptions& options) {
  const CampaignData d = load(campaign_file);
  std::vector<long> complete;
  std::array<long, kNumSimStatus> counts{};
  long done = 0;
  for (long i = 0; i < d.n; ++i) {
    const std::int64_t s = d.status[static_cast<size_t>(i)];
    if (s == kStatusPending) continue;
    ++done;
    if (s >= 0 && s < kNumSimStatus) ++counts[static_cast<size_t>(s)];
    if (d.complete(i)) complete.push_back(i);
  }
  json report;
  report["file"] = campaign_file;
  report["study_name"] = d.study.name;
  report["study_hash"] = d.id.study_hash;
  report["seed"] = std::to_string(d.id.seed);
  report["design"] = d.id.design;
  report["mode"] = to_string(d.study.uncertainty.mode);
  report["side"] = to_string(d.study.uncertainty.side);
  report["samples"] = d.n;
  report["done"] = done;
  report["complete_trajectories"] = complete.size();
  json status = json::object();
  for (int c = 0; c < kNumSimStatus; ++c)
    status[to_string(static_cast<SimStatus>(c))] = counts[static_cast<size_t>(c)];
  report["status"] = status;
  json failures = json::array();
  for (long i = 0; i < d.n && failures.size() < 20; ++i) {
    const std::int64_t s = d.status[static_cast<size_t>(i)];
    if (s > 0)
      failures.push_back({{"index", i},
                          {"status", to_string(static_cast<SimStatus>(s))},
                          {"message", d.messages[static_cast<size_t>(i)]}});
  }
  report["first_failures"] = failures;

  const long ok = counts[static_cast<size_t>(SimStatus::kOk)];
  report["failure_rate"] = proportion_json(done - ok, done, options.level);
  long mu_exceed = 0;
  for (long i : complete)
    mu_exceed += d.at(kMuRequired, i) > d.study.campaign.mu_limit;
  report["mu_limit"] = d.study.campaign.mu_limit;
  report["mu_exceedance_rate"] =
      proportion_json(mu_exceed, static_cast<long>(complete.size()), options.level);
  const long nc = static_cast<long>(complete.size());
  report["probabilistic_worst_case"] = {
      {"n", nc},
      {"delta", options.delta},
      {"epsilon", nc > 0 ? num(stats::worst_case_epsilon(nc, options.delta)) : json("nan")},
      {"statement",
       "with confidence 1 - delta, a new parameter set drawn from the box exceeds the sampled worst "
       "case of a metric with probability at most epsilon = 1 - delta^(1/n)"},
      {"valid_for_design", d.id.design == "random"
                               ? "yes (independent samples)"
                               : "approximate: the bound assumes independent random samples"}};

  json metrics = json::object();
  json sensitivity = json::object();
  std::vector<int> coords;
  {
    const Sampler sampler(d.study.campaign.design, d.study.uncertainty, d.n, d.id.seed);
    coords = sampler.active_coordinates();
  }
  for (const Headline& h : kHeadlines) {
    metrics[h.name] = headline_json(d, h, complete, options.level);
    sensitivity[h.name] = sensitivity_json(d, h, complete, coords);
  }
  report["metrics"] = metrics;
  report["sensitivity"] = sensitivity;

  // Lyapunov summary: does the theory's promise hold in simulation?
  long nu_ok = 0, margin_ok = 0;
  json left_layer = json::array();
  for (long i : complete) {
    const bool nu_below = max_over(d, kNuRealized, i) < 1.0;
    const bool margin_held = min_over(d, kAlphaMargin, i) >= 1.0;
    nu_ok += nu_below;
    margin_ok += margin_held;
    if (margin_held && max_over(d, kSOutsideFraction, i) > 0.0 && left_layer.size() < 50)
      left_layer.push_back(i);
  }
  double kmin = complete.empty() ? kNaN : std::numeric_limits<double>::infinity();
  for (long i : complete)
    kmin = std::min(kmin, min_over(d, kKMinRealized, i));
  report["lyapunov"] = {{"n", nc},
                        {"nu_below_one", nu_ok},
                        {"alpha_margin_at_least_one", margin_ok},
                        {"k_min_realized", num(kmin)},
                        {"k_min_design", d.study.controller.k_min},
                        {"margin_held_but_left_boundary_layer", left_layer}};
  // Friction: what the feet need against what the centre-of-mass motion alone imposes.
  {
    std::vector<double> mu, bound, excess;
    for (long i : complete) {
      const double m = d.at(kMuRequired, i), b = d.at(kMuComBound, i);
      if (!std::isfinite(m) || !std::isfinite(b)) continue;
      mu.push_back(m);
      bound.push_back(b);
      if (b > 0.0) excess.push_back(m / b - 1.0);
    }
    const auto median = [](std::vector<double> v) {
      if (v.empty()) return json("nan");
      const auto mid = v.begin() + static_cast<std::ptrdiff_t>(v.size() / 2);
      std::nth_element(v.begin(), mid, v.end());
      if (v.size() % 2 == 1) return json(*mid);
      return json(0.5 * (*mid + *std::max_element(v.begin(), mid)));
    };
    const auto worst = [](const std::vector<double>& v) {
      return v.empty() ? json("nan") : json(*std::max_element(v.begin(), v.end()));
    };
    report["friction"] = {
        {"distribution", to_string(d.study.controller.distribution)},
        {"n", mu.size()},
        {"mu_required_median", median(mu)},
        {"mu_required_worst", worst(mu)},
        {"mu_com_bound_median", median(bound)},
        {"mu_com_bound_worst", worst(bound)},
        {"excess_over_bound_median", median(excess)},
        {"excess_over_bound_worst", worst(excess)},
        {"statement",
         "mu_com_bound = |F_x| / F_y of the total ground force M (a_com - g): no split of the load "
         "between the feet can need less (src/control/README.md)"}};
  }
  if (options.search) report["worst_case_search"] = search_json(d, complete, options);
  return report;
}

namespace {

std::string fmt(const json& v, int precision = 4) {
  return json_text(v, precision);
}

} // namespace

std::string report_markdown(const json& r) {
  std::ostringstream md;
  md << "# Robustness report: " << r["study_name"].get<std::string>() << "\n\n";
  md << "Campaign `" << r["file"].get<std::string>() << "`: " << r["samples"] << " samples ("
     << r["design"].get<std::string>() << " design, seed " << r["seed"].get<std::string>() << ", "
     << r["mode"].get<std::string>() << ", " << r["side"].get<std::string>() << " box), " << r["done"]
     << " done, " << r["complete_trajectories"] << " complete trajectories.\n\n";
  md << "| status | samples |\n|---|---|\n";
  for (const auto& [name, count] : r["status"].items())
    md << "| " << name << " | " << count << " |\n";
  const json& fr = r["failure_rate"];
  const json& mr = r["mu_exceedance_rate"];
  md << "\nFailure rate " << fmt(fr["estimate"]) << " (" << fr["k"] << "/" << fr["n"] << ", "
     << 100 * fr["level"].get<double>() << " % Clopper-Pearson interval [" << fmt(fr["ci"][0]) << ", "
     << fmt(fr["ci"][1]) << "]).  ";
  md << "Fraction needing mu > " << fmt(r["mu_limit"]) << ": " << fmt(mr["estimate"]) << " (" << mr["k"]
     << "/" << mr["n"] << ", interval [" << fmt(mr["ci"][0]) << ", " << fmt(mr["ci"][1]) << "]).\n\n";
  const json& pw = r["probabilistic_worst_case"];
  md << "Probabilistic worst case: with confidence " << 1.0 - pw["delta"].get<double>()
     << ", a new parameter set exceeds a "
     << "sampled worst case with probability at most " << fmt(pw["epsilon"]) << " (n = " << pw["n"] << "; "
     << pw["valid_for_design"].get<std::string>() << ").\n\n";

  md << "## Headline metrics\n\n| metric | unit | worst | sample | q50 [CI] | q90 [CI] | q99 [CI] "
        "|\n|---|---|---|---|---|---|---|\n";
  for (const auto& [name, m] : r["metrics"].items()) {
    if (!m.contains("worst")) continue;
    md << "| " << name << (m["larger_is_worse"].get<bool>() ? "" : " (low is bad)") << " | "
       << m["units"].get<std::string>() << " | " << fmt(m["worst"]) << " | " << m["worst_sample"]["index"];
    for (const json& q : m["quantiles"])
      md << " | " << fmt(q["value"]) << " [" << fmt(q["ci"][0], 3) << ", " << fmt(q["ci"][1], 3) << "]"
         << (q["bounded"].get<bool>() ? "" : "*");
    md << " |\n";
  }
  md << "\nQuantiles of the bad tail (for \"low is bad\" metrics the 50/10/1 % quantiles); intervals are "
        "distribution-free"
        " order-statistic intervals at 95 %; * marks an interval that N cannot make reach that level.\n\n";

  md << "## Lyapunov conditions (20)-(21) along the trajectories\n\n";
  const json& ly = r["lyapunov"];
  md << "- samples with realized nu_i < 1 for all i: " << ly["nu_below_one"] << " of " << ly["n"] << "\n";
  md << "- samples with alpha margin >= 1 for all i: " << ly["alpha_margin_at_least_one"] << " of " << ly["n"]
     << "\n";
  const auto worst_of = [&r](const char* name) {
    const json& m = r["metrics"][name];
    if (!m.contains("worst")) return std::string("none (no complete trajectory)");
    return fmt(m["worst"]) + " (sample " + m["worst_sample"]["index"].dump() + ")";
  };
  md << "- worst realized nu: " << worst_of("nu_realized")
     << "; worst alpha margin: " << worst_of("alpha_margin") << "\n";
  md << "- realized K_min (min diagonal of C C_hat^-): " << fmt(ly["k_min_realized"]) << " (design assumes "
     << fmt(ly["k_min_design"]) << ")\n";
  md << "- samples where the margin held but |s| left the boundary layer: "
     << ly["margin_held_but_left_boundary_layer"].size()
     << (ly["margin_held_but_left_boundary_layer"].empty()
             ? ""
             : " " + ly["margin_held_but_left_boundary_layer"].dump())
     << "\n\n";

  if (r.contains("friction")) {
    const json& fr = r["friction"];
    md << "## Friction\n\n";
    md << "- torque distribution: " << fr["distribution"].get<std::string>() << "\n";
    md << "- required mu: median " << fmt(fr["mu_required_median"]) << ", worst "
       << fmt(fr["mu_required_worst"]) << "\n";
    md << "- centre-of-mass lower bound |F_x|/F_y of the total ground force (no split between the feet needs "
          "less): median "
       << fmt(fr["mu_com_bound_median"]) << ", worst " << fmt(fr["mu_com_bound_worst"]) << "\n";
    md << "- required mu above that bound, per sample: median +"
       << (fr["excess_over_bound_median"].is_number()
               ? fmt(100.0 * fr["excess_over_bound_median"].get<double>(), 3)
               : fmt(fr["excess_over_bound_median"]))
       << " %, worst +"
       << (fr["excess_over_bound_worst"].is_number()
               ? fmt(100.0 * fr["excess_over_bound_worst"].get<double>(), 3)
               : fmt(fr["excess_over_bound_worst"]))
       << " % (distribution = \"friction_optimal\" plans the split to meet it)\n\n";
  }
  md << "## Sensitivity (partial rank correlation, top 5 per metric)\n\n| metric | most influential "
        "parameters (PRCC) |\n|---|---|\n";
  for (const auto& [name, s] : r["sensitivity"].items()) {
    if (!s.contains("ranking")) continue;
    md << "| " << name << " |";
    int shown = 0;
    for (const json& p : s["ranking"]) {
      if (shown++ == 5) break;
      md << " " << p.get<std::string>() << " (" << fmt(s["prcc"][p.get<std::string>()], 2) << ")";
    }
    md << " |\n";
  }
  if (r.contains("worst_case_search")) {
    md << "\n## Worst-case search\n\n| objective | sampled max | after local search | evaluations "
          "|\n|---|---|---|---|\n";
    for (const auto& [name, s] : r["worst_case_search"].items()) {
      int evals = 0;
      for (const json& run : s["runs"])
        evals += run["evaluations"].get<int>();
      md << "| " << name << " | " << fmt(s["sampled_max"]) << " | " << fmt(s["searched_max"]) << " | "
         << evals << " |\n";
    }
    md << "\nA compass search over the parameter box from the worst samples (src/campaign/README.md).\n";
  }
  if (!r["first_failures"].empty()) {
    md << "\n## First failed samples\n\n| sample | status | reason |\n|---|---|---|\n";
    for (const json& f : r["first_failures"])
      md << "| " << f["index"] << " | " << f["status"].get<std::string>() << " | "
         << f["message"].get<std::string>() << " |\n";
  }
  return md.str();
}

} // namespace bipedmc
