// [compare] of a study: the equivalence margins `bipedmc compare` applies when a campaign of
// this study is the candidate, so that a CI job's margins live in the study file it gates on
// (src/report/compare.hpp, "tolerance").  `--tolerance NAME=...` on the command line replaces
// the study's margin of that NAME.
#pragma once

#include <cmath>
#include <string>
#include <vector>

#include "base/describe.hpp"

namespace bipedmc {

struct CompareConfig {
  /// "NAME=VALUE[%], NAME=VALUE[%], ...": NAME a headline metric, failure_rate,
  /// mu_exceedance_rate or all; VALUE >= 0 in the metric's SI unit, or % of the baseline's
  /// quantile (for a rate: percentage points).  Empty: no margin (the plain tests).
  std::string tolerance;
};

/// The items of a tolerance list, split at commas, blanks trimmed (empty items dropped).
inline std::vector<std::string> tolerance_items(const std::string& list) {
  std::vector<std::string> out;
  size_t start = 0;
  while (start <= list.size()) {
    size_t end = list.find(',', start);
    if (end == std::string::npos) end = list.size();
    std::string item = list.substr(start, end - start);
    const size_t a = item.find_first_not_of(" \t"), b = item.find_last_not_of(" \t");
    if (a != std::string::npos) out.push_back(item.substr(a, b - a + 1));
    start = end + 1;
  }
  return out;
}

/// The syntax of one item, NAME=VALUE or NAME=VALUE% with VALUE a finite number >= 0: "" when
/// it is right, else what is wrong.  (Whether NAME is a metric is checked by parse_tolerance,
/// which knows the metrics.)
inline std::string tolerance_item_problem(const std::string& item) {
  const size_t eq = item.find('=');
  if (eq == std::string::npos || eq == 0 || eq + 1 == item.size())
    return "'" + item + "': expected NAME=VALUE or NAME=VALUE%";
  std::string value = item.substr(eq + 1);
  if (value.back() == '%') value.pop_back();
  char* end = nullptr;
  const double v = value.empty() ? -1.0 : std::strtod(value.c_str(), &end);
  if (value.empty() || end != value.c_str() + value.size() || !std::isfinite(v) || v < 0.0)
    return "'" + item + "': VALUE must be a finite number >= 0";
  return "";
}

/// [compare] of a study file.
template <class Archive> void describe(Archive& a, CompareConfig& c) {
  a.field("tolerance", c.tolerance,
          {"",
           "equivalence margins of `bipedmc compare` with this study's campaign as candidate: "
           "\"NAME=VALUE[%], ...\" (NAME a headline metric, failure_rate, mu_exceedance_rate or all; "
           "--tolerance overrides a NAME)",
           {},
           0.0});
  a.check("tolerance is a list of NAME=VALUE[%]", [&c]() -> Problem {
    for (const std::string& item : tolerance_items(c.tolerance))
      if (const std::string p = tolerance_item_problem(item); !p.empty()) return {"tolerance", p};
    return {};
  });
}

} // namespace bipedmc
