#include "reference/dsp_reference.hpp"

namespace bipedmc {

DspReference::DspReference(const ReferenceConfig& config)
    : duration_(config.duration), q_{Quintic(config.x_h, config.duration),
                                     Quintic(config.y_h, config.duration),
                                     Quintic(config.theta_3, config.duration)} {}

ReferencePoint DspReference::at(double t) const {
  ReferencePoint r;
  for (int i = 0; i < kNumCoords; ++i)
    q_[i].evaluate(t, r.p[i], r.p_dot[i], r.p_ddot[i]);
  return r;
}

} // namespace bipedmc
