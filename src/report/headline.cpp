#include "report/headline.hpp"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <sstream>

namespace bipedmc {

const std::array<Headline, kNumHeadlines> kHeadlines = {{
    {"max_abs_e_x_h", "m", true, kMaxAbsE, Reduce::kColumn, kHipX, true},
    {"max_abs_e_y_h", "m", true, kMaxAbsE, Reduce::kColumn, kHipY, true},
    {"max_abs_e_theta_3", "rad", true, kMaxAbsE, Reduce::kColumn, kTrunk, true},
    {"mu_required", "1", true, kMuRequired, Reduce::kColumn, 0, true},
    {"min_normal_force", "N", false, kMinNormalForce, Reduce::kMin, 0, true},
    {"peak_tau", "N m", true, kPeakTau, Reduce::kMax, 0, true},
    {"torque_tv", "N m", true, kTorqueTv, Reduce::kSum, 0, true},
    {"nu_realized", "1", true, kNuRealized, Reduce::kMax, 0, false},
    {"alpha_margin", "1", false, kAlphaMargin, Reduce::kMin, 0, false},
}};

double headline_value(const Headline& h, const double* row) {
  if (h.reduce == Reduce::kColumn) return row[h.col];
  const int cols = kMetrics[h.metric].cols;
  double v = h.reduce == Reduce::kSum ? 0.0 : row[0];
  for (int c = h.reduce == Reduce::kSum ? 0 : 1; c < cols; ++c)
    v = h.reduce == Reduce::kMax   ? std::max(v, row[c])
        : h.reduce == Reduce::kMin ? std::min(v, row[c])
                                   : v + row[c];
  return v;
}

nlohmann::ordered_json json_number(double v) {
  if (std::isnan(v)) return "nan";
  if (std::isinf(v)) return v > 0 ? "inf" : "-inf";
  return v;
}

std::string json_text(const nlohmann::ordered_json& v, int precision) {
  std::ostringstream s;
  if (v.is_number())
    s << std::setprecision(precision) << v.get<double>();
  else if (v.is_string())
    s << v.get<std::string>();
  else
    s << v.dump();
  return s.str();
}

} // namespace bipedmc
