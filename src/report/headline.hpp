// The headline metrics of a campaign (one number per sample) and the JSON formatting the report
// and the comparison share.
#pragma once

#include <array>
#include <string>

#include <nlohmann/json.hpp>

#include "campaign/sample_metrics.hpp"

namespace bipedmc {

/// How a headline value is made from a metric's columns.
enum class Reduce { kColumn, kMax, kMin, kSum };

struct Headline {
  const char* name;
  const char* units;
  bool larger_is_worse;
  Metric metric;
  Reduce reduce;
  int col;       ///< for Reduce::kColumn
  bool compared; ///< part of `bipedmc compare`'s regression test and its Bonferroni family
  /// One line saying what the number is (the report's definitions table).
  const char* definition;
  /// The engineering unit the Markdown report shows it in, and its factor from SI: value in
  /// display units = display_scale * value in `units` (the JSON report stays in SI).
  const char* display_units;
  double display_scale;
};

inline constexpr int kNumHeadlines = 11;
extern const std::array<Headline, kNumHeadlines> kHeadlines;

/// The headline value of one sample; `row` holds the kMetrics[h.metric].cols values of the sample.
double headline_value(const Headline& h, const double* row);
/// The column of `row` a kMax / kMin headline takes its value from (the first attaining it),
/// -1 for kColumn and kSum headlines (and for a row of NaN).
int headline_column(const Headline& h, const double* row);

/// A JSON number, or "inf" / "-inf" / "nan" (JSON has no non-finite numbers).
nlohmann::ordered_json json_number(double v);
/// A JSON value as text: numbers with `precision` significant digits, strings as they are.
std::string json_text(const nlohmann::ordered_json& v, int precision);

} // namespace bipedmc
