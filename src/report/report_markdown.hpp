// The robustness report as Markdown (`<stem>.report.md`, printed by `bipedmc report`).
#pragma once

#include <string>

#include "report/robustness_report.hpp"

namespace bipedmc {

std::string report_markdown(const RobustnessReport& r);

} // namespace bipedmc
