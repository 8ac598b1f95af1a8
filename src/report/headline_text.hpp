// The text of the report's numbers, one reading for every renderer (report_markdown,
// report_html): significant digits, "n/a" for NaN, engineering units, and the quantiles and
// interval ends that fall among the censored samples ("> v" / "< v", src/campaign/README.md
// "Failures").
#pragma once

#include <string>

#include "report/robustness_report.hpp"

namespace bipedmc::report_text {

/// How a renderer writes the comparisons: plain text (Markdown) or HTML entities.
struct Comparisons {
  const char* greater;  ///< "> "
  const char* less;     ///< "< "
  const char* at_least; ///< ">= "
  const char* at_most;  ///< "<= "
};
inline constexpr Comparisons kPlain{"> ", "< ", ">= ", "<= "};
inline constexpr Comparisons kHtml{"&gt; ", "&lt; ", "&ge; ", "&le; "};

/// A number of the report with `precision` significant digits: "inf" for +inf (a contact lost:
/// the worst value), "n/a" where nothing could be computed (NaN), in every section alike.
std::string fmt(double v, int precision = 4);

/// A value of headline h in the report's engineering units (µm, mrad, N, N m).
std::string shown(const Headline& h, double v, int precision = 4);

/// A quantile or interval end of a headline: a number, or "> v" / "< v" (v the worst value of
/// the ok samples; "failed" when none ended ok) where it falls among the censored samples.
std::string quantile_text(const HeadlineSummary& m, double v, int precision, const Comparisons& c);

/// A quantile with its interval: "v [lo, hi]" ("*" when the interval is not distribution-free
/// at its level), "v [>= lo]+" / "v [<= hi]+" for a one-sided bound.
std::string quantile_cell(const HeadlineSummary& m, const QuantileRow& q, const Comparisons& c);

} // namespace bipedmc::report_text
