// The robustness report as Markdown (`<stem>.report.md`, printed by `bipedmc report`).
#pragma once

#include <string>

#include "report/robustness_report.hpp"

namespace bipedmc {

std::string report_markdown(const RobustnessReport& r);

/// The report's "What was tested" section alone (the box, the sampling, the implementation
/// factors, the gains, the implementation, the boundary-layer bound), as report_markdown writes
/// it: the HTML report (report_html.hpp) shows the same text.
std::string what_was_tested_markdown(const RobustnessReport& r);

} // namespace bipedmc
