// Metrics that sampled-data control makes relevant (issue #14): the chattering of the torque
// and how often a torque limit binds, from the recorded series of one run.
#pragma once

#include <cmath>

#include "base/types.hpp"
#include "sim/simulation_result.hpp"

namespace bipedmc {

/// Total variation sum_k |tau_i(t_{k+1}) - tau_i(t_k)| of each actuator torque over the output
/// grid [N m].  Under zero-order hold it is the exact variation of the held torque when the
/// output grid contains every control instant (dt_output = h / m, m integer).
inline Vec6 torque_total_variation(const SimulationResult& r) {
  Vec6 tv = Vec6::Zero();
  for (int k = 1; k < r.tau.rows(); ++k)
    tv += (r.tau.row(k) - r.tau.row(k - 1)).cwiseAbs().transpose();
  return tv;
}

/// Fraction of the output rows where some actuator with a limit (> 0) is at it, |tau_i| >=
/// (1 - 1e-12) limit_i [-]; 0 without limits.
inline double torque_limit_active_fraction(const SimulationResult& r, const Vec6& limit) {
  if (r.tau.rows() == 0) return 0.0;
  long active = 0;
  for (int k = 0; k < r.tau.rows(); ++k) {
    bool at = false;
    for (int i = 0; i < kNumActuators; ++i)
      at = at || (limit[i] > 0.0 && std::abs(r.tau(k, i)) >= (1.0 - 1e-12) * limit[i]);
    active += at ? 1 : 0;
  }
  return static_cast<double>(active) / static_cast<double>(r.tau.rows());
}

} // namespace bipedmc
