// [margin] of a study: the settings of `bipedmc margin` (src/margin/README.md).  Every key has
// a default, so a study without the section gets the documented margin study.
#pragma once

#include "base/describe.hpp"
#include "base/types.hpp"

namespace bipedmc {

/// Settings of the robustness margins of `bipedmc margin`.
struct MarginConfig {
  long samples = 200;      ///< campaign samples per level of the probabilistic margins
  double tolerance = 0.01; ///< bisection ends when k_fail - k_pass <= tolerance * k_fail
  double k_max = 8.0;      ///< largest box scale tried (the bracket's cap)
  /// NLopt simulations per requirement and level of the worst-case search: by default the
  /// campaign search's budget per objective (3 starts x 200), which finds mu = 0.47 in the
  /// paper's box where 40 find nothing above 0.4 (results/margin_paper/README.md).
  int evaluations = 600;
  double oat_max = 5.0;    ///< largest relative error of a one-at-a-time margin (5: +500 %)
  double lower_cap = 0.99; ///< a relative error is never below -lower_cap (-1 is unphysical)
  /// Unit direction of the initial-state axis when the study gives no initial error bounds:
  /// k = 1 is 1 mm, 1 mm, 1 mrad and 1 cm/s, 1 cm/s, 10 mrad/s.
  Vec3 p_error_unit{1e-3, 1e-3, 1e-3};
  Vec3 p_dot_error_unit{1e-2, 1e-2, 1e-2};
  /// Control rate at k = 1 of the control-period axis when the study's implementation.control_rate
  /// is 0 (the continuous-time law): k = h / h_1, h_1 = 1 / control_rate_unit [Hz].
  double control_rate_unit = 1000.0;
};

/// [margin] of a study file.
template <class Archive> void describe(Archive& a, MarginConfig& c) {
  a.field("samples", c.samples,
          {"", "campaign samples per box scale k of the probabilistic margins", range::closed(1.0, 1e7)});
  a.field("tolerance", c.tolerance,
          {"1", "relative width of the final bracket of every bisection on k", range::closed(1e-4, 0.5)});
  a.field("k_max", c.k_max, {"1", "largest box scale k tried", range::closed(1.0, 1e3)});
  a.field("evaluations", c.evaluations,
          {"", "NLopt simulations per requirement and level of the deterministic margins",
           range::closed(0.0, 1e6)});
  a.field("oat_max", c.oat_max,
          {"1", "largest relative error of a one-at-a-time margin (5: +500 %)", range::closed(0.01, 100.0)});
  a.field("lower_cap", c.lower_cap,
          {"1", "a scaled lower bound stops at -lower_cap (a relative error <= -1 is unphysical)",
           range::left_open(0.0, 0.999999)});
  a.field("p_error_unit", c.p_error_unit,
          {"m, m, rad", "initial-state axis at k = 1 when [uncertainty] gives no p_error",
           range::closed(0.0, 1.0)});
  a.field("p_dot_error_unit", c.p_dot_error_unit,
          {"m/s, m/s, rad/s", "initial-state axis at k = 1 when [uncertainty] gives no p_dot_error",
           range::closed(0.0, 10.0)});
  a.field("control_rate_unit", c.control_rate_unit,
          {"Hz", "control rate at k = 1 of the control-period axis when implementation.control_rate is 0",
           range::closed(1.0, 1e6)});
}

} // namespace bipedmc
