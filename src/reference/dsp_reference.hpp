// Reference trajectory of the DSP, p_d(t) = (x_h, y_h, theta_3); design in src/reference/README.md.
#pragma once

#include "base/types.hpp"
#include "reference/quintic.hpp"
#include "reference/reference_config.hpp"

namespace bipedmc {

/// p_d, p_dot_d, p_ddot_d at one time.
struct ReferencePoint {
  Vec3 p;      ///< [m, m, rad]
  Vec3 p_dot;  ///< [m/s, m/s, rad/s]
  Vec3 p_ddot; ///< [m/s^2, m/s^2, rad/s^2]
};

/// One quintic per coordinate over [0, duration]: C^2 (in fact C^infinity) inside the
/// DSP, and C^2 across its ends when the boundary data match the neighbouring SSPs.
class DspReference {
public:
  explicit DspReference(const ReferenceConfig& config);
  ReferencePoint at(double t) const;
  double duration() const { return duration_; }

private:
  double duration_;
  Quintic q_[kNumCoords];
};

} // namespace bipedmc
