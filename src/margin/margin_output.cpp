// The margin result as JSON (margin file) and as a markdown summary (src/margin/README.md).
#include <cmath>
#include <cstdio>
#include <sstream>

#include <nlohmann/json.hpp>

#include "margin/margin.hpp"

namespace bipedmc::margin {

namespace {

using Json = nlohmann::ordered_json;

/// +inf (no failure up to the cap) and NaN are written as null.
Json num(double x) {
  return std::isfinite(x) ? Json(x) : Json(nullptr);
}

std::string fmt(double x, int digits = 3) {
  if (x == kInf) return "inf";
  char buf[64];
  std::snprintf(buf, sizeof buf, "%.*g", digits, x);
  return buf;
}

Json point_json(const std::array<double, kNumSampled>& v) {
  Json j = Json::object();
  for (int i = 0; i < kNumSampled; ++i)
    j[kSampledNames[static_cast<size_t>(i)]] = v[static_cast<size_t>(i)];
  return j;
}

Json check_json(const std::vector<Requirement>& reqs, const PointCheck& c) {
  Json met = Json::object();
  Json values = Json::object();
  for (size_t r = 0; r < reqs.size(); ++r) {
    met[reqs[r].name] = c.met.empty() ? false : static_cast<bool>(c.met[r]);
    values[reqs[r].name] = num(requirement_value(reqs[r], c.metrics));
  }
  return {{"status", to_string(c.metrics.status)},
          {"message", c.message},
          {"all_met", c.all_met},
          {"first_failed",
           c.first_failed >= 0 ? Json(reqs[static_cast<size_t>(c.first_failed)].name) : Json(nullptr)},
          {"failure_mode", failure_mode(reqs, c)},
          {"met", met},
          {"values", values},
          {"point", point_json(c.point)}};
}

Json bracket_json(const Bracket& b) {
  Json steps = Json::array();
  for (const BisectionStep& s : b.steps)
    steps.push_back({{"k", s.k}, {"pass", s.pass}});
  return {{"k_pass", b.k_pass}, {"k_fail", num(b.k_fail)},  {"cap", num(b.cap)},
          {"capped", b.capped}, {"below_min", b.below_min}, {"steps", steps}};
}

Json box_json(const UncertaintyConfig& u) {
  const auto b = sampled_bounds(u);
  Json j = Json::object();
  for (int i = 0; i < kNumSampled; ++i)
    j[kSampledNames[static_cast<size_t>(i)]] = b[static_cast<size_t>(i)];
  return {{"side", to_string(u.side)}, {"bounds", j}};
}

Json axis_json(const std::vector<Requirement>& reqs, const AxisMargin& a) {
  Json j = {{"axis", a.axis},
            {"unit_box", box_json(a.unit_box)},
            {"cap", num(a.cap)},
            {"cap_reason", a.cap_reason}};
  Json det = {{"bracket", bracket_json(a.det)}};
  Json levels = Json::array();
  for (const DeterministicLevel& L : a.det_levels) {
    Json l = {{"k", L.k}, {"pass", L.pass}, {"evaluations", L.evaluations}};
    if (!L.pass) l["found_by"] = L.found_by, l["worst"] = check_json(reqs, L.worst);
    levels.push_back(l);
  }
  det["levels"] = levels;
  det["k_star"] = a.det.k_pass;
  if (a.axis == "parameters" || a.axis == "initial_state") det["fails_at_nominal"] = a.limit_fails;
  if (!a.det_fail.pass) {
    det["binding_requirement"] = reqs[static_cast<size_t>(a.det_fail.worst_requirement)].name;
    det["failure"] = check_json(reqs, a.det_fail.worst);
    det["found_by"] = a.det_fail.found_by;
  }
  j["deterministic"] = det;
  if (a.has_prob) {
    Json pl = Json::array();
    for (const ProbabilisticLevel& L : a.prob_levels) {
      Json met = Json::object();
      for (size_t r = 0; r < reqs.size(); ++r)
        met[reqs[r].name] = L.met[r];
      Json st = Json::object();
      for (int s = 0; s < kNumSimStatus; ++s)
        st[to_string(static_cast<SimStatus>(s))] = L.status[static_cast<size_t>(s)];
      pl.push_back({{"k", L.k},
                    {"all_met", L.verdict.k},
                    {"n", L.verdict.n},
                    {"yield", L.verdict.estimate},
                    {"interval", {L.verdict.lo, L.verdict.hi}},
                    {"verdict", to_string(L.verdict.verdict)},
                    {"met", met},
                    {"status", st}});
    }
    j["probabilistic"] = {{"k_star", a.prob_pass.k_pass},
                          {"k_fail", num(a.prob_not_fail.k_fail)},
                          {"inconclusive_from", num(a.prob_pass.k_fail)},
                          {"pass_bracket", bracket_json(a.prob_pass)},
                          {"not_fail_bracket", bracket_json(a.prob_not_fail)},
                          {"levels", pl}};
  }
  return j;
}

/// The control rate f_1 / k [Hz] of level k of the control-period axis (+inf at k = 0).
double rate_of(const AxisMargin& a, double k) {
  return k > 0.0 ? 1.0 / (k * a.unit) : kInf;
}

/// The changes of the control-period axis's answer: each as the rate that passes and the
/// neighbouring rate that fails [Hz], and whether the failure is below (too slow) or above (too
/// fast: more rate is worse).
Json rate_changes_json(const AxisMargin& a) {
  Json changes = Json::array();
  for (const Change& c : a.det_changes) {
    const double pass_k = c.pass_below ? c.k_lo : c.k_hi, fail_k = c.pass_below ? c.k_hi : c.k_lo;
    changes.push_back({{"f_pass_hz", num(rate_of(a, pass_k))},
                       {"f_fail_hz", num(rate_of(a, fail_k))},
                       {"fails", c.pass_below ? "below" : "above"}});
  }
  return changes;
}

std::string implementation_text(const AxisMargin& a, const Bracket& b);

/// "passes from 2830 Hz up (fails at 2800 Hz), fails from 21300 Hz up (passes at 21100 Hz)":
/// each change of the answer, slowest first.
std::string rate_changes_text(const AxisMargin& a) {
  std::string out;
  for (auto it = a.det_changes.rbegin(); it != a.det_changes.rend(); ++it) {
    const Change& c = *it;
    // k_lo is the faster rate of the two.
    out += (out.empty() ? "" : ", ") + (c.pass_below
                                            ? "passes from " + fmt(rate_of(a, c.k_lo), 4) +
                                                  " Hz up (fails at " + fmt(rate_of(a, c.k_hi), 4) + " Hz)"
                                            : "fails from " + fmt(rate_of(a, c.k_lo), 4) +
                                                  " Hz up (passes at " + fmt(rate_of(a, c.k_hi), 4) + " Hz)");
  }
  return out;
}

/// "nominal robot: f_min = 410 Hz; the box at k*_det = 0.496: f_min = 2830 Hz" of the smaller boxes.
std::string smaller_boxes_text(const AxisMargin& a) {
  std::string out;
  for (const AxisMargin& b : a.smaller_boxes) {
    out +=
        (out.empty() ? "" : "; ") +
        (b.box_scale == 0.0 ? std::string("the nominal robot: ")
                            : "the box at k*_det = " + fmt(b.box_scale, 3) + " (the largest that passes): ") +
        implementation_text(b, b.det);
    if (!b.det_changes.empty() && b.faster_fails) out += " (" + rate_changes_text(b) + ")";
  }
  return out;
}

/// axis_json plus what k means on an implementation axis: the rates [Hz] of the control-period
/// axis, the delays [periods] of the delay axis.
Json implementation_axis_json(const std::vector<Requirement>& reqs, const AxisMargin& a) {
  Json j = axis_json(reqs, a);
  if (a.axis == "control_period") {
    j["box_scale"] = a.box_scale;
    j["deterministic"]["changes"] = rate_changes_json(a);
    j["deterministic"]["faster_fails"] = a.faster_fails;
    if (a.faster_fails) j["deterministic"]["faster_fails_reason"] = a.faster_fails_reason;
    Json smaller = Json::array();
    for (const AxisMargin& b : a.smaller_boxes)
      smaller.push_back(implementation_axis_json(reqs, b));
    j["smaller_boxes"] = smaller;
    j["unit_period_s"] = a.unit;
    j["unit_rate_hz"] = 1.0 / a.unit;
    j["deterministic"]["fails_in_continuous_time"] = a.limit_fails;
    j["deterministic"]["f_min_hz"] = num(rate_of(a, a.det.k_pass));
    j["deterministic"]["f_fail_hz"] = num(a.det.k_fail < kInf ? rate_of(a, a.det.k_fail) : 0.0);
    if (a.has_prob) {
      j["probabilistic"]["f_min_hz"] = num(rate_of(a, a.prob_pass.k_pass));
      j["probabilistic"]["f_fail_hz"] =
          num(a.prob_not_fail.k_fail < kInf ? rate_of(a, a.prob_not_fail.k_fail) : 0.0);
    }
  } else {
    j["deterministic"]["delay_max_periods"] = a.det.k_pass;
    j["deterministic"]["fails_without_delay"] = a.limit_fails;
    if (a.has_prob) j["probabilistic"]["delay_max_periods"] = a.prob_pass.k_pass;
  }
  return j;
}

/// "f_min = 2050 Hz (fails at 2030 Hz)" / "delay <= 0.5 periods (fails at 0.52)" for a bracket.
std::string implementation_text(const AxisMargin& a, const Bracket& b) {
  std::ostringstream s;
  if (&b == &a.det && a.limit_fails)
    return a.axis == "control_period" ? "fails already with the continuous-time law (no rate can pass)"
                                      : "fails already without delay (no delay can pass)";
  if (a.axis == "control_period") {
    if (b.below_min && &b == &a.det && !a.det_levels.empty())
      s << "fails at every rate scanned, " << fmt(rate_of(a, a.cap), 4) << " to "
        << fmt(rate_of(a, b.k_fail), 4) << " Hz";
    else if (b.below_min)
      s << "fails even at " << fmt(rate_of(a, b.k_fail), 4) << " Hz";
    else if (b.capped)
      s << "holds down to " << fmt(rate_of(a, b.k_pass), 4) << " Hz (the cap: " << a.cap_reason << ")";
    else
      s << "f_min = " << fmt(rate_of(a, b.k_pass), 4) << " Hz (fails at " << fmt(rate_of(a, b.k_fail), 4)
        << " Hz)";
  } else {
    if (b.below_min)
      s << "fails even at a delay of " << fmt(b.k_fail, 3) << " periods";
    else if (b.capped)
      s << "delay >= " << fmt(b.k_pass, 3) << " periods (the cap: " << a.cap_reason << ")";
    else
      s << "delay_max = " << fmt(b.k_pass, 3) << " periods (fails at " << fmt(b.k_fail, 3) << ")";
  }
  return s.str();
}

/// Whether the phase of an axis ran (null in the file otherwise).
bool ran(const AxisMargin& a) {
  return !a.det_levels.empty() || a.has_prob;
}

std::string det_text(const std::vector<Requirement>& reqs, const AxisMargin& a) {
  std::ostringstream s;
  const bool box_axis = a.axis == "parameters" || a.axis == "initial_state";
  if (a.limit_fails && box_axis) {
    s << "fails at k = 0: the nominal robot already fails, no scale of the box passes";
  } else if (a.limit_fails) {
    s << "fails in the limit k -> 0";
  } else if (a.det.below_min) {
    s << "fails already at k = " << fmt(a.det.k_fail);
  } else if (a.det.capped) {
    s << "k* >= " << fmt(a.det.k_pass) << " (no failure up to the cap: " << a.cap_reason << ")";
  } else {
    s << "k* = " << fmt(a.det.k_pass) << " (fails at " << fmt(a.det.k_fail) << ")";
  }
  const SimStatus st = a.det_fail.worst.metrics.status;
  if (!a.det_fail.pass && st != SimStatus::kOk && st != SimStatus::kContactLost)
    s << "; binding: no complete DSP (status " << to_string(st) << "), "
      << failure_mode(reqs, a.det_fail.worst) << " (" << a.det_fail.found_by << ")";
  else if (!a.det_fail.pass)
    s << "; binding: `" << reqs[static_cast<size_t>(a.det_fail.worst_requirement)].name << "`, "
      << failure_mode(reqs, a.det_fail.worst) << " (" << a.det_fail.found_by << ")";
  return s.str();
}

std::string prob_text(const AxisMargin& a) {
  if (!a.has_prob) return "not computed (no yield in [requirements])";
  if (a.limit_fails && (a.axis == "parameters" || a.axis == "initial_state"))
    return "not run: the nominal robot fails (no scale of the box passes)";
  std::ostringstream s;
  if (a.prob_pass.capped)
    s << "pass up to the cap k = " << fmt(a.cap);
  else if (a.prob_pass.below_min)
    s << "no pass down to k = 1/1024";
  else
    s << "k*_prob = " << fmt(a.prob_pass.k_pass) << " (last pass)";
  if (!a.prob_pass.capped && a.prob_not_fail.k_fail < kInf) {
    if (a.prob_pass.k_fail < a.prob_not_fail.k_fail)
      s << ", inconclusive from " << fmt(a.prob_pass.k_fail) << ", fail from " << fmt(a.prob_not_fail.k_fail);
    else
      s << ", fail from " << fmt(a.prob_not_fail.k_fail);
  } else if (!a.prob_pass.capped) {
    s << ", inconclusive from " << fmt(a.prob_pass.k_fail) << " up to the cap";
  }
  return s.str();
}

} // namespace

namespace {

std::string parameter_sentence(const MarginResult& r) {
  const AxisMargin& a = r.parameters;
  std::ostringstream s;
  if (a.limit_fails) {
    s << "the nominal robot (k = 0) already fails, so no scale of the study's box passes: "
      << failure_mode(r.requirements, a.det_fail.worst);
  } else if (a.det.below_min) {
    s << "the controller fails even at k = 1/1024 of the study's box";
  } else if (a.det.capped) {
    s << "the controller tolerates k* >= " << fmt(a.det.k_pass)
      << " x the study's box (no failure found up to the cap, " << a.cap_reason << ")";
  } else {
    s << "the controller tolerates k* = " << fmt(a.det.k_pass)
      << " x the study's box (worst case of corners + "
      << "DIRECT-L/BOBYQA); the first failure is at k = " << fmt(a.det.k_fail) << ": "
      << failure_mode(r.requirements, a.det_fail.worst);
  }
  return s.str();
}

/// "over the study's box, the controller needs f_c >= 2050 Hz (at 2030 Hz: ...)".
std::string implementation_sentence(const MarginResult& r, const AxisMargin& a) {
  std::ostringstream s;
  const bool rate = a.axis == "control_period";
  s << "over the study's box (worst case), " << implementation_text(a, a.det);
  if (a.limit_fails)
    s << ": " << failure_mode(r.requirements, a.det_fail.worst);
  else if (!a.det_fail.pass)
    s << "; at " << (rate ? fmt(rate_of(a, a.det.k_fail), 4) + " Hz" : fmt(a.det.k_fail, 3) + " periods")
      << ": " << failure_mode(r.requirements, a.det_fail.worst);
  if (rate && a.faster_fails)
    s << "; more rate is worse here (" << rate_changes_text(a) << "): " << a.faster_fails_reason;
  if (rate && !a.smaller_boxes.empty()) s << "; " << smaller_boxes_text(a);
  return s.str();
}

} // namespace

std::string headline_sentence(const MarginResult& r) {
  std::string s;
  if (!r.parameters.det_levels.empty()) s = parameter_sentence(r);
  for (const AxisMargin* a : {&r.control_period, &r.delay})
    if (!a->det_levels.empty()) s += (s.empty() ? "" : "; ") + implementation_sentence(r, *a);
  return s.empty() ? "the deterministic margin was not computed" : s;
}

std::string margin_json(const CampaignStudy& study, const MarginConfig& c, const MarginResult& r) {
  Json reqs = Json::array();
  for (const Requirement& q : r.requirements)
    reqs.push_back(
        {{"name", q.name}, {"condition", q.condition}, {"limit", num(q.limit)}, {"units", q.units}});
  Json oat = Json::array();
  for (const OatMargin& o : r.oat) {
    oat.push_back(
        {{"item", oat_item_name(o.item)},
         {"direction", o.direction},
         {"start", o.start},
         {"cap", o.cap},
         {"margin", o.direction * o.bracket.k_pass},
         {"fails_at", o.bracket.k_fail < kInf ? Json(o.direction * o.bracket.k_fail) : Json(nullptr)},
         {"capped", o.bracket.capped},
         {"below_min", o.bracket.below_min},
         {"breaks", o.breaks >= 0 ? Json(r.requirements[static_cast<size_t>(o.breaks)].name) : Json(nullptr)},
         {"failure_mode", o.failure},
         {"evaluations", o.bracket.steps.size()}});
  }
  Json cfg = {{"samples", c.samples},
              {"tolerance", c.tolerance},
              {"k_max", c.k_max},
              {"evaluations", c.evaluations},
              {"oat_max", c.oat_max},
              {"lower_cap", c.lower_cap},
              {"p_error_unit", {c.p_error_unit[0], c.p_error_unit[1], c.p_error_unit[2]}},
              {"p_dot_error_unit", {c.p_dot_error_unit[0], c.p_dot_error_unit[1], c.p_dot_error_unit[2]}}};
  Json j = {
      {"study", study.source_path},
      {"name", study.name},
      {"headline", headline_sentence(r)},
      {"margin", cfg},
      {"seed", std::to_string(r.seed)},
      {"design", to_string(study.campaign.design)},
      {"requirements", reqs},
      {"yield_target", study.requirements.yield > 0.0 ? Json(study.requirements.yield) : Json(nullptr)},
      {"confidence", study.requirements.yield > 0.0 ? Json(study.requirements.confidence) : Json(nullptr)},
      {"nominal", check_json(r.requirements, r.nominal)},
      {"parameters", ran(r.parameters) ? axis_json(r.requirements, r.parameters) : Json(nullptr)},
      {"one_at_a_time", oat},
      {"initial_state", ran(r.initial) ? axis_json(r.requirements, r.initial) : Json(nullptr)},
      {"initial_state_from_study", r.initial_from_study},
      {"control_period",
       ran(r.control_period) ? implementation_axis_json(r.requirements, r.control_period) : Json(nullptr)},
      {"delay", ran(r.delay) ? implementation_axis_json(r.requirements, r.delay) : Json(nullptr)},
      {"simulations", r.simulations},
      {"threads", r.threads},
      {"wall_time_s", r.wall_time}};
  return j.dump(2) + "\n";
}

std::string margin_markdown(const CampaignStudy& study, const MarginConfig& c, const MarginResult& r) {
  std::ostringstream md;
  md << "# Robustness margins of `" << study.source_path << "`\n\n";
  md << "**" << headline_sentence(r) << ".**\n\n";
  md << "Requirements: ";
  for (size_t i = 0; i < r.requirements.size(); ++i)
    md << (i ? "; " : "") << r.requirements[i].condition;
  if (study.requirements.yield > 0.0)
    md << "; yield >= " << fmt(study.requirements.yield) << " at "
       << fmt(100.0 * study.requirements.confidence) << " % (Clopper-Pearson)";
  md << ".  Nominal plant: " << failure_mode(r.requirements, r.nominal) << ".\n\n";
  md << "Box scale k multiplies every bound of the study's `[uncertainty]` (side "
     << to_string(study.uncertainty.side) << "); bisection to a relative " << fmt(c.tolerance) << "; "
     << c.evaluations << " NLopt simulations per requirement and level after the corners; " << c.samples
     << " samples per level (design " << to_string(study.campaign.design) << ", seed " << r.seed
     << ", the same at every k).\n\n";
  md << "| axis | deterministic (worst case) | probabilistic (yield) |\n|---|---|---|\n";
  if (ran(r.parameters))
    md << "| parameters (cap " << fmt(r.parameters.cap) << ") | " << det_text(r.requirements, r.parameters)
       << " | " << prob_text(r.parameters) << " |\n";
  if (ran(r.initial)) {
    md << "| initial state (cap " << fmt(r.initial.cap) << ", k = 1: "
       << (r.initial_from_study ? "the study's p_error, p_dot_error"
                                : "1 mm, 1 mm, 1 mrad, 1 cm/s, 1 cm/s, 10 mrad/s")
       << ") | " << det_text(r.requirements, r.initial) << " | " << prob_text(r.initial) << " |\n";
  }
  for (const AxisMargin* a : {&r.control_period, &r.delay}) {
    if (!ran(*a)) continue;
    const bool rate = a == &r.control_period;
    md << "| "
       << (rate ? "control rate (k = h / h_1, h_1 = 1 / " + fmt(1.0 / a->unit, 5) + " Hz)"
                : "computation delay (k = periods at " + fmt(study.implementation.control_rate, 5) + " Hz)")
       << ", study's box | "
       << (a->det_levels.empty() ? std::string("not computed")
                                 : implementation_text(*a, a->det) + "; " + det_text(r.requirements, *a))
       << " | "
       << (a->has_prob ? implementation_text(*a, a->prob_pass) + "; " + prob_text(*a)
                       : std::string("not computed (no yield in [requirements])"))
       << " |\n";
  }
  if (ran(r.control_period) && !r.control_period.det_levels.empty()) {
    const AxisMargin& a = r.control_period;
    if (a.limit_fails)
      md << "\nControl rate, deterministic: the study's box fails with the continuous-time law, so no rate "
            "passes and none was scanned.";
    else
      md << "\nControl rate, deterministic: scanned at k = 1 and k = 4^j / 64 up to the cap before bisecting "
            "(the answer need not be monotone in the rate); "
         << (a.det_changes.empty() ? std::string("no change of the answer between the scanned rates")
                                   : "the answer changes: " + rate_changes_text(a))
         << ".";
    if (a.faster_fails) md << "  More rate is worse here: " << a.faster_fails_reason << ".";
    if (!a.smaller_boxes.empty()) md << "  Minimum rates of smaller boxes: " << smaller_boxes_text(a) << ".";
    md << "\n";
  }
  for (const AxisMargin* a : {&r.parameters, &r.initial, &r.control_period, &r.delay}) {
    if (a->det_fail.pass) continue;
    const bool init = a == &r.initial;
    md << "\n## Worst point of the first failure (" << a->axis << ", k = " << fmt(a->det.k_fail, 4) << ", "
       << a->det_fail.found_by << ")\n\n"
       << failure_mode(r.requirements, a->det_fail.worst) << ".\n\n";
    const int first = init ? kNumSampledParams : 0, last = init ? kNumSampled : kNumSampledParams;
    md << "|";
    for (int i = first; i < last; ++i)
      md << " " << kSampledNames[static_cast<size_t>(i)] << " |";
    md << "\n|";
    for (int i = first; i < last; ++i)
      md << "---|";
    md << "\n|";
    for (int i = first; i < last; ++i) {
      const double v = a->det_fail.worst.point[static_cast<size_t>(i)];
      md << " " << (init ? fmt(1e3 * v, 3) : fmt(100.0 * v, 3) + " %") << " |";
    }
    md << "\n" << (init ? "\n(mm, mrad, mm/s, mrad/s)\n" : "");
  }
  for (const AxisMargin* a : {&r.parameters, &r.initial, &r.control_period, &r.delay}) {
    if (!a->has_prob) continue;
    md << "\n## Yield against k (" << a->axis
       << ")\n\n| k | all met | yield | CP interval | verdict |\n|---|---|---|---|---|\n";
    for (const ProbabilisticLevel& L : a->prob_levels)
      md << "| " << fmt(L.k, 4) << " | " << L.verdict.k << " / " << L.verdict.n << " | "
         << fmt(L.verdict.estimate, 4) << " | [" << fmt(L.verdict.lo, 4) << ", " << fmt(L.verdict.hi, 4)
         << "] | " << to_string(L.verdict.verdict) << " |\n";
  }
  if (!r.oat.empty()) {
    md << "\n## One at a time (others nominal; relative error before a requirement breaks)\n\n"
       << "| parameter | down | breaks | up | breaks |\n|---|---|---|---|---|\n";
    for (int item = 0; item < kNumOatItems; ++item) {
      const OatMargin& up = r.oat[static_cast<size_t>(2 * item)];
      const OatMargin& dn = r.oat[static_cast<size_t>(2 * item + 1)];
      const auto cell = [&](const OatMargin& o) {
        std::string s = o.bracket.capped
                            ? (o.direction > 0 ? ">= +" : "<= -") + fmt(100.0 * o.cap) + " %"
                            : (o.direction > 0 ? "+" : "-") + fmt(100.0 * o.bracket.k_pass) + " %";
        return s;
      };
      const auto brk = [&](const OatMargin& o) {
        return o.breaks >= 0 ? r.requirements[static_cast<size_t>(o.breaks)].name : std::string("-");
      };
      md << "| " << oat_item_name(item) << " | " << cell(dn) << " | " << brk(dn) << " | " << cell(up) << " | "
         << brk(up) << " |\n";
    }
  }
  md << "\n"
     << r.simulations << " simulations, " << fmt(r.wall_time) << " s on " << r.threads << " threads.\n";
  return md.str();
}

} // namespace bipedmc::margin
