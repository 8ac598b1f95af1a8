// The robustness report as JSON (the schema of `<stem>.report.json`, src/campaign/README.md).
#pragma once

#include <nlohmann/json.hpp>

#include "report/robustness_report.hpp"

namespace bipedmc {

/// Non-finite numbers are written as "nan", "inf", "-inf" (json_number).
nlohmann::ordered_json report_json(const RobustnessReport& r);

} // namespace bipedmc
