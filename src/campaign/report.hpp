// The robustness report of a campaign file (src/campaign/README.md, "Report").
#pragma once

#include <string>

#include <nlohmann/json.hpp>

namespace bipedmc {

struct ReportOptions {
  bool search = true;  ///< run the worst-case search (costs simulations)
  int threads = 0;     ///< for the search; 0: all cores
  double level = 0.95; ///< confidence level of the intervals
  double delta = 0.01; ///< 1 - confidence of the probabilistic worst-case statement
};

/// Reads a campaign file and computes the report as JSON (schema in the README).
nlohmann::ordered_json make_report(const std::string& campaign_file, const ReportOptions& options);

/// The same report as Markdown.
std::string report_markdown(const nlohmann::ordered_json& report);

} // namespace bipedmc
