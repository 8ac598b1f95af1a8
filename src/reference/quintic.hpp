// Quintic polynomial through given position, velocity and acceleration at both ends.
#pragma once

#include <array>

#include "reference/reference_config.hpp"

namespace bipedmc {

/// q(t) = sum_k c_k t^k on [0, T], with q, q', q'' prescribed at t = 0 and t = T.
class Quintic {
public:
  Quintic() = default;
  Quintic(const QuinticBoundary& b, double duration);
  /// Position, velocity and acceleration at time t (clamped to [0, T] by the caller's choice:
  /// the polynomial is evaluated as is, also outside [0, T]).
  void evaluate(double t, double& q, double& qd, double& qdd) const;
  const std::array<double, 6>& coefficients() const { return c_; }

private:
  std::array<double, 6> c_{};
};

} // namespace bipedmc
