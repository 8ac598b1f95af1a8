#include "report/headline_text.hpp"

#include <cmath>

namespace bipedmc::report_text {

std::string fmt(double v, int precision) {
  if (std::isnan(v)) return "n/a";
  return json_text(json_number(v), precision);
}

std::string shown(const Headline& h, double v, int precision) {
  return fmt(h.display_scale * v, precision);
}

std::string quantile_text(const HeadlineSummary& m, double v, int precision, const Comparisons& c) {
  const Headline& h = *m.headline;
  if (m.censored > 0 && std::isinf(v) && (v > 0) == h.larger_is_worse) {
    if (std::isnan(m.worst_completed)) return "failed";
    return (h.larger_is_worse ? c.greater : c.less) + shown(h, m.worst_completed, precision);
  }
  return shown(h, v, precision);
}

std::string quantile_cell(const HeadlineSummary& m, const QuantileRow& q, const Comparisons& c) {
  std::string cell = quantile_text(m, q.value, 4, c);
  if (q.one_sided == "lower") return cell + " [" + c.at_least + quantile_text(m, q.lo, 3, c) + "]+";
  if (q.one_sided == "upper") return cell + " [" + c.at_most + quantile_text(m, q.hi, 3, c) + "]+";
  return cell + " [" + quantile_text(m, q.lo, 3, c) + ", " + quantile_text(m, q.hi, 3, c) + "]" +
         (q.bounded ? "" : "*");
}

} // namespace bipedmc::report_text
