#include "report/report_json.hpp"

#include <cmath>

#include "campaign/sample_metrics.hpp"

namespace bipedmc {

namespace {

using json = nlohmann::ordered_json;

json num(double v) {
  return json_number(v);
}

/// The nonzero sampled values by name.
json values_json(const std::array<double, kNumSampled>& v) {
  json params = json::object();
  for (int c = 0; c < kNumSampled; ++c) {
    if (v[static_cast<size_t>(c)] != 0.0)
      params[kSampledNames[static_cast<size_t>(c)]] = v[static_cast<size_t>(c)];
  }
  return params;
}

json rate_json(const RateEstimate& p) {
  if (p.n == 0) return {{"k", 0}, {"n", 0}, {"estimate", "nan"}, {"ci", {"nan", "nan"}}, {"level", p.level}};
  return {{"k", p.k}, {"n", p.n}, {"estimate", p.estimate}, {"ci", {p.lo, p.hi}}, {"level", p.level}};
}

json headline_json(const HeadlineSummary& m) {
  const Headline& h = *m.headline;
  json j = {{"units", h.units},
            {"larger_is_worse", h.larger_is_worse},
            {"definition", h.definition},
            {"n", m.n},
            {"censored", m.censored}};
  if (m.n == 0) return j;
  j["worst"] = num(m.worst);
  j["worst_status"] = to_string(m.worst_status);
  j["worst_completed"] = num(m.worst_completed);
  j["worst_completed_sample"] = m.worst_completed_sample.index;
  if (m.worst_column >= 0) {
    const std::vector<std::string> names = column_names(kMetrics[h.metric].column_set);
    if (static_cast<size_t>(m.worst_column) < names.size())
      j["worst_column"] = names[static_cast<size_t>(m.worst_column)];
  }
  j["worst_sample"] = {{"index", m.worst_sample.index}, {"values", values_json(m.worst_sample.values)}};
  json q = json::array();
  for (const QuantileRow& e : m.quantiles)
    q.push_back({{"p", e.p},
                 {"value", num(e.value)},
                 {"ci", {num(e.lo), num(e.hi)}},
                 {"coverage", e.coverage},
                 {"bounded", e.bounded},
                 {"one_sided", e.one_sided},
                 // Among the failed samples: not identifiable, only beyond worst_completed.
                 {"censored", m.censored > 0 && std::isinf(e.value) && (e.value > 0) == h.larger_is_worse}});
  j["quantiles"] = q;
  return j;
}

json sensitivity_json(const Sensitivity& s) {
  json j = json::object();
  if (s.constant) j["constant"] = true; // the same value in every sample: no ranking
  if (!s.computed) return j;
  json sp = json::object(), pr = json::object(), ranking = json::array();
  for (size_t c = 0; c < s.coords.size(); ++c) {
    const char* name = coordinate_name(s.coords[c]);
    sp[name] = num(s.spearman[c]);
    pr[name] = num(s.prcc[c]);
  }
  for (int c : s.ranking)
    ranking.push_back(coordinate_name(c));
  j["spearman"] = sp;
  j["prcc"] = pr;
  j["ranking"] = ranking;
  return j;
}

json search_json(const WorstCaseSearch& search) {
  json out = json::object();
  for (const WorstCaseObjective& o : search.objectives) {
    json runs = json::array();
    for (const WorstCaseRun& r : o.runs)
      runs.push_back({{"start_sample", r.start_sample},
                      {"start_corner", r.start_corner},
                      {"start_value", num(r.start_value)},
                      {"start_status", to_string(r.start_status)},
                      {"best_value", num(r.best_value)},
                      {"best_status", to_string(r.best_metrics.status)},
                      {"best_message", r.best_message},
                      {"evaluations", r.evaluations},
                      {"best_values", values_json(r.best)}});
    out[o.name] = {
        {"description", o.description},
        {"sampled_max", num(o.sampled_max)},
        {"sampled_failures", o.sampled_failures},
        {"searched_max", num(o.searched_max)},
        {"basis", "every point ranked with the contact held (its uncensored value); statuses as it runs"},
        {"runs", runs}};
    if (o.corner_best >= 0) {
      out[o.name]["corner_max"] = num(o.corner_max);
      out[o.name]["corner_best"] = o.corner_best;
    }
  }
  return out;
}

/// A median or worst value of the friction summary: a number, "inf" (contact lost) or "nan"
/// (no sample), as every other number of the report (json_number).
json maybe(double v) {
  return json_number(v);
}

template <class V> json vec_json(const V& v) {
  json out = json::array();
  for (Eigen::Index k = 0; k < v.size(); ++k)
    out.push_back(num(v[k]));
  return out;
}

/// What the campaign tested: the box, the initial-state bounds, the gains and the
/// boundary-layer bound they promise (SI units).
json study_json(const RobustnessReport& r) {
  const UncertaintyConfig& u = r.study.uncertainty;
  const ControllerConfig& c = r.study.controller;
  json gains = {{"Lambda", vec_json(c.Lambda)},
                {"epsilon", vec_json(c.epsilon)},
                {"sigma", vec_json(c.sigma)},
                {"eta", vec_json(c.eta)},
                {"k_min", c.k_min},
                {"switching", to_string(c.switching)},
                {"distribution", to_string(c.distribution)}};
  if (c.alpha_from_epsilon)
    gains["alpha"] = "designed per sample by (21), safety " + json_text(json_number(c.alpha_safety), 6);
  else
    gains["alpha"] = vec_json(c.alpha);
  return {{"box",
           {{"mode", to_string(u.mode)},
            {"side", to_string(u.side)},
            {"m", vec_json(u.bound.m)},
            {"I", vec_json(u.bound.I)},
            {"l", vec_json(u.bound.l)},
            {"d", vec_json(u.bound.d)},
            {"p_error", vec_json(u.p_error_bound)},
            {"p_dot_error", vec_json(u.p_dot_error_bound)}}},
          {"gains", gains},
          {"boundary_layer_bound", vec_json(r.boundary_layer_bound)},
          {"boundary_layer_bound_statement",
           "2 eps_i / (e Lambda_i) [m, m, rad]: |s_i| <= eps_i keeps |e_i| within it"}};
}

json requirements_json(const RequirementResults& q) {
  json list = json::array();
  for (size_t k = 0; k < q.list.size(); ++k) {
    const Requirement& e = q.list[k];
    const long met = q.met[k];
    json item = {{"name", e.name},
                 {"condition", e.condition},
                 {"limit", num(e.limit)},
                 {"units", e.units},
                 {"met", met},
                 {"n", q.done - q.design_failures},
                 {"rate", q.done > q.design_failures ? num(static_cast<double>(met) /
                                                           static_cast<double>(q.done - q.design_failures))
                                                     : json("nan")}};
    list.push_back(item);
  }
  json j = {{"requirements", list},
            {"done", q.done},
            {"design_failures", q.design_failures},
            {"all_met", q.all_met},
            {"attribution",
             "a failed sample breaks the requirement its failure belongs to (slip: mu_required; "
             "contact_lost: mu_required, min_normal_force, contact_kept; other closed-loop and "
             "design failures: all) and is judged on the others by its values up to the "
             "failure; each requirement's n excludes the design failures"}};
  if (!q.has_target) return j;
  const YieldVerdict& v = q.verdict;
  j["verdict"] = {
      {"verdict", to_string(v.verdict)},
      {"yield", num(v.estimate)},
      {"ci", {num(v.lo), num(v.hi)}},
      {"level", v.level},
      {"target", v.target},
      {"more_samples", v.more_samples},
      {"rule", "pass when the Clopper-Pearson interval of the yield lies at or above the target, fail when "
               "it lies below, inconclusive otherwise"}};
  return j;
}

} // namespace

json report_json(const RobustnessReport& r) {
  json report;
  report["file"] = r.file;
  report["study_name"] = r.study_name;
  report["study_hash"] = r.study_hash;
  report["seed"] = r.seed;
  report["design"] = r.design;
  report["mode"] = r.mode;
  report["side"] = r.side;
  report["distribution"] = r.distribution;
  report["study"] = study_json(r);
  report["samples"] = r.samples;
  report["done"] = r.done;
  report["complete_trajectories"] = r.complete_trajectories;
  if (!r.missing_metrics.empty()) report["missing_metrics"] = r.missing_metrics;
  json status = json::object();
  for (int c = 0; c < kNumSimStatus; ++c)
    status[to_string(static_cast<SimStatus>(c))] = r.status[static_cast<size_t>(c)];
  report["status"] = status;
  json failures = json::array();
  for (const FailedSample& f : r.first_failures)
    failures.push_back({{"index", f.index}, {"status", to_string(f.status)}, {"message", f.message}});
  report["first_failures"] = failures;
  report["failure_rate"] = rate_json(r.failure_rate);
  report["design_failure_rate"] = rate_json(r.design_failure_rate);
  report["closed_loop_failure_rate"] = rate_json(r.closed_loop_failure_rate);
  report["mu_limit"] = r.mu_limit;
  report["mu_exceedance_rate"] = rate_json(r.mu_exceedance_rate);
  report["probabilistic_worst_case"] = {
      {"n", r.worst_case_n},
      {"delta", r.delta},
      {"epsilon", r.worst_case_n > 0 ? num(r.epsilon) : json("nan")},
      {"statement",
       "with confidence 1 - delta, a new parameter set drawn from the box exceeds the sampled worst "
       "case of a metric with probability at most epsilon = 1 - delta^(1/n)"},
      {"valid_for_design", r.valid_for_design}};
  json metrics = json::object(), sensitivity = json::object();
  for (size_t k = 0; k < kHeadlines.size(); ++k) {
    metrics[kHeadlines[k].name] = headline_json(r.metrics[k]);
    sensitivity[kHeadlines[k].name] = sensitivity_json(r.sensitivity[k]);
  }
  report["metrics"] = metrics;
  report["sensitivity"] = sensitivity;
  const LyapunovSummary& ly = r.lyapunov;
  json left_layer = json::array();
  for (long i : ly.margin_held_but_left_layer)
    left_layer.push_back(i);
  report["lyapunov"] = {{"n", ly.n},
                        {"failed", ly.failed},
                        {"nu_below_one", ly.nu_below_one},
                        {"alpha_margin_at_least_one", ly.alpha_margin_at_least_one},
                        {"k_min_realized", num(ly.k_min_realized)},
                        {"k_min_design", ly.k_min_design},
                        {"margin_held_but_left_boundary_layer", left_layer}};
  const FrictionSummary& fr = r.friction;
  report["friction"] = {
      {"distribution", fr.distribution},
      {"n", fr.n},
      {"contact_lost", fr.contact_lost},
      {"slip", fr.slip},
      {"failed", fr.failed},
      {"mu_required_worst_completed", maybe(fr.mu_required_worst_completed)},
      {"mu_required_median", maybe(fr.mu_required_median)},
      {"mu_required_worst", maybe(fr.mu_required_worst)},
      {"mu_com_bound_median", maybe(fr.mu_com_bound_median)},
      {"mu_com_bound_worst", maybe(fr.mu_com_bound_worst)},
      {"excess_over_bound_median", maybe(fr.excess_median)},
      {"excess_over_bound_worst", maybe(fr.excess_worst)},
      {"statement",
       "mu_com_bound = |F_x| / F_y of the total ground force M (a_com - g): no split of the load "
       "between the feet can need less (src/control/README.md)"}};
  if (r.search_section == SearchSection::kStored) {
    report["worst_case_search"] = search_json(r.search);
    if (r.search.method != "compass") { // this version's search: the method and the corners
      report["worst_case_method"] = r.search.method;
      json corners = json::array();
      for (const WorstCaseCorner& c : r.search.corners)
        corners.push_back(
            {{"label", c.label},
             {"values", values_json(c.point)},
             {"status", r.search.has_status ? json(to_string(c.metrics.status)) : json("not stored")},
             {"message", c.message}});
      report["worst_case_corners"] = corners;
    }
  }
  if (!r.requirements.list.empty()) report["requirements"] = requirements_json(r.requirements);
  return report;
}

} // namespace bipedmc
