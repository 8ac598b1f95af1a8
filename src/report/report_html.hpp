// The robustness report as one self-contained HTML page (`bipedmc report FILE --html [OUT]`):
// the verdict, what was tested, the headline tables, the figures (inline SVG drawn here: no
// script, no network, nothing outside the file) and the command that replays every point shown.
// The numbers are the analysis' (robustness_report.hpp), as the Markdown and JSON reports give
// them; the figures' per-sample values are the campaign's, read through headline_value.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "report/robustness_report.hpp"

namespace bipedmc {

struct CampaignData;
struct SimulationResult;

/// A replayed campaign sample whose trajectories the page draws (the caller replays it: the
/// report layer simulates nothing; `bipedmc report --html` replays worst_sample_to_replay).
struct HtmlReplay {
  const SimulationResult* result = nullptr; ///< none: no trajectory figure
  long sample = -1;
  std::string why; ///< "worst in 4 of the 11 headline metrics"
};

/// The HTML page of report `r` of campaign `d` (the file r was computed from).  `campaign_arg`:
/// the campaign file as the replay commands name it (r.file when empty).  `margin`: the JSON of
/// `bipedmc margin` (is_margin_json), drawn as its yield-against-k curves and tornado.
std::string report_html(const RobustnessReport& r, const CampaignData& d,
                        const std::string& campaign_arg = "", const HtmlReplay& replay = {},
                        const nlohmann::ordered_json* margin = nullptr);

/// Whether `j` is the JSON of `bipedmc margin` (its keys headline, parameters, one_at_a_time):
/// what `report --margin FILE` accepts.
bool is_margin_json(const nlohmann::ordered_json& j);

/// The sample whose trajectories the page shows: the first sample that failed in closed loop
/// when one did, else the sample that is the worst of the most headline metrics of `compare`'s
/// family (Headline::compared: not chatter_frequency nor torque_limit_active, often constant) (the
/// lowest index among equals); -1 when no sample has a value.  `why` says which.
long worst_sample_to_replay(const RobustnessReport& r, std::string& why);

/// The comparison of two campaigns (report/compare.hpp's JSON, `bipedmc compare A B --html OUT`)
/// as one self-contained page: the verdict banner, compare_markdown's tables and text, and per
/// metric a figure of the q50/q90/q99 shifts with their intervals about zero.
std::string compare_html(const nlohmann::ordered_json& comparison);

/// `text` with &, <, >, " and ' escaped for HTML.
std::string html_escape(const std::string& text);

} // namespace bipedmc
