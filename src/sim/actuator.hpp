// Actuators of the sampled-data loop (src/sim/implementation.md): saturation of the command,
// then a first-order lag and/or a rate limit, solved exactly between two command changes.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>

#include "base/types.hpp"
#include "sim/implementation_config.hpp"

namespace bipedmc {

/// tau clamped to [-limit_i, limit_i] for every actuator with limit_i > 0.  The rear ankle
/// (entry 0) is passive: its torque is 0 whatever the command (actuator_from_generalized
/// already gives exactly 0 there).
inline Vec6 saturate(const Vec6& tau, const Vec6& limit) {
  Vec6 out = tau;
  for (int i = 1; i < kNumActuators; ++i) {
    if (limit[i] > 0.0) out[i] = std::clamp(tau[i], -limit[i], limit[i]);
  }
  out[0] = 0.0;
  return out;
}

/// Output of the actuators between two command changes: the command c arrived at t0, when
/// the output was y0.  Each actuator follows tau_dot = clamp((c - tau) / T, -r, r) (T the
/// lag, r the rate limit; T = 0: no lag, r = 0: no rate limit), whose exact solution is a
/// ramp at rate r until |c - tau| = r T, then the exponential c - (c - tau) exp(-dt / T).
/// The output stays between y0 and c, so inside the saturation limits when both are.
struct ActuatorSegment {
  Vec6 command = Vec6::Zero(); ///< c [N m]
  Vec6 start = Vec6::Zero();   ///< y0 [N m]
  double t0 = 0.0;             ///< [s]
  double lag = 0.0;            ///< T [s]
  double rate = 0.0;           ///< r [N m/s]

  Vec6 output(double t) const {
    if (lag <= 0.0 && rate <= 0.0) return command; // ideal actuator: the held command
    const double dt = std::max(0.0, t - t0);
    Vec6 y;
    for (int i = 0; i < kNumActuators; ++i)
      y[i] = component(start[i], command[i], dt);
    return y;
  }

  /// The first time after t (by more than `tolerance` [s]) where an actuator's output has a
  /// kink: the end of its ramp, t0 + (|c - y0| - r T) / r while |c - y0| > r T (with T = 0,
  /// t0 + |c - y0| / r, where the command is reached); +inf when none is ahead.  Between two
  /// kinks the output is smooth in t (a ramp, an exponential, a constant), so an integrator that
  /// lands on them steps over no discontinuity of the torque's rate.
  double next_kink(double t, double tolerance) const {
    double next = std::numeric_limits<double>::infinity();
    if (rate <= 0.0) return next; // a pure lag is smooth from the command change on
    const double ramp_gap = rate * std::max(lag, 0.0);
    for (int i = 0; i < kNumActuators; ++i) {
      const double gap = std::abs(command[i] - start[i]);
      if (!(gap > ramp_gap)) continue;
      const double kink = t0 + (gap - ramp_gap) / rate;
      if (kink > t + tolerance) next = std::min(next, kink);
    }
    return next;
  }

private:
  double component(double y0, double c, double dt) const {
    const double gap = c - y0;
    if (gap == 0.0) return c;
    const double sgn = gap > 0.0 ? 1.0 : -1.0;
    if (lag <= 0.0) { // pure rate limit: ramp until the command is reached
      const double step = rate * dt;
      return std::abs(gap) <= step ? c : y0 + sgn * step;
    }
    if (rate <= 0.0) return c - gap * std::exp(-dt / lag); // pure first-order lag
    // Both: the lag asks |c - tau| / T; the ramp lasts while that exceeds r.
    const double ramp_gap = rate * lag; // |c - tau| where the lag takes over
    double remaining = std::abs(gap), t_exp = dt;
    if (remaining > ramp_gap) {
      const double t_ramp = (remaining - ramp_gap) / rate;
      if (dt <= t_ramp) return y0 + sgn * rate * dt;
      remaining = ramp_gap;
      t_exp = dt - t_ramp;
    }
    return c - sgn * remaining * std::exp(-t_exp / lag);
  }
};

} // namespace bipedmc
