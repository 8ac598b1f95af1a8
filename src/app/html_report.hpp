// The self-contained HTML report of a campaign with its worst sample's trajectories: the page of
// report/report_html.hpp, the sample worst_sample_to_replay chooses replayed for its figures (the
// report layer simulates nothing).  `bipedmc report FILE --html` calls it.
#pragma once

#include <string>

#include <nlohmann/json.hpp>

#include "report/robustness_report.hpp"

namespace bipedmc {

struct CampaignData;

/// The HTML page of report `r` of campaign `d` (loaded by load_campaign), with the trajectories of
/// the replayed worst sample (bit for bit the campaign's row).  When that replay throws, the page
/// has no trajectory figure and `warning` (when given) says why; `campaign_arg` and `margin` (the
/// JSON of `bipedmc margin`, or none) as report_html.
std::string html_report(const RobustnessReport& r, const CampaignData& d, const std::string& campaign_arg,
                        std::string* warning = nullptr, const nlohmann::ordered_json* margin = nullptr);

} // namespace bipedmc
