// Initial state error of a simulation.  Units are SI.
#pragma once

#include "model/types.hpp"

namespace bipedmc {

/// Initial state of the plant relative to the reference at t = 0.
struct InitialStateConfig {
  Vec3 p_error = Vec3::Zero();     ///< p(0) - p_d(0) [m, m, rad]
  Vec3 p_dot_error = Vec3::Zero(); ///< p_dot(0) - p_dot_d(0) [m/s, m/s, rad/s]
};

} // namespace bipedmc
