#include "report/headline.hpp"

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <sstream>

namespace bipedmc {

const std::array<Headline, kNumHeadlines> kHeadlines = {{
    {"max_abs_e_x_h", "m", true, kMaxAbsE, Reduce::kColumn, kHipX, true,
     "largest |x_h - x_h,d| over the DSP: horizontal hip tracking error", "µm", 1e6},
    {"max_abs_e_y_h", "m", true, kMaxAbsE, Reduce::kColumn, kHipY, true,
     "largest |y_h - y_h,d| over the DSP: vertical hip tracking error", "µm", 1e6},
    {"max_abs_e_theta_3", "rad", true, kMaxAbsE, Reduce::kColumn, kTrunk, true,
     "largest |theta_3 - theta_3,d| over the DSP: torso angle tracking error", "mrad", 1e3},
    {"mu_required", "1", true, kMuRequired, Reduce::kColumn, 0, true,
     "friction coefficient the feet need: max over the DSP and both feet of |F_x| / F_y (inf: contact lost)",
     "1", 1.0},
    {"min_normal_force", "N", false, kMinNormalForce, Reduce::kMin, 0, true,
     "smallest normal force F_y of either foot over the DSP (<= 0: the foot unloads)", "N", 1.0},
    {"peak_tau", "N m", true, kPeakTau, Reduce::kMax, 0, true,
     "largest |tau_j| over the DSP and the actuators (the actuator reaching it named)", "N m", 1.0},
    {"torque_tv", "N m", true, kTorqueTv, Reduce::kSum, 0, true,
     "total variation of the torques on the output grid, summed over the actuators (chattering)", "N m", 1.0},
    {"nu_realized", "1", true, kNuRealized, Reduce::kMax, 0, true,
     "largest nu_i of (20) with the true model along the trajectory (>= 1: the Lyapunov argument fails)", "1",
     1.0},
    {"alpha_margin", "1", false, kAlphaMargin, Reduce::kMin, 0, true,
     "smallest alpha_i / alpha_required_i of (21) along the trajectory (< 1: the design does not hold)", "1",
     1.0},
    // The implementation quantities (issue #32): what a sampled controller does to the torques.
    // Reported, not in compare's regression test: its verdict and Bonferroni family stay those of
    // the nine above.
    {"chatter_frequency", "Hz", true, kChatterFrequency, Reduce::kMax, 0, false,
     "largest main oscillation frequency of an actuator torque on the output grid (chattering; "
     "resolved up to 1/(2 dt_output))",
     "Hz", 1.0},
    {"torque_limit_active", "1", true, kTorqueLimitActive, Reduce::kMax, 0, false,
     "largest fraction of the output times an actuator torque sits at its limit (0: unlimited or never "
     "reached)",
     "%", 100.0},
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

int headline_column(const Headline& h, const double* row) {
  if (h.reduce != Reduce::kMax && h.reduce != Reduce::kMin) return -1;
  const double v = headline_value(h, row);
  for (int c = 0; c < kMetrics[h.metric].cols; ++c)
    if (row[c] == v) return c;
  return -1;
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
