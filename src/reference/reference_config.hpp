// Settings of the DSP reference p_d(t) (src/reference/README.md).  Units are SI.
#pragma once

#include "base/describe.hpp"

namespace bipedmc {

/// Boundary data of one coordinate's quintic over the DSP [unit, unit/s, unit/s^2].
struct QuinticBoundary {
  double start = 0.0, end = 0.0;
  double v_start = 0.0, v_end = 0.0;
  double a_start = 0.0, a_end = 0.0;
};

/// An inline table { start, end, v_start, v_end, a_start, a_end } of [reference].
template <class Archive> void describe(Archive& a, QuinticBoundary& q) {
  a.field("start", q.start, {"m or rad", "value at t = 0", range::closed(-10.0, 10.0)});
  a.field("end", q.end, {"m or rad", "value at t = duration", range::closed(-10.0, 10.0)});
  a.field("v_start", q.v_start, {"m/s or rad/s", "velocity at t = 0", range::closed(-100.0, 100.0)});
  a.field("v_end", q.v_end, {"m/s or rad/s", "velocity at t = duration", range::closed(-100.0, 100.0)});
  a.field("a_start", q.a_start, {"m/s^2 or rad/s^2", "acceleration at t = 0", range::closed(-1e4, 1e4)});
  a.field("a_end", q.a_end, {"m/s^2 or rad/s^2", "acceleration at t = duration", range::closed(-1e4, 1e4)});
}

/// DSP reference p_d(t) = (x_h, y_h, theta_3): one quintic per coordinate (C^2 at
/// both ends by construction, src/reference/README.md for the design and its numbers).
struct ReferenceConfig {
  double duration = 0.1; ///< DSP duration [s]
  // Defaults: the design of src/reference/README.md.
  QuinticBoundary x_h{0.31, 0.41, 0.85, 1.00, 1.0, -1.0};     ///< [m], [m/s], [m/s^2]
  QuinticBoundary y_h{0.42, 0.435, 0.00, 0.25, 5.5, 2.5};     ///< [m], [m/s], [m/s^2]
  QuinticBoundary theta_3{0.05, 0.00, 0.00, -0.35, 5.0, 5.0}; ///< [rad], [rad/s], [rad/s^2]
};

/// [reference] of a study file.
template <class Archive> void describe(Archive& a, ReferenceConfig& r) {
  a.field("duration", r.duration, {"s", "DSP duration", range::left_open(0.0, 10.0)});
  a.section("x_h", "quintic of the hip's x_h [m]", [&](auto& t) { describe(t, r.x_h); });
  a.section("y_h", "quintic of the hip's y_h [m]", [&](auto& t) { describe(t, r.y_h); });
  a.section("theta_3", "quintic of the torso angle theta_3 [rad]", [&](auto& t) { describe(t, r.theta_3); });
}

} // namespace bipedmc
