// The Markdown of a comparison (`bipedmc compare`), rendered from its JSON (report/compare.hpp):
// rendering apart from the statistics.
#include <cmath>
#include <iomanip>
#include <sstream>
#include <string>

#include "report/compare.hpp"
#include "report/headline.hpp"

namespace bipedmc {

using json = nlohmann::ordered_json;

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
