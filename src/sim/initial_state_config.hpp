// Initial state error of a simulation.  Units are SI.
#pragma once

#include "base/describe.hpp"
#include "base/types.hpp"

namespace bipedmc {

/// Initial state of the plant relative to the reference at t = 0.
struct InitialStateConfig {
  Vec3 p_error = Vec3::Zero();     ///< p(0) - p_d(0) [m, m, rad]
  Vec3 p_dot_error = Vec3::Zero(); ///< p_dot(0) - p_dot_d(0) [m/s, m/s, rad/s]
};

/// [initial] of a study file.
template <class Archive> void describe(Archive& a, InitialStateConfig& s) {
  a.field("p_error", s.p_error, {"m, m, rad", "initial error p(0) - p_d(0)", range::closed(-1.0, 1.0)});
  a.field("p_dot_error", s.p_dot_error,
          {"m/s, m/s, rad/s", "initial error p_dot(0) - p_dot_d(0)", range::closed(-10.0, 10.0)});
}

} // namespace bipedmc
